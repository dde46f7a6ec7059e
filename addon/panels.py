"""The Mimic tab in the 3D viewport's sidebar (N panel)."""

import bpy


class _SidebarTab:
    """Where every Mimic panel lives: the 3D viewport's sidebar, tab "Mimic"."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Mimic"


class MIMIC_PT_main(_SidebarTab, bpy.types.Panel):
    bl_label = "Mimic"
    bl_idname = "MIMIC_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.mimic
        col = layout.column(align=True)
        col.prop(settings, "source")
        col.prop(settings, "target")
        layout.operator("mimic.import_bvh", icon="IMPORT")
        col = layout.column(align=True)
        col.prop(settings, "sensors")
        row = col.row(align=True)
        row.prop(settings, "epsilon")
        row.prop(settings, "smoothing")
        row = col.row(align=True)
        row.prop(settings, "mode", text="")
        row.prop(settings, "find_gaze")
        col.prop(settings, "key_tolerance")
        row = col.row(align=True)
        row.prop(settings, "plant_feet")
        row.prop(settings, "clearance")
        col.prop(settings, "root_motion")
        row = layout.row(align=True)
        row.scale_y = 1.3
        row.operator("mimic.abstract", icon="VIEWZOOM")
        row.operator("mimic.retarget", icon="ARMATURE_DATA")
        layout.operator("mimic.abstract_retarget", icon="PLAY")
        from .operators import why_not_ready
        why = why_not_ready(context, True)
        if why:
            layout.label(text=why, icon="INFO")


class MIMIC_PT_tags(_SidebarTab, bpy.types.Panel):
    bl_label = "Tags"
    bl_idname = "MIMIC_PT_tags"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        layout = self.layout
        row = layout.row(align=True)
        for kind, icon in (("SELF", "USER"), ("FIXED", "MESH_PLANE"), ("MOBILE", "OBJECT_DATA")):
            row.operator("mimic.tag_selected", text=kind.title(), icon=icon).tag_type = kind
        row.operator("mimic.tag_selected", text="", icon="X").tag_type = "NONE"
        layout.operator("mimic.add_mouth", icon="USER")
        tagged = [o for o in context.scene.objects if "mimic_tag" in o.keys()]
        if not tagged:
            layout.label(text="No tagged objects", icon="INFO")
        box = layout.column(align=True)
        for obj in tagged:
            line = box.row(align=True)
            line.label(text=obj.name, icon="EMPTY_AXIS" if obj.type == "EMPTY" else "OBJECT_DATA")
            kind = str(obj["mimic_tag"])
            status = f" · {obj.get('mimic_status', 'FREE')}" if kind == "MOBILE" else ""
            line.label(text=kind + status)


def _list_row(layout, item, icon, error_text):
    """[x] frame (click to jump) | tag | error: one row of the constraint and gaze lists."""
    row = layout.row(align=True)
    row.prop(item, "enabled", text="")
    split = row.split(factor=0.22, align=True)
    op = split.operator("mimic.jump_to_constraint", text=str(item.frame), emboss=False)
    op.frame = item.frame
    split = split.split(factor=0.7, align=True)
    split.label(text=item.tag, icon=icon)
    split.label(text=error_text)


class MIMIC_UL_constraints(bpy.types.UIList):
    ICONS = {"SELF": "USER", "FIXED": "MESH_PLANE", "MOBILE": "OBJECT_DATA"}

    def draw_item(self, _context, layout, _data, item, _icon, _active, _propname):
        error = f"{item.error_after * 1000:.1f} mm" if item.error_after >= 0 else ""
        _list_row(layout, item, self.ICONS.get(item.type, "DOT"), error)


class MIMIC_UL_gaze(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active, _propname):
        _list_row(layout, item, "HIDE_OFF", f"{item.error_after_deg:.1f}°" if item.error_after_deg >= 0 else "")


class MIMIC_UL_bone_map(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active, _propname):
        row = layout.row(align=True)
        row.label(text=item.role)
        row.prop(item, "source_bone", text="")
        row.prop(item, "target_bone", text="")


class MIMIC_PT_constraints(_SidebarTab, bpy.types.Panel):
    bl_label = "Constraints"
    bl_idname = "MIMIC_PT_constraints"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        s = context.scene.mimic
        layout = self.layout
        layout.template_list("MIMIC_UL_constraints", "", s, "constraints", s, "constraint_index", rows=4)
        if 0 <= s.constraint_index < len(s.constraints):
            item = s.constraints[s.constraint_index]
            col = layout.column(align=True)
            col.prop(item, "frame")
            row = col.row(align=True)
            row.prop(item, "hold_start")
            row.prop(item, "hold_end")
            if item.type != "SELF":
                col.prop(item, "location")
            col.label(text=f"{item.sensor}: {item.action.lower()}, {item.distance * 100:.1f} cm away")
        layout.label(text="Gaze")
        layout.template_list("MIMIC_UL_gaze", "", s, "gaze", s, "gaze_index", rows=2)


class MIMIC_PT_bone_map(_SidebarTab, bpy.types.Panel):
    bl_label = "Bone Map"
    bl_idname = "MIMIC_PT_bone_map"
    bl_parent_id = "MIMIC_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        s = context.scene.mimic
        layout = self.layout
        col = layout.column(align=True)
        for which, obj in (("Source", s.source), ("Target", s.target)):
            if obj is not None:
                col.label(text=f"{which}: {preset_label(obj)}", icon="ARMATURE_DATA")
        layout.template_list("MIMIC_UL_bone_map", "", s, "bone_map", s, "bone_map_index", rows=5)
        row = layout.row(align=True)
        row.operator("mimic.load_bone_map", icon="IMPORT")
        row.operator("mimic.save_bone_map", icon="EXPORT")


def preset_label(armature):
    """The known rig an armature's bone names match ("Mixamo", ..., "Generic")."""
    from .native import core
    return core.match_rig_preset([b.name for b in armature.data.bones])[1]


classes = (MIMIC_UL_constraints, MIMIC_UL_gaze, MIMIC_UL_bone_map, MIMIC_PT_main, MIMIC_PT_tags,
           MIMIC_PT_constraints, MIMIC_PT_bone_map)

"""The Mimic tab in the 3D viewport's sidebar (N panel).

Laid out for the default sidebar width: one setting a row with its label beside it
(use_property_split, as Blender's own panels), sub-panels for settings, tags, constraints,
gaze and the bone map; lengths and times carry units; frames are scene frames.
"""

import json
import textwrap

import bpy

from ..blender import tag_props
from ..core import report, settings_schema
from .operators import RUNNING, why_not_ready


class _SidebarTab:
    """Where every Mimic panel lives: the 3D viewport's sidebar, tab "Mimic"."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Mimic"


def _split(layout):
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


class MIMIC_PT_main(_SidebarTab, bpy.types.Panel):
    bl_label = "Mimic"
    bl_idname = "MIMIC_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.mimic
        col = layout.column(align=True)
        # Each name on a row of its own, the label above: the panel's whole width for the name
        # ("adult_drink_from_mug", "Armature.001" are cut beside a label at the default width).
        for prop in ("source", "target"):
            col.label(text=settings.bl_rna.properties[prop].name)
            col.prop(settings, prop, text="")
        layout.operator("mimic.import_bvh", text="Import BVH", icon="IMPORT")
        row = layout.row(align=True)
        row.operator("mimic.import_clip", text="Clip FBX/glTF", icon="IMPORT")
        row.operator("mimic.import_character", text="Character", icon="IMPORT")
        col = layout.column(align=True)
        row = col.row(align=True)
        row.scale_y = 1.3
        row.operator("mimic.abstract", icon="VIEWZOOM")
        row.operator("mimic.retarget", icon="ARMATURE_DATA")
        col.operator("mimic.abstract_retarget", icon="PLAY")
        col.operator("mimic.frame_result", icon="ZOOM_ALL")
        row = layout.row(align=True)
        row.operator("mimic.export_fbx", text="Export FBX", icon="EXPORT")
        row.operator("mimic.export_glb", text="Export GLB", icon="EXPORT")
        # One status row, always drawn: when it came and went, the panels below moved under the
        # pointer (a click aimed at Fixed landed on Add Mouth Site).
        layout.label(**status_line(context))


def status_line(context):
    """The main panel's one status row (text and icon): why the buttons are grey, an edited
    list's note, or ready."""
    settings = context.scene.mimic
    if RUNNING:
        return {"text": f"Running {RUNNING['label']}...", "icon": "SORTTIME"}
    why = why_not_ready(context, True)
    if why:
        return {"text": why, "icon": "INFO"}
    if any(i.edited for i in settings.constraints) or any(i.edited for i in settings.gaze):
        return {"text": "List edited: Retarget keeps edits", "icon": "INFO"}
    return {"text": "Ready", "icon": "CHECKMARK"}


def _labelled(layout, data, prop):
    """Label | field at half the width each: Blender's property split gives labels 40 %, which
    cuts "Interpolation" and "Key Tolerance" in a default-width sidebar."""
    split = layout.split(factor=0.5, align=True)
    row = split.row()
    row.alignment = "RIGHT"
    row.label(text=data.bl_rna.properties[prop].name)
    split.prop(data, prop, text="")


class MIMIC_PT_settings(_SidebarTab, bpy.types.Panel):
    bl_label = "Settings"
    bl_idname = "MIMIC_PT_settings"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        s = context.scene.mimic
        col = self.layout.column()
        fields = [f for f in settings_schema.FIELDS if f.prop]  # the switches under "Keep", the rest above
        for f in fields:
            if f.type is not bool:
                _labelled(col, s, f.prop)
        col = _split(self.layout.column(heading="Keep"))
        for f in fields:
            if f.type is bool:
                col.prop(s, f.prop)


class MIMIC_PT_tags(_SidebarTab, bpy.types.Panel):
    bl_label = "Tags"
    bl_idname = "MIMIC_PT_tags"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        layout = self.layout
        layout.operator("mimic.demo_props", icon="MESH_CUBE")
        layout.label(text="Tag Selected Objects")
        col = layout.column(align=True)
        row = col.row(align=True)
        for kind in ("SELF", "FIXED", "MOBILE"):
            row.operator("mimic.tag_selected", text=kind.title()).tag_type = kind
        row = col.row(align=True)
        row.operator("mimic.add_mouth", icon="USER")
        row.operator("mimic.tag_selected", text="", icon="X").tag_type = "NONE"
        tagged = tag_props.tagged_objects(context.scene)
        if not tagged:
            layout.label(text="No tagged objects", icon="INFO")
        col = layout.column(align=True)
        active = context.view_layer.objects.active
        for obj in tagged:
            row = col.row(align=True)
            icon = "EMPTY_AXIS" if obj.type == "EMPTY" else "OBJECT_DATA"
            row.operator("mimic.select_tag", text=obj.name, icon=icon, emboss=False,
                         depress=obj == active).name = obj.name
            row.label(text=str(obj[tag_props.TAG]).title())
        if active is not None and tag_props.is_tagged(active):
            tag = active.mimic_tag_props
            box = _split(layout.box().column())
            box.label(text=active.name, icon="OBJECT_DATA")
            box.prop(tag, "type")
            if tag.type == "MOBILE":
                box.prop(tag, "status")
            row = box.row(heading="Threshold")
            row.prop(tag, "use_epsilon", text="")
            sub = row.row()
            sub.active = tag.use_epsilon
            sub.prop(tag, "epsilon", text="")
            box.prop_search(tag, "figure", context.scene, "objects")


def _list_row(layout, item, index, kind, icon, error_text):
    """[x] frame (click: select and jump) | tag | error: one row of the constraint and gaze lists."""
    row = layout.row(align=True)
    row.prop(item, "enabled", text="")
    # frame | tag | error at 20 / 50 / 30 %: the tag column holds "mug_handle" at the default width
    split = row.split(factor=0.2, align=True)
    op = split.operator("mimic.jump_to_constraint", text=str(item.frame), emboss=False)
    op.frame, op.index, op.list = item.frame, index, kind
    split = split.split(factor=0.62, align=True)
    split.label(text=item.tag)
    split.label(text=error_text)


class MIMIC_UL_constraints(bpy.types.UIList):
    ICONS = {"SELF": "USER", "FIXED": "MESH_PLANE", "MOBILE": "OBJECT_DATA"}

    def draw_item(self, _context, layout, _data, item, _icon, _active, _propname, index=0):
        error = f"{item.error_after * 1000:.2f} mm" if item.error_after >= 0 else ""
        _list_row(layout, item, index, "CONSTRAINTS", self.ICONS.get(item.type, "DOT"), error)


class MIMIC_UL_gaze(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active, _propname, index=0):
        error = f"{item.error_after_deg:.2f}°" if item.error_after_deg >= 0 else ""
        _list_row(layout, item, index, "GAZE", "HIDE_OFF", error)


def _role_name(role):
    return role.replace("_", " ").title()


class MIMIC_UL_bone_map(bpy.types.UIList):
    """Role | target bone; the selected row's bones are picked below the list."""

    def draw_item(self, _context, layout, _data, item, _icon, _active, _propname, _index=0):
        split = layout.split(factor=0.5)
        split.label(text=_role_name(item.role))
        split.label(text=item.target_bone or "-")


def _describe(item):
    """What the contact means, in two short lines: "rHand near mouth", "14.3 cm (within 15 cm)"."""
    def length(metres):
        return bpy.utils.units.to_string("METRIC", "LENGTH", metres, precision=1)
    verb = {"GRASP": "takes", "RELEASE": "puts down on", "CONTACT": "at"}.get(item.action, "at")
    if item.type == "SELF":
        verb = "near"
    distance = length(item.distance) + (f" (within {length(item.epsilon)})" if item.epsilon > 0 else "")
    return f"{item.sensor} {verb} {item.tag}", distance


class MIMIC_PT_constraints(_SidebarTab, bpy.types.Panel):
    bl_label = "Constraints"
    bl_idname = "MIMIC_PT_constraints"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        s = context.scene.mimic
        layout = self.layout
        layout.template_list("MIMIC_UL_constraints", "", s, "constraints", s, "constraint_index", rows=3)
        if not s.constraints:
            _near_misses(context, layout, s)
        if 0 <= s.constraint_index < len(s.constraints):
            item = s.constraints[s.constraint_index]
            what, distance = _describe(item)
            col = layout.column(align=True)
            col.label(text=what, icon=MIMIC_UL_constraints.ICONS.get(item.type, "DOT"))
            col.label(text=distance, icon="BLANK1")
            col = _split(layout.column(align=True))
            col.prop(item, "frame")
            col.prop(item, "hold_start", text="Hold Start")
            col.prop(item, "hold_end", text="End")
            if item.type != "SELF":
                col.prop(item, "location")


def _near_misses(context, layout, settings):
    """When the last run kept no constraint: report.near_miss_lines (per sensor and tag the
    closest approach, its frame and the threshold, bpy-free) under the empty list, each line
    wrapped to the sidebar's width."""
    if not settings.last_report:
        return
    col = layout.column(align=True)
    for line in report.near_miss_lines(json.loads(settings.last_report)):
        _wrapped(context, col, line, "INFO")


def _wrapped(context, layout, text, icon):
    """A long text as label rows that fit the region (about 6.5 px a character of the widget font
    at UI scale 1, less the icon and the margins): the first row with the icon, the rest indented."""
    width = context.region.width if context.region else 300
    chars = max(20, int((width - 60) / (6.5 * context.preferences.view.ui_scale)))
    for i, row in enumerate(textwrap.wrap(text, chars)):
        layout.label(text=row, icon=icon if i == 0 else "BLANK1")


class MIMIC_PT_gaze(_SidebarTab, bpy.types.Panel):
    bl_label = "Gaze"
    bl_idname = "MIMIC_PT_gaze"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        s = context.scene.mimic
        self.layout.template_list("MIMIC_UL_gaze", "", s, "gaze", s, "gaze_index", rows=2)
        if 0 <= s.gaze_index < len(s.gaze):
            col = _split(self.layout.column(align=True))
            col.prop(s.gaze[s.gaze_index], "frame")


class MIMIC_PT_bone_map(_SidebarTab, bpy.types.Panel):
    bl_label = "Bone Map"
    bl_idname = "MIMIC_PT_bone_map"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        s = context.scene.mimic
        layout = self.layout
        col = layout.column(align=True)
        for which, obj in (("Source", s.source), ("Target", s.target)):
            if obj is not None:  # the rig the names match, on a line of its own (the names are long)
                col.label(text=f"{which} rig:")
                col.label(text=preset_label(obj), icon="ARMATURE_DATA")
        split = layout.split(factor=0.5)
        split.label(text="Role")
        split.label(text="Target Bone")
        layout.template_list("MIMIC_UL_bone_map", "", s, "bone_map", s, "bone_map_index", rows=4)
        if 0 <= s.bone_map_index < len(s.bone_map):
            item = s.bone_map[s.bone_map_index]
            col = _split(layout.column(align=True))
            col.label(text=_role_name(item.role))
            for prop, rig, text in (("source_bone", s.source, "Source"), ("target_bone", s.target, "Target")):
                if rig is not None and rig.type == "ARMATURE":
                    col.prop_search(item, prop, rig.data, "bones", text=text)
                else:
                    col.prop(item, prop, text=text)
        row = layout.row(align=True)
        row.operator("mimic.load_bone_map", text="Load", icon="IMPORT")
        row.operator("mimic.save_bone_map", text="Save", icon="EXPORT")


def preset_label(armature):
    """The known rig an armature's bone names match ("Mixamo", ..., "Generic")."""
    from ..core.native import core
    return core.match_rig_preset([b.name for b in armature.data.bones])[1]


classes = (MIMIC_UL_constraints, MIMIC_UL_gaze, MIMIC_UL_bone_map, MIMIC_PT_main, MIMIC_PT_settings, MIMIC_PT_tags,
           MIMIC_PT_constraints, MIMIC_PT_gaze, MIMIC_PT_bone_map)

"""The Mimic tab in the 3D viewport's sidebar (N panel)."""

import bpy


class MIMIC_PT_main(bpy.types.Panel):
    bl_label = "Mimic"
    bl_idname = "MIMIC_PT_main"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Mimic"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.mimic
        col = layout.column(align=True)
        col.prop(settings, "source")
        col.prop(settings, "target")
        layout.operator("mimic.import_bvh", icon="IMPORT")


class MIMIC_PT_tags(bpy.types.Panel):
    bl_label = "Tags"
    bl_idname = "MIMIC_PT_tags"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Mimic"
    bl_parent_id = "MIMIC_PT_main"

    def draw(self, context):
        layout = self.layout
        row = layout.row(align=True)
        for kind, icon in (("SELF", "USER"), ("FIXED", "MESH_PLANE"), ("MOBILE", "OBJECT_DATA")):
            row.operator("mimic.tag_selected", text=kind.title(), icon=icon).tag_type = kind
        row.operator("mimic.tag_selected", text="", icon="X").tag_type = "NONE"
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


classes = (MIMIC_PT_main, MIMIC_PT_tags)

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


classes = (MIMIC_PT_main,)

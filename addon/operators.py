"""Operators: thin wrappers that gather settings, call the pipeline, report MimicError."""

import time

import bpy
from bpy_extras.io_utils import ImportHelper

from . import bridge
from .errors import MimicError


class MIMIC_OT_import_bvh(bpy.types.Operator, ImportHelper):
    """Import a BVH motion capture file as an animated armature (Mimic's native reader)"""

    bl_idname = "mimic.import_bvh"
    bl_label = "Import BVH (Mimic)"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".bvh"
    filter_glob: bpy.props.StringProperty(default="*.bvh", options={"HIDDEN"})
    unit_scale: bpy.props.FloatProperty(
        name="Scale", default=0.0, min=0.0, soft_max=1.0, precision=5,
        description="Metres per file unit; 0 detects cm, m, mm, inches or CMU units from the body size")
    set_scene_timing: bpy.props.BoolProperty(
        name="Set Scene Frame Rate and Range", default=True,
        description="Set the scene's fps and frame range to the clip's")
    use_as_source: bpy.props.BoolProperty(
        name="Use as Mimic Source", default=True,
        description="Pick the imported armature as Mimic's source")

    def execute(self, context):
        start = time.perf_counter()
        try:
            obj, clip = bridge.import_bvh(context, self.filepath, self.unit_scale,
                                          set_timing=self.set_scene_timing)
        except MimicError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        for warning in clip.warnings:
            self.report({"WARNING"}, warning)
        if self.use_as_source and hasattr(context.scene, "mimic"):
            context.scene.mimic.source = obj
        elapsed = time.perf_counter() - start
        self.report({"INFO"}, f"Imported {clip.motion.num_frames} frames of {clip.skeleton.num_joints} joints "
                              f"({clip.units}) in {elapsed:.2f} s")
        return {"FINISHED"}


class MIMIC_OT_tag_selected(bpy.types.Operator):
    """Tag the selected objects for Mimic (writes the mimic_tag custom property)"""

    bl_idname = "mimic.tag_selected"
    bl_label = "Tag Selected"
    bl_options = {"REGISTER", "UNDO"}

    tag_type: bpy.props.EnumProperty(
        name="Type",
        items=[("SELF", "Self", "A site on the source's own body (parent it to a bone)"),
               ("FIXED", "Fixed", "An object that does not move (table, floor)"),
               ("MOBILE", "Mobile", "An object the character picks up and moves (mug)"),
               ("NONE", "Untag", "Remove Mimic's tag properties")])

    @classmethod
    def poll(cls, context):
        if not context.selected_objects:
            cls.poll_message_set("Select the objects to tag")
            return False
        return True

    def execute(self, context):
        keys = ("mimic_tag", "mimic_status", "mimic_figure", "mimic_epsilon")
        for obj in context.selected_objects:
            if obj.type == "ARMATURE":
                continue
            if self.tag_type == "NONE":
                for key in keys:
                    if key in obj.keys():
                        del obj[key]
                continue
            obj["mimic_tag"] = self.tag_type
            if self.tag_type == "MOBILE" and "mimic_status" not in obj.keys():
                obj["mimic_status"] = "FREE"
        return {"FINISHED"}


def _menu_import(self, _context):
    self.layout.operator(MIMIC_OT_import_bvh.bl_idname, text="BVH (Mimic) (.bvh)")


classes = (MIMIC_OT_import_bvh, MIMIC_OT_tag_selected)


def add_menu_entries():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def remove_menu_entries():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)

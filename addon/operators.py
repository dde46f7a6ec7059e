"""Operators: thin wrappers that gather settings, call the pipeline, report MimicError."""

import time

import bpy
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import bone_map_file, bridge, scene, tag_objects
from .errors import MimicError


def why_not_ready(context, need_target):
    """The reason an Abstract/Retarget button is disabled, or None."""
    s = getattr(context.scene, "mimic", None)
    if s is None:
        return "Mimic is not registered"
    if s.source is None:
        return "Pick a source armature"
    if s.source.animation_data is None or s.source.animation_data.action is None:
        return f"Source '{s.source.name}' has no action"
    if need_target:
        if s.target is None:
            return "Pick a target armature"
        if s.target == s.source:
            return "Source and target must differ"
    return None


class _MimicRun:
    bl_options = {"REGISTER", "UNDO"}
    need_target = True

    @classmethod
    def poll(cls, context):
        why = why_not_ready(context, cls.need_target)
        if why:
            cls.poll_message_set(why)
        return why is None

    def execute(self, context):
        wm = context.window_manager
        wm.progress_begin(0, len(scene.STAGES))
        start = time.perf_counter()
        try:
            message = self.run(context, lambda stage: wm.progress_update(scene.STAGES.index(stage)))
        except MimicError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report({"INFO"}, f"{message} ({time.perf_counter() - start:.2f} s)")
        return {"FINISHED"}


class MIMIC_OT_abstract(_MimicRun, bpy.types.Operator):
    """Find the spatial and gaze constraints of the source's motion near the tagged objects"""

    bl_idname = "mimic.abstract"
    bl_label = "Abstract"
    need_target = False

    def run(self, context, progress):
        clip, abstraction = scene.abstract(context, progress=progress)
        _report_warnings(self, clip.warnings)
        return f"Found {len(abstraction.constraints)} constraints and {len(abstraction.gaze)} gaze targets"


class MIMIC_OT_retarget(_MimicRun, bpy.types.Operator):
    """Retarget the source's motion onto the target, keeping the listed constraints"""

    bl_idname = "mimic.retarget"
    bl_label = "Retarget"

    def run(self, context, progress):
        clip, *_, data = scene.retarget(context, use_stored=True, progress=progress)
        _report_warnings(self, clip.warnings)
        return _summary(data)


class MIMIC_OT_abstract_retarget(_MimicRun, bpy.types.Operator):
    """Abstract, then Retarget, in one step"""

    bl_idname = "mimic.abstract_retarget"
    bl_label = "Abstract & Retarget"

    def run(self, context, progress):
        clip, *_, data = scene.retarget(context, use_stored=False, progress=progress)
        _report_warnings(self, clip.warnings)
        return _summary(data)


def _report_warnings(operator, warnings):
    for warning in warnings:
        operator.report({"WARNING"}, warning)


def _summary(data):
    kept = [c for c in data["constraints"] if c["error_after"] is not None]
    worst = max((c["error_after"] for c in kept), default=0.0)
    return f"Retargeted with {len(kept)} constraints, worst error {worst * 1000:.2f} mm"


class MIMIC_OT_jump_to_constraint(bpy.types.Operator):
    """Go to this constraint's frame"""

    bl_idname = "mimic.jump_to_constraint"
    bl_label = "Jump to Constraint"
    frame: bpy.props.IntProperty()

    def execute(self, context):
        context.scene.frame_set(self.frame + context.scene.frame_start)
        return {"FINISHED"}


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
            obj, info = bridge.import_bvh(context, self.filepath, self.unit_scale,
                                          set_timing=self.set_scene_timing)
        except MimicError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        _report_warnings(self, info.warnings)
        if self.use_as_source and hasattr(context.scene, "mimic"):
            context.scene.mimic.source = obj
        elapsed = time.perf_counter() - start
        self.report({"INFO"}, f"Imported {info.num_frames} frames of {info.num_joints} joints "
                              f"({info.units}) in {elapsed:.2f} s")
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


class MIMIC_OT_add_mouth(bpy.types.Operator):
    """Add a SELF tag "mouth" on the source's head bone, placed from the rig's eyes or head"""

    bl_idname = "mimic.add_mouth"
    bl_label = "Add Mouth Site"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        s = getattr(context.scene, "mimic", None)
        if s is None or s.source is None:
            cls.poll_message_set("Pick a source armature")
            return False
        return True

    def execute(self, context):
        try:
            empty = tag_objects.add_mouth_site(context, context.scene.mimic.source)
        except MimicError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Added '{empty.name}' on bone '{empty.parent_bone}'")
        return {"FINISHED"}


class _BoneMapFileOperator:
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return getattr(context.scene, "mimic", None) is not None


class MIMIC_OT_save_bone_map(_BoneMapFileOperator, bpy.types.Operator, ExportHelper):
    """Save the Bone Map list (source and target bones per role) as a bone-map JSON file"""

    bl_idname = "mimic.save_bone_map"
    bl_label = "Save Bone Map"

    def execute(self, context):
        items = context.scene.mimic.bone_map
        source = {i.role: i.source_bone for i in items if i.source_bone}
        target = {i.role: i.target_bone for i in items if i.target_bone}
        try:
            bone_map_file.save(self.filepath, source, target)
        except (MimicError, OSError) as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Saved {len(source)} source and {len(target)} target roles to {self.filepath}")
        return {"FINISHED"}


class MIMIC_OT_load_bone_map(_BoneMapFileOperator, bpy.types.Operator, ImportHelper):
    """Replace the Bone Map list with a bone-map JSON file's roles"""

    bl_idname = "mimic.load_bone_map"
    bl_label = "Load Bone Map"

    def execute(self, context):
        try:
            maps = bone_map_file.load(self.filepath)
        except MimicError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        items = context.scene.mimic.bone_map
        items.clear()
        for role in sorted(set(maps.source) | set(maps.target)):
            item = items.add()
            item.role = role
            item.source_bone = maps.source.get(role, "")
            item.target_bone = maps.target.get(role, "")
        self.report({"INFO"}, f"Loaded {len(maps.source)} source and {len(maps.target)} target roles")
        return {"FINISHED"}


def _menu_import(self, _context):
    self.layout.operator(MIMIC_OT_import_bvh.bl_idname, text="BVH (Mimic) (.bvh)")


classes = (MIMIC_OT_import_bvh, MIMIC_OT_tag_selected, MIMIC_OT_abstract, MIMIC_OT_retarget,
           MIMIC_OT_abstract_retarget, MIMIC_OT_jump_to_constraint, MIMIC_OT_add_mouth, MIMIC_OT_save_bone_map,
           MIMIC_OT_load_bone_map)


def add_menu_entries():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def remove_menu_entries():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)

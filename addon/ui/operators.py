"""Operators: thin wrappers that gather settings, call the pipeline, report MimicError."""

import time

import bpy
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..blender import anim, bake, bridge, scene, scene_files, tag_objects, tag_props
from ..core import bone_map_file, tags
from ..core import report as mimic_report
from ..core.errors import MimicError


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


def report(operator, kind, message):
    """operator.report, also kept in window_manager.mimic_messages (the last operation's reports)."""
    operator.report({kind}, message)
    wm = bpy.context.window_manager
    if hasattr(wm, "mimic_messages"):
        wm.mimic_messages = (wm.mimic_messages + "\n" if wm.mimic_messages else "") + f"{kind}: {message}"


def _begin_messages():
    wm = bpy.context.window_manager
    if hasattr(wm, "mimic_messages"):
        wm.mimic_messages = ""


RUNNING = {}  # the run in progress (its label), for the panel's status row


class _MimicRun:
    """A run with a word on screen while it works: invoked from a button, it first shows
    "Running <label>..." (status bar, the panel's status row, a wait cursor), lets Blender
    draw that, then runs (a blocking call: nothing would be drawn until it ended). Scripts
    call execute directly."""

    bl_options = {"REGISTER", "UNDO"}
    need_target = True

    @classmethod
    def poll(cls, context):
        why = why_not_ready(context, cls.need_target)
        if why:
            cls.poll_message_set(why)
        return why is None

    def invoke(self, context, _event):
        if context.window is None:
            return self.execute(context)
        RUNNING["label"] = self.bl_label
        context.workspace.status_text_set(f"Mimic: running {self.bl_label}...")
        context.window.cursor_modal_set("WAIT")
        _redraw_sidebars(context)
        self._timer = context.window_manager.event_timer_add(0.05, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"RUNNING_MODAL"}  # the run starts at the first tick, after the word is drawn
        context.window_manager.event_timer_remove(self._timer)
        try:
            return self.execute(context)
        finally:
            RUNNING.clear()
            context.workspace.status_text_set(None)
            context.window.cursor_modal_restore()
            _redraw_sidebars(context)

    def execute(self, context):
        wm = context.window_manager
        _begin_messages()
        wm.progress_begin(0, len(scene.STAGES))
        start = time.perf_counter()
        try:
            message = self.run(context, lambda stage: wm.progress_update(scene.STAGES.index(stage)))
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        report(self, "INFO", f"{message} ({time.perf_counter() - start:.2f} s)")
        return {"FINISHED"}


def _redraw_sidebars(context):
    for area in context.window.screen.areas:
        if area.type == "VIEW_3D":
            area.tag_redraw()


class MIMIC_OT_abstract(_MimicRun, bpy.types.Operator):
    """Find the spatial and gaze constraints of the source's motion near the tagged objects"""

    bl_idname = "mimic.abstract"
    bl_label = "Abstract"
    need_target = False

    def run(self, context, progress):
        clip, abstraction = scene.abstract(context, progress=progress)
        _report_warnings(self, clip.warnings)
        return f"Found {len(abstraction.constraints)} constraints and {len(abstraction.gaze)} gaze targets"


class _Retarget(_MimicRun):
    use_stored = True  # Retarget keeps the constraint list as the user left it; Abstract & Retarget finds it anew

    def run(self, context, progress):
        clip, *_, data = scene.retarget(context, use_stored=self.use_stored, progress=progress)
        _report_warnings(self, clip.warnings)
        return _summary(data)


class MIMIC_OT_retarget(_Retarget, bpy.types.Operator):
    """Retarget the source's motion onto the target, keeping the listed constraints"""

    bl_idname = "mimic.retarget"
    bl_label = "Retarget"


class MIMIC_OT_abstract_retarget(_Retarget, bpy.types.Operator):
    """Find the constraints again, then Retarget, in one step (edits in the constraint list are replaced: """ \
        """use Retarget to keep them)"""

    bl_idname = "mimic.abstract_retarget"
    bl_label = "Abstract & Retarget"
    use_stored = False


def _report_warnings(operator, warnings):
    for warning in warnings:
        report(operator, "WARNING", warning)


def _summary(data):
    kept = [c for c in data["constraints"] if c["error_after"] is not None]
    worst = max((c["error_after"] for c in kept), default=0.0)
    text = f"Retargeted with {len(kept)} constraints, worst error {worst * 1000:.2f} mm"
    misses = mimic_report.near_miss_lines(data)
    if not kept and misses:  # why nothing was found: the closest approach (all of them in the panel)
        text += f"; closest: {misses[0]}"
    return text


class MIMIC_OT_jump_to_constraint(bpy.types.Operator):
    """Select this constraint and go to its frame"""

    bl_idname = "mimic.jump_to_constraint"
    bl_label = "Jump to Constraint"
    frame: bpy.props.IntProperty(description="Scene frame")
    index: bpy.props.IntProperty(default=-1, description="Row to select in the list")
    list: bpy.props.EnumProperty(items=[("CONSTRAINTS", "Constraints", ""), ("GAZE", "Gaze", "")])

    def execute(self, context):
        s = context.scene.mimic
        if self.index >= 0:
            if self.list == "GAZE":
                s.gaze_index = self.index
            else:
                s.constraint_index = self.index
        context.scene.frame_set(self.frame)
        return {"FINISHED"}


class MIMIC_OT_import_bvh(bpy.types.Operator, ImportHelper):
    """Import a BVH motion capture file as an animated armature (Mimic's native reader)"""

    bl_idname = "mimic.import_bvh"
    bl_label = "Import BVH (Mimic)"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".bvh"
    filter_glob: bpy.props.StringProperty(default="*.bvh", options={"HIDDEN"})
    detect_units: bpy.props.BoolProperty(
        name="Detect Units", default=True,
        description="Detect cm, m, mm, inches or CMU units from the body's size")
    unit_scale: bpy.props.FloatProperty(
        name="Metres per Unit", default=1.0, min=0.0, soft_min=1e-4, soft_max=1.0, precision=4,
        description="Metres per file unit, when units are not detected (0 also detects them)")
    set_scene_timing: bpy.props.BoolProperty(
        name="Set Scene Frame Rate and Range", default=True,
        description="Set the scene's fps and frame range to the clip's")
    use_as_source: bpy.props.BoolProperty(
        name="Use as Mimic Source", default=True,
        description="Pick the imported armature as Mimic's source")

    def draw(self, _context):
        # Checkboxes with their text beside them over the whole width: in the file browser's
        # narrow options region a property split cut "Set Frame Rate a..." (issue 30).
        layout = self.layout
        layout.use_property_decorate = False
        layout.prop(self, "detect_units")
        col = layout.column()
        col.active = not self.detect_units
        col.label(text="Metres per Unit")
        col.prop(self, "unit_scale", text="")
        layout.prop(self, "set_scene_timing", text="Set Frame Rate and Range")
        layout.prop(self, "use_as_source")

    def execute(self, context):
        _begin_messages()
        start = time.perf_counter()
        # A script's explicit unit_scale (e.g. unit_scale=0.01) is honoured as before.
        explicit = self.properties.is_property_set("unit_scale") and not self.properties.is_property_set(
            "detect_units")
        scale = self.unit_scale if (explicit or not self.detect_units) else 0.0
        scene = context.scene
        source = scene.mimic.source if hasattr(scene, "mimic") else None
        keep = bridge.source_frame_range(context, source) if source is not None and not self.use_as_source else None
        try:
            obj, info = bridge.import_bvh(context, self.filepath, scale, set_timing=self.set_scene_timing)
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        _report_warnings(self, info.warnings)
        if self.set_scene_timing and keep is not None:
            # Not the source: the range still shows all of the source's clip.
            scene.frame_start, scene.frame_end = min(scene.frame_start, keep[0]), max(scene.frame_end, keep[1])
        if self.use_as_source and hasattr(scene, "mimic"):
            kept = scene.frame_start, scene.frame_end
            scene.mimic.source = obj  # (a pick sets the scene range from the source's action)
            if not self.set_scene_timing:
                scene.frame_start, scene.frame_end = kept
        if self.set_scene_timing:
            frame_timelines(context)
        elapsed = time.perf_counter() - start
        report(self, "INFO", f"Imported '{obj.name}': {info.num_frames} frames of {info.num_joints} joints "
                             f"({info.units}) in {elapsed:.2f} s; scene frames {scene.frame_start}-{scene.frame_end}")
        return {"FINISHED"}


def frame_timelines(context):
    """Show the scene's whole frame range in every timeline and dope sheet of the window."""
    screen = context.window.screen if context.window else None
    if screen is None:
        return
    for area in screen.areas:
        if area.type not in {"DOPESHEET_EDITOR", "GRAPH_EDITOR", "NLA_EDITOR"}:
            continue
        region = next((r for r in area.regions if r.type == "WINDOW"), None)
        if region is None:
            continue
        view_all = {"DOPESHEET_EDITOR": bpy.ops.action.view_all, "GRAPH_EDITOR": bpy.ops.graph.view_all,
                    "NLA_EDITOR": bpy.ops.nla.view_all}[area.type]
        with context.temp_override(window=context.window, area=area, region=region):
            view_all()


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
        _begin_messages()
        source = getattr(context.scene, "mimic", None) and context.scene.mimic.source
        done, armatures = [], []
        for obj in context.selected_objects:
            if obj.type == "ARMATURE":
                armatures.append(obj.name)
                continue
            obj.mimic_tag_props.type = self.tag_type
            done.append(obj.name)
            if self.tag_type == "SELF" and (obj.parent is None or obj.parent != source or obj.parent_type != "BONE"):
                report(self, "WARNING", f"'{obj.name}' is tagged SELF but is not parented to a bone of the source "
                                        "armature: Abstract will refuse it (parent it to a bone, or use Add Mouth Site)")
        if armatures:
            names = ", ".join(f"'{n}'" for n in armatures)
            report(self, "WARNING" if done else "ERROR",
                   f"Armatures are not tagged ({names}): tag Empties or meshes; for a site on the body use "
                   "Add Mouth Site or parent an Empty to a bone")
        if not done:
            return {"CANCELLED"}
        what = "Untagged" if self.tag_type == "NONE" else f"Tagged {self.tag_type}:"
        report(self, "INFO", f"{what} {', '.join(repr(n) for n in done)}")
        return {"FINISHED"}


class MIMIC_OT_select_tag(bpy.types.Operator):
    """Select this tagged object and make it active (its tag fields show below the list)"""

    bl_idname = "mimic.select_tag"
    bl_label = "Select Tagged Object"
    bl_options = {"REGISTER", "UNDO"}
    name: bpy.props.StringProperty()

    def execute(self, context):
        obj = context.scene.objects.get(self.name)
        if obj is None:
            report(self, "ERROR", f"no object '{self.name}' in the scene")
            return {"CANCELLED"}
        for other in context.selected_objects:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        return {"FINISHED"}


class MIMIC_OT_demo_props(bpy.types.Operator):
    """Build the walkthrough's table and mug (assets/demo_tags.json): box meshes with their
    origins at the contact points, untagged (tag them with Fixed and Mobile)"""

    bl_idname = "mimic.demo_props"
    bl_label = "Demo Props"
    bl_options = {"REGISTER", "UNDO"}
    filepath: bpy.props.StringProperty(
        name="Tags JSON", subtype="FILE_PATH",
        description="Tags JSON whose FIXED and MOBILE tags become props (empty: the repository's "
                    "assets/demo_tags.json)")

    def execute(self, context):
        _begin_messages()
        path = self.filepath or tags.demo_tags_path()
        try:
            specs = tags.load_json(path)
            made = tag_objects.add_props(context, specs, context.collection or context.scene.collection)
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        report(self, "INFO", f"Added {', '.join(repr(o.name) for o in made)} from {path}, origins at the contact "
                             "points: tag them with Fixed / Mobile")
        return {"FINISHED"}


class MIMIC_OT_frame_result(bpy.types.Operator):
    """Frame the source, the target and the tagged objects in the 3D viewport"""

    bl_idname = "mimic.frame_result"
    bl_label = "Frame Result"

    @classmethod
    def poll(cls, context):
        s = getattr(context.scene, "mimic", None)
        if s is None or s.source is None or s.target is None:
            cls.poll_message_set("Pick a source and a target armature")
            return False
        return True

    def execute(self, context):
        s = context.scene.mimic
        objects = [s.source, s.target] + tag_props.tagged_objects(context.scene)
        result = bpy.data.collections.get(bake.RESULT_COLLECTION)
        if result is not None:
            objects += list(result.objects)
        areas = [a for a in (context.window.screen.areas if context.window else ()) if a.type == "VIEW_3D"]
        if not areas:
            report(self, "ERROR", "no 3D viewport to frame the result in")
            return {"CANCELLED"}
        shown = [o for o in objects if o.visible_get()]
        if not shown:
            report(self, "ERROR", "the source, the target and the tagged objects are all hidden: nothing to frame")
            return {"CANCELLED"}
        selected = list(context.selected_objects)
        active = context.view_layer.objects.active
        for obj in selected:
            obj.select_set(False)
        for obj in shown:
            obj.select_set(True)
        try:
            for area in areas:
                region = next(r for r in area.regions if r.type == "WINDOW")
                with context.temp_override(area=area, region=region):
                    bpy.ops.view3d.view_selected()
        finally:
            for obj in shown:
                obj.select_set(False)
            for obj in selected:
                obj.select_set(True)
            context.view_layer.objects.active = active
        report(self, "INFO", f"Framed {', '.join(repr(o.name) for o in shown)}")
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
        _begin_messages()
        source = context.scene.mimic.source
        old = bpy.data.objects.get("mouth")
        was = old.parent.name if old is not None and old.parent is not None and old.parent != source else None
        try:
            empty = tag_objects.add_mouth_site(context, source)
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        moved = f" (moved from '{was}')" if was else ""
        report(self, "INFO", f"Added '{empty.name}' on bone '{empty.parent_bone}' of '{source.name}'{moved}")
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


class MIMIC_OT_import_clip(bpy.types.Operator, ImportHelper):
    """Import a motion clip from an FBX or glTF/GLB file (Blender's importers) as Mimic's source,
    at the clip's own frame rate"""

    bl_idname = "mimic.import_clip"
    bl_label = "Import Clip (FBX/glTF)"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".fbx"
    filter_glob: bpy.props.StringProperty(default="*.fbx;*.glb;*.gltf", options={"HIDDEN"})
    animation: bpy.props.StringProperty(
        name="Animation", default="",
        description="The take or animation to import (empty: the file's only one; a refusal lists them)")

    def execute(self, context):
        _begin_messages()
        try:
            obj, clip, fps = scene_files.import_clip(context, self.filepath, self.animation or None)
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        scene = context.scene
        if hasattr(scene, "mimic"):
            scene.mimic.source = obj
        frame_timelines(context)
        report(self, "INFO", f"Imported clip '{clip}' on '{obj.name}' at {fps:g} fps; scene frames "
                             f"{scene.frame_start}-{scene.frame_end}")
        return {"FINISHED"}


class MIMIC_OT_import_character(bpy.types.Operator, ImportHelper):
    """Import a character (its armature and the meshes it deforms) from a .blend, FBX or glTF/GLB
    file as Mimic's target; its own animations are dropped"""

    bl_idname = "mimic.import_character"
    bl_label = "Import Character"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".glb"
    filter_glob: bpy.props.StringProperty(default="*.blend;*.fbx;*.glb;*.gltf", options={"HIDDEN"})
    object_name: bpy.props.StringProperty(
        name="Armature", default="", description="The armature object to take (empty: the file's only one)")

    def execute(self, context):
        _begin_messages()
        spec = f"{self.filepath}:{self.object_name}" if self.object_name else self.filepath
        try:
            arm = scene_files.import_target(context, spec)
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        if hasattr(context.scene, "mimic"):
            context.scene.mimic.target = arm
        report(self, "INFO", f"Imported character '{arm.name}' ({len(arm.data.bones)} bones) from {self.filepath}")
        return {"FINISHED"}


class _ExportTarget(ExportHelper):
    """Write Mimic's target with the action it plays (the retargeted one) for a game engine."""

    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        s = getattr(context.scene, "mimic", None)
        if s is None or s.target is None:
            return False
        return anim.played_action(s.target) is not None

    def execute(self, context):
        _begin_messages()
        arm = context.scene.mimic.target
        try:
            scene_files.export_target(context, arm, self.filepath, self.file_format)
        except MimicError as err:
            report(self, "ERROR", str(err))
            return {"CANCELLED"}
        except RuntimeError as err:  # the exporter's own failure, one line
            report(self, "ERROR", f"{self.filepath}: Blender could not write it ({str(err).strip().splitlines()[-1]})")
            return {"CANCELLED"}
        report(self, "INFO", f"Wrote '{arm.name}' with '{anim.played_action(arm).name}' to {self.filepath}")
        return {"FINISHED"}


class MIMIC_OT_export_fbx(_ExportTarget, bpy.types.Operator):
    """Write the target with its retargeted action as FBX (deform bones, every frame keyed)"""

    bl_idname = "mimic.export_fbx"
    bl_label = "Export FBX"
    filename_ext = ".fbx"
    file_format = "fbx"
    filter_glob: bpy.props.StringProperty(default="*.fbx", options={"HIDDEN"})


class MIMIC_OT_export_glb(_ExportTarget, bpy.types.Operator):
    """Write the target with its retargeted action as GLB (deform bones, every frame keyed)"""

    bl_idname = "mimic.export_glb"
    bl_label = "Export GLB"
    filename_ext = ".glb"
    file_format = "glb"
    filter_glob: bpy.props.StringProperty(default="*.glb", options={"HIDDEN"})


def _menu_import(self, _context):
    self.layout.operator(MIMIC_OT_import_bvh.bl_idname, text="BVH (Mimic) (.bvh)")


classes = (MIMIC_OT_import_bvh, MIMIC_OT_tag_selected, MIMIC_OT_select_tag, MIMIC_OT_abstract, MIMIC_OT_retarget,
           MIMIC_OT_abstract_retarget, MIMIC_OT_jump_to_constraint, MIMIC_OT_add_mouth, MIMIC_OT_save_bone_map,
           MIMIC_OT_load_bone_map, MIMIC_OT_demo_props, MIMIC_OT_frame_result, MIMIC_OT_import_clip,
           MIMIC_OT_import_character, MIMIC_OT_export_fbx, MIMIC_OT_export_glb)


def add_menu_entries():
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def remove_menu_entries():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)

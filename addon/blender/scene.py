"""Abstract & Retarget on Blender scene objects (the orchestration): gathers inputs through the
bridge, runs the bpy-free pipeline, stores the editable constraint list and markers, and has
bake.py write the results. Shared by the operators and by cli.py inside Blender.

Results are non-destructive (docs/spec.md §5): a new action "<source action>.mimic" on the target
(replaced on re-run), animated copies of carried objects in the collection "Mimic Result".
Everything is computed before anything is written, so a refused run changes nothing.
Tags JSON as scene objects and the mouth site: tag_objects.py; the batch CLI: cli.py.
"""

import json
import time
from dataclasses import dataclass

import numpy as np

from . import bake, bridge, control_rig
from ..core import pipeline, report, settings_schema
from ..core.errors import MimicError
from ..core.native import call, core

STAGES = ("read", "abstract", "map", "bake")  # reported to a progress callback, in this order
MARKER_PREFIX = "mimic "  # Mimic's timeline markers: one per constraint and gaze, removed with the list


def remove_markers(scene):
    for m in [m for m in scene.timeline_markers if m.name.startswith(MARKER_PREFIX)]:
        scene.timeline_markers.remove(m)


def settings_from_scene(scene):
    s = scene.mimic
    overrides_src = {i.role: i.source_bone for i in s.bone_map if i.source_bone}
    overrides_tgt = {i.role: i.target_bone for i in s.bone_map if i.target_bone}
    return pipeline.Settings(**settings_schema.from_panel(s), source_map=overrides_src, target_map=overrides_tgt)


def source_clip(context, source):
    if source is None:
        raise MimicError("no source armature: pick one in the Mimic panel")
    skeleton, motion, start = bridge.read_source(context, source)
    action = source.animation_data.action if source.animation_data else None
    name = action.name if action else source.name
    units = source.get("mimic_bvh_units", "m")
    mpu = float(source.get("mimic_metres_per_unit", 1.0))
    clip = pipeline.Clip(skeleton, motion, name, units, mpu)
    clip.frame_start = start
    clip.warnings = []
    captured = source.get("mimic_bvh_fps")
    if captured and abs(captured - motion.fps) > 1e-6 * captured:
        # The keys are the capture's frames one to one; seconds-based settings (smoothing, holds)
        # mean the capture's seconds, so the clip keeps its rate and the user is told.
        clip.motion = call(core.Motion, motion.rotations, motion.translations, float(captured))
        clip.warnings.append(f"armature '{source.name}': the scene runs at {motion.fps:g} fps, the clip was captured "
                             f"at {captured:g} fps; Mimic times it at {captured:g} fps (frames stay one to one)")
    return clip


def _no_progress(_stage):
    pass


def abstract(context, settings=None, progress=_no_progress):
    """Find the constraints of the scene's source; store them in scene.mimic; return the Abstraction."""
    scene = context.scene
    source = scene.mimic.source
    settings = settings or settings_from_scene(scene)
    progress("read")
    clip = source_clip(context, source)
    progress("abstract")
    tag_specs = bridge.scene_tags(context, source, clip.frame_start)
    abstraction = pipeline.abstract(clip, tag_specs, settings)
    _store(scene, abstraction, clip.frame_start)
    scene.mimic.abstracted_source = source.name
    _set_markers(scene, abstraction, clip.frame_start)
    return clip, abstraction


def _store(scene, abstraction, frame_start, target_map=None):
    """The constraint and gaze lists (in scene frames: clip frame + frame_start) and the bone map."""
    s = scene.mimic
    s.list_frame_start = frame_start
    s.constraints.clear()
    for c in abstraction.constraints:
        item = s.constraints.add()
        item.cid, item.frame = int(c["id"]), int(c["frame"]) + frame_start
        item.hold_start, item.hold_end = int(c["hold"][0]) + frame_start, int(c["hold"][1]) + frame_start
        item.sensor, item.tag, item.type = c["sensor"], c["tag"], c["type"]
        item.action = c.get("action", "")
        item.distance = float(c["distance"])
        item.epsilon = float(abstraction.epsilons.get(c["tag"], -1.0))
        item.location = tuple(map(float, c["location_ws"]))
        item.edited = False
    s.gaze.clear()
    for g in abstraction.gaze:
        item = s.gaze.add()
        item.gid, item.frame, item.tag = int(g["id"]), int(g["frame"]) + frame_start, g["tag"]
        item.point = tuple(map(float, g["point"]))
        item.edited = False
    roles = {i.role: i for i in s.bone_map}
    for role in sorted(set(abstraction.source_map) | set(target_map or {})):
        item = roles.get(role)
        if item is None:
            item = roles[role] = s.bone_map.add()
            item.role = role
        if not item.source_bone and role in abstraction.source_map:
            item.source_bone = abstraction.source_map[role]
        if not item.target_bone and target_map and role in target_map:
            item.target_bone = target_map[role]


def count_edits(scene):
    """How many listed constraints and gaze constraints were changed since Abstract found them."""
    s = scene.mimic
    return sum(i.edited for i in s.constraints) + sum(i.edited for i in s.gaze)


def _apply_edits(scene, abstraction):
    """The user's edits of the stored list (enable, frame, hold, location) onto a fresh Abstraction."""
    s = scene.mimic
    stored = {i.cid: i for i in s.constraints}
    if len(stored) != len(abstraction.constraints) or any(
            c["id"] not in stored or stored[c["id"]].tag != c["tag"] for c in abstraction.constraints):
        raise MimicError("the scene changed since Abstract (tags, source or settings): press Abstract again")
    last = len(abstraction.raw["tag_sites"]) - 1
    offset = s.list_frame_start
    for c in abstraction.constraints:
        item = stored[c["id"]]
        c["enabled"] = item.enabled
        frame = min(max(item.frame - offset, 0), last)
        start = min(max(item.hold_start - offset, 0), frame)
        end = max(min(item.hold_end - offset, last), frame)
        c["frame"], c["hold"] = frame, (start, end)
        if c["type"] != "SELF":
            c["location_ws"] = np.array(item.location, dtype=np.float64)
    gaze = {i.gid: i for i in s.gaze}
    for g in abstraction.gaze:
        if g["id"] in gaze:
            g["enabled"] = gaze[g["id"]].enabled
            g["frame"] = min(max(gaze[g["id"]].frame - offset, 0), last)
            g["point"] = np.array(gaze[g["id"]].point, dtype=np.float64)


def _set_markers(scene, abstraction, frame_start):
    remove_markers(scene)
    for c in abstraction.constraints:
        scene.timeline_markers.new(f"{MARKER_PREFIX}{c['id']} {c['sensor']}>{c['tag']}",
                                   frame=int(c["frame"]) + frame_start)
    for g in abstraction.gaze:
        scene.timeline_markers.new(f"{MARKER_PREFIX}gaze {g['id']} {g['tag']}", frame=int(g["frame"]) + frame_start)


@dataclass
class _MotionShape:
    num_frames: int
    fps: float


def retarget(context, settings=None, use_stored=True, progress=_no_progress, keep_mapped=False):
    """Retarget the scene's source onto its target, keeping the (edited) constraints; bake.
    keep_mapped: also return the naive copy (retargeting.mapped) and keep clip.motion and
    retargeting.motion (for plots and exports); otherwise they are freed before the bake.

    Returns the report dict (also stored in scene.mimic.last_report).
    """
    scene = context.scene
    s = scene.mimic
    settings = settings or settings_from_scene(scene)
    source, target = s.source, s.target
    if target is None:
        raise MimicError("no target armature: pick one in the Mimic panel")
    if target == source:
        raise MimicError(f"source and target are the same armature '{source.name}'")
    timing = {}
    begin = start = time.perf_counter()
    progress("read")
    clip = source_clip(context, source)
    timing["read"] = time.perf_counter() - start
    progress("abstract")
    tag_specs = bridge.scene_tags(context, source, clip.frame_start)
    abstraction = pipeline.abstract(clip, tag_specs, settings)
    listed = s.abstracted_source == source.name and len(s.constraints) + len(s.gaze) > 0
    if use_stored and listed:
        _apply_edits(scene, abstraction)
    elif listed and count_edits(scene):
        clip.warnings.append(f"Abstract & Retarget found the constraints again: your edits to {count_edits(scene)} "
                             "listed constraints were replaced (Retarget keeps edits)")
    progress("map")
    rig = control_rig.detect(target, keep=settings.target_map.values())
    if rig is not None:
        target_skeleton, _ = control_rig.skeleton(rig)
    else:
        target_skeleton, _ = bridge.skeleton_from_armature(target, keep=settings.target_map.values(), keyed=True)
    retargeting = pipeline.retarget(clip, abstraction, target_skeleton, settings, target_name=target.name,
                                    keep_mapped=keep_mapped or rig is not None)
    if rig is not None:  # the preset of the whole rig, not of the original bones Mimic maps onto
        retargeting.target_preset = call(core.match_rig_preset, [b.name for b in target.data.bones])[0]
    # Everything is computed: now write.
    progress("bake")
    start = time.perf_counter()
    action_name = f"{clip.name}.mimic"
    exact = bake.exact_frames(target_skeleton, retargeting)
    follow = None
    if rig is not None:
        names, keys = control_rig.control_keys(rig, target_skeleton, retargeting.motion, clip.frame_start,
                                               settings.key_tolerance, set().union(*exact.values()))
        control_rig.write(rig, action_name, names, keys, clip.frame_start)
        follow = bake.follow_check(rig, target_skeleton, retargeting)
    else:
        keys = bridge.world_motion_keys(target, target_skeleton, retargeting.motion, clip.frame_start,
                                        settings.key_tolerance, exact)
    if not keep_mapped:
        # Nothing after the bake needs the motions (the report needs their size only): free
        # them, so the memory they held goes to Blender's keys.
        clip.motion = _MotionShape(clip.motion.num_frames, clip.motion.fps)
        retargeting.motion = None
    if rig is None:
        bridge.write_action(target, action_name, target_skeleton.names, keys)
    del keys
    bake.carried_copies(context, abstraction, retargeting, clip.frame_start)
    timing["bake"] = time.perf_counter() - start
    start = time.perf_counter()
    # Blender evaluates the new action here.
    mats = bake.measure_baked(context, target, target_skeleton, retargeting, clip.frame_start,
                              extra_bones=follow[2] if follow else ())
    if follow:
        bake.warn_follow(context, rig, follow, mats, clip.frame_start, clip.warnings)
    timing["measure"] = time.perf_counter() - start
    timing["total"] = time.perf_counter() - begin
    data = pipeline.report(clip, abstraction, retargeting, timing)
    data["warnings"][:0] = clip.warnings
    _store(scene, abstraction, clip.frame_start, retargeting.target_map)
    by_id = {c["id"]: c for c in data["constraints"]}
    for item in s.constraints:
        c = by_id.get(item.cid)
        if c and c["error_after"] is not None:
            item.error_before, item.error_after = c["error_before"], c["error_after"]
        item.enabled = c["enabled"] if c else item.enabled
        item.edited = False
    for item, g in zip(s.gaze, data["gaze"]):
        item.enabled = g["enabled"]
        item.edited = False
        if g["error_after_deg"] is not None:
            item.error_after_deg = g["error_after_deg"]
    s.abstracted_source = source.name
    _set_markers(scene, abstraction, clip.frame_start)
    s.last_report = json.dumps(report.clean(data))
    return clip, abstraction, retargeting, target_skeleton, data

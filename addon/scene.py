"""Abstract & Retarget on Blender scene objects: gathers inputs through the bridge, runs the
bpy-free pipeline, stores the editable constraint list and bakes results. Shared by the
operators and by cli.py inside Blender.

Results are non-destructive (SPEC §5): a new action "<source action>.mimic" on the target
(replaced on re-run), animated copies of carried objects in the collection "Mimic Result".
Everything is computed before anything is written, so a refused run changes nothing.
"""

import json
import os
import sys
import time
from dataclasses import dataclass

import bpy
import numpy as np

from . import bridge, control_rig, pipeline, report, rig_geometry, tags
from .errors import MimicError
from .native import call, core

RESULT_COLLECTION = "Mimic Result"
STAGES = ("read", "abstract", "map", "bake")  # reported to a progress callback, in this order
MARKER_PREFIX = "mimic "
FOLLOW_TOL_M = 1e-3  # a control rig's bones against the mapped pose, as Blender evaluates them


def settings_from_scene(scene):
    s = scene.mimic
    overrides_src = {i.role: i.source_bone for i in s.bone_map if i.source_bone}
    overrides_tgt = {i.role: i.target_bone for i in s.bone_map if i.target_bone}
    sensors = [n.strip() for n in s.sensors.split(",") if n.strip()] or None
    return pipeline.Settings(sensors=sensors, epsilon=s.epsilon, smoothing_s=s.smoothing, mode=s.mode,
                             find_gaze=s.find_gaze, plant_feet=s.plant_feet, clearance=s.clearance,
                             source_map=overrides_src, target_map=overrides_tgt,
                             key_tolerance=s.key_tolerance, root_motion=s.root_motion)


def _source_clip(context, source):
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
    clip = _source_clip(context, source)
    progress("abstract")
    tag_specs = bridge.scene_tags(context, source)
    abstraction = pipeline.abstract(clip, tag_specs, settings)
    _store(scene, abstraction)
    scene.mimic.abstracted_source = source.name
    _set_markers(scene, abstraction, clip.frame_start)
    return clip, abstraction


def _store(scene, abstraction):
    s = scene.mimic
    s.constraints.clear()
    for c in abstraction.constraints:
        item = s.constraints.add()
        item.cid, item.frame = int(c["id"]), int(c["frame"])
        item.hold_start, item.hold_end = int(c["hold"][0]), int(c["hold"][1])
        item.sensor, item.tag, item.type = c["sensor"], c["tag"], c["type"]
        item.action = c.get("action", "")
        item.distance = float(c["distance"])
        item.location = tuple(map(float, c["location_ws"]))
    s.gaze.clear()
    for g in abstraction.gaze:
        item = s.gaze.add()
        item.gid, item.frame, item.tag = int(g["id"]), int(g["frame"]), g["tag"]
        item.point = tuple(map(float, g["point"]))
    roles = {i.role: i for i in s.bone_map}
    for role, bone in abstraction.source_map.items():
        item = roles.get(role) or s.bone_map.add()
        item.role = role
        if not item.source_bone:
            item.source_bone = bone


def _apply_edits(scene, abstraction):
    """The user's edits of the stored list (enable, frame, hold, location) onto a fresh Abstraction."""
    s = scene.mimic
    stored = {i.cid: i for i in s.constraints}
    if len(stored) != len(abstraction.constraints) or any(
            c["id"] not in stored or stored[c["id"]].tag != c["tag"] for c in abstraction.constraints):
        raise MimicError("the scene changed since Abstract (tags, source or settings): press Abstract again")
    last = len(abstraction.raw["tag_sites"]) - 1
    for c in abstraction.constraints:
        item = stored[c["id"]]
        c["enabled"] = item.enabled
        frame = min(item.frame, last)
        start, end = min(item.hold_start, frame), max(item.hold_end, frame)
        c["frame"], c["hold"] = frame, (start, end)
        if c["type"] != "SELF":
            c["location_ws"] = np.array(item.location, dtype=np.float64)
    gaze = {i.gid: i for i in s.gaze}
    for g in abstraction.gaze:
        if g["id"] in gaze:
            g["enabled"] = gaze[g["id"]].enabled
            g["frame"] = gaze[g["id"]].frame
            g["point"] = np.array(gaze[g["id"]].point, dtype=np.float64)


def _set_markers(scene, abstraction, frame_start):
    for m in [m for m in scene.timeline_markers if m.name.startswith(MARKER_PREFIX)]:
        scene.timeline_markers.remove(m)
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
    clip = _source_clip(context, source)
    timing["read"] = time.perf_counter() - start
    progress("abstract")
    tag_specs = bridge.scene_tags(context, source)
    abstraction = pipeline.abstract(clip, tag_specs, settings)
    if use_stored and s.abstracted_source == source.name and len(s.constraints) + len(s.gaze) > 0:
        _apply_edits(scene, abstraction)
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
    exact = _exact_frames(target_skeleton, retargeting)
    if rig is not None:
        names, keys = control_rig.control_keys(rig, target_skeleton, retargeting.motion, clip.frame_start,
                                               settings.key_tolerance, set().union(*exact.values()))
        control_rig.write(rig, action_name, names, keys, clip.frame_start)
        follow = _follow_check(rig, target_skeleton, retargeting)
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
    _carried_copies(context, abstraction, retargeting, clip.frame_start)
    timing["bake"] = time.perf_counter() - start
    start = time.perf_counter()
    # Blender evaluates the new action here.
    mats = _measure_baked(context, target, target_skeleton, retargeting,
                          extra_bones=follow[2] if rig is not None else ())
    if rig is not None:
        _warn_follow(context, rig, follow, mats, clip.warnings)
    timing["measure"] = time.perf_counter() - start
    timing["total"] = time.perf_counter() - begin
    data = pipeline.report(clip, abstraction, retargeting, timing)
    data["warnings"][:0] = clip.warnings
    _store(scene, abstraction)
    by_id = {c["id"]: c for c in data["constraints"]}
    for item in s.constraints:
        c = by_id.get(item.cid)
        if c and c["error_after"] is not None:
            item.error_before, item.error_after = c["error_before"], c["error_after"]
        item.enabled = c["enabled"] if c else item.enabled
    for item, g in zip(s.gaze, data["gaze"]):
        item.enabled = g["enabled"]
        if g["error_after_deg"] is not None:
            item.error_after_deg = g["error_after_deg"]
    s.abstracted_source = source.name
    _set_markers(scene, abstraction, clip.frame_start)
    s.last_report = json.dumps(report._clean(data))
    return clip, abstraction, retargeting, target_skeleton, data


def _measure_frames(retargeting):
    """Clip frames the bake is measured at: each constraint's frame and the ends of its hold."""
    return sorted({f for c in retargeting.constraints for f in (c["frame"], *c["hold"])})


def _follow_check(rig, target_skeleton, retargeting):
    """What a control rig's original bones must show where the bake is measured (the clip's
    first, middle and last frames if it has no constraints): (frames, {bone: heads (F, 3)
    world}, bones)."""
    count = retargeting.motion.num_frames
    frames = _measure_frames(retargeting) or sorted({0, count // 2, count - 1})
    expected = control_rig.mapped_heads(rig, target_skeleton, retargeting.motion, frames)
    return frames, expected, sorted(expected)


def _warn_follow(context, rig, follow, mats, warnings):
    """Warn when the control rig's mechanism, as Blender evaluates it, does not follow the solved
    controls (settings or rig types the solve does not know)."""
    frames, expected, _ = follow
    if mats is None:  # no constraint frames: evaluate the check's own
        mats = bridge.evaluated_bone_matrices(context, rig.obj, frames, sorted(expected))
    worst, bone = max((float(np.linalg.norm(mats[n][:, :3, 3] - heads, axis=1).max()), n)
                      for n, heads in expected.items())
    if worst > FOLLOW_TOL_M:
        warnings.append(f"{rig.spec.name} rig '{rig.obj.name}': bone '{bone}' lands {worst * 1000:.1f} mm from "
                        f"the mapped pose (a rig setting or rig type Mimic does not know?)")


def _exact_frames(skeleton, retargeting):
    """Bone name -> frames the bake keys exactly whatever the key tolerance: each constraint's
    effector and the bone it is relative to, with their ancestors, at its frame and hold; the
    carrying hand's chain while it carries (the copy is baked on every frame from the solved hand)."""
    names, parents = skeleton.names, skeleton.parents
    exact = {}

    def keep(bone, frames):
        j = skeleton.find(bone)
        while j >= 0:
            exact.setdefault(names[j], set()).update(frames)
            j = parents[j]

    for c in retargeting.constraints:
        frames = {c["frame"], *range(c["hold"][0], c["hold"][1] + 1)}
        for bone in (c["effector"], c["relative_to"]):
            if bone is not None:
                keep(bone, frames)
    for item in retargeting.carried:
        keep(item["effector"], range(item["grasp"], item["release"] + 1))
    return exact


def _measure_baked(context, target, target_skeleton, retargeting, extra_bones=()):
    """Re-measure every kept constraint on the baked action (at the constraint frame and both
    ends of its hold); error_after becomes that measurement. The pose is read from the action's
    keys as Blender interpolates them (linear), then posed by the core's FK, which equals
    Blender's own evaluation (blender_tests/test_import_bvh.py); a target whose pose also
    depends on constraints or drivers is evaluated by Blender, frame by frame (the constraints'
    bones and `extra_bones`; those evaluated frames are returned, else None)."""
    frames = _measure_frames(retargeting)
    if not frames:
        return None
    mats = None
    index = {f: i for i, f in enumerate(frames)}
    start = context.scene.frame_start
    if bridge.needs_depsgraph(target):
        bones = {b for c in retargeting.constraints for b in (c["effector"], c["relative_to"]) if b}
        mats = bridge.evaluated_bone_matrices(context, target, frames, sorted(bones | set(extra_bones)))
        heads = {name: m[:, :3, 3] for name, m in mats.items()}
        rotations = {name: rig_geometry.matrices_to_quaternions(m[:, :3, :3]) for name, m in mats.items()}
    else:
        scale, _, _ = bridge._world_similarity(target)
        motion = bridge.motion_from_action(target, target_skeleton, target.animation_data.action, 0, 0, 1.0, scale,
                                           frames=[f + start for f in frames])
        pos, rot = call(core.forward_kinematics, target_skeleton, motion)
        names = target_skeleton.names
        heads = {n: pos[:, j] for j, n in enumerate(names)}
        rotations = {n: rot[:, j] for j, n in enumerate(names)}
    for c in retargeting.constraints:
        worst = 0.0
        for f in {c["frame"], *c["hold"]}:
            i = index[f]
            hand = heads[c["effector"]][i]
            if c["relative_to"] is not None:
                rel = c["relative_to"]
                goal = heads[rel][i] + rig_geometry.rotate(rotations[rel][i], c["offset"])
            else:
                goal = np.asarray(c["goal_location"])
            worst = max(worst, float(np.linalg.norm(hand - goal)))
        c["error_after_native"] = c["error_after"]
        c["error_after"] = worst
    return mats


def _carried_copies(context, abstraction, retargeting, frame_start):
    """Animated copies of carried objects (their figure, else the site) in "Mimic Result":
    "<object>.mimic" carried by the target, and "<object>.source" carried by the source (for
    comparison; the tag objects themselves are never animated or changed)."""
    if not retargeting.carried:
        return
    scene = context.scene
    coll = bpy.data.collections.get(RESULT_COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(RESULT_COLLECTION)
    if coll.name not in scene.collection.children:
        scene.collection.children.link(coll)
    tag_names = [t.name for t in abstraction.tags]
    sites = np.asarray(abstraction.raw["tag_sites"])
    site_rotations = np.asarray(abstraction.raw["tag_rotations"])
    for item in retargeting.carried:
        site = scene.objects.get(item["tag"])
        if site is None:
            continue
        figure_name = site.get("mimic_figure")
        original = scene.objects.get(figure_name) if figure_name else (
            site if bridge._has_geometry(site) else (site.parent if bridge._has_geometry(site.parent) else site))
        # The copy keeps its pose relative to the site: world(f) = site(f) @ site(0)^-1 @ original(0).
        first = scene.frame_start
        site0 = bridge.world_matrices(site, [first], context)[0]
        orig0 = bridge.world_matrices(original, [first], context)[0]
        rel = np.linalg.inv(rig_geometry.unscaled(site0)) @ orig0
        t = tag_names.index(item["tag"])
        tracks = (("mimic", item["positions"], item["rotations"]), ("source", sites[:, t], site_rotations[:, t]))
        for suffix, positions, rotations in tracks:
            _animated_copy(original, f"{original.name}.{suffix}", coll, rel, np.asarray(positions),
                           np.asarray(rotations), frame_start)


def _animated_copy(original, name, collection, rel, positions, rotations, frame_start):
    old = bpy.data.objects.get(name)
    if old is not None:
        bpy.data.objects.remove(old)
    copy = original.copy()
    copy.name = name
    copy.animation_data_clear()
    for key in ("mimic_tag", "mimic_status", "mimic_figure", "mimic_epsilon"):
        if key in copy.keys():
            del copy[key]
    collection.objects.link(copy)
    mats = np.tile(np.eye(4), (len(positions), 1, 1))
    mats[:, :3, :3] = rig_geometry.quaternions_to_matrices(rotations)
    mats[:, :3, 3] = positions
    world = mats @ rel
    scale = np.linalg.norm(rel[:3, :3], axis=0)
    quats = rig_geometry.matrices_to_quaternions(world[:, :3, :3] / scale)
    copy.scale = tuple(scale)
    bridge.bake_object_track(copy, world[:, :3, 3], quats, f"{name}.action", frame_start)
    return copy


# --- Tags JSON as scene objects ---------------------------------------------------------

def add_tag_objects(context, tag_specs, source):
    """Create tagged Empties (and figure boxes) for TagSpecs read from JSON, so the scene and
    the saved .blend hold them like hand-made tags. Returns the created objects."""
    scene = context.scene
    coll = scene.collection
    created = []
    context.view_layer.update()
    for t in tag_specs:
        if t.name in bpy.data.objects:
            raise MimicError(f"tag '{t.name}' from JSON: an object of that name already exists")
        empty = bpy.data.objects.new(t.name, None)
        empty.empty_display_type = "SPHERE"
        empty.empty_display_size = 0.03
        coll.objects.link(empty)
        created.append(empty)
        empty["mimic_tag"] = t.type
        if t.type == "MOBILE":
            empty["mimic_status"] = t.status
        if t.epsilon is not None:
            empty["mimic_epsilon"] = t.epsilon
        if t.type == "SELF":
            if t.bone not in source.data.bones:
                raise MimicError(f"tag '{t.name}': bone '{t.bone}' is not in the source armature '{source.name}'")
            world = np.array(source.matrix_world, dtype=np.float64)
            rest = world @ np.array(source.data.bones[t.bone].matrix_local, dtype=np.float64)
            pose = world @ np.array(source.pose.bones[t.bone].matrix, dtype=np.float64)
            offset_ls = np.linalg.solve(rest[:3, :3], np.asarray(t.offset))
            site = pose @ np.append(offset_ls, 1.0)
            empty.parent = source
            empty.parent_type = "BONE"
            empty.parent_bone = t.bone
            context.view_layer.update()
            empty.matrix_world = _matrix(np.eye(3), site[:3])
        else:
            empty.location = t.location
            if t.figure_size is not None:
                box = bridge.box_mesh_object(f"{t.name}.figure", t.figure_size, coll)
                axes = np.array(t.figure_axes, dtype=np.float64).T
                box.matrix_world = _matrix(axes, t.figure_center)
                box.display_type = "WIRE"
                created.append(box)
                empty["mimic_figure"] = box.name
                if t.type == "MOBILE":
                    # The mug moves as one piece: its box follows the handle site.
                    box.parent = empty
                    box.matrix_parent_inverse = _matrix(np.eye(3), t.location).inverted()
    context.view_layer.update()
    return created


def add_mouth_site(context, source, name="mouth", epsilon=0.15):
    """A SELF "mouth" Empty on the source's head bone, placed from the rig's line of sight:
    6 cm below and 2 cm in front of the eyes, or 10 cm in front of and 1 cm above the head
    joint when the rig has no eyes. Replaces an earlier site of that name on the same rig."""
    from .native import call, core
    skeleton, scale = bridge.skeleton_from_armature(source, world=False, whole=True)
    sight = call(core.find_line_of_sight, skeleton)
    if sight["head"] < 0:
        raise MimicError(f"source '{source.name}' has no head bone to put a mouth on")
    head = sight["head_name"]
    rest = np.array(source.data.bones[head].matrix_local, dtype=np.float64)[:3, :3]
    up_ls = rest.T @ np.array([0.0, 0.0, 1.0])
    forward = np.asarray(sight["forward"])
    if sight["eyes"]:
        offset_ls = np.asarray(sight["origin"]) + 0.02 * forward - 0.06 * up_ls
    else:
        offset_ls = 0.10 * forward + 0.01 * up_ls
    old = bpy.data.objects.get(name)
    if old is not None and old.parent == source and old.get("mimic_tag") == "SELF":
        bpy.data.objects.remove(old)
    elif old is not None:
        raise MimicError(f"an object named '{name}' exists already and is not this rig's mouth site")
    empty = bpy.data.objects.new(name, None)
    empty.empty_display_type = "SPHERE"
    empty.empty_display_size = 0.02
    context.scene.collection.objects.link(empty)
    empty.parent, empty.parent_type, empty.parent_bone = source, "BONE", head
    empty["mimic_tag"] = "SELF"
    empty["mimic_epsilon"] = epsilon
    context.view_layer.update()
    pose = np.array(source.matrix_world, dtype=np.float64) @ np.array(source.pose.bones[head].matrix)
    empty.matrix_world = _matrix(np.eye(3), (pose @ np.append(offset_ls, 1.0))[:3])
    return empty


def _matrix(rotation, translation):
    from mathutils import Matrix
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = translation
    return Matrix(m.tolist())


# --- The batch CLI inside Blender ---------------------------------------------------------

def run_cli(args):
    """cli.py's work inside Blender; returns the exit code (MimicError propagates).

    Inputs are all read and checked before the first output is written.
    """
    from . import outputs
    if not bpy.data.filepath:
        # No scene given: start from an empty one rather than the default cube, camera and light.
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if not hasattr(bpy.types.Scene, "mimic"):
            sys.modules[__package__].register()
    context = bpy.context
    scene = context.scene
    timing = {}
    if args.bvh:
        start = time.perf_counter()
        source, clip_in = bridge.import_bvh(context, args.bvh, args.bvh_scale)
        timing["import"] = time.perf_counter() - start
        for warning in clip_in.warnings:
            print(f"mimic: warning: {warning}", file=sys.stderr)  # as without Blender
    else:
        source = scene.objects.get(args.source)
        if source is None or source.type != "ARMATURE":
            raise MimicError(f"--source '{args.source}' is not an armature in {bpy.data.filepath or 'the scene'}")
    scene.mimic.source = source
    if args.tags:
        add_tag_objects(context, tags.load_json(args.tags, {b.name for b in source.data.bones}), source)
    if args.target:
        target = scene.objects.get(args.target)
        if target is None or target.type != "ARMATURE":
            raise MimicError(f"--target '{args.target}' is not an armature in {bpy.data.filepath or 'the scene'}")
        description = f"armature '{target.name}'"
    else:
        skeleton, description = outputs.target_skeleton(args, _source_clip(context, source))
        name = os.path.splitext(os.path.basename(args.target_bvh))[0] if args.target_bvh else "Child"
        target = bridge.create_armature(context, name, skeleton)
    scene.mimic.target = target
    settings = outputs.settings_from_args(args)
    clip, abstraction, retargeting, target_skeleton, data = retarget(context, settings, use_stored=False,
                                                                     keep_mapped=True)
    outputs.write_outputs(args, clip, abstraction, retargeting, target_skeleton, timing, data)
    if args.out:
        _save_blend(args.out)
        print(f"mimic: wrote {args.out}")
    outputs.print_summary(data, description)
    return 0


def _save_blend(path):
    path = os.path.abspath(path)
    tmp = f"{path}.tmp-{os.getpid()}.blend"
    try:
        bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True)
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, tmp + "1"):
            if os.path.exists(leftover):
                os.remove(leftover)

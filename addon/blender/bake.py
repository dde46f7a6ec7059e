"""Writing and measuring a retarget's result in the scene: which frames the bake keys exactly,
the animated copies of carried objects in "Mimic Result", and the constraint errors measured
on the baked action. Called by scene.retarget once everything is computed.
"""

import bpy
import numpy as np

from . import bridge, control_rig, tag_props
from ..core import rig_geometry
from ..core.native import call, core

RESULT_COLLECTION = "Mimic Result"
FOLLOW_TOL_M = 1e-3  # a control rig's bones against the mapped pose, as Blender evaluates them


def exact_frames(skeleton, retargeting):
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


def measure_frames(retargeting):
    """Clip frames the bake is measured at: each constraint's frame and the ends of its hold."""
    return sorted({f for c in retargeting.constraints for f in (c["frame"], *c["hold"])})


def measure_baked(context, target, target_skeleton, retargeting, frame_start, extra_bones=()):
    """Re-measure every kept constraint on the baked action (at the constraint frame and both
    ends of its hold); error_after becomes that measurement. The pose is read from the action's
    keys as Blender interpolates them (linear), then posed by the core's FK, which equals
    Blender's own evaluation (blender_tests/test_import_bvh.py); a target whose pose also
    depends on constraints or drivers is evaluated by Blender, frame by frame (the constraints'
    bones and `extra_bones`; those evaluated frames are returned, else None). Clip frame 0 is
    scene frame frame_start."""
    frames = measure_frames(retargeting)
    if not frames:
        return None
    mats = None
    index = {f: i for i, f in enumerate(frames)}
    start = frame_start
    if bridge.needs_depsgraph(target):
        bones = {b for c in retargeting.constraints for b in (c["effector"], c["relative_to"]) if b}
        mats = bridge.evaluated_bone_matrices(context, target, frames, names=sorted(bones | set(extra_bones)),
                                              frame_start=frame_start)
        heads = {name: m[:, :3, 3] for name, m in mats.items()}
        rotations = {name: rig_geometry.matrices_to_quaternions(m[:, :3, :3]) for name, m in mats.items()}
    else:
        scale, _, _ = bridge.world_similarity(target)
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


def follow_check(rig, target_skeleton, retargeting):
    """What a control rig's original bones must show where the bake is measured (the clip's
    first, middle and last frames if it has no constraints): (frames, {bone: heads (F, 3)
    world}, bones)."""
    count = retargeting.motion.num_frames
    frames = measure_frames(retargeting) or sorted({0, count // 2, count - 1})
    expected = control_rig.mapped_heads(rig, target_skeleton, retargeting.motion, frames)
    return frames, expected, sorted(expected)


def warn_follow(context, rig, follow, mats, frame_start, warnings):
    """Warn when the control rig's mechanism, as Blender evaluates it, does not follow the solved
    controls (settings or rig types the solve does not know)."""
    frames, expected, _ = follow
    if mats is None:  # no constraint frames: evaluate the check's own
        mats = bridge.evaluated_bone_matrices(context, rig.obj, frames, names=sorted(expected), frame_start=frame_start)
    worst, bone = max((float(np.linalg.norm(mats[n][:, :3, 3] - heads, axis=1).max()), n)
                      for n, heads in expected.items())
    if worst > FOLLOW_TOL_M:
        warnings.append(f"{rig.spec.name} rig '{rig.obj.name}': bone '{bone}' lands {worst * 1000:.1f} mm from "
                        f"the mapped pose (a rig setting or rig type Mimic does not know?)")


def carried_copies(context, abstraction, retargeting, frame_start):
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
    items = []
    for item in retargeting.carried:
        site = scene.objects.get(item["tag"])
        if site is not None:  # a site without a figure is copied itself
            items.append((item, site, tag_props.figure(site, scene) or site))
    if not items:
        return
    # Every site and figure at the clip's first frame, from one evaluation of the scene.
    worlds = bridge.objects_world_matrices([o for _, site, original in items for o in (site, original)],
                                           frame_start, context)
    for k, (item, site, original) in enumerate(items):
        # The copy keeps its pose relative to the site: world(f) = site(f) @ site(0)^-1 @ original(0).
        site0, orig0 = worlds[2 * k], worlds[2 * k + 1]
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
    tag_props.clear(copy)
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

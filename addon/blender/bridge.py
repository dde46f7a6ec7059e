"""The one module that moves bulk data between bpy and numpy (foreach_get / foreach_set).

Armature objects built here sit at the world origin with identity transform, so armature
space is Blender's world: Z up, metres. Clip frame i is scene frame FRAME_OFFSET + i.
"""

import os
from dataclasses import dataclass

import bpy
import numpy as np

from . import anim, tag_props
from ..core import rig_geometry
from ..core.errors import MimicError
from ..core.native import call, core
from ..core.tags import BOX_FACES

FRAME_OFFSET = 1  # clip frame 0 -> scene frame 1, like Blender's own BVH importer
# Imported keys stay within this of every frame's value (quaternion components, ~0.001 degrees
# per joint; metres): a key is kept where linear interpolation needs it; 0 keys every frame.
# Baked retargets use pipeline.Settings.key_tolerance (1e-4, keyed exactly at constraints).
KEY_TOLERANCE = 1e-5
_LINEAR = 1  # bpy enum value of Keyframe.interpolation 'LINEAR'


def create_armature(context, name, skeleton):
    """Build an armature object whose bones' heads are the skeleton's rest heads.

    Returns the object, linked to the active collection. Bone rolls are 0: rest frames come
    from Blender and the motion is re-expressed over them (see bvh_keys).
    """
    heads, rest_q = call(core.rest_pose, skeleton)
    end_sites_ms = rig_geometry.rotate(rest_q, skeleton.end_sites)
    tails = rig_geometry.bone_tails(heads, skeleton.parents, end_sites_ms, skeleton.has_end_site)
    names = skeleton.names
    for n in names:
        if len(n.encode("utf-8")) > 63:
            raise MimicError(f"joint name '{n[:40]}...' is longer than Blender's 63-byte bone name limit")

    data = bpy.data.armatures.new(name)
    data["mimic_skeleton"] = True  # every bone is a joint of the skeleton (humanoid_bones keeps them all)
    obj = bpy.data.objects.new(name, data)
    context.collection.objects.link(obj)
    previous_mode = context.object.mode if context.object else "OBJECT"
    if previous_mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        edit_bones = []
        for j, bone_name in enumerate(names):
            eb = data.edit_bones.new(bone_name)
            eb.head = heads[j]
            eb.tail = tails[j]
            eb.roll = 0.0
            parent = skeleton.parents[j]
            if parent >= 0:
                eb.parent = edit_bones[parent]
            edit_bones.append(eb)
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
    if [b.name for b in data.bones] != list(names):
        raise MimicError(f"Blender renamed bones of '{name}' (duplicate or invalid joint names)")
    obj.select_set(True)
    context.view_layer.objects.active = obj
    return obj


def bone_rest_rotations(obj):
    """Model-space rest frames of the armature's bones as (J, 4) quaternions (w, x, y, z)."""
    bones = obj.data.bones
    flat = np.empty(len(bones) * 16, dtype=np.float32)
    bones.foreach_get("matrix_local", flat)
    # foreach_get yields column-major 4x4 matrices.
    mats = flat.reshape(-1, 4, 4).transpose(0, 2, 1).astype(np.float64)
    return rig_geometry.matrices_to_quaternions(mats[:, :3, :3])


def write_action(obj, action_name, names, keys):
    """Write core.curve_keys output as action `action_name` on obj and assign it. An existing
    action of that name is replaced in place (same datablock), so re-runs never duplicate it,
    unless another object plays it (the same clip retargeted onto another character): then
    this one gets a new action (Blender numbers its name)."""
    action = bpy.data.actions.get(action_name)
    if action is not None and any(o is not obj and o.animation_data and o.animation_data.action == action
                                  for o in bpy.data.objects):
        action = None
    if action is None:
        action = bpy.data.actions.new(action_name)
    curves = anim.curves_for_writing(obj, action)
    curves.clear()
    _write_curves(obj, curves, names, keys)
    tag_written(action)
    return action


def tag_written(action):
    """Tell Blender an action's keys were written (_write_channel), as FCurve.update() does for
    each curve: its depsgraph copy is made again at the next evaluation."""
    action.update_tag(refresh={"TIME"})


# Fresh memory is slow on some machines (first writes to new pages at a few hundred MB/s on a
# VM), and the first Abstract after an import reads a motion of the imported clip's size: the
# import lends its parsed motion's storage to that read (motion_from_action fills it again from
# the action's keys, so nothing of the parse is reused but the memory). One motion, taken once.
_spare_motion = []


def _rest_motion(count, joints, fps):
    """core.Motion.rest(count, joints, fps), in the lent storage when there is one."""
    if _spare_motion:
        motion = _spare_motion.pop()
        call(motion.reset_to_rest, count, joints, fps)
        return motion
    return call(core.Motion.rest, count, joints, fps)


def bvh_keys(obj, skeleton, motion, key_tolerance=KEY_TOLERANCE):
    """Keys of a motion for the armature create_armature built from `skeleton`: its joint
    frames re-expressed over the Blender bones' rest frames, so posed bone heads equal the
    native forward kinematics (core.curve_keys)."""
    rest = bone_rest_rotations(obj)
    return call(core.curve_keys, motion, frame_start=float(FRAME_OFFSET), translation_scale=1.0, rotation_tolerance=key_tolerance,
                translation_tolerance=key_tolerance, skeleton=skeleton, new_rest_rotations=rest)


def set_scene_timing(scene, fps, num_frames):
    """Scene fps and frame range for a clip (fps kept exact through fps_base)."""
    whole = max(1, int(round(fps)))
    scene.render.fps = whole
    scene.render.fps_base = whole / fps
    scene.frame_start = FRAME_OFFSET
    scene.frame_end = FRAME_OFFSET + num_frames - 1


def evaluated_heads(context, obj, frames):
    """Posed bone heads in world space, (len(frames), J, 3), evaluated by Blender frame by frame.

    For tests and fallbacks only: it steps the scene.
    """
    bones = obj.pose.bones
    out = np.empty((len(frames), len(bones), 3), dtype=np.float64)
    buf = np.empty(len(bones) * 3, dtype=np.float32)
    world = np.array(obj.matrix_world, dtype=np.float64)
    scene = context.scene
    for i, f in enumerate(frames):
        scene.frame_set(int(f) + FRAME_OFFSET)
        bones.foreach_get("head", buf)
        local = buf.reshape(-1, 3).astype(np.float64)
        out[i] = local @ world[:3, :3].T + world[:3, 3]
    return out


def evaluated_bone_matrices(context, obj, frames, names=None, frame_start=None):
    """World frames of the posed bones (all, or those named) at clip frames, evaluated by
    Blender: {bone name: (len(frames), 4, 4)}, rigid (the object's scale taken out of the axes,
    so offsets in metres apply as they are) with the head at the translation. Clip frame 0 is
    scene frame frame_start (default: the scene's first frame). Steps the scene; for a few frames."""
    scene = context.scene
    if frame_start is None:
        frame_start = scene.frame_start
    current = scene.frame_current
    pose_bones = [obj.pose.bones[n] for n in names] if names is not None else list(obj.pose.bones)
    out = {pb.name: np.empty((len(frames), 4, 4)) for pb in pose_bones}
    try:
        for i, f in enumerate(frames):
            scene.frame_set(int(f) + frame_start)
            world = np.array(obj.matrix_world, dtype=np.float64)
            for pb in pose_bones:
                out[pb.name][i] = rig_geometry.unscaled(world @ np.array(pb.matrix, dtype=np.float64))
    finally:
        scene.frame_set(current)
    return out


@dataclass
class BvhInfo:
    """What an import read, without the motion (which lives on in the action)."""

    num_frames: int
    fps: float
    num_joints: int
    units: str
    metres_per_unit: float
    warnings: list


def import_bvh(context, filepath, unit_scale=0.0, name=None, set_timing=True, source_map=None, map_origin=None):
    """Read a BVH with the native reader, build its armature and bake its action.

    Returns (armature object, BvhInfo). Raises MimicError naming the file and line on bad input;
    on error nothing is added to the file. source_map (role -> bone overrides, may be empty):
    the clip must be a source Mimic can read with them, checked before anything is built (a
    20,000-joint chain would otherwise cost minutes of armature building before the refusal);
    map_origin: the bone-map file they came from, named in the refusal.
    """
    clip = call(core.read_bvh, filepath, unit_scale)
    info = BvhInfo(clip.motion.num_frames, clip.motion.fps, clip.skeleton.num_joints, clip.units,
                   clip.metres_per_unit, list(clip.warnings))
    base = name or os.path.splitext(os.path.basename(filepath))[0]
    if source_map is not None:
        from ..core.pipeline import bone_map
        bone_map(clip.skeleton, source_map, f"source '{base}'", map_origin)
    obj = None
    try:
        obj = create_armature(context, base, clip.skeleton)
        keys = bvh_keys(obj, clip.skeleton, clip.motion)
        names = clip.skeleton.names
        _spare_motion[:] = [clip.motion]  # the motion is in the keys now: its storage goes to the next read
        del clip
        write_action(obj, base, names, keys)
        # The clip's frames are the action's manual frame range: its keys alone do not tell
        # (constant channels keep one key), and the source is read over this range.
        action = obj.animation_data.action
        action.use_frame_range = True
        action.frame_end = FRAME_OFFSET + info.num_frames - 1
        action.frame_start = FRAME_OFFSET
    except Exception:
        if obj is not None:
            remove_object(obj)
        raise
    # Evaluate once, as the viewport would: Blender copies the new action into its depsgraph
    # here (about 0.3 s for 10,000 frames x 43 bones), not in the first Abstract afterwards.
    context.view_layer.update()
    obj["mimic_bvh_path"] = filepath
    obj["mimic_bvh_units"] = info.units
    obj["mimic_metres_per_unit"] = info.metres_per_unit
    obj["mimic_bvh_fps"] = info.fps  # the capture's rate, kept if the scene's is changed
    if set_timing:
        set_scene_timing(context.scene, info.fps, info.num_frames)
    return obj, info


def remove_object(obj):
    """Remove an object made by this module with its armature data and action."""
    data = obj.data
    action = obj.animation_data.action if obj.animation_data else None
    bpy.data.objects.remove(obj)
    if data is not None and data.users == 0:
        bpy.data.armatures.remove(data)
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)


# --- Reading rigs and motion back from Blender -------------------------------------------

def depth_first_bones(obj):
    """The armature's bones with every parent before its children: list of bpy Bone."""
    ordered = []
    stack = [b for b in reversed(obj.data.bones) if b.parent is None]
    while stack:
        bone = stack.pop()
        ordered.append(bone)
        stack.extend(reversed(bone.children))
    return ordered


def world_similarity(obj):
    """obj.matrix_world as (uniform scale, rotation quaternion, translation); refuses shear and
    non-uniform scale, which a skeleton of rigid bones cannot represent."""
    world = np.array(obj.matrix_world, dtype=np.float64)
    linear = world[:3, :3]
    scales = np.linalg.norm(linear, axis=0)
    if np.ptp(scales) > 1e-5 * scales.max() or scales.min() < 1e-9:
        raise MimicError(f"armature '{obj.name}' has non-uniform scale {tuple(np.round(scales, 4))}; "
                         f"apply its scale (Ctrl+A) first")
    rotation = linear / scales[0]
    if np.linalg.det(rotation) < 0:
        raise MimicError(f"armature '{obj.name}' is mirrored (negative scale); apply its transform first")
    quat = rig_geometry.matrices_to_quaternions(rotation[None])[0]
    return float(scales[0]), quat, world[:3, 3].copy()


def humanoid_bones(obj, keep=(), whole=False, keyed=False):
    """The bones Mimic reads and keys, parents first (list of bpy Bone).

    The humanoid is found by role (core.detect_bone_map over every bone, whatever the number of
    root bones): its role bones and their ancestors, plus the bones named in `keep` (bone-map
    overrides) with theirs. Control, mechanism, widget and property bones, face bones, breasts
    and heels are left out: they are neither keyed nor a reason to refuse. whole=True: every
    bone under the humanoid's root bone (a source's tags and sensors may name any bone). An
    armature Mimic built from a BVH keeps every joint (they are the file's joints). keyed=True
    (a target): refuse bones that constraints or drivers move (refuse_constraint_driven)."""
    bones = depth_first_bones(obj)
    if not bones:
        raise MimicError(f"armature '{obj.name}' has no bones")
    roots = [b for b in bones if b.parent is None]
    if obj.data.get("mimic_skeleton") and len(roots) == 1:
        return bones
    index = {b.name: i for i, b in enumerate(bones)}
    shift = 1 if len(roots) > 1 else 0  # several roots: a virtual one above them, for detection only
    names = ["mimic:armature"] * shift + [b.name for b in bones]
    parents = [-1] * shift + [index[b.parent.name] + shift if b.parent else shift - 1 for b in bones]
    count = len(names)
    detection = call(core.Skeleton, names, parents, np.zeros((count, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (count, 1)),
                     np.zeros((count, 3)), [False] * count)
    found = call(core.detect_bone_map, detection, {})
    if found["missing_required"] and found.get("notes") and not keep:
        # Bones left out below would hide why: e.g. a foot that is not below its leg.
        raise MimicError(f"armature '{obj.name}': {'; '.join(found['notes'])}")
    wanted = set(found["map"].values()) | {k for k in keep if k in index}
    if not wanted:
        if len(roots) == 1:
            return bones
        raise MimicError(f"armature '{obj.name}': no humanoid hierarchy found under its root bones "
                         f"({', '.join(r.name for r in roots[:4])}{', ...' if len(roots) > 4 else ''})")
    included = set()
    for name in wanted:
        bone = obj.data.bones[name]
        while bone is not None and bone.name not in included:
            included.add(bone.name)
            bone = bone.parent
    if keyed:
        refuse_constraint_driven(obj, [b.name for b in bones if b.name in included])
    tops = {b.name for b in roots if b.name in included}
    if len(tops) > 1:
        raise MimicError(f"armature '{obj.name}': its humanoid bones hang from several root bones "
                         f"({', '.join(sorted(tops))}); parent them under one root")
    if whole:
        top = obj.data.bones[tops.pop()]
        included = {top.name} | {b.name for b in top.children_recursive}
    return [b for b in bones if b.name in included]


def skeleton_from_armature(obj, world=True, keep=(), whole=False, keyed=False):
    """A native Skeleton of the armature's humanoid bones (humanoid_bones) in world space
    (Blender's, metres).

    The object's transform (uniform scale, rotation, translation) is folded into the root, so
    FK of the result gives world positions (world=False: armature space, as the bones' keys are).
    Joints are ordered parents first: skeleton.names is [b.name for b in humanoid_bones(obj, ...)].
    Returns (skeleton, scale) where scale converts armature-space lengths to metres.
    """
    bones = humanoid_bones(obj, keep, whole, keyed)
    parents = [b.parent.name if b.parent else None for b in bones]
    has_end = [has_end_site(b) for b in bones]
    skeleton, scale = skeleton_of_bones(obj, bones, parents, has_end, world)
    # A toe bone whose children were left out (Mixamo's Toe_End) still ends at its tail: the toe
    # tip the planted feet keep on the floor (foot_contacts.h).
    kept = {b.name for b in bones}
    toes = {call(core.detect_bone_map, skeleton, {})["map"].get(f"{side}_toes") for side in ("left", "right")}
    ends = [e or (b.name in toes and not any(c.name in kept for c in b.children)) for b, e in zip(bones, has_end)]
    if ends != has_end:
        skeleton, scale = skeleton_of_bones(obj, bones, parents, ends, world)
    return skeleton, scale


# The tails Blender's exporters write as bones (FBX add_leaf_bones: "<bone>_end", glTF
# export_leaf_bone: "<bone>_leaf"): a BVH's end sites after an FBX or glTF round trip.
_LEAF_SUFFIXES = ("_end", "_leaf")


def has_end_site(bone):
    """Whether the bone's tail is an end site: a leaf, or a bone whose only children are the leaf
    bones an exporter wrote for its tail (the importers put the tail on that child's head)."""
    return not bone.children or all(
        not c.children and c.name.lower() in {bone.name.lower() + s for s in _LEAF_SUFFIXES} for c in bone.children)


def skeleton_of_bones(obj, bones, parent_names, has_end, world=True):
    """A native Skeleton of some of obj's bones (parents first) under the given parents (bone
    names, None for a root: a control rig's original bones hang from mechanism bones, their
    logical parents are given instead). has_end: per bone, whether its tail is an end site.
    Returns (skeleton, scale) as skeleton_from_armature."""
    bpy.context.view_layer.update()  # matrix_world is stale after edits until the depsgraph runs
    index = {b.name: i for i, b in enumerate(bones)}
    scale, world_q, world_t = world_similarity(obj) if world else (1.0, np.array([1.0, 0, 0, 0]), np.zeros(3))
    heads = np.array([b.head_local for b in bones], dtype=np.float64)
    mats = np.array([np.array(b.matrix_local, dtype=np.float64)[:3, :3] for b in bones])
    rest_ms = rig_geometry.matrices_to_quaternions(mats)
    lengths = np.array([b.length for b in bones])
    for b, length in zip(bones, lengths):
        # Blender 4.x deletes a bone whose tail meets its head when edit mode ends; 5.x keeps it,
        # its tail nudged about 2e-6 away: shorter than 10 micrometres is no bone to pose.
        if length < 1e-5:
            raise MimicError(f"bone '{b.name}' of '{obj.name}' has zero length")
    parents = [index[p] if p is not None else -1 for p in parent_names]
    # World rest frames: the object's rotation times the armature-space frames.
    # (All bones at once: the products are elementwise, so each bone's numbers are as one at a time.)
    rest_ws = rig_geometry.quat_multiply(world_q, rest_ms)
    heads_ws = rig_geometry.rotate(np.tile(world_q, (len(bones), 1)), heads * scale) + world_t
    offsets, local = heads_ws.copy(), rest_ws.copy()  # roots: in the world
    child = np.flatnonzero(np.asarray(parents) >= 0)
    up = np.asarray(parents)[child]
    inv_p = rig_geometry.quat_conjugate(rest_ws[up])
    offsets[child] = rig_geometry.rotate(inv_p, heads_ws[child] - heads_ws[up])
    local[child] = rig_geometry.quat_multiply(inv_p, rest_ws[child])
    tails = np.array([b.tail_local for b in bones], dtype=np.float64)
    end_ls = rig_geometry.rotate(rig_geometry.quat_conjugate(rest_ms), (tails - heads) * scale)
    skeleton = call(core.Skeleton, [b.name for b in bones], parents, offsets, local, end_ls, list(has_end))
    return skeleton, scale


_EULER_ORDERS = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"}


def curve_samples(fc, frames):
    """Values of one F-curve at integer `frames` (ndarray); bulk reads for baked or linear keys."""
    count = len(fc.keyframe_points)
    if count == 0:
        return None
    co, interp = anim.keyframe_arrays(fc)
    key_frames, key_values = co[:, 0].astype(np.float64), co[:, 1].astype(np.float64)
    plain = len(fc.modifiers) == 0 and fc.extrapolation == "CONSTANT"
    if plain and count == len(frames) and np.array_equal(key_frames, frames):
        return key_values  # baked: one key per frame, nothing to evaluate
    if plain and (count == 1 or np.all(interp == _LINEAR)):
        return np.interp(frames, key_frames, key_values)
    # Bezier, constant or modified curves: let Blender evaluate (exact, slower).
    return np.array([fc.evaluate(f) for f in frames], dtype=np.float64)


def needs_depsgraph(obj):
    """True when the pose is not a function of the action alone (constraints, drivers, NLA)."""
    if any(len(pb.constraints) for pb in obj.pose.bones):
        return True
    ad = obj.animation_data
    if ad is not None and (len(ad.drivers) or any(not t.mute for t in ad.nla_tracks)):
        return True
    return False


def constraint_driven(obj, names):
    """The named bones whose pose constraints or drivers decide (a list, in the given order)."""
    driven = {fc.data_path.split('"')[1] for fc in (obj.animation_data.drivers if obj.animation_data else ())
              if fc.data_path.startswith('pose.bones["')}
    return [n for n in names if n in driven or any(not c.mute and c.influence > 0.0
                                                    for c in obj.pose.bones[n].constraints)]


def refuse_constraint_driven(obj, names):
    """Refuse (naming one) when constraints or drivers decide where bones Mimic would key go,
    and control_rig cannot key what moves them instead: keys there would be overridden."""
    for name in constraint_driven(obj, names)[:1]:
        raise MimicError(f"target '{obj.name}': bone '{name}' is driven by constraints or drivers that Mimic cannot "
                         f"key through (it keys the bones a Copy Transforms follows, and Rigify's controls)")


def motion_from_action(obj, skeleton, action, frame_start, frame_end, fps, scale=1.0, frames=None):
    """Pose values of skeleton's joints (from skeleton_from_armature) read from `action`'s curves
    at integer frames frame_start..frame_end (or at the scene frames `frames`), without stepping
    the scene. `scale` is the armature object's uniform scale (pose translations are in
    armature units)."""
    frames = (np.arange(frame_start, frame_end + 1, dtype=np.float64) if frames is None
              else np.asarray(frames, dtype=np.float64))
    count = len(frames)
    joints = skeleton.num_joints
    curves = {}
    for fc in anim.fcurves(obj, action):
        curves[(fc.data_path, fc.array_index)] = fc
    motion = _rest_motion(count, joints, fps)  # filled a joint at a time, in place
    for j, name in enumerate(skeleton.names):
        pb = obj.pose.bones[name]
        base = f'pose.bones["{bpy.utils.escape_identifier(name)}"]'

        def channel(prop, size, default):
            out = np.empty((count, size))
            out[:] = default
            found = False
            for i in range(size):
                fc = curves.get((f"{base}.{prop}", i))
                if fc is not None and not fc.mute:
                    values = curve_samples(fc, frames)
                    if values is not None:
                        out[:, i] = values
                        found = True
            return out, found

        mode = pb.rotation_mode
        if mode == "QUATERNION":
            q, _ = channel("rotation_quaternion", 4, tuple(pb.rotation_quaternion))
        elif mode == "AXIS_ANGLE":
            aa, _ = channel("rotation_axis_angle", 4, tuple(pb.rotation_axis_angle))
            axis = aa[:, 1:]
            norm = np.linalg.norm(axis, axis=1, keepdims=True)
            axis = np.where(norm > 1e-12, axis / np.maximum(norm, 1e-12), [[0.0, 1.0, 0.0]])
            q = np.concatenate([np.cos(aa[:, :1] / 2), axis * np.sin(aa[:, :1] / 2)], axis=1)
        elif mode in _EULER_ORDERS:
            e, _ = channel("rotation_euler", 3, tuple(pb.rotation_euler))
            # Blender's 'XYZ' applies X first: R = Rz Ry Rx, i.e. our order 'ZYX' on reversed angles.
            order = mode[::-1]
            reordered = np.stack([e[:, "XYZ".index(a)] for a in order], axis=1)
            q = call(core.euler_to_quat, reordered, order)
        else:
            raise MimicError(f"bone '{name}' has rotation mode {mode}, which Mimic cannot read")
        if np.einsum("ij,ij->i", q, q).min() < 1e-18:
            raise MimicError(f"bone '{name}' of '{obj.name}' has a zero rotation quaternion in action '{action.name}'")
        loc, moved = channel("location", 3, tuple(pb.location))
        call(motion.set_joint, j, q, loc * scale if moved or np.any(loc) else None)  # set_joint normalises
    return motion


def motion_from_depsgraph(context, obj, skeleton, frame_start, frame_end, fps):
    """Pose values sampled from Blender's evaluated pose, frame by frame (constraints, drivers)."""
    frames = range(frame_start, frame_end + 1)
    bones = obj.pose.bones
    order = [bones.find(n) for n in skeleton.names]
    buf = np.empty(len(bones) * 16, dtype=np.float32)
    mats = np.empty((len(frames), len(bones), 4, 4))
    scene = context.scene
    current = scene.frame_current
    try:
        for i, f in enumerate(frames):
            scene.frame_set(f)
            bones.foreach_get("matrix", buf)
            mats[i] = buf.reshape(-1, 4, 4).transpose(0, 2, 1)
    finally:
        scene.frame_set(current)
    mats = mats[:, order]
    scale, world_q, world_t = world_similarity(obj)
    rot = rig_geometry.matrices_to_quaternions(
        (mats[:, :, :3, :3] / np.linalg.norm(mats[:, :, :3, 0], axis=-1)[..., None, None]).reshape(-1, 3, 3))
    rot = rig_geometry.quat_multiply(np.tile(world_q, (len(rot), 1)), rot).reshape(len(frames), -1, 4)
    pos = rig_geometry.rotate(np.tile(world_q, (len(frames), len(order), 1)), mats[:, :, :3, 3] * scale) + world_t
    return call(core.local_pose_from_model, skeleton, pos, rot, fps)


def source_frame_range(context, obj):
    """(first, last) scene frame of an armature's motion: its action's frame range (the manual
    range when the action has one), whatever the scene's range is; the scene's range for an
    armature without an action (posed by constraints or drivers alone)."""
    action = obj.animation_data.action if obj.animation_data else None
    if action is not None and action.use_frame_range:
        return int(round(action.frame_start)), int(round(action.frame_end))
    # The keys' extent (action.frame_range pads a one-key action to two frames).
    ranges = [fc.range() for fc in anim.fcurves(obj, action) if len(fc.keyframe_points)] if action is not None else []
    if not ranges:
        return context.scene.frame_start, context.scene.frame_end
    return int(round(min(r[0] for r in ranges))), int(round(max(r[1] for r in ranges)))


def read_source(context, obj):
    """(skeleton, motion, frame_start) of an armature over its action's frame range
    (source_frame_range).

    Reads the action's curves directly when the pose depends on the action alone; otherwise
    samples Blender's evaluated pose frame by frame.
    """
    skeleton, scale = skeleton_from_armature(obj, whole=True)
    scene = context.scene
    fps = scene.render.fps / scene.render.fps_base
    start, end = source_frame_range(context, obj)
    action = obj.animation_data.action if obj.animation_data else None
    if action is None and not needs_depsgraph(obj):
        raise MimicError(f"armature '{obj.name}' has no action to read")
    if action is not None and anim.played_action(obj) is None:
        raise MimicError(f"armature '{obj.name}' has action '{action.name}' assigned without a slot, so it does not "
                         f"move: pick the action's slot for it (Action editor or Properties > Animation)")
    if needs_depsgraph(obj):
        motion = motion_from_depsgraph(context, obj, skeleton, start, end, fps)
    else:
        motion = motion_from_action(obj, skeleton, action, start, end, fps, scale)
    return skeleton, motion, start


# --- Tag sites from the scene (docs/spec.md §2) -----------------------------------------------------

def _figure_box(obj):
    """World oriented bounding box of an object with geometry: (centre, axes 3x3 columns, size)."""
    world = np.array(obj.matrix_world, dtype=np.float64)
    corners = np.array([tuple(c) for c in obj.bound_box], dtype=np.float64)
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    linear = world[:3, :3]
    scales = np.linalg.norm(linear, axis=0)
    axes = linear / np.where(scales > 1e-12, scales, 1.0)
    centre = world[:3, :3] @ ((lo + hi) / 2) + world[:3, 3]
    size = (hi - lo) * scales
    return tuple(centre), tuple(map(tuple, axes.T)), tuple(np.maximum(size, 1e-4))


def scene_tags(context, source, first_frame=None):
    """Every object with `mimic_tag` as a TagSpec, validated against the source armature.

    Locations are read at first_frame (the clip's first scene frame; default the scene's).
    Raises MimicError naming the object.
    """
    from ..core.tags import STATUSES, TYPES, TagSpec, validate
    scene = context.scene
    current = scene.frame_current
    scene.frame_set(scene.frame_start if first_frame is None else first_frame)
    try:
        tags = []
        world_src = np.array(source.matrix_world, dtype=np.float64) if source else None
        for obj in scene.objects:
            if not tag_props.is_tagged(obj):
                continue
            where = f"object '{obj.name}'"
            kind = obj[tag_props.TAG]
            if not isinstance(kind, str) or kind.upper() not in TYPES:
                raise MimicError(f"{where}: {tag_props.TAG} {kind!r} is not SELF, FIXED or MOBILE")
            kind = kind.upper()
            status = obj.get(tag_props.STATUS, "FREE")
            if not isinstance(status, str) or status.upper() not in STATUSES:
                raise MimicError(f"{where}: {tag_props.STATUS} {status!r} is not FREE or CONSTRAINED")
            epsilon = obj.get(tag_props.EPSILON)
            if epsilon is not None:
                if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)):
                    raise MimicError(f"{where}: {tag_props.EPSILON} must be a number of metres")
                if epsilon <= 0:
                    raise MimicError(f"{where}: {tag_props.EPSILON} must be positive, got {epsilon}")
            figure = tag_props.figure(obj, scene)
            spec = TagSpec(name=obj.name, type=kind, status=status.upper(),
                           epsilon=float(epsilon) if epsilon is not None else None, source=where)
            site_ws = np.array(obj.matrix_world.translation, dtype=np.float64)
            if kind == "SELF":
                if source is None or obj.parent != source or obj.parent_type != "BONE" or not obj.parent_bone:
                    raise MimicError(f"{where}: a SELF site must be parented to a bone of the source armature"
                                     + (f" '{source.name}'" if source else ""))
                if obj.parent_bone not in source.pose.bones:
                    raise MimicError(f"{where}: parent bone '{obj.parent_bone}' is not in '{source.name}'")
                pose = world_src @ np.array(source.pose.bones[obj.parent_bone].matrix, dtype=np.float64)
                offset_ls = np.linalg.inv(pose) @ np.append(site_ws, 1.0)
                rest = world_src @ np.array(source.data.bones[obj.parent_bone].matrix_local, dtype=np.float64)
                spec.bone = obj.parent_bone
                spec.offset = tuple(rest[:3, :3] @ offset_ls[:3])  # world axes at rest, metres
            else:
                spec.location = tuple(site_ws)
            if figure is not None:
                spec.figure_center, spec.figure_axes, spec.figure_size = _figure_box(figure)
            tags.append(spec)
    finally:
        scene.frame_set(current)
    bone_names = {b.name for b in source.data.bones} if source else None
    return validate(tags, bone_names)


# --- Writing results ----------------------------------------------------------------------

def world_motion_keys(obj, skeleton_ws, motion, frame_start, key_tolerance=KEY_TOLERANCE, exact_frames=None):
    """Keys (core.curve_keys) of a motion of skeleton_from_armature(obj) (world space) in obj's
    own space. skeleton_ws differs from the armature-space skeleton only by the object's
    similarity transform folded into the root (rest frame and offset) and the scale of every
    offset, so the same local rotations pose both and translations only change by 1 / scale:
    the pose values are keyed as they are, with no forward kinematics. exact_frames: joint name ->
    clip frames its curves key exactly, whatever the tolerance."""
    names = list(skeleton_ws.names)
    bones = obj.data.bones
    if any(n not in bones for n in names) or any(
            (bones[n].parent.name if bones[n].parent else None) != (names[p] if p >= 0 else None)
            for n, p in zip(names, skeleton_ws.parents)):
        raise MimicError(f"the motion does not fit armature '{obj.name}' (its bones changed); run Retarget again")
    scale, _, _ = world_similarity(obj)
    return call(core.curve_keys, motion, frame_start=float(frame_start), translation_scale=1.0 / scale,
                rotation_tolerance=key_tolerance, translation_tolerance=key_tolerance, exact_frames=[sorted(exact_frames.get(n, ())) for n in names] if exact_frames else [])


def _write_curves(obj, curves, names, keys):
    """Keys for every bone from core.curve_keys into anim.Curves: rotation_quaternion always,
    location for the bones it names (pose bones are switched to quaternion rotation)."""
    for j, bone_name in enumerate(names):
        obj.pose.bones[bone_name].rotation_mode = "QUATERNION"
        base = f'pose.bones["{bpy.utils.escape_identifier(bone_name)}"]'
        _write_channel(curves, f"{base}.rotation_quaternion", keys["rotation_co"][4 * j:4 * j + 4], bone_name)
    for k, j in enumerate(keys["translated_joints"]):
        base = f'pose.bones["{bpy.utils.escape_identifier(names[j])}"]'
        _write_channel(curves, f"{base}.location", keys["translation_co"][3 * k:3 * k + 3], names[j])


def write_property_keys(obj, action, properties, frame):
    """One constant key per (pose bone, custom property, value) in obj's action: a control rig's switches."""
    curves = anim.curves_for_writing(obj, action)
    for bone, prop, value in properties:
        base = f'pose.bones["{bpy.utils.escape_identifier(bone)}"]'
        co = np.array([frame, value], dtype=np.float32)
        _write_channel(curves, f'{base}["{bpy.utils.escape_identifier(prop)}"]', [co], bone)
    tag_written(action)


def _write_channel(target, data_path, curves, group):
    """One linear F-curve per float32 array of (time, value) pairs, written with foreach_set
    (float32 is the keys' own type: a straight copy, no per-item conversion). The times are
    distinct whole frames (core.curve_keys), so of FCurve.update()'s three passes (sort, merge
    duplicate keys, handles) the merge, which copies every key again, would change nothing and
    is left out: the keys are those update() makes (blender_tests/test_animates.py). Blender is
    told of the new keys once per action (tag_written)."""
    linear = np.full(max(len(co) // 2 for co in curves), _LINEAR, dtype=np.int32)
    for index, co in enumerate(curves):
        fc = target.new(data_path, index, group)
        points = fc.keyframe_points
        points.add(len(co) // 2)
        points.foreach_set("co", co)
        points.foreach_set("interpolation", linear[:len(co) // 2])
        points.sort()  # one pass over sorted keys; it also sets a lone key's handles as update() does
        points.handles_recalc()


def bake_object_track(obj, positions, rotations, action_name, frame_start):
    """Animate an object's world transform (no parent) from (F, 3) positions, (F, 4) w,x,y,z."""
    obj.parent = None
    obj.rotation_mode = "QUATERNION"
    action = bpy.data.actions.get(action_name) or bpy.data.actions.new(action_name)
    target = anim.curves_for_writing(obj, action)
    target.clear()
    quats = rig_geometry.continuous_quaternions(np.asarray(rotations)[:, None, :])[:, 0, :]
    times = np.arange(len(quats), dtype=np.float32) + frame_start
    for prop, values in (("location", np.asarray(positions)), ("rotation_quaternion", quats)):
        curves = [np.column_stack([times, column]).astype(np.float32).ravel() for column in values.T]
        _write_channel(target, prop, curves, "Object Transforms")
    tag_written(action)
    return action


def objects_world_matrices(objects, frame, context):
    """Each object's matrix_world at one scene frame (a list of (4, 4)): one evaluation for all."""
    scene = context.scene
    current = scene.frame_current
    try:
        scene.frame_set(int(frame))
        return [np.array(obj.matrix_world, dtype=np.float64) for obj in objects]
    finally:
        scene.frame_set(current)


def box_mesh_object(name, size, collection):
    """A box mesh object of full extents `size` (metres) centred on its origin."""
    hx, hy, hz = (0.5 * float(v) for v in size)
    verts = [(x, y, z) for x in (-hx, hx) for y in (-hy, hy) for z in (-hz, hz)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], BOX_FACES)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj

"""The one module that moves bulk data between bpy and numpy (foreach_get / foreach_set).

Armature objects built here sit at the world origin with identity transform, so armature
space is Blender's world: Z up, metres. Clip frame i is scene frame FRAME_OFFSET + i.
"""

import os

import bpy
import numpy as np

from . import rig_geometry
from .errors import MimicError
from .native import call, core

FRAME_OFFSET = 1  # clip frame 0 -> scene frame 1, like Blender's own BVH importer
_LINEAR = 1  # bpy enum value of Keyframe.interpolation 'LINEAR'


def create_armature(context, name, skeleton):
    """Build an armature object whose bones' heads are the skeleton's rest heads.

    Returns the object, linked to the active collection. Bone rolls are 0: rest frames come
    from Blender and the motion is re-expressed over them (see bake_motion).
    """
    heads, rest_q = call(core.rest_pose, skeleton)
    end_sites_ms = rig_geometry.rotate(rest_q, skeleton.end_sites)
    tails = rig_geometry.bone_tails(heads, skeleton.parents, end_sites_ms, skeleton.has_end_site)
    names = skeleton.names
    for n in names:
        if len(n.encode("utf-8")) > 63:
            raise MimicError(f"joint name '{n[:40]}...' is longer than Blender's 63-byte bone name limit")

    data = bpy.data.armatures.new(name)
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


def bake_motion(obj, skeleton, motion, action_name):
    """Write motion as a new action on obj (armature built by create_armature from skeleton).

    The motion's joint frames are re-expressed over the Blender bones' rest frames, so posed
    bone heads equal the native forward kinematics. Every curve is written with foreach_set.
    Returns the action.
    """
    rest = bone_rest_rotations(obj)
    _, blender_motion = call(core.reorient_rest, skeleton, motion, rest)
    quats = rig_geometry.continuous_quaternions(blender_motion.rotations)
    locs = blender_motion.translations
    frames = np.arange(motion.num_frames, dtype=np.float64) + FRAME_OFFSET

    action = bpy.data.actions.new(action_name)
    action.id_root = "OBJECT"
    animated_loc = np.any(np.abs(locs) > 0.0, axis=(0, 2))
    co = np.empty(2 * motion.num_frames, dtype=np.float64)
    co[0::2] = frames
    interpolation = np.full(motion.num_frames, _LINEAR, dtype=np.int32)
    for j, bone_name in enumerate(skeleton.names):
        obj.pose.bones[bone_name].rotation_mode = "QUATERNION"
        base = f'pose.bones["{bpy.utils.escape_identifier(bone_name)}"]'
        channels = [("rotation_quaternion", quats[:, j, :])]
        if animated_loc[j]:
            channels.append(("location", locs[:, j, :]))
        for prop, values in channels:
            for index in range(values.shape[1]):
                fc = action.fcurves.new(f"{base}.{prop}", index=index, action_group=bone_name)
                fc.keyframe_points.add(motion.num_frames)
                co[1::2] = values[:, index]
                fc.keyframe_points.foreach_set("co", co)
                fc.keyframe_points.foreach_set("interpolation", interpolation)
                fc.update()
    if obj.animation_data is None:
        obj.animation_data_create()
    obj.animation_data.action = action
    return action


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


def import_bvh(context, filepath, unit_scale=0.0, name=None, set_timing=True):
    """Read a BVH with the native reader, build its armature and bake its action.

    Returns (armature object, BvhClip). Raises MimicError naming the file and line on bad input;
    on error nothing is added to the file.
    """
    clip = call(core.read_bvh, filepath, unit_scale)
    base = name or os.path.splitext(os.path.basename(filepath))[0]
    obj = None
    try:
        obj = create_armature(context, base, clip.skeleton)
        bake_motion(obj, clip.skeleton, clip.motion, base)
    except Exception:
        if obj is not None:
            remove_object(obj)
        raise
    obj["mimic_bvh_path"] = filepath
    obj["mimic_bvh_units"] = clip.units
    obj["mimic_metres_per_unit"] = clip.metres_per_unit
    if set_timing:
        set_scene_timing(context.scene, clip.motion.fps, clip.motion.num_frames)
    return obj, clip


def remove_object(obj):
    """Remove an object made by this module with its armature data and action."""
    data = obj.data
    action = obj.animation_data.action if obj.animation_data else None
    bpy.data.objects.remove(obj)
    if data is not None and data.users == 0:
        bpy.data.armatures.remove(data)
    if action is not None and action.users == 0:
        bpy.data.actions.remove(action)

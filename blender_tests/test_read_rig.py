"""Reading rigs and motion back from Blender: fast action reads and depsgraph sampling agree
with Blender's evaluated pose, for BVH-built rigs and hand-built ones."""

import math
import os

import bpy
import numpy as np
import pytest

from conftest import SHARED_DATA

POSITION_TOL_M = 1e-4  # 0.1 mm, world space


def _fk_world(skeleton, motion):
    from mimic.core.native import core
    pos, _ = core.forward_kinematics(skeleton, motion)
    return pos


def _blender_heads(obj, skeleton, frames):
    from mimic.blender import bridge
    heads = bridge.evaluated_heads(bpy.context, obj, [f - bridge.FRAME_OFFSET for f in frames])
    order = [obj.pose.bones.find(n) for n in skeleton.names]
    return heads[:, order]


def _hand_built_arm(rotation_mode="XYZ"):
    """Three bones with rolls and a bend, keyed with Bezier keys through keyframe_insert."""
    data = bpy.data.armatures.new("Arm")
    obj = bpy.data.objects.new("Arm", data)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    root = data.edit_bones.new("root"); root.head = (0, 0, 1); root.tail = (0, 0.1, 1.2); root.roll = 0.4
    upper = data.edit_bones.new("upper"); upper.head = (0, 0.1, 1.2); upper.tail = (0.3, 0.1, 1.25)
    upper.roll = -1.0; upper.parent = root
    lower = data.edit_bones.new("lower"); lower.head = (0.32, 0.12, 1.25); lower.tail = (0.55, 0.0, 1.1)
    lower.roll = 2.0; lower.parent = upper
    bpy.ops.object.mode_set(mode="OBJECT")
    for i, pb in enumerate(obj.pose.bones):
        pb.rotation_mode = rotation_mode
        for f in (1, 10, 20):
            angle = 0.3 * (i + 1) * math.sin(f / 5.0)
            if rotation_mode == "QUATERNION":
                pb.rotation_quaternion = (math.cos(angle / 2), math.sin(angle / 2), 0, 0)
                pb.keyframe_insert("rotation_quaternion", frame=f)
            elif rotation_mode == "AXIS_ANGLE":
                pb.rotation_axis_angle = (angle, 0.2, 1.0, 0.3)
                pb.keyframe_insert("rotation_axis_angle", frame=f)
            else:
                pb.rotation_euler = (angle, -0.5 * angle, 0.2 + angle)
                pb.keyframe_insert("rotation_euler", frame=f)
            pb.location = (0.01 * f * (i == 0), 0, 0.02 * math.cos(f))
            pb.keyframe_insert("location", frame=f)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 20
    return obj


def test_bvh_rig_reads_back_from_its_action(clean_scene):
    from mimic.blender import bridge
    from mimic.core.native import core
    path = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    obj = bpy.context.scene.mimic.source
    assert not bridge.needs_depsgraph(obj)
    skeleton, motion, start = bridge.read_source(bpy.context, obj)
    assert start == 1 and motion.num_frames == 504
    clip = core.read_bvh(path)
    expected = _fk_world(clip.skeleton, clip.motion)
    order = [clip.skeleton.find(n) for n in skeleton.names]
    error = np.linalg.norm(_fk_world(skeleton, motion) - expected[:, order], axis=2).max()
    print(f"\nread back from action: max error {error * 1000:.4f} mm")
    assert error < POSITION_TOL_M


def _api_keys(fc):
    points = fc.keyframe_points
    co = np.empty(2 * len(points), dtype=np.float32)
    points.foreach_get("co", co)
    interpolation = np.empty(len(points), dtype=np.int32)
    points.foreach_get("interpolation", interpolation)
    return co.reshape(-1, 2), interpolation


def test_keys_read_from_their_array_are_the_apis(clean_scene):
    """anim.raw_keys reads every key from Blender's own array on this Blender (not the slow
    foreach_get fallback), and they are foreach_get's keys: an imported action, and a hand-built
    curve with Bezier and constant keys."""
    from mimic.blender import anim
    assert bpy.ops.mimic.import_bvh(filepath=os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")) == {
        "FINISHED"}
    curves = list(anim.fcurves(bpy.context.scene.mimic.source))
    obj = _hand_built_arm()
    fc = anim.fcurves(obj)[0]
    fc.keyframe_points[1].interpolation = "CONSTANT"
    curves.append(fc)
    assert len(curves) > 100
    for fc in curves:
        raw = anim.raw_keys(fc)
        assert raw is not None, f"{fc.data_path}: keys not read from their array"
        for ours, api in zip(raw, _api_keys(fc)):
            assert ours.dtype == api.dtype and np.array_equal(ours, api), fc.data_path
    assert {2, 0} <= set(anim.raw_keys(curves[-1])[1].tolist())  # BEZIER and CONSTANT read as the API's values


def test_an_edited_action_is_read_again(clean_scene):
    """Keys edited after the import (a key moved through the API, a curve rewritten with
    foreach_set) are what the next read of the source sees: nothing of the import is reused."""
    from mimic.blender import anim, bridge
    assert bpy.ops.mimic.import_bvh(filepath=os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")) == {
        "FINISHED"}
    obj = bpy.context.scene.mimic.source
    skeleton, before, _ = bridge.read_source(bpy.context, obj)
    rotations = np.array(before.rotations)
    hips = skeleton.names[0]
    curves = {(fc.data_path, fc.array_index): fc for fc in anim.fcurves(obj)}
    location_z = curves[(f'pose.bones["{hips}"].location', 2)]
    co, _ = anim.keyframe_arrays(location_z)
    co[:, 1] += 0.25
    location_z.keyframe_points.foreach_set("co", co.ravel())
    knee = "rShin"
    w = curves[(f'pose.bones["{knee}"].rotation_quaternion', 0)]
    assert len(w.keyframe_points) > 10
    key = w.keyframe_points[len(w.keyframe_points) // 2]
    frame = int(round(key.co[0])) - bridge.FRAME_OFFSET
    key.co[1] = 0.5 * key.co[1]
    _, after, _ = bridge.read_source(bpy.context, obj)
    scale = obj.matrix_world.to_scale()[0]
    moved = np.array(after.translations)[:, 0] - np.array(before.translations)[:, 0]
    assert np.allclose(np.linalg.norm(moved, axis=1), 0.25 * scale, atol=1e-6), "the moved curve was not read"
    j = skeleton.find(knee)
    changed = np.flatnonzero(np.abs(np.array(after.rotations)[:, j] - rotations[:, j]).max(axis=1) > 1e-9)
    assert frame in changed, "the moved key was not read"


@pytest.mark.parametrize("mode", ["XYZ", "ZXY", "YZX", "QUATERNION", "AXIS_ANGLE"])
def test_hand_built_rig_with_bezier_keys(clean_scene, mode):
    from mimic.blender import bridge
    obj = _hand_built_arm(mode)
    skeleton, motion, start = bridge.read_source(bpy.context, obj)
    got = _fk_world(skeleton, motion)
    want = _blender_heads(obj, skeleton, range(1, 21))
    assert np.abs(got - want).max() < POSITION_TOL_M


def test_transformed_object_is_world_space(clean_scene):
    from mimic.blender import bridge
    obj = _hand_built_arm("XYZ")
    obj.location = (1.0, -2.0, 0.5)
    obj.rotation_euler = (0.1, 0.2, 1.3)
    obj.scale = (1.7, 1.7, 1.7)
    skeleton, motion, _ = bridge.read_source(bpy.context, obj)
    assert not bridge.needs_depsgraph(obj)
    got = _fk_world(skeleton, motion)
    want = _blender_heads(obj, skeleton, range(1, 21))
    assert np.abs(got - want).max() < POSITION_TOL_M
    obj.scale = (1.0, 2.0, 1.0)
    from mimic.core.errors import MimicError
    with pytest.raises(MimicError, match="'Arm' has non-uniform scale"):
        bridge.read_source(bpy.context, obj)


def test_constrained_rig_is_sampled_through_depsgraph(clean_scene):
    from mimic.blender import bridge
    obj = _hand_built_arm("QUATERNION")
    target = bpy.data.objects.new("Driver", None)
    bpy.context.collection.objects.link(target)
    target.rotation_euler = (0.0, 0.7, 0.0)
    target.keyframe_insert("rotation_euler", frame=1)
    target.rotation_euler = (0.5, -0.3, 0.9)
    target.keyframe_insert("rotation_euler", frame=20)
    con = obj.pose.bones["upper"].constraints.new("COPY_ROTATION")
    con.target = target
    assert bridge.needs_depsgraph(obj)
    skeleton, motion, _ = bridge.read_source(bpy.context, obj)
    got = _fk_world(skeleton, motion)
    want = _blender_heads(obj, skeleton, range(1, 21))
    assert np.abs(got - want).max() < POSITION_TOL_M

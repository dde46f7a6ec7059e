"""Every bound function of the foundation: shapes, quaternion order, errors."""

import os

import numpy as np
import pytest

from mimic.core.native import core
from conftest import SHARED_DATA

DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")


def chain():
    return core.Skeleton(["root", "a", "b"], [-1, 0, 1],
                         np.array([[0, 0, 1], [0, 0, 1], [0.5, 0, 0]], float),
                         np.tile([1.0, 0, 0, 0], (3, 1)))


def test_skeleton_round_trips_its_arrays():
    s = chain()
    assert s.num_joints == 3 and s.names == ["root", "a", "b"] and s.parents == [-1, 0, 1]
    np.testing.assert_allclose(s.rest_offsets[2], [0.5, 0, 0])
    np.testing.assert_allclose(s.rest_rotations[:, 0], 1.0)
    assert s.find("b") == 2 and s.find("nope") == -1
    assert s.has_end_site == [False, False, False]


def test_skeleton_rejects_bad_input():
    with pytest.raises(ValueError, match=r"rest_offsets of shape \(J, 3\)"):
        core.Skeleton(["r"], [-1], np.zeros((1, 2)), np.array([[1.0, 0, 0, 0]]))
    with pytest.raises(core.InputError, match="duplicate joint name 'r'"):
        core.Skeleton(["r", "r"], [-1, 0], np.zeros((2, 3)), np.tile([1.0, 0, 0, 0], (2, 1)))
    assert issubclass(core.InputError, ValueError)


def test_forward_kinematics_uses_wxyz_quaternions():
    s = chain()
    rot = np.tile([1.0, 0, 0, 0], (1, 3, 1))
    half = np.sqrt(0.5)
    rot[0, 1] = [half, 0, 0, half]  # (w, x, y, z): 90 degrees about +z
    m = core.Motion(rot, np.zeros((1, 3, 3)), 30.0)
    pos, frames = core.forward_kinematics(s, m)
    assert pos.shape == (1, 3, 3) and frames.shape == (1, 3, 4)
    np.testing.assert_allclose(pos[0, 2], [0, 0.5, 2], atol=1e-12)
    np.testing.assert_allclose(frames[0, 2], [half, 0, 0, half], atol=1e-12)


def test_motion_shapes_are_checked():
    with pytest.raises(ValueError, match=r"rotations of shape \(F, J, 4\)"):
        core.Motion(np.zeros((2, 3, 3)), np.zeros((2, 3, 3)), 30.0)
    with pytest.raises(ValueError, match="translations of shape"):
        core.Motion(np.zeros((2, 3, 4)), np.zeros((2, 2, 3)), 30.0)
    m = core.Motion(np.tile([1.0, 0, 0, 0], (2, 2, 1)), np.zeros((2, 2, 3)), 30.0)
    with pytest.raises(core.InputError, match="2 joints, skeleton has 3"):
        core.forward_kinematics(chain(), m)


def test_rest_pose_and_reorient_rest_keep_positions():
    s = chain()
    heads, frames = core.rest_pose(s)
    np.testing.assert_allclose(heads, [[0, 0, 1], [0, 0, 2], [0.5, 0, 2]])
    rng = np.random.default_rng(1)
    q = rng.normal(size=(5, 3, 4))
    q /= np.linalg.norm(q, axis=2, keepdims=True)
    m = core.Motion(q, np.zeros((5, 3, 3)), 60.0)
    new_rest = rng.normal(size=(3, 4))
    new_rest /= np.linalg.norm(new_rest, axis=1, keepdims=True)
    s2, m2 = core.reorient_rest(s, m, new_rest)
    p1, _ = core.forward_kinematics(s, m)
    p2, _ = core.forward_kinematics(s2, m2)
    np.testing.assert_allclose(p1, p2, atol=1e-12)
    with pytest.raises(ValueError, match=r"new_rest_rotations of shape \(J, 4\)"):
        core.reorient_rest(s, m, new_rest[:2])


def test_euler_conversions_round_trip():
    rng = np.random.default_rng(2)
    angles = rng.uniform(-1.5, 1.5, size=(50, 3))
    for order in ("XYZ", "ZXY", "YZX", "XZY", "ZYX", "YXZ"):
        q = core.euler_to_quat(angles, order)
        np.testing.assert_allclose(core.quat_to_euler(q, order), angles, atol=1e-9)
    # Rz(90) alone, (w, x, y, z)
    np.testing.assert_allclose(core.euler_to_quat(np.array([[np.pi / 2, 0, 0]]), "ZXY")[0],
                               [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-12)
    with pytest.raises(ValueError, match="three distinct axes"):
        core.euler_to_quat(angles, "XXY")
    with pytest.raises(ValueError, match=r"angles of shape \(N, 3\)"):
        core.euler_to_quat(np.zeros((4, 2)), "XYZ")
    with pytest.raises(ValueError, match=r"\(N, 4\)"):
        core.quat_to_euler(np.zeros((4, 3)), "XYZ")


def test_read_bvh_detects_units_and_axes():
    clip = core.read_bvh(DRINK)
    assert clip.units == "cm" and clip.metres_per_unit == pytest.approx(0.01)
    assert clip.motion.num_frames == 504 and clip.motion.fps == 120.0
    assert clip.header_frames == 504 and clip.warnings == []
    assert clip.channels[0] == ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"]
    pos, _ = core.forward_kinematics(clip.skeleton, clip.motion)
    head = clip.skeleton.find("head")
    assert 1.3 < pos[0, head, 2] < 1.7  # Z up, metres


def test_read_bvh_text_and_errors():
    with pytest.raises(core.InputError, match="line 1: expected HIERARCHY"):
        core.read_bvh_text("MOTION\n")
    with pytest.raises(core.InputError, match="nope.bvh: cannot open"):
        core.read_bvh("/nonexistent/nope.bvh")
    assert core.detect_bvh_units(170.0) == ("cm", pytest.approx(0.01))


def test_write_bvh_round_trip(tmp_path):
    clip = core.read_bvh(DRINK)
    out = tmp_path / "rt.bvh"
    core.write_bvh(str(out), clip.skeleton, clip.motion, clip.channels, clip.metres_per_unit)
    back = core.read_bvh(str(out), clip.metres_per_unit)
    p1, _ = core.forward_kinematics(clip.skeleton, clip.motion)
    p2, _ = core.forward_kinematics(back.skeleton, back.motion)
    assert np.abs(p1 - p2).max() < 1e-4
    assert back.channels == clip.channels
    with pytest.raises(ValueError, match="unknown BVH channel 'Wrot'"):
        core.write_bvh(str(out), clip.skeleton, clip.motion, [["Wrot"]])
    with pytest.raises(core.InputError, match="cannot write"):
        core.write_bvh("/nonexistent/dir/x.bvh", clip.skeleton, clip.motion)


def test_local_pose_from_model_inverts_fk():
    clip = core.read_bvh(DRINK)
    pos, rot = core.forward_kinematics(clip.skeleton, clip.motion)
    back = core.local_pose_from_model(clip.skeleton, pos, rot, clip.motion.fps)
    pos2, _ = core.forward_kinematics(clip.skeleton, back)
    assert np.abs(pos - pos2).max() < 1e-9
    with pytest.raises(ValueError, match=r"positions of shape \(F, J, 3\)"):
        core.local_pose_from_model(clip.skeleton, pos[:, :5], rot, 120.0)


def test_forward_kinematics_of_chosen_frames_equals_the_whole_clip_rows():
    clip = core.read_bvh(DRINK)
    pos, rot = core.forward_kinematics(clip.skeleton, clip.motion)
    some_pos, some_rot = core.forward_kinematics(clip.skeleton, clip.motion, [300, 5, 300])
    assert np.array_equal(some_pos, pos[[300, 5, 300]]) and np.array_equal(some_rot, rot[[300, 5, 300]])
    with pytest.raises(core.InputError, match="frame 504 is outside the clip"):
        core.forward_kinematics(clip.skeleton, clip.motion, [504])


def test_curve_keys_stay_within_tolerance_of_every_frame():
    clip = core.read_bvh(DRINK)
    q = clip.motion.rotations  # (F, J, 4)
    frames = np.arange(clip.motion.num_frames, dtype=np.float64)
    counts = {}
    for tol in (0.0, 1e-5, 1e-4):
        keys = core.curve_keys(clip.motion, frame_start=1.0, translation_scale=2.0,
                               rotation_tolerance=tol, translation_tolerance=tol)
        assert keys["translated_joints"] == [0]
        worst = 0.0
        for j in range(clip.skeleton.num_joints):
            rows = [keys["rotation_co"][4 * j + c].reshape(-1, 2) for c in range(4)]
            assert all(r.dtype == np.float32 for r in rows)
            curve = np.stack([np.interp(frames + 1.0, r[:, 0], r[:, 1]) for r in rows], axis=1)
            sign = np.sign(np.sum(curve * q[:, j], axis=1))[:, None]
            worst = max(worst, np.abs(curve - sign * q[:, j]).max())
        loc = [keys["translation_co"][c].reshape(-1, 2) for c in range(3)]
        loc_curve = np.stack([np.interp(frames + 1.0, r[:, 0], r[:, 1]) for r in loc], axis=1)
        loc_worst = np.abs(loc_curve - 2.0 * clip.motion.translations[:, 0]).max()
        counts[tol] = keys["keys"]
        print(f"tolerance {tol:g}: {keys['keys']} keys, worst rotation component {worst:.2g}, "
              f"worst location {loc_worst / 2.0 * 1000:.4f} mm")
        assert worst <= tol + 1e-6  # float32 storage
        assert loc_worst <= 2.0 * tol + 1e-5
    assert counts[0.0] > counts[1e-5] > counts[1e-4]
    with pytest.raises(ValueError, match="tolerances must be >= 0"):
        core.curve_keys(clip.motion, frame_start=1.0, translation_scale=1.0,
                        rotation_tolerance=-1.0, translation_tolerance=0.0)
    with pytest.raises(TypeError):  # the options are keyword-only
        core.curve_keys(clip.motion, 1.0)


def _keyed_motion(clip, keys):
    """The motion Blender plays from curve_keys output (linear keys, frame_start 0)."""
    frames = np.arange(clip.motion.num_frames, dtype=np.float64)
    joints = clip.skeleton.num_joints
    out = core.Motion.rest(clip.motion.num_frames, joints, clip.motion.fps)
    for j in range(joints):
        q = np.stack([np.interp(frames, *keys["rotation_co"][4 * j + c].reshape(-1, 2).T) for c in range(4)], axis=1)
        t = None
        if j in keys["translated_joints"]:
            k = keys["translated_joints"].index(j)
            t = np.stack([np.interp(frames, *keys["translation_co"][3 * k + c].reshape(-1, 2).T) for c in range(3)],
                         axis=1)
        out.set_joint(j, q / np.linalg.norm(q, axis=1, keepdims=True), t)
    return out


def test_curve_keys_key_exact_frames_on_every_curve_and_stay_close_elsewhere():
    """The bake's default (1e-4, pipeline.Settings.key_tolerance): exact at the constraint frames,
    every joint within 0.5 mm of the solved pose elsewhere."""
    clip = core.read_bvh(DRINK)
    exact = [0, 40, 41, 42, 43, 44, 45, 480, clip.motion.num_frames - 1]
    joints = clip.skeleton.num_joints
    keys = core.curve_keys(clip.motion, frame_start=0.0, translation_scale=1.0,
                           rotation_tolerance=1e-4, translation_tolerance=1e-4, exact_frames=[exact] * joints)
    plain = core.curve_keys(clip.motion, frame_start=0.0, translation_scale=1.0,
                            rotation_tolerance=1e-4, translation_tolerance=1e-4)
    for co in keys["rotation_co"] + keys["translation_co"]:
        assert set(exact) <= set(co.reshape(-1, 2)[:, 0].astype(int).tolist())
    assert keys["keys"] <= plain["keys"] + len(exact) * (len(keys["rotation_co"]) + len(keys["translation_co"]))
    pos, _ = core.forward_kinematics(clip.skeleton, clip.motion)
    keyed, _ = core.forward_kinematics(clip.skeleton, _keyed_motion(clip, keys))
    d = np.linalg.norm(keyed - pos, axis=2)
    print(f"\n1e-4: {keys['keys'] / clip.motion.num_frames:.1f} keys per frame, joints within {d.max() * 1000:.3f} mm, "
          f"at the exact frames {d[exact].max() * 1000:.4f} mm")
    assert d.max() <= 5e-4
    assert d[exact].max() <= 1e-5  # float32 keys
    with pytest.raises(ValueError, match="exact_frames must be increasing"):
        core.curve_keys(clip.motion, frame_start=0.0, translation_scale=1.0,
                        rotation_tolerance=1e-4, translation_tolerance=1e-4, exact_frames=[[5, 5]] * joints)
    with pytest.raises(ValueError, match="exact_frames must be increasing"):
        core.curve_keys(clip.motion, frame_start=0.0, translation_scale=1.0,
                        rotation_tolerance=1e-4, translation_tolerance=1e-4,
                        exact_frames=[[clip.motion.num_frames]] * joints)
    with pytest.raises(ValueError, match="one list of frames per joint"):
        core.curve_keys(clip.motion, frame_start=0.0, translation_scale=1.0,
                        rotation_tolerance=1e-4, translation_tolerance=1e-4, exact_frames=[[1]])
    # Only the listed joints' curves are pinned.
    one = core.curve_keys(clip.motion, frame_start=0.0, translation_scale=1.0,
                          rotation_tolerance=1e-4, translation_tolerance=1e-4,
                          exact_frames=[[]] * (joints - 1) + [exact])
    assert one["keys"] <= plain["keys"] + 4 * len(exact)


def test_curve_keys_over_new_rest_frames_equal_keys_of_the_reoriented_motion():
    clip = core.read_bvh(DRINK)
    rng = np.random.default_rng(3)
    rest = rng.normal(size=(clip.skeleton.num_joints, 4))
    rest /= np.linalg.norm(rest, axis=1, keepdims=True)
    _, reoriented = core.reorient_rest(clip.skeleton, clip.motion, rest)
    a = core.curve_keys(reoriented, frame_start=1.0, translation_scale=1.0,
                        rotation_tolerance=0.0, translation_tolerance=0.0)
    b = core.curve_keys(clip.motion, frame_start=1.0, translation_scale=1.0,
                        rotation_tolerance=0.0, translation_tolerance=0.0,
                        skeleton=clip.skeleton, new_rest_rotations=rest)
    assert a["translated_joints"] == b["translated_joints"] and a["keys"] == b["keys"]
    for x, y in zip(a["rotation_co"] + a["translation_co"], b["rotation_co"] + b["translation_co"]):
        assert np.allclose(x, y, atol=1e-6)
    with pytest.raises(ValueError, match="new_rest_rotations of shape"):
        core.curve_keys(clip.motion, frame_start=1.0, translation_scale=1.0,
                        rotation_tolerance=0.0, translation_tolerance=0.0,
                        skeleton=clip.skeleton, new_rest_rotations=rest[:3])


def test_motion_built_a_joint_at_a_time_equals_the_whole_array_motion():
    clip = core.read_bvh(DRINK)
    q, t = clip.motion.rotations, clip.motion.translations
    built = core.Motion.rest(clip.motion.num_frames, clip.skeleton.num_joints, clip.motion.fps)
    for j in range(clip.skeleton.num_joints):
        built.set_joint(j, q[:, j] * 2.0, t[:, j] if j == 0 else None)  # rotations are normalised
    assert np.allclose(built.rotations, q) and np.array_equal(built.translations[:, 0], t[:, 0])
    assert not built.translations[:, 1:].any()
    with pytest.raises(ValueError, match="rotations of shape"):
        built.set_joint(0, q[:10, 0])
    with pytest.raises(ValueError, match="joint 99 is out of range"):
        built.set_joint(99, q[:, 0])


def test_solve_controls_puts_a_follower_on_its_joint_in_armature_space():
    s = chain()
    rng = np.random.default_rng(3)
    q = rng.normal(size=(6, 3, 4))
    motion = core.Motion(q / np.linalg.norm(q, axis=2, keepdims=True), np.zeros((6, 3, 3)), 30.0)
    pos, rot = core.forward_kinematics(s, motion)
    half = np.sqrt(0.5)
    turn = np.array([half, half, 0.0, 0.0])  # the object turned 90 degrees about X, scale 0.01
    bases = core.solve_controls(s, motion, 0.01, turn, [0.0, 0.0, 0.0],
                                [core.ControlTarget(kind="follow", joint=2, key_location="always"),
                                 core.ControlTarget(kind="rest")])
    assert bases.num_joints == 2 and bases.num_frames == 6
    # Armature space: world = 0.01 * turn * armature.
    back = 0.01 * np.array([[v[0], -v[2], v[1]] for v in bases.translations[:, 0]])
    np.testing.assert_allclose(back, pos[:, 2], atol=1e-12)
    np.testing.assert_allclose(bases.rotations[:, 1], np.tile([1.0, 0, 0, 0], (6, 1)))
    with pytest.raises(TypeError, match=r"ControlTarget\(\): no field 'bone'"):
        core.ControlTarget(bone="b")
    with pytest.raises(core.InputError, match="control kind must be 'follow', 'pole' or 'rest', got 'fk'"):
        core.ControlTarget(kind="fk")
    with pytest.raises(core.InputError, match="control 0: joint index out of range"):
        core.solve_controls(s, motion, 1.0, [1.0, 0, 0, 0], [0, 0, 0], [core.ControlTarget(kind="follow", joint=7)])
    with pytest.raises(TypeError):  # a dict is no control
        core.solve_controls(s, motion, 1.0, [1.0, 0, 0, 0], [0, 0, 0], [{"kind": "rest"}])


def test_motion_reset_to_rest_refills_in_place():
    """reset_to_rest is Motion.rest in the motion's own storage: shape, fps and rest values as new,
    whatever it held before (translations of joints set_joint skips stay zero)."""
    clip = core.read_bvh(DRINK)
    motion = clip.motion
    motion.reset_to_rest(10, 3, 24.0)
    fresh = core.Motion.rest(10, 3, 24.0)
    assert (motion.num_frames, motion.num_joints, motion.fps) == (10, 3, 24.0)
    np.testing.assert_array_equal(motion.rotations, fresh.rotations)
    np.testing.assert_array_equal(motion.translations, np.zeros((10, 3, 3)))
    with pytest.raises(ValueError, match="fps > 0"):
        motion.reset_to_rest(10, 3, 0.0)

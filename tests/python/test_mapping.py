"""Python tests of the mapping bindings (plain python3 + numpy, no bpy)."""
import os

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from mimic.core.native import core as mn

CLIP = os.path.join(REPO, "..", "shared", "data", "bvh", "cmu_14_37_drink_soda.bvh")


@pytest.fixture(scope="module")
def clip():
    if not os.path.exists(CLIP):
        pytest.fail("missing test clip (CMU, ../shared/data)")
    return mn.read_bvh(CLIP)


@pytest.fixture(scope="module")
def child(clip):
    skel, info = mn.derive_scaled_skeleton(clip.skeleton, age=9)
    return skel, info


def test_bone_roles_and_detect(clip):
    roles = mn.bone_roles()
    assert "hips" in roles and "left_forearm" in roles and "right_little_3" in roles
    d = mn.detect_bone_map(clip.skeleton)
    assert d["map"]["left_hand"] == "lHand"
    assert d["map"]["left_upper_arm"] == "lShldr"
    assert d["missing_required"] == []
    assert "upper_chest" in d["unmapped"]
    assert (d["preset"], d["preset_label"]) == ("cmu_daz", "CMU BVH (DAZ-friendly)")
    o = mn.detect_bone_map(clip.skeleton, {"neck": ""})
    assert "neck" not in o["map"]
    with pytest.raises(ValueError, match="elbow"):
        mn.detect_bone_map(clip.skeleton, {"elbow": "lHand"})
    with pytest.raises(ValueError, match="nope"):
        mn.detect_bone_map(clip.skeleton, {"neck": "nope"})


def test_match_rig_preset():
    ue4 = ["root", "pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "head", "clavicle_l", "upperarm_l",
           "lowerarm_l", "hand_l", "thigh_l", "calf_l", "foot_l", "ball_l"]
    assert mn.match_rig_preset(ue4) == ("unreal_ue4", "Unreal Mannequin (UE4)")
    assert mn.match_rig_preset(ue4 + ["spine_04", "spine_05", "neck_02"])[0] == "unreal_ue5"
    assert mn.match_rig_preset(["Root"] + ue4[1:]) == ("makehuman_game_engine", "MakeHuman / MPFB game engine")
    assert mn.match_rig_preset(ue4[1:]) == ("generic", "Generic")
    assert mn.match_rig_preset([]) == ("generic", "Generic")


def test_decompose_chains(clip):
    chains = mn.decompose_chains(clip.skeleton)
    assert "lShldr" in chains["left_arm"]
    assert "head" in chains["neck_head"]
    assert sum(len(v) for v in chains.values()) == clip.skeleton.num_joints
    with pytest.raises(ValueError):
        mn.decompose_chains(clip.skeleton, {"hips": "nope"})


def test_stature_and_scaling(clip, child):
    skel, info = child
    assert abs(info["stature"] - 1.33) < 1e-3
    assert abs(mn.stature_for_age(9) - 1.33) < 1e-9
    assert abs(mn.estimate_stature(skel) - 1.33) < 1e-3
    assert skel.names == clip.skeleton.names
    s2, info2 = mn.derive_scaled_skeleton(clip.skeleton, stature=1.5)
    assert abs(info2["stature"] - 1.5) < 1e-3
    with pytest.raises(ValueError):
        mn.derive_scaled_skeleton(clip.skeleton)


def test_transfer_motion(clip, child):
    skel, _ = child
    m = mn.transfer_motion(clip.skeleton, clip.motion, skel)
    assert m.rotations.shape == (clip.motion.num_frames, skel.num_joints, 4)
    assert np.all(np.isfinite(m.rotations))
    same = mn.transfer_motion(clip.skeleton, clip.motion, clip.skeleton)
    p0, _ = mn.forward_kinematics(clip.skeleton, clip.motion)
    p1, _ = mn.forward_kinematics(clip.skeleton, same)
    assert np.max(np.abs(p0 - p1)) < 1e-9
    with pytest.raises(ValueError):
        mn.transfer_motion(clip.skeleton, clip.motion, skel, {"hips": "nope"})


def test_map_offset(clip, child):
    skel, _ = child
    same = mn.map_offset(clip.skeleton, clip.skeleton, "head", [0.0, -0.1, 0.05])
    assert same.shape == (3,)
    assert np.allclose(same, [0.0, -0.1, 0.05])
    scaled = mn.map_offset(clip.skeleton, skel, "lForeArm", np.array([0.0, -0.1, 0.05]))
    assert 0.5 < np.linalg.norm(scaled) / np.linalg.norm([0.0, -0.1, 0.05]) < 1.0
    with pytest.raises(ValueError, match=r"\(3,\)"):
        mn.map_offset(clip.skeleton, skel, "head", [1.0, 2.0])
    with pytest.raises(ValueError, match="nobody"):
        mn.map_offset(clip.skeleton, skel, "nobody", [1.0, 2.0, 3.0])


def test_solve_two_bone(clip):
    s = clip.skeleton
    rot = clip.motion.rotations[30]
    tr = clip.motion.translations[30]
    up, lo, ef = s.find("lShldr"), s.find("lForeArm"), s.find("lHand")
    pos, _ = mn.forward_kinematics(s, mn.Motion(rot[None], tr[None], 120.0))
    target = pos[0, ef] + np.array([0.05, -0.05, 0.05])
    new_rot, remaining = mn.solve_two_bone(s, rot, tr, up, lo, ef, target)
    assert new_rot.shape == (s.num_joints, 4)
    p2, _ = mn.forward_kinematics(s, mn.Motion(new_rot[None], tr[None], 120.0))
    assert np.linalg.norm(p2[0, ef] - target) < 1e-6
    assert remaining < 1e-6
    _, far = mn.solve_two_bone(s, rot, tr, up, lo, ef, pos[0, up] + np.array([0, -3.0, 0]))
    assert far > 2.0
    with pytest.raises(ValueError, match=r"\(J, 4\)"):
        mn.solve_two_bone(s, rot[:3], tr, up, lo, ef, target)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        mn.solve_two_bone(s, rot, tr, up, lo, ef, target[:2])
    with pytest.raises(ValueError):
        mn.solve_two_bone(s, rot, tr, lo, up, ef, target)


def test_progress(clip):
    s_hat = mn.progress(clip.motion, [22, 23, 24], 20, 120)
    assert s_hat.shape == (101,)
    assert s_hat[0] == 0.0 and s_hat[-1] == 1.0
    assert np.all(np.diff(s_hat) >= 0)
    with pytest.raises(ValueError):
        mn.progress(clip.motion, [22], 50, 10)
    with pytest.raises(ValueError):
        mn.progress(clip.motion, [999], 0, 10)


def test_retarget(clip, child):
    skel, _ = child
    src = clip.skeleton
    pos, rot = mn.forward_kinematics(src, clip.motion)
    hand, head = src.find("lHand"), src.find("head")
    grasp = 26
    # Mouth offset in the head frame (identity rest frames on BVH rigs), scaled by head size.
    def matrix(q):
        w, x, y, z = q
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    offset = matrix(rot[245, head]).T @ (pos[245, hand] - pos[245, head]) * 0.9
    goals = [
        {"effector": "lHand", "frame": grasp, "location": pos[grasp, hand]},
        {"effector": "lHand", "frame": 245, "hold": (200, 290), "relative_to": "head", "offset": offset},
        {"effector": "lHand", "frame": 475, "location": pos[475, hand], "orientation": rot[475, hand]},
    ]
    gaze = [{"frame": grasp, "point": pos[grasp, hand]}]
    carried = [{"effector": "lHand", "grasp_frame": grasp, "release_frame": 475, "offset_position": [0, -0.03, 0.05]}]
    for mode in ("warp", "profile"):
        settings = mn.RetargetSettings()
        settings.mode = mode
        r = mn.retarget(src, clip.motion, skel, goals=goals, gaze=gaze, carried=carried, settings=settings)
        m = r["motion"]
        assert m.rotations.shape == (clip.motion.num_frames, skel.num_joints, 4)
        assert r["mapped"].rotations.shape == m.rotations.shape
        assert np.all(np.isfinite(m.rotations))
        tp, _ = mn.forward_kinematics(skel, m)
        assert np.linalg.norm(tp[grasp, hand] - pos[grasp, hand]) < 1e-3
        for g in r["goals"]:
            print(mode, "goal error before %.1f mm after %.4f mm" % (g["error_before"] * 1e3, g["error_after"] * 1e3))
            assert g["error_after"] < 1e-3 and g["reached"]
            assert g["error_before"] > g["error_after"]
        assert r["gaze"][0]["error_after_deg"] < 1.0
        c = r["carried"][0]
        assert c["positions"].shape == (clip.motion.num_frames, 3)
        assert c["rotations"].shape == (clip.motion.num_frames, 4)
        assert np.allclose(c["positions"][0], c["positions"][grasp])
        assert isinstance(r["warnings"], list)
    los = mn.retarget(src, clip.motion, skel, gaze=gaze, line_of_sight={"head": "head", "forward": [0.0, -1.0, 0.0]})
    assert los["gaze"][0]["error_after_deg"] < 1.0
    with pytest.raises(ValueError, match="line_of_sight"):
        mn.retarget(src, clip.motion, skel, gaze=gaze, line_of_sight={"forward": [0.0, -1.0, 0.0]})
    with pytest.raises(ValueError):
        mn.retarget(src, clip.motion, skel, gaze=gaze, line_of_sight={"head": "head", "forward": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="mode must be 'warp' or 'profile', got 'fast'"):
        mn.RetargetSettings().mode = "fast"
    with pytest.raises(TypeError):  # everything after the target by keyword
        mn.retarget(src, clip.motion, skel, None)
    with pytest.raises(ValueError, match="goal 0: unknown key 'locaton'"):
        mn.retarget(src, clip.motion, skel, goals=[{"effector": "lHand", "frame": 1, "locaton": [0, 0, 1]}])
    with pytest.raises(ValueError, match="goal 0: no joint named 'nobody'"):
        mn.retarget(src, clip.motion, skel, goals=[{"effector": "nobody", "frame": 1, "location": [0, 0, 1]}])
    with pytest.raises(ValueError, match="goal 0"):
        mn.retarget(src, clip.motion, skel, goals=[{"effector": "lHand", "frame": 99999, "location": [0, 0, 1]}])
    with pytest.raises(ValueError, match="nobody"):
        mn.retarget(src, clip.motion, skel, goals=[{"effector": "nobody", "frame": 1, "location": [0, 0, 1]}])
    with pytest.raises(ValueError, match=r"\(3,\)"):
        mn.retarget(src, clip.motion, skel, goals=[{"effector": "lHand", "frame": 1, "location": [0, 1]}])
    with pytest.raises(ValueError, match="location"):
        mn.retarget(src, clip.motion, skel, goals=[{"effector": "lHand", "frame": 1}])
    with pytest.raises(ValueError, match="gaze"):
        mn.retarget(src, clip.motion, skel, gaze=[{"frame": 1}])
    with pytest.raises(ValueError, match="carried"):
        mn.retarget(src, clip.motion, skel, carried=[{"effector": "lHand", "grasp_frame": 10, "release_frame": 5}])


def test_retarget_settings_are_named_fields_with_the_cores_defaults_and_names():
    s = mn.RetargetSettings()
    assert (s.mode, s.root_motion, s.spine_assist, s.keep_mapped) == ("warp", "scaled", True, True)
    assert s.root_scale == 0.0 and s.reach_tolerance_m == pytest.approx(1e-4)
    assert not s.feet.enabled and s.feet.floor_height is None and s.feet.max_extension == pytest.approx(0.97)
    assert not s.clearance.enabled and s.clearance.max_iterations == 6
    s.feet.enabled = True  # nested settings are edited in place
    s.feet.floor_height = 0.02
    s.clearance.margin_m = 0.03
    s.root_motion = "in-place"
    assert s.feet.enabled and s.feet.floor_height == pytest.approx(0.02) and s.clearance.margin_m == pytest.approx(0.03)
    assert s.root_motion == "in-place"
    s.feet.floor_height = None
    assert s.feet.floor_height is None
    with pytest.raises(ValueError, match="root motion must be"):
        s.root_motion = "sideways"
    with pytest.raises(AttributeError):
        s.plant_feet = True  # not a field: refused, not silently added
    with pytest.raises(AttributeError):
        s.feet.floor = 0.0


def test_constraint_goals_maps_roles_offsets_orientations_and_carries(clip, child):
    skel, _ = child
    src = clip.skeleton
    pos, _ = mn.forward_kinematics(src, clip.motion)
    hand = src.find("lHand")
    constraints = [
        {"id": 0, "frame": 26, "hold": (20, 30), "sensor": "lHand", "tag": "bottle", "type": "MOBILE",
         "action": "GRASP", "location_ws": pos[26, hand], "enabled": True},
        {"id": 1, "frame": 245, "hold": (200, 290), "sensor": "lHand", "tag": "mouth", "type": "SELF",
         "bone": "head", "location": [0.02, -0.1, 0.03], "action": "CONTACT"},
    ]
    carries = [{"tag": "bottle", "sensor": "lHand", "start": 26, "end": clip.motion.num_frames - 1,
                "grasp_offset": [0.0, 0.05, 0.0], "grasp_rotation": [1.0, 0.0, 0.0, 0.0]}]
    out = mn.constraint_goals(src, clip.motion, skel, constraints=constraints, carries=carries,
                              obstacles={"bottle": 0})
    assert out["constraint_of_goal"] == [0, 1] and out["warnings"] == []
    grasp, mouth = out["goals"]
    assert grasp["effector"] == "lHand" and grasp["hold"] == (20, 30) and grasp["obstacle"] == 0
    assert np.allclose(grasp["location"], pos[26, hand]) and grasp["orientation"].shape == (4,)
    assert mouth["relative_to"] == "head" and "orientation" not in mouth
    assert np.allclose(mouth["offset"], mn.map_offset(src, skel, "head", [0.02, -0.1, 0.03]))
    (carried,) = out["carried"]
    assert carried["effector"] == "lHand" and carried["release_frame"] is None and out["carry_of"] == [0]
    # The goals are what retarget takes.
    r = mn.retarget(src, clip.motion, skel, goals=out["goals"], carried=out["carried"],
                    obstacles=[{"center": pos[26, hand], "size": [0.1, 0.1, 0.1]}])
    assert all(g["reached"] for g in r["goals"])
    with pytest.raises(ValueError, match="constraint 0: type must be 'SELF', 'FIXED' or 'MOBILE', got 'TABLE'"):
        mn.constraint_goals(src, clip.motion, skel, constraints=[dict(constraints[0], type="TABLE")])
    with pytest.raises(ValueError, match="constraint 0: no joint named 'nobody'"):
        mn.constraint_goals(src, clip.motion, skel, constraints=[dict(constraints[0], sensor="nobody")])
    with pytest.raises(ValueError, match="constraint 0: frame 99999 is outside the clip"):
        mn.constraint_goals(src, clip.motion, skel, constraints=[dict(constraints[0], frame=99999)])

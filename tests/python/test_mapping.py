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
    lhand = skel.find("lHand")
    goals = [
        mn.EffectorGoal(effector=lhand, frame=grasp, location_ms=pos[grasp, hand]),
        mn.EffectorGoal(effector=lhand, frame=245, hold_start=200, hold_end=290, kind=mn.GoalLocationKind.relative,
                        relative_joint=skel.find("head"), relative_offset_ls=offset),
        mn.EffectorGoal(effector=lhand, frame=475, location_ms=pos[475, hand], keep_orientation=True,
                        orientation_ms=rot[475, hand]),
    ]
    gaze = [mn.GazeGoal(frame=grasp, point_ms=pos[grasp, hand])]
    carried = [mn.CarriedObject(effector=lhand, grasp_frame=grasp, release_frame=475,
                                offset_position_ls=[0, -0.03, 0.05])]
    for mode in ("warp", "profile"):
        settings = mn.RetargetSettings(mode=mode)
        r = mn.retarget(src, clip.motion, skel, goals=goals, gaze=gaze, carried=carried, settings=settings)
        m = r.motion
        assert m.rotations.shape == (clip.motion.num_frames, skel.num_joints, 4)
        assert r.mapped.rotations.shape == m.rotations.shape
        assert np.all(np.isfinite(m.rotations))
        tp, _ = mn.forward_kinematics(skel, m)
        assert np.linalg.norm(tp[grasp, hand] - pos[grasp, hand]) < 1e-3
        assert len(r.goals) == len(goals)
        for g in r.goals:
            print(mode, "goal error before %.1f mm after %.4f mm" % (g.error_before_m * 1e3, g.error_after_m * 1e3))
            assert g.error_after_m < 1e-3 and g.reached
            assert g.error_before_m > g.error_after_m
        assert r.gaze[0].error_after_deg < 1.0
        c = r.carried[0]
        assert c.positions_ms.shape == (clip.motion.num_frames, 3)
        assert c.rotations_ms.shape == (clip.motion.num_frames, 4)
        assert np.allclose(c.positions_ms[0], c.positions_ms[grasp])
        assert isinstance(r.warnings, list)
    unmapped = mn.retarget(src, clip.motion, skel, goals=goals[:1], settings=mn.RetargetSettings(keep_mapped=False))
    assert unmapped.mapped.num_frames == 0 and unmapped.motion.num_frames == clip.motion.num_frames
    los = mn.retarget(src, clip.motion, skel, gaze=gaze,
                      line_of_sight=mn.LineOfSight(head=skel.find("head"), forward_ls=[0.0, -1.0, 0.0]))
    assert los.gaze[0].error_after_deg < 1.0
    with pytest.raises(ValueError):
        mn.retarget(src, clip.motion, skel, gaze=gaze,
                    line_of_sight=mn.LineOfSight(head=skel.find("head"), forward_ls=[0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="mode must be 'warp' or 'profile', got 'fast'"):
        mn.RetargetSettings().mode = "fast"
    with pytest.raises(TypeError):  # everything after the target by keyword
        mn.retarget(src, clip.motion, skel, None)
    with pytest.raises(TypeError, match=r"EffectorGoal\(\): no field 'location'"):
        mn.EffectorGoal(effector=lhand, frame=1, location=[0, 0, 1])
    with pytest.raises(TypeError, match=r"EffectorGoal\(\): field 'location_ms' cannot take \[0, 1\]"):
        mn.EffectorGoal(effector=lhand, frame=1, location_ms=[0, 1])
    with pytest.raises(ValueError, match="goal 0"):
        mn.retarget(src, clip.motion, skel, goals=[mn.EffectorGoal(effector=lhand, frame=99999)])
    with pytest.raises(ValueError, match="goal 0"):
        mn.retarget(src, clip.motion, skel, goals=[mn.EffectorGoal(effector=-1, frame=1)])
    with pytest.raises(ValueError, match="gaze"):
        mn.retarget(src, clip.motion, skel, gaze=[mn.GazeGoal(frame=-1)])
    with pytest.raises(ValueError, match="carried"):
        mn.retarget(src, clip.motion, skel, carried=[mn.CarriedObject(effector=lhand, grasp_frame=10, release_frame=5)])
    with pytest.raises(TypeError):  # a dict is no goal
        mn.retarget(src, clip.motion, skel, goals=[{"effector": lhand, "frame": 1}])


def test_bound_structs_have_named_fields_and_quaternions_w_first():
    g = mn.EffectorGoal(frame=3, orientation_ms=(2.0, 0.0, 0.0, 0.0), location_ms=(1, 2, 3))
    assert g.frame == 3 and g.effector == -1 and g.hold_start == -1  # the core's defaults
    assert g.orientation_ms.tolist() == [1.0, 0.0, 0.0, 0.0]  # (w, x, y, z), normalised
    assert g.location_ms.tolist() == [1.0, 2.0, 3.0] and g.kind == mn.GoalLocationKind.absolute
    with pytest.raises(ValueError, match="read-only"):
        g.location_ms[2] = 4.0  # a field's array is a read-only view: assign the whole field
    g.location_ms = [1.0, 2.0, 4.0]
    assert g.location_ms[2] == 4.0
    assert mn.EffectorGoal._fields[:3] == ("effector", "effector_offset_ls", "frame")
    assert "frame=3" in repr(g)
    o = mn.Obstacle(box_ms=mn.OrientedBox(center=[0, 0, 1], half_extents=[0.1, 0.2, 0.3]), last_frame=9)
    assert o.box_ms.half_extents.tolist() == [0.1, 0.2, 0.3] and o.first_frame == 0 and o.last_frame == 9
    o.box_ms.center = [1.0, 1.0, 1.0]  # nested structs are edited in place
    assert o.box_ms.center.tolist() == [1.0, 1.0, 1.0]
    c = mn.ReviewedConstraint(type="SELF", action="GRASP")
    assert (c.type, c.action) == ("SELF", "GRASP")
    with pytest.raises(ValueError, match="'TABLE'"):
        c.type = "TABLE"
    assert mn.GoalReport._fields == ("error_before_m", "error_after_m", "remaining_m", "reached", "spine_used",
                                     "surface_moved_m", "surface_location_ms")
    assert mn.BODY_POINT_NAMES == ["left_hand", "right_hand", "left_knee", "right_knee"]


def test_retarget_settings_are_named_fields_with_the_cores_defaults_and_names():
    s = mn.RetargetSettings()
    assert (s.mode, s.transfer.root_motion, s.spine_assist, s.keep_mapped) == ("warp", "scaled", True, True)
    assert s.transfer.root_scale == 0.0 and s.transfer.floor_m is None and s.reach_tolerance_m == pytest.approx(1e-4)
    assert not s.feet.enabled and s.feet.floor_height_m is None and s.feet.max_extension == pytest.approx(0.97)
    assert not s.clearance.enabled and s.clearance.max_iterations == 6
    s.feet.enabled = True  # nested settings are edited in place
    s.feet.floor_height_m = 0.02
    s.clearance.margin_m = 0.03
    s.transfer.root_motion = "in-place"
    assert s.feet.enabled and s.feet.floor_height_m == pytest.approx(0.02) and s.clearance.margin_m == pytest.approx(0.03)
    assert s.transfer.root_motion == "in-place"
    s.feet.floor_height_m = None
    assert s.feet.floor_height_m is None
    with pytest.raises(ValueError, match="root motion must be"):
        s.transfer.root_motion = "sideways"
    with pytest.raises(AttributeError):
        s.plant_feet = True  # not a field: refused, not silently added
    with pytest.raises(AttributeError):
        s.feet.floor_height = 0.0


def test_constraint_goals_maps_roles_offsets_orientations_and_carries(clip, child):
    skel, _ = child
    src = clip.skeleton
    pos, _ = mn.forward_kinematics(src, clip.motion)
    hand = src.find("lHand")
    lhand, head = src.find("lHand"), src.find("head")
    constraints = [
        mn.ReviewedConstraint(id=0, frame=26, hold_start=20, hold_end=30, sensor=lhand, tag="bottle", type="MOBILE",
                              action="GRASP", location=pos[26, hand], obstacle=0),
        mn.ReviewedConstraint(id=1, frame=245, hold_start=200, hold_end=290, sensor=lhand, tag="mouth", type="SELF",
                              bone=head, location=[0.02, -0.1, 0.03]),
    ]
    carries = [mn.SourceCarry(sensor=lhand, start=26, end=clip.motion.num_frames - 1, grasp_offset_ls=[0.0, 0.05, 0.0],
                              grasp_rotation_ls=[1.0, 0.0, 0.0, 0.0])]
    out = mn.constraint_goals(src, clip.motion, skel, constraints=constraints, carries=carries)
    assert out.constraint_of_goal == [0, 1] and out.warnings == []
    grasp, mouth = out.goals
    t_hand = skel.find("lHand")
    assert grasp.effector == t_hand and (grasp.first(), grasp.last()) == (20, 30) and grasp.obstacle == 0
    assert np.allclose(grasp.location_ms, pos[26, hand]) and grasp.keep_orientation
    assert grasp.kind == mn.GoalLocationKind.absolute
    assert mouth.kind == mn.GoalLocationKind.relative and mouth.relative_joint == skel.find("head")
    assert not mouth.keep_orientation
    assert np.allclose(mouth.relative_offset_ls, mn.map_offset(src, skel, "head", [0.02, -0.1, 0.03]))
    (carried,) = out.carried
    assert carried.effector == t_hand and carried.release_frame == -1 and out.carry_of == [0]
    # The goals are what retarget takes.
    box = mn.OrientedBox(center=pos[26, hand], half_extents=[0.05, 0.05, 0.05])
    r = mn.retarget(src, clip.motion, skel, goals=out.goals, carried=out.carried, obstacles=[mn.Obstacle(box_ms=box)])
    assert all(g.reached for g in r.goals)
    with pytest.raises(ValueError, match="type must be 'SELF', 'FIXED' or 'MOBILE', got 'TABLE'"):
        mn.ReviewedConstraint(type="TABLE")
    with pytest.raises(ValueError, match="constraint 0"):
        mn.constraint_goals(src, clip.motion, skel, constraints=[mn.ReviewedConstraint(id=0, frame=26, sensor=-5)])
    with pytest.raises(ValueError, match="constraint 0: frame 99999 is outside the clip"):
        mn.constraint_goals(src, clip.motion, skel,
                            constraints=[mn.ReviewedConstraint(id=0, frame=99999, sensor=lhand, location=[0, 0, 1])])

"""Bindings of the abstraction stage (plain python3 + numpy, no bpy)."""
import os

import numpy as np
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from mimic.core.native import core as mn

DATA = os.path.join(REPO, "..", "shared", "data", "bvh")
DRINK = os.path.join(DATA, "cmu_14_37_drink_soda.bvh")


def min_jerk(t):
    t = np.clip(t, 0.0, 1.0)
    return t ** 3 * (10 - 15 * t + 6 * t * t)


def reach(fps=120.0):
    """One reach of 0.4 m along -Y: rest 0.5 s, move 0.8 s, rest 0.7 s."""
    t = np.arange(int(2.0 * fps)) / fps
    pts = np.zeros((len(t), 3))
    pts[:, 1] = -0.4 * min_jerk((t - 0.5) / 0.8)
    pts[:, 2] = 1.0
    return pts


def test_filter_trajectory_shapes_and_values():
    pts = reach()
    out = mn.filter_trajectory(pts, 120.0, 0.05)
    for key in ("position", "velocity", "acceleration"):
        assert out[key].shape == (240, 3)
    assert out["speed"].shape == (240,)
    assert out["tangential_acceleration"].shape == (240,)
    assert abs(out["speed"].max() - 1.875 * 0.4 / 0.8) < 0.05
    # constant velocity is exact, also at the ends
    lin = np.outer(np.arange(30) / 120.0, [0.5, 0.0, -0.2])
    v = mn.filter_trajectory(lin, 120.0, 0.05)["velocity"]
    np.testing.assert_allclose(v, np.tile([0.5, 0.0, -0.2], (30, 1)), atol=1e-9)


def test_filter_trajectory_rejects_bad_input():
    with pytest.raises(ValueError, match=r"\(F, 3\)"):
        mn.filter_trajectory(np.zeros((10, 2)), 120.0, 0.05)
    with pytest.raises(ValueError, match="fps"):
        mn.filter_trajectory(np.zeros((10, 3)), 0.0, 0.05)
    bad = np.zeros((10, 3))
    bad[4, 1] = np.nan
    with pytest.raises(mn.InputError, match="frame 4"):
        mn.filter_trajectory(bad, 120.0, 0.05)


def test_speed_extrema():
    out = mn.filter_trajectory(reach(), 120.0, 0.055)
    ex = mn.speed_extrema(out["speed"], out["tangential_acceleration"])
    assert list(ex["kind"]) == [0, 1, 0]
    assert abs(int(ex["frame"][1]) - 108) <= 1
    assert abs(int(ex["first_frame"][2]) - 156) <= 4
    assert set(ex) == {"frame", "kind", "speed", "first_frame", "last_frame"}
    with pytest.raises(ValueError, match="like speed"):
        mn.speed_extrema(out["speed"], out["tangential_acceleration"][:-1])
    with pytest.raises(ValueError, match=r"\(F,\)"):
        mn.speed_extrema(np.zeros((5, 2)), np.zeros(5))
    with pytest.raises(ValueError, match="min_prominence"):
        mn.speed_extrema(out["speed"], out["tangential_acceleration"], min_prominence=0.0)
    with pytest.raises(ValueError, match="offset_fraction"):
        mn.speed_extrema(out["speed"], out["tangential_acceleration"], offset_fraction=1.5)


def test_ray_box_distance():
    d = mn.ray_box_distance([0, 0, 1], [0, -2, 0], [0, -2, 1], [1, 0, 0, 0], [0.5, 0.25, 0.5])
    assert abs(d - 1.75) < 1e-12
    assert mn.ray_box_distance([0, 0, 1], [0, 1, 0], [0, -2, 1], [1, 0, 0, 0], [0.5, 0.25, 0.5]) == -1.0
    with pytest.raises(ValueError, match=r"rotation of shape \(4,\)"):
        mn.ray_box_distance([0, 0, 1], [0, -1, 0], [0, -2, 1], [1, 0, 0], [0.5, 0.25, 0.5])
    with pytest.raises(ValueError, match="non-zero"):
        mn.ray_box_distance([0, 0, 1], [0, 0, 0], [0, -2, 1], [1, 0, 0, 0], [0.5, 0.25, 0.5])


@pytest.fixture(scope="module")
def drink():
    return mn.read_bvh(DRINK)


def test_find_line_of_sight_and_offsets(drink):
    s = drink.skeleton
    los = mn.find_line_of_sight(s)
    assert los["head_name"] == "head"
    assert [s.names[e] for e in los["eyes"]] == ["leftEye", "rightEye"]
    assert los["origin"].shape == (3,) and los["forward"].shape == (3,)
    assert los["forward"][1] < -0.99
    off = mn.self_offset_from_rest_axes(s, s.find("head"), np.array([0.0, -0.1, 0.01]))
    assert off.shape == (3,)
    with pytest.raises(ValueError, match="bone index"):
        mn.self_offset_from_rest_axes(s, 99, np.zeros(3))
    with pytest.raises(ValueError, match=r"\(3,\)"):
        mn.self_offset_from_rest_axes(s, 4, np.zeros(2))


def mouth_tag(s, **fields):
    # Mouth SELF site on the head bone: 0.10 m in front of the head joint, 0.01 m up (rest axes).
    head = s.find("head")
    return mn.TagSite(**{"name": "mouth", "type": "SELF", "bone": head, "epsilon": 0.15,
                         "offset_ls": mn.self_offset_from_rest_axes(s, head, np.array([0.0, -0.10, 0.01])), **fields})


def sensor(s, joint, **fields):
    return mn.Sensor(joint=s.find(joint), **fields)


def test_abstract_drink(drink):
    s, mo = drink.skeleton, drink.motion
    sensors = [sensor(s, "lHand"), sensor(s, "rHand"), sensor(s, "head")]
    tags = [mouth_tag(s), mn.TagSite(name="shelf", type="FIXED", location_ws=[0.0, -2.0, 1.5],
                                     figure_ss=mn.OrientedBox(half_extents=[0.5, 0.1, 0.5]))]
    r = mn.abstract(s, mo, sensors, tags)
    F = mo.num_frames
    assert len(r["constraints"]) == 1
    c = r["constraints"][0]
    assert c["sensor"] == "lHand" and c["tag"] == "mouth" and c["type"] == "SELF" and c["kind"] == "SPATIAL"
    assert c["bone"] == "head" and c["action"] == "CONTACT" and c["released_tag"] is None
    start, end = c["hold"]
    assert start <= c["frame"] <= end and 180 <= start <= 230 and 260 <= end <= 310
    assert c["location"].shape == (3,) and c["location_ws"].shape == (3,)
    assert c["distance"] < 0.15
    assert r["tag_sites"].shape == (F, 2, 3)
    assert r["tag_rotations"].shape == (F, 2, 4)
    assert r["tag_carrier"].shape == (F, 2)
    assert r["sensor_positions"].shape == (3, F, 3)
    assert r["sensor_speed"].shape == (3, F)
    assert len(r["sensor_extrema"]) == 3
    assert r["gaze_speed"].shape == (F,)
    assert r["line_of_sight"]["head_name"] == "head"
    for g in r["gaze"]:
        assert g["tag"] == "shelf" and g["point"].shape == (3,) and g["kind"] == "GAZE"
    # the same through precomputed joint transforms
    pos, rot = mn.forward_kinematics(s, mo)
    r2 = mn.abstract_track(s, pos, rot, mo.fps, sensors, tags)
    assert [k["frame"] for k in r2["constraints"]] == [c["frame"]]
    assert r2["constraints"][0]["hold"] == c["hold"]


def test_abstract_mobile_grasp_and_settings(drink):
    s, mo = drink.skeleton, drink.motion
    pos, rot = mn.forward_kinematics(s, mo)
    lh = s.find("lHand")
    # A bottle where the left hand rests at the end of the clip, already in hand at frame 0 ...
    tags = [mn.TagSite(name="bottle", type="MOBILE", location_ws=pos[0, lh] + [0, 0, 0.05],
                       initial_status="CONSTRAINED", initial_carrier=0,
                       figure_ss=mn.OrientedBox(half_extents=[0.035, 0.035, 0.11])),
            mn.TagSite(name="table", type="FIXED", location_ws=pos[-1, lh] + [0, 0, -0.03], epsilon=0.08)]
    r = mn.abstract(s, mo, [sensor(s, "lHand", name="left")], tags, mn.AbstractionSettings(find_gaze=False))
    assert r["carries"] and r["carries"][0]["sensor"] == "left" and r["carries"][0]["start"] == 0
    assert r["carries"][0]["grasp_rotation"].shape == (4,)
    released = [c for c in r["constraints"] if c["action"] == "RELEASE"]
    assert released and released[0]["released_tag"] == "bottle" and released[0]["tag"] == "table"
    assert (r["tag_carrier"][0, 0] == 0) and (r["tag_carrier"][-1, 0] == -1)
    assert r["gaze"] == [] and r["gaze_speed"].shape == (0,)


def test_abstract_rejects_bad_input(drink):
    s, mo = drink.skeleton, drink.motion
    sensors = [sensor(s, "lHand")]
    with pytest.raises(TypeError, match=r"Sensor\(\): field 'offset_ls' cannot take \[0, 0\]"):
        mn.Sensor(joint=3, offset_ls=[0, 0])
    with pytest.raises(ValueError, match="type must be"):
        mn.TagSite(name="x", type="STATIC")
    with pytest.raises(TypeError, match=r"TagSite\(\): no field 'colour'"):
        mn.TagSite(name="x", colour="red")
    with pytest.raises(ValueError, match="status must be"):
        mn.TagSite(name="b", type="MOBILE", initial_status="HELD")
    with pytest.raises(TypeError):  # a dict is no tag
        mn.abstract(s, mo, sensors, [{"name": "mouth", "type": "SELF"}])
    with pytest.raises(mn.InputError, match="tag 'mouth': epsilon"):
        mn.abstract(s, mo, sensors, [mouth_tag(s, epsilon=-1.0)])
    with pytest.raises(mn.InputError, match="SELF site needs a bone"):
        mn.abstract(s, mo, sensors, [mn.TagSite(name="m", type="SELF")])
    with pytest.raises(mn.InputError, match="sensor 0"):
        mn.abstract(s, mo, [mn.Sensor(joint=99)], [mouth_tag(s)])
    with pytest.raises(mn.InputError, match="sensor 0"):
        mn.abstract(s, mo, [mn.Sensor()], [mouth_tag(s)])  # no joint
    with pytest.raises(TypeError, match=r"AbstractionSettings\(\): no field 'sigma'"):
        mn.AbstractionSettings(sigma=1)
    with pytest.raises(AttributeError):
        mn.AbstractionSettings().smoothing_sigma_s = 0.1  # it is constraints.smoothing_sigma_s
    bad_gaze = mn.AbstractionSettings()
    bad_gaze.gaze.zero_crossings.offset_fraction = -0.1  # nested settings are edited in place
    with pytest.raises(mn.InputError, match="gaze zero-crossings: offset_fraction"):
        mn.abstract(s, mo, sensors, [mouth_tag(s)], bad_gaze)
    with pytest.raises(mn.InputError, match="smoothing_sigma_s"):
        mn.abstract(s, mo, sensors, [mouth_tag(s)], mn.AbstractionSettings(constraints=mn.ConstraintSettings(
            smoothing_sigma_s=0.0)))
    with pytest.raises(TypeError):  # a dict is no settings
        mn.abstract(s, mo, sensors, [mouth_tag(s)], {"find_gaze": False})
    pos, rot = mn.forward_kinematics(s, mo)
    with pytest.raises(ValueError, match=r"positions of shape \(F, J, 3\)"):
        mn.abstract_track(s, pos[:, :5], rot, mo.fps, sensors, [mouth_tag(s)])
    with pytest.raises(ValueError, match=r"rotations of shape \(F, J, 4\)"):
        mn.abstract_track(s, pos, rot[:-1], mo.fps, sensors, [mouth_tag(s)])
    with pytest.raises(mn.InputError, match="fps"):
        mn.abstract_track(s, pos, rot, 0.0, sensors, [mouth_tag(s)])

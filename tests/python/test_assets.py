"""The demo data (tests/fixtures/make_assets.py): regenerated into a temp dir, read back, checked by FK and
by abstracting it with the tags it ships with.

Run with -s to see the detection table (found vs ground truth frames, holds, gaze)."""

import json

import numpy as np
import pytest


from fixtures import make_assets
from mimic.core import pipeline
from mimic.core import tags as tags_json
from mimic.core.native import core

FRAME_TOL = 4          # frames at 120 Hz: docs/spec.md §7's detection window
HOLD_END_TOL = 12      # frames: a hold ends when the hand is slow, a little after it sets off
CONTACT_TOL_M = 0.010  # the wrist meets the handle / the mouth site within 1 cm
SENSORS = ("lHand", "rHand", "head")
DAZ_NAMES = ["hip", "abdomen", "chest", "neck", "head", "leftEye", "rightEye", "lCollar", "lShldr", "lForeArm",
             "lHand", "rCollar", "rShldr", "rForeArm", "rHand", "lThigh", "lShin", "lFoot", "rThigh", "rShin",
             "rFoot"]


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = make_assets.generate(str(tmp_path_factory.mktemp("assets")))
    clips = {key: core.read_bvh(out["paths"][key]) for key in ("drink", "touch", "example")}
    return out, clips


def quat_matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def load_tags(path, skeleton):
    """Tags JSON (through the add-on's parser) -> the TagSites core.abstract takes (the core's default epsilon)."""
    return [pipeline.tag_site(skeleton, t, 0.0) for t in tags_json.load_json(path, bone_names=set(skeleton.names))]


def tag_by_name(path):
    with open(path, encoding="utf-8") as f:
        return {t["name"]: t for t in json.load(f)["tags"]}


def self_site(clip, pos, rot, bone, offset_rest):
    """SELF site per frame: offset (world axes at rest) carried rigidly by the bone."""
    j = clip.skeleton.find(bone)
    _, rest_rot = core.rest_pose(clip.skeleton)
    local = quat_matrix(rest_rot[j]).T @ np.asarray(offset_rest)
    return pos[:, j] + np.einsum("fab,b->fa", np.array([quat_matrix(q) for q in rot[:, j]]), local)


def test_files_parse_in_cm_at_120_fps(generated):
    out, clips = generated
    for key in ("drink", "touch", "example"):
        clip = clips[key]
        assert clip.units == "cm" and abs(clip.metres_per_unit - 0.01) < 1e-12, key
        assert clip.motion.fps == 120.0
        assert list(clip.skeleton.names) == DAZ_NAMES
        assert not clip.warnings
    assert clips["drink"].motion.num_frames == out["drink"]["frames"]
    assert clips["touch"].motion.num_frames == out["touch"]["frames"]
    # 1.75 m adult: top of the head end site
    pos, _ = core.rest_pose(clips["drink"].skeleton)
    assert 1.50 < pos[clips["drink"].skeleton.find("head"), 2] < 1.60
    doc = tag_by_name(out["paths"]["tags"])
    assert {n: doc[n]["type"] for n in doc} == {"table_top": "FIXED", "mug_handle": "MOBILE", "mouth": "SELF"}
    assert doc["mug_handle"]["status"] == "FREE" and doc["mouth"]["bone"] == "head"
    assert 0.12 <= doc["mouth"]["epsilon"] <= 0.15
    assert abs(doc["table_top"]["location"][2] - 0.75) < 1e-9  # on the table top, Blender Z up


def test_generation_is_deterministic(tmp_path):
    a = make_assets.generate(str(tmp_path / "a"))
    b = make_assets.generate(str(tmp_path / "b"))
    with open(a["paths"]["tags"], "rb") as fa, open(b["paths"]["tags"], "rb") as fb:
        assert fa.read() == fb.read()
    # Clips: equal to the last written digit (numpy may differ in the last bit between runs, which
    # can flip a rounding of the 6th decimal).
    for key in ("drink", "touch", "example"):
        ma, mb = core.read_bvh(a["paths"][key]).motion, core.read_bvh(b["paths"][key]).motion
        assert np.abs(np.asarray(ma.rotations) - np.asarray(mb.rotations)).max() < 1e-6, key
        assert np.abs(np.asarray(ma.translations) - np.asarray(mb.translations)).max() < 1e-7, key


def test_clean_ik_meets_every_target(generated):
    """Without noise the wrist is exactly on the handle, the mouth site and the table spots."""
    out, _ = generated
    skel = out["skeleton"]
    rh, hd = make_assets.J("rHand"), make_assets.J("head")
    pos, rot = core.forward_kinematics(skel, out["clean"]["drink"])
    tr = out["drink"]
    grasp = range(tr["grasp_hold"][0], tr["grasp_hold"][1] + 1)
    assert np.abs(pos[grasp, rh] - make_assets.GRASP_WRIST).max() < 1e-6
    down = range(tr["release_hold"][0], tr["release_hold"][1] + 1)
    assert np.abs(pos[down, rh] - make_assets.PUTDOWN_WRIST).max() < 1e-6
    drink = range(tr["mouth_hold"][0], tr["mouth_hold"][1] + 1)
    mouth = pos[drink, hd] + np.einsum("fab,b->fa", np.array([quat_matrix(q) for q in rot[drink, hd]]),
                                       make_assets.MOUTH_WRIST_HEAD)
    assert np.abs(pos[drink, rh] - mouth).max() < 1e-6
    pos, _ = core.forward_kinematics(skel, out["clean"]["touch"])
    hold = range(out["touch"]["hold"][0], out["touch"]["hold"][1] + 1)
    assert np.abs(pos[hold, rh] - make_assets.TOUCH_WRIST).max() < 1e-6


def test_fk_contacts_in_the_files(generated):
    """Read back from the BVH files (Blender world): the noisy wrist is within 1 cm of the handle
    while it holds it, of the mouth site while drinking, and within epsilon of the table site."""
    out, clips = generated
    doc = tag_by_name(out["paths"]["tags"])
    tr = out["drink"]
    clip = clips["drink"]
    pos, rot = core.forward_kinematics(clip.skeleton, clip.motion)
    rh = clip.skeleton.find("rHand")
    handle = np.array(doc["mug_handle"]["location"])
    g0, g1 = tr["grasp_hold"]
    d_grasp = np.linalg.norm(pos[g0:g1 + 1, rh] - handle, axis=-1)
    mouth = self_site(clip, pos, rot, "head", doc["mouth"]["offset"])
    m0, m1 = tr["mouth_hold"]
    d_mouth = np.linalg.norm(pos[m0:m1 + 1, rh] - mouth[m0:m1 + 1], axis=-1)
    table = np.array(doc["table_top"]["location"])
    d_down = np.linalg.norm(pos[tr["put_down"], rh] - table)
    d_pick = np.linalg.norm(pos[tr["grasp"], rh] - table)
    tclip = clips["touch"]
    tpos, _ = core.forward_kinematics(tclip.skeleton, tclip.motion)
    h0, h1 = out["touch"]["hold"]
    d_touch = np.linalg.norm(tpos[h0:h1 + 1, tclip.skeleton.find("rHand")] - table, axis=-1)
    print(f"\nFK: wrist-handle over the grasp hold {1000 * d_grasp.mean():.1f} mm mean, {1000 * d_grasp.max():.1f} max"
          f"; wrist-mouth site over the drink {1000 * d_mouth.mean():.1f} mean, {1000 * d_mouth.max():.1f} max"
          f"; wrist-table site at put-down {1000 * d_down:.0f} mm (at pick-up {1000 * d_pick:.0f})"
          f"; touch wrist-palm site {1000 * d_touch.mean():.0f} mm")
    assert d_grasp.max() < CONTACT_TOL_M
    assert d_mouth.max() < CONTACT_TOL_M
    eps_table = doc["table_top"]["epsilon"]
    assert d_down < eps_table - 0.02 and d_pick > eps_table + 0.02  # the put-down, not the pick-up
    assert d_touch.max() < eps_table - 0.02


def savitzky_golay_residual(x, window=15, order=3):
    """x minus its local cubic fit (per column), and the fraction of white noise it keeps."""
    half = window // 2
    A = np.vander(np.arange(-half, half + 1), order + 1, increasing=True)
    h = np.linalg.pinv(A)[0]  # the smoothing kernel (value at the window's centre)
    smooth = np.stack([np.convolve(x[:, k], h[::-1], mode="valid") for k in range(x.shape[1])], -1)
    return x[half:-half] - smooth, np.sqrt(1.0 - h[half])


def test_noise_is_1_to_2_mm(generated):
    out, clips = generated
    for key in ("drink", "touch"):
        clip = clips[key]
        pos, _ = core.forward_kinematics(clip.skeleton, clip.motion)
        levels = {}
        for name in clip.skeleton.names:
            r, kept = savitzky_golay_residual(pos[:, clip.skeleton.find(name)])
            levels[name] = np.sqrt((r ** 2).sum(-1).mean()) / kept  # 3D RMS, metres
        # The exact noise: the file's FK (read Y up, as written) minus the generator's noise-free FK.
        clean, _ = core.forward_kinematics(out["skeleton"], out["clean"][key])
        noisy, _ = core.forward_kinematics(out["skeleton"], core.read_bvh(out["paths"][key], 0.0, False).motion)
        true_rms = np.sqrt(((noisy - clean) ** 2).sum(-1).mean(0))
        print(f"\n{key}: high-pass residual, 3D RMS mm: " +
              ", ".join(f"{n} {1000 * v:.2f}" for n, v in levels.items() if n in ("hip", "head", "lHand", "rHand"))
              + f"; all joints median {1000 * np.median(list(levels.values())):.2f},"
              + f" max {1000 * max(levels.values()):.2f}"
              + f" ({max(levels, key=levels.get)})"
              + f"; exact (noisy - clean FK) {1000 * true_rms.min():.2f}-{1000 * true_rms.max():.2f}")
        for name in ("lHand", "rHand", "head"):
            assert 0.0010 <= levels[name] <= 0.0021, (key, name, levels[name])
        assert 0.0010 <= true_rms.min() and true_rms.max() <= 0.0021


def _abstract(clip, tags_path):
    tags = load_tags(tags_path, clip.skeleton)
    sensors = [core.Sensor(joint=clip.skeleton.find(name)) for name in SENSORS]
    return core.abstract(clip.skeleton, clip.motion, sensors, tags)


def _print_result(title, rows, r):
    print(f"\n{title}")
    for what, truth, c in rows:
        if c is None:
            print(f"  {what:<28} truth {truth}   NOT FOUND")
        else:
            print(f"  {what:<28} truth {truth}   found frame {c['frame']} hold {tuple(c['hold'])} "
                  f"({c['sensor']} {c['tag']} {c['type']} {c['action']}, {1000 * c['distance']:.0f} mm)")
    for c in r["constraints"]:
        print(f"  constraint {c['id']}: frame {c['frame']} hold {tuple(c['hold'])} {c['sensor']} -> {c['tag']} "
              f"{c['type']} {c['action']}")
    for g in r["gaze"]:
        print(f"  gaze {g['id']}: frame {g['frame']} (event {g['event_frame']}) at {g['tag']} "
              f"point {np.round(g['point'], 3).tolist()} {g['distance']:.2f} m")


def test_abstract_finds_the_drink(generated):
    out, clips = generated
    tr = out["drink"]
    r = _abstract(clips["drink"], out["paths"]["tags"])
    cs = r["constraints"]

    def pick(**want):
        found = [c for c in cs if all(c[k] == v for k, v in want.items())]
        return found[0] if found else None

    grasp = pick(sensor="rHand", tag="mug_handle", action="GRASP")
    mouth = pick(sensor="rHand", tag="mouth", type="SELF")
    down = pick(sensor="rHand", tag="table_top", action="RELEASE")
    _print_result("drink: abstraction vs ground truth (frames at 120 Hz)", [
        ("grasp the handle", f"{tr['grasp']} hold {tr['grasp_hold']}", grasp),
        ("mug at the mouth", f"{tr['mouth_hold'][0]} hold {tr['mouth_hold']}", mouth),
        ("put down on the table", f"{tr['put_down']} hold {tr['release_hold']}", down)], r)
    print(f"  glance at the mug ends at {tr['glance']}, the reach starts at "
          f"{make_assets.frame_of(make_assets.DRINK['reach'][0])}")
    assert grasp and mouth and down
    assert len(cs) == 3
    assert abs(grasp["frame"] - tr["grasp"]) <= FRAME_TOL
    assert abs(mouth["frame"] - tr["mouth_hold"][0]) <= FRAME_TOL
    assert abs(mouth["hold"][0] - tr["mouth_hold"][0]) <= FRAME_TOL
    assert abs(mouth["hold"][1] - tr["mouth_hold"][1]) <= FRAME_TOL
    assert abs(down["frame"] - tr["put_down"]) <= FRAME_TOL
    assert down["released_tag"] == "mug_handle"
    for c, (h0, h1) in ((grasp, tr["grasp_hold"]), (down, tr["release_hold"])):
        assert abs(c["hold"][0] - h0) <= 2 * FRAME_TOL and 0 <= c["hold"][1] - h1 <= HOLD_END_TOL
    assert [(k["tag"], k["start"], k["end"]) for k in r["carries"]] == [("mug_handle", grasp["frame"], down["frame"])]
    # Attention: the mug is looked at before the hand sets off.
    reach_start = make_assets.frame_of(make_assets.DRINK["reach"][0])
    looks = [g for g in r["gaze"] if g["tag"] == "mug_handle" and g["frame"] <= reach_start]
    assert looks and abs(looks[0]["frame"] - tr["glance"]) <= FRAME_TOL


def test_abstract_finds_the_touch(generated):
    out, clips = generated
    tr = out["touch"]
    r = _abstract(clips["touch"], out["paths"]["tags"])
    cs = r["constraints"]
    touch = cs[0] if cs else None
    _print_result("touch: abstraction vs ground truth (frames at 120 Hz)",
                  [("palm on the table", f"{tr['touch']} hold {tr['hold']}", touch)], r)
    assert len(cs) == 1
    assert touch["sensor"] == "rHand" and touch["tag"] == "table_top" and touch["type"] == "FIXED"
    assert touch["action"] == "CONTACT"
    assert abs(touch["frame"] - tr["touch"]) <= FRAME_TOL
    assert abs(touch["hold"][0] - tr["hold"][0]) <= 2 * FRAME_TOL
    assert 0 <= touch["hold"][1] - tr["hold"][1] <= HOLD_END_TOL
    reach_start = make_assets.frame_of(make_assets.TOUCH["reach"][0])
    looks = [g for g in r["gaze"] if g["tag"] == "table_top" and g["frame"] <= reach_start]
    assert looks and abs(looks[0]["frame"] - tr["glance"]) <= FRAME_TOL

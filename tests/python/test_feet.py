"""Planted feet on the CMU walk and clearance in the demo's drink, measured from the CLI's outputs.

The foot-skate ratio is computed here from the exported BVH, independently of the core's
report (which it must match): heel and toe sole points (core.sole_tracks), the clip resampled
to 20 fps (every 6th frame at 120 Hz: the rate the measure was defined at) and at the clip's
120 fps; a contact step has the point below 5 cm above the floor at both ends, it skates when
it moves more than 2.5 cm horizontally. Run with -s to see the numbers."""

import json
import os
import subprocess

import numpy as np
import pytest

from conftest import REPO, SHARED_DATA

from mimic.core.native import core
from fixtures import make_assets
from fixtures.feet_measure import knee_jump, skate

CLI = os.path.join(REPO, "addon", "cli.py")
WALK = os.path.join(SHARED_DATA, "bvh", "cmu_131_01_start_walk_stop.bvh")
METRE_TOL = 1e-3


def run_cli(*args):
    r = subprocess.run(["/usr/bin/python3", CLI, *args], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    if not os.path.exists(WALK):
        pytest.fail(f"missing test clip {WALK}")
    d = tmp_path_factory.mktemp("walk")
    out = {}
    for name, extra in (("planted", []), ("naive_legs", ["--no-plant-feet"])):
        bvh, rep = str(d / f"{name}.bvh"), str(d / f"{name}.json")
        run_cli("--bvh", WALK, "--target-age", "9", "--export-bvh", bvh, "--report", rep, *extra)
        with open(rep, encoding="utf-8") as f:
            out[name] = (bvh, json.load(f))
    source = core.read_bvh(WALK, 0.0)
    return source, out


def measured(source, bvh, report):
    child = core.read_bvh(bvh, source.metres_per_unit)
    src_tracks = core.sole_tracks(source.skeleton, source.motion)
    res_tracks = core.sole_tracks(child.skeleton, child.motion)
    feet = report["feet"]
    rows = {}
    for step, fps in ((6, 20), (1, 120)):
        rows[fps] = {"source": skate(src_tracks, feet["source_floor"], step),
                     "result": skate(res_tracks, feet["target_floor"], step)}
    jumps = {"source": knee_jump(source.skeleton, source.motion)[0], "result": knee_jump(child.skeleton, child.motion)[0]}
    return rows, jumps


def test_walk_report_matches_the_outputs(walk):
    source, out = walk
    bvh, report = out["planted"]
    rows, jumps = measured(source, bvh, report)
    feet = report["feet"]
    assert feet["planted"] and feet["skate_fps"] == 20.0
    for key in ("left_heel", "left_toe", "right_heel", "right_toe"):
        assert feet["contacts"][key], key
    print()
    for fps, key in ((20, "skate"), (120, "skate_clip_fps")):
        r = feet[key]
        print(f"walk -> child, skate ratio at {fps} fps: source {r['source']['ratio']:.4f} "
              f"({r['source']['skating_steps']}/{r['source']['contact_steps']}), naive {r['naive']['ratio']:.4f} "
              f"({r['naive']['skating_steps']}/{r['naive']['contact_steps']}), result {r['result']['ratio']:.4f} "
              f"({r['result']['skating_steps']}/{r['result']['contact_steps']}); measured from the BVH: "
              f"source {rows[fps]['source'][0]:.4f} result {rows[fps]['result'][0]:.4f}")
        assert rows[fps]["source"][0] == pytest.approx(r["source"]["ratio"], abs=1e-9)
        # The BVH round trip (text, 6 decimals) may move a borderline step.
        assert abs(rows[fps]["result"][1] - r["result"]["skating_steps"]) <= 1
    print(f"largest knee jump per frame: source {np.degrees(jumps['source']):.2f} deg, result "
          f"{np.degrees(jumps['result']):.2f} deg (report: {feet['knee_jump_deg']})")
    assert feet["plant_error"] <= METRE_TOL
    naive = out["naive_legs"][1]["feet"]
    assert not naive["planted"]
    assert naive["skate"]["result"] == naive["skate"]["naive"]


# The walk's skating, planted travel and knee jumps against the bounds: test_gaits.py.


@pytest.fixture(scope="module")
def drink(tmp_path_factory):
    d = tmp_path_factory.mktemp("drink")
    assets = make_assets.generate(str(d))
    rep = str(d / "report.json")
    bvh = str(d / "child.bvh")
    run_cli("--bvh", assets["paths"]["drink"], "--target-age", "9", "--tags", assets["paths"]["tags"],
            "--export-bvh", bvh, "--report", rep)
    with open(rep, encoding="utf-8") as f:
        report = json.load(f)
    with open(assets["paths"]["tags"], encoding="utf-8") as f:
        tags = {t["name"]: t for t in json.load(f)["tags"]}
    return assets, report, bvh, tags


def test_drink_hand_stays_out_of_the_table(drink):
    assets, report, bvh, tags = drink
    source = core.read_bvh(assets["paths"]["drink"], 0.0)
    child = core.read_bvh(bvh, source.metres_per_unit)
    pos, _ = core.forward_kinematics(child.skeleton, child.motion)
    table = tags["table_top"]
    centre, half = np.asarray(table["figure_center"]), np.asarray(table["figure_size"]) / 2
    holds = [c["hold"] for c in report["constraints"] if c["tag"] == "table_top"]
    inside = []
    for hand in ("lHand", "rHand"):
        q = np.abs(pos[:, child.skeleton.find(hand)] - centre)
        depth = np.min(half - q, axis=1)
        for f in np.nonzero(depth > 0)[0]:
            if hand == "rHand" and any(a <= f <= b for a, b in holds):
                continue  # the put-down: the hand is on the table, as asked
            inside.append((hand, int(f), float(depth[f])))
    errors = [c["error_after"] for c in report["constraints"]]
    clearance = report["clearance"]
    print(f"\ndrink child: hand frames inside the table box {len(inside)} (report: {clearance}); "
          f"constraint errors after {[f'{e * 1000:.4f} mm' for e in errors]}")
    assert not inside, inside[:5]
    assert clearance["frames_inside_after"] == 0
    assert max(errors) <= METRE_TOL


def test_switches_turn_the_stages_off(drink, tmp_path):
    assets, _, _, _ = drink
    rep = str(tmp_path / "r.json")
    run_cli("--bvh", assets["paths"]["drink"], "--target-age", "9", "--tags", assets["paths"]["tags"], "--report", rep,
            "--no-plant-feet", "--no-clearance")
    with open(rep, encoding="utf-8") as f:
        report = json.load(f)
    assert report["feet"]["planted"] is False
    assert "clearance" not in report


def test_detect_floor_contacts_binding():
    fps = 120.0
    still = np.tile([0.0, 0.0, 0.01], (60, 1))
    swing = np.column_stack([np.linspace(0.0, 0.6, 40), np.zeros(40), 0.01 + 0.15 * np.sin(np.linspace(0, np.pi, 40))])
    points = np.vstack([still, swing, still + [0.6, 0.0, 0.0]])
    contacts = core.detect_floor_contacts(points, fps, 0.0)
    print(f"\ncontacts {contacts} (truth [0, 59], [100, 159])")
    assert len(contacts) == 2
    assert abs(contacts[0][0] - 0) <= 4 and abs(contacts[0][1] - 59) <= 4
    assert abs(contacts[1][0] - 100) <= 4 and abs(contacts[1][1] - 159) <= 4
    with pytest.raises(ValueError):
        core.detect_floor_contacts(np.zeros((10, 2)), fps, 0.0)
    with pytest.raises(TypeError):  # the options are keyword-only
        core.detect_floor_contacts(points, fps, 0.0, 0.1)
    assert core.detect_floor_contacts(points, fps, 0.0, height_tolerance=0.1, raised_supports=False) == contacts
    # A raised support is below its limb's root: the same still steps 1.8 m up are contacts at any
    # height, none above a hip 1 m up, and still contacts below a hip 2.7 m up.
    air = points + [0.0, 0.0, 1.8]
    assert core.detect_floor_contacts(air, fps, 0.0) == contacts
    assert core.detect_floor_contacts(air, fps, 0.0, roots=np.tile([0.0, 0.1, 1.0], (len(air), 1))) == []
    assert core.detect_floor_contacts(air, fps, 0.0, roots=np.tile([0.0, 0.1, 2.7], (len(air), 1))) == contacts
    with pytest.raises(ValueError):  # one root per point
        core.detect_floor_contacts(air, fps, 0.0, roots=np.zeros((len(air) - 1, 3)))
    with pytest.raises(Exception):
        core.detect_floor_contacts(points, 0.0, 0.0)


def test_sole_tracks_binding(walk):
    source, _ = walk
    tracks = core.sole_tracks(source.skeleton, source.motion)
    assert tracks.shape == (4, source.motion.num_frames, 3)
    pos, _ = core.forward_kinematics(source.skeleton, source.motion)
    m = core.detect_bone_map(source.skeleton, {})["map"]
    # The heel point hangs below the ankle by a fixed distance; the toe point below the toe joint.
    for row, role in ((0, "left_foot"), (1, "left_toes"), (2, "right_foot"), (3, "right_toes")):
        gap = np.linalg.norm(tracks[row] - pos[:, source.skeleton.find(m[role])], axis=1)
        assert np.ptp(gap) < 1e-9

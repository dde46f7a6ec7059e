"""Planted feet on walks the feet were never tuned on ("Fidelity", part 2), measured from the
CLI's exported BVH (tests/fixtures/feet_measure.py), never from Mimic's own report.

Clips: every walking clip in ../shared/data (CMU 131_01, also with every 2nd and every 4th
frame: 60 and 30 fps) and generated gaits of every kind
(tests/fixtures/gait_clips.py: walks with speed changes, turns, stops, side steps, stairs) from seeds
100-103, which only this test reads (development used seeds 1-20): seeds 100 and 101 at 120
fps, 102 at 60 fps, 103 at 30 fps. Each goes onto a child of 9 (seeds 100 and 102, and CMU) or
a teenager of 14 (seeds 101 and 103). For the generated clips the contacts
are the generator's truth; for CMU the core's detector on the source.

Per clip: the result's skate ratio at 20 fps and at the clip's rate is at most 2 % and at most
the source's; every contact's planted point moves at most 1 cm over the floor; the largest
knee-angle change per frame is at most the source's + 1 degree; no sole point goes below the
target's floor. Run with -s for the table in docs/measurements.md."""

import json
import os
import subprocess

import pytest

from conftest import REPO, SHARED_DATA

from fixtures import feet_measure
from fixtures import gait_clips

CLI = os.path.join(REPO, "addon", "cli.py")
KINDS = ("walk", "turn", "stop", "side", "stairs")
TEST_SEEDS = {100: (120.0, "9"), 101: (120.0, "14"), 102: (60.0, "9"), 103: (30.0, "14")}  # seed -> (fps, target age)
CMU_WALK = "cmu_131_01_start_walk_stop"
CMU_RATES = {CMU_WALK: 1, f"{CMU_WALK}_60fps": 2, f"{CMU_WALK}_30fps": 4}  # name -> every n-th frame of the 120 fps clip
CLIPS = [f"{k}_{s}" for s in TEST_SEEDS for k in KINDS] + list(CMU_RATES)
def retarget(source, age, out_dir, name):
    bvh, rep = os.path.join(out_dir, f"{name}.child.bvh"), os.path.join(out_dir, f"{name}.report.json")
    r = subprocess.run(["/usr/bin/python3", CLI, "--bvh", source, "--target-age", age, "--export-bvh", bvh, "--report", rep],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{name}: {r.stderr}"
    with open(rep, encoding="utf-8") as f:
        return bvh, json.load(f)


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("gaits"))
    rows = {}
    for seed, (fps, age) in TEST_SEEDS.items():
        for kind in KINDS:
            name = f"{kind}_{seed}"
            text, truth = gait_clips.make_gait(kind, seed, fps)
            source = os.path.join(d, f"{name}.bvh")
            with open(source, "w", encoding="utf-8") as f:
                f.write(text)
            bvh, report = retarget(source, age, d, name)
            rows[name] = feet_measure.measure(source, bvh, report, feet_measure.truth_contacts(truth))
    clip = os.path.join(SHARED_DATA, "bvh", f"{CMU_WALK}.bvh")
    if not os.path.exists(clip):
        pytest.fail(f"missing test clip {clip}")
    with open(clip, encoding="utf-8") as f:
        text = f.read()
    for name, n in CMU_RATES.items():
        source = os.path.join(d, f"{name}.bvh")
        with open(source, "w", encoding="utf-8") as f:
            f.write(feet_measure.every_nth_frame(text, n) if n > 1 else text)
        bvh, report = retarget(source, "9", d, name)
        rows[name] = feet_measure.measure(source, bvh, report)
    print("\n" + feet_measure.TABLE_HEAD)
    for name, m in rows.items():
        print(feet_measure.row(name, m))
    return rows


@pytest.mark.parametrize("name", CLIPS)
def test_no_skating(measured, name):
    m = measured[name]
    for key in ("skate20", "skate_clip"):
        src, res = m[f"{key}_source"][0], m[f"{key}_result"][0]
        assert res <= 0.02, f"{name}: {key} {res:.4f} > 2 %"
        assert res <= src, f"{name}: {key} {res:.4f} above the source's {src:.4f}"


@pytest.mark.parametrize("name", CLIPS)
def test_planted_points_hold(measured, name):
    m = measured[name]
    assert m["contacts"] >= 10, f"{name}: only {m['contacts']} contacts measured"
    assert m["travel_max_m"] <= 0.01, f"{name}: {m['travel_worst']} moves {100 * m['travel_max_m']:.2f} cm"


@pytest.mark.parametrize("name", CLIPS)
def test_no_new_knee_pops(measured, name):
    m = measured[name]
    assert m["knee_jump_result_deg"] <= m["knee_jump_source_deg"] + 1.0, \
        f"{name}: knee jump {m['knee_jump_result_deg']:.2f} deg at {m['knee_jump_result_at']} (source {m['knee_jump_source_deg']:.2f})"


@pytest.mark.parametrize("name", CLIPS)
def test_no_foot_below_the_floor(measured, name):
    assert measured[name]["below_floor_m"] <= 0.001, f"{name}: {100 * measured[name]['below_floor_m']:.2f} cm below"

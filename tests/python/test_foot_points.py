"""All of the foot on the floor (issue 26, items 1 and 4): heel, ball and toe tip of each foot,
measured from the CLI's exported BVH (tests/fixtures/feet_measure.py: the rigs' own FK through the
core's BVH reader), never from Mimic's report.

Clips: a generated walk and turn (tests/fixtures/gait_clips.py, seeds 104 and 105, which only this test
reads; development used seeds 1-8 at 30 fps and seeds 1-4 at 60 and 120 fps), each made at
120, 60 and 30 fps, and the CMU walk in ../shared/data with every frame, every 2nd and every
4th (120, 60, 30 fps). Targets: a nine-year-old (--target-age 9), a rig 15 % taller than the
source (--target-stature), and a Mixamo-named rig of other foot proportions
(gait_clips.mixamo_rig_bvh: mixamorig: names, ToeBase + Toe_End), also with toes but no
Toe_End and with no toes at all.

Per clip and target: no foot point more than 1 mm below the target's floor (each point's
height above the floor minus its own rest height, the rig standing flat-footed); on the
source's contact frames of each point (feet_measure.point_contacts) each of the target's
points within 1 cm of the source's height; planted travel at most the source's + 1 cm; skate
at most 2 % and at most the source's; knee jump at most the source's + 1 degree. Run with -s
for the table docs/feet.md shows."""

import json
import os
import subprocess

import pytest

from conftest import REPO, SHARED_DATA

from mimic.core.native import core
from fixtures import feet_measure
from fixtures import gait_clips

CLI = os.path.join(REPO, "addon", "cli.py")
SEEDS = {104: "walk", 105: "turn"}  # test seeds only this file reads
RATES = (120.0, 60.0, 30.0)
CMU_WALK = os.path.join(SHARED_DATA, "bvh", "cmu_131_01_start_walk_stop.bvh")
TARGETS = ("age9", "taller", "mixamo", "mixamo_tip", "mixamo_notoes")
CLIPS = [f"{k}_{s}_{int(r)}" for s, k in SEEDS.items() for r in RATES] + [f"cmu_{int(r)}" for r in RATES]
# Known misses, kept failing loudly (strict): on the CMU walk at 120 and 60 fps onto the
# nine-year-old the left toe tip stands 1.3-1.4 cm above the source's for 3 frames where the
# swing's lift (kept clear of the skate measure's height) raises the foot while the source's
# tip, its toe pointing down 50 degrees, is still on the floor.
KNOWN = {("cmu_120", "age9"), ("cmu_60", "age9")}
CASES = [pytest.param((c, t), marks=pytest.mark.xfail(strict=True, reason="the swing lift over a source tip still down"))
         if (c, t) in KNOWN else (c, t) for c in CLIPS for t in TARGETS]
CASE_IDS = [f"{c}-{t}" for c in CLIPS for t in TARGETS]


def target_args(target, source, d):
    if target == "age9":
        return ["--target-age", "9"]
    if target == "taller":
        clip = core.read_bvh(source, 0.0)
        return ["--target-stature", f"{1.15 * core.estimate_stature(clip.skeleton, None):.4f}"]
    toes = {"mixamo": "end", "mixamo_tip": "tip", "mixamo_notoes": "none"}[target]
    rig = os.path.join(d, f"{target}.bvh")
    if not os.path.exists(rig):
        with open(rig, "w", encoding="utf-8") as f:
            f.write(gait_clips.mixamo_rig_bvh(1.0, toes))
    return ["--target-bvh", rig]


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("foot_points"))
    out = {}
    for seed, kind in SEEDS.items():
        for fps in RATES:
            text, truth = gait_clips.make_gait(kind, seed, fps)
            out[f"{kind}_{seed}_{int(fps)}"] = (text, truth)
    if not os.path.exists(CMU_WALK):
        pytest.fail(f"missing test clip {CMU_WALK}")
    with open(CMU_WALK, encoding="utf-8") as f:
        cmu = f.read()
    for n, fps in ((1, 120), (2, 60), (4, 30)):
        out[f"cmu_{fps}"] = (feet_measure.every_nth_frame(cmu, n) if n > 1 else cmu, None)
    print("\n" + feet_measure.POINTS_HEAD)
    return d, out


_ROWS = {}


@pytest.fixture
def measured(clips, request):
    name, target = request.param
    if (name, target) not in _ROWS:
        d, texts = clips
        text, truth = texts[name]
        source = os.path.join(d, f"{name}.bvh")
        if not os.path.exists(source):
            with open(source, "w", encoding="utf-8") as f:
                f.write(text)
        bvh, rep = os.path.join(d, f"{name}.{target}.bvh"), os.path.join(d, f"{name}.{target}.json")
        r = subprocess.run(["/usr/bin/python3", CLI, "--bvh", source, *target_args(target, source, d), "--export-bvh", bvh,
                            "--report", rep], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"{name} -> {target}: {r.stderr}"
        with open(rep, encoding="utf-8") as f:
            report = json.load(f)
        m = feet_measure.measure(source, bvh, report, feet_measure.truth_contacts(truth) if truth else None)
        _ROWS[(name, target)] = m
        print("\n" + feet_measure.points_row(f"{name} → {target}", m))
    return _ROWS[(name, target)]


@pytest.mark.parametrize("measured", CASES, indirect=True, ids=CASE_IDS)
def test_all_of_the_foot_on_the_floor(measured):
    m = measured
    assert set(k.split("_")[1] for k in m["points"]) >= {"heel", "tip"}, f"points measured: {sorted(m['points'])}"
    for point, (lowest, err_lo, err_hi, frames) in m["points"].items():
        assert lowest >= -0.001, f"{point} {100 * lowest:.2f} cm below the floor"
        assert -0.01 <= err_lo and err_hi <= 0.01, \
            f"{point} {100 * err_lo:+.2f} .. {100 * err_hi:+.2f} cm from the source's height on its {frames} contact frames"
    assert m["travel_max_m"] <= m["travel_source_max_m"] + 0.01, f"planted travel {100 * m['travel_max_m']:.2f} cm"
    for key in ("skate20", "skate_clip"):
        src, res = m[f"{key}_source"][0], m[f"{key}_result"][0]
        assert res <= 0.02 and res <= src, f"{key} {100 * res:.2f} % (source {100 * src:.2f} %)"
    assert m["knee_jump_result_deg"] <= m["knee_jump_source_deg"] + 1.0, \
        f"knee jump {m['knee_jump_result_deg']:.2f} deg at {m['knee_jump_result_at']} (source {m['knee_jump_source_deg']:.2f})"

"""Hands and knees on the floor (native/src/retarget/stages/body_holds.h) on clips the stage was never
tuned on, measured from the CLI's exported BVH (tests/fixtures/holds_measure.py), never from Mimic's
own report (only its floor heights are read).

Clips: generated push-ups, crawls and kneeling (tests/fixtures/floor_clips.py) from seeds 100 and 101,
which only this test reads (development used seeds 1-20), at 60 fps; the generator's truth gives
each hand's and knee's floor contacts. Each goes onto a child of 9 (derived from the clip:
shorter limbs, a larger head), onto a rig 15 % taller than the clip's body, and onto the clip's
own body with arms 20 % shorter (floor_clips.short_armed: the body must lower or lean for the
hands to reach the floor).

Per clip and limb, on the source's contact frames: the result's hand or knee within 1 cm of the
floor height the source's has (scaled by the legs' ratio), and travelling at most 1 cm. Run
with -s for the table docs/holds.md shows."""

import json
import os
import subprocess

import pytest

from conftest import REPO

from fixtures import floor_clips
from fixtures import holds_measure

CLI = os.path.join(REPO, "addon", "cli.py")
KINDS = ("pushup", "crawl", "kneel")
TEST_SEEDS = (100, 101)
TARGETS = ("age9", "taller15", "shortarms")
CLIPS = [(k, s, t) for s in TEST_SEEDS for k in KINDS for t in TARGETS]
# Crawls onto the short-armed body from seeds only these lines read: with 20 % shorter arms the
# hands reach the floor only if the trunk pitches forward. body_holds shifts the root and, where no
# shift keeps hands and knees at once, turns the trunk about the hips as well; the hands stay down
# and the held knees too, but on two of these clips a knee is still 3.5-4.1 cm off its height (on
# the development seeds that shows, the knee rests on the floor in the truth where the core's
# detector finds no contact, so no goal holds it, and the root shift moves it). Those cases are
# strict xfails, so a fix shows.
CLIPS += [("crawl", s, "shortarms") for s in (102, 103, 104, 105)]
SHORT_ARM_GAP = {"height": {103, 104}, "travel": set()}
FLOOR_TOL_M = 0.01
TRAVEL_TOL_M = 0.01


def _known_gap(request, measure, kind, seed, target):
    if target == "shortarms" and kind == "crawl" and seed in SHORT_ARM_GAP[measure]:
        request.applymarker(pytest.mark.xfail(strict=True, reason="a knee off the floor: one without a contact goal moves with the root shift"))


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("holds"))
    rows = {}
    for kind, seed, target in CLIPS:
        name = f"{kind}_{seed}_{target}"
        text, truth = floor_clips.make_clip(kind, seed, 60.0)
        source = os.path.join(d, f"{kind}_{seed}.bvh")
        with open(source, "w", encoding="utf-8") as f:
            f.write(text)
        if target == "shortarms":
            rig = os.path.join(d, f"{kind}_{seed}_shortarms.bvh")
            with open(rig, "w", encoding="utf-8") as f:
                f.write(floor_clips.short_armed(text, truth, 0.8))
            who = ["--target-bvh", rig]
        else:
            who = ["--target-age", "9"] if target == "age9" else ["--target-stature", f"{1.15 * truth['body_height_m']:.4f}"]
        bvh, rep = os.path.join(d, f"{name}.out.bvh"), os.path.join(d, f"{name}.report.json")
        r = subprocess.run(["/usr/bin/python3", CLI, "--bvh", source, *who, "--export-bvh", bvh, "--report", rep],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, f"{name}: {r.stderr}"
        with open(rep, encoding="utf-8") as f:
            report = json.load(f)
        rows[name] = holds_measure.measure(source, bvh, report, holds_measure.truth_contacts(truth))
    print("\n" + holds_measure.TABLE_HEAD)
    for name, m in rows.items():
        print(holds_measure.row(name, m))
    return rows


_IDS = [f"{k}_{s}_{t}" for k, s, t in CLIPS]


@pytest.mark.parametrize("kind,seed,target", CLIPS, ids=_IDS)
def test_hands_and_knees_rest_on_the_floor(request, measured, kind, seed, target):
    _known_gap(request, "height", kind, seed, target)
    m = measured[f"{kind}_{seed}_{target}"]
    assert sum(r["contacts"] for r in m["limbs"].values()) > 0, "the truth lists no contact"
    for limb, r in m["limbs"].items():
        assert r["height_m"] <= FLOOR_TOL_M, (limb, r)


@pytest.mark.parametrize("kind,seed,target", CLIPS, ids=_IDS)
def test_hands_and_knees_do_not_slide(request, measured, kind, seed, target):
    _known_gap(request, "travel", kind, seed, target)
    m = measured[f"{kind}_{seed}_{target}"]
    for limb, r in m["limbs"].items():
        assert r["travel_m"] <= TRAVEL_TOL_M, (limb, r)

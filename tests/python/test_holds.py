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

from fixtures import feet_measure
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
        source, truth, bvh, report = _retarget(d, kind, seed, 60.0, target)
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


# ----------------------------------------------------------------------------------------------
# Whole-body floor moves (issue 26 item 2's other cases): generated handstands (a kick-up from
# standing, hands planted, inverted, come-down), cartwheels (hand, hand, foot, foot along a
# line) and getting up from the floor (lying, hands and knees, kneeling, half kneel, standing),
# from seeds 100 and 101 at 60 fps onto the same three targets, and seed 102 at 30 fps onto the
# child and seed 103 at 120 fps onto the taller rig; development used seeds 1-20. Measured as
# above for hands and knees, and for the feet (tests/fixtures/feet_measure.py over the
# generator's truth foot contacts): planted travel at most the source's + 1 cm, no sole point
# below the floor, every foot point within 1 cm of the source's height on its contact frames,
# the knee jump at most the source's + 1 degree.
#
# Known gaps, each a strict xfail naming its cause (diagnosed on the development seeds where they
# show there; WHOLE_GAPS lists the test clips that show them):
# * CONTACT_ENDS: a cartwheel's contacts are short and quick at both ends; the core's detectors
#   (smoothed speed) start one a frame or two after the source's point is still on the floor and
#   end it as much before, and the goals cover only the detected frames with no easing: there
#   the point follows the mapped pose. On the development seeds (6 of 20) a hand moves 1.0-1.2 cm
#   sideways on the child and floats 1.9-2.6 cm with short arms; on the test seeds a landing foot:
#   the taller rig's ball 1.1 cm above the source's height on the frame before the feet stage's
#   contact begins (120 fps).
# * SWING_HELD: body_holds' root shift treats every absolute goal on a leg as a hold, the feet
#   stage's swing goals too: where the shift lowers the short-armed body onto its hands in a
#   cartwheel, the swinging leg's foot is held where the feet stage put it before the shift, and
#   the leg stretches (development seed 15: the right knee 43.6 -> 0.0 -> 28.1 degrees over frames
#   72-77, source 46 -> 36): knee jumps of 13-28 degrees against the source's 8-25 (18 of 20 seeds).
#   In a handstand the same: once the feet leave the floor after the kick-up the whole inverted
#   hold is their swing, and with short arms both legs stretch straight where the shift lowers
#   the body (development seed 1: both knees 28 -> 0.0 degrees over frames 137-151 and straight
#   through the hold, the source's 28; seeds 1-6: knee jumps of 12.9-21.8 degrees against the
#   source's 4.1-8.2).
# * TOUCHDOWN_30FPS: at 30 fps the feet stage's swing correction, blended into the touchdown,
#   bends a cartwheel's landing knee faster than the source's (seed 102 onto the child: +12.2 and
#   +18.6 degrees over frames 48-50 against the source's +3.5 and +13.4, the right foot's
#   contact from 53).
WHOLE_KINDS = ("handstand", "cartwheel", "getup")
WHOLE_CLIPS = [(k, s, 60.0, t) for s in TEST_SEEDS for k in WHOLE_KINDS for t in TARGETS]
WHOLE_CLIPS += [(k, 102, 30.0, "age9") for k in WHOLE_KINDS] + [(k, 103, 120.0, "taller15") for k in WHOLE_KINDS]
CONTACT_ENDS = "the core's contact starts and ends a frame or two inside the source's: the point follows the mapped pose there"
SWING_HELD = "the root shift holds the swinging foot's goals (absolute) in place: the leg stretches where the shift changes"
TOUCHDOWN_30FPS = "at 30 fps the swing correction's blend into the touchdown bends the landing knee faster than the source's"
WHOLE_GAPS = {  # (measure, kind, target) -> (seeds, cause)
    ("knee", "handstand", "shortarms"): ({100, 101}, SWING_HELD),
    ("feet", "cartwheel", "taller15"): ({103}, CONTACT_ENDS),
    ("knee", "cartwheel", "shortarms"): ({100, 101}, SWING_HELD),
    ("knee", "cartwheel", "age9"): ({102}, TOUCHDOWN_30FPS),
}


def _whole_gap(request, measure, kind, seed, target):
    seeds, cause = WHOLE_GAPS.get((measure, kind, target), ((), ""))
    if seed in seeds:
        request.applymarker(pytest.mark.xfail(strict=True, reason=cause))


def _retarget(d, kind, seed, fps, target):
    """The clip, its target and the CLI's exported BVH and report: (source, truth, result, report)."""
    text, truth = floor_clips.make_clip(kind, seed, fps)
    source = os.path.join(d, f"{kind}_{seed}_{fps:g}.bvh")
    with open(source, "w", encoding="utf-8") as f:
        f.write(text)
    if target == "shortarms":
        rig = os.path.join(d, f"{kind}_{seed}_{fps:g}_shortarms.bvh")
        with open(rig, "w", encoding="utf-8") as f:
            f.write(floor_clips.short_armed(text, truth, 0.8))
        who = ["--target-bvh", rig]
    else:
        who = ["--target-age", "9"] if target == "age9" else ["--target-stature", f"{1.15 * truth['body_height_m']:.4f}"]
    name = f"{kind}_{seed}_{fps:g}_{target}"
    bvh, rep = os.path.join(d, f"{name}.out.bvh"), os.path.join(d, f"{name}.report.json")
    r = subprocess.run(["/usr/bin/python3", CLI, "--bvh", source, *who, "--export-bvh", bvh, "--report", rep],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"{name}: {r.stderr}"
    with open(rep, encoding="utf-8") as f:
        return source, truth, bvh, json.load(f)


def _whole_id(kind, seed, fps, target):
    return f"{kind}_{seed}_{target}" + ("" if fps == 60.0 else f"_{fps:g}fps")


@pytest.fixture(scope="module")
def measured_whole(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("whole"))
    rows = {}
    for kind, seed, fps, target in WHOLE_CLIPS:
        source, truth, bvh, report = _retarget(d, kind, seed, fps, target)
        rows[_whole_id(kind, seed, fps, target)] = (
            holds_measure.measure(source, bvh, report, holds_measure.truth_contacts(truth)),
            feet_measure.measure(source, bvh, report, floor_clips.feet_truth(truth)))
    print("\n" + holds_measure.TABLE_HEAD)
    for name, (m, _) in rows.items():
        print(holds_measure.row(name, m))
    print("\n" + feet_measure.POINTS_HEAD)
    for name, (_, fm) in rows.items():
        print(feet_measure.points_row(name, fm))
    return rows


_WHOLE_IDS = [_whole_id(*c) for c in WHOLE_CLIPS]


@pytest.mark.parametrize("kind,seed,fps,target", WHOLE_CLIPS, ids=_WHOLE_IDS)
def test_whole_body_hands_and_knees_rest_on_the_floor(request, measured_whole, kind, seed, fps, target):
    _whole_gap(request, "height", kind, seed, target)
    m, _ = measured_whole[_whole_id(kind, seed, fps, target)]
    assert sum(r["contacts"] for r in m["limbs"].values()) > 0, "the truth lists no contact"
    for limb, r in m["limbs"].items():
        assert r["height_m"] <= FLOOR_TOL_M, (limb, r)


@pytest.mark.parametrize("kind,seed,fps,target", WHOLE_CLIPS, ids=_WHOLE_IDS)
def test_whole_body_hands_and_knees_do_not_slide(request, measured_whole, kind, seed, fps, target):
    _whole_gap(request, "travel", kind, seed, target)
    m, _ = measured_whole[_whole_id(kind, seed, fps, target)]
    for limb, r in m["limbs"].items():
        assert r["travel_m"] <= TRAVEL_TOL_M, (limb, r)


@pytest.mark.parametrize("kind,seed,fps,target", WHOLE_CLIPS, ids=_WHOLE_IDS)
def test_whole_body_feet_stay_planted(request, measured_whole, kind, seed, fps, target):
    _whole_gap(request, "feet", kind, seed, target)
    _, fm = measured_whole[_whole_id(kind, seed, fps, target)]
    assert fm["contacts"] > 0, "the truth lists no foot contact"
    assert fm["travel_max_m"] <= fm["travel_source_max_m"] + TRAVEL_TOL_M, (fm["travel_worst"], fm["travel_max_m"])
    assert fm["below_floor_m"] <= 0.001, fm["below_floor_m"]
    lo, hi = fm["contact_error_m"]
    assert -FLOOR_TOL_M <= lo and hi <= FLOOR_TOL_M, fm["points"]


@pytest.mark.parametrize("kind,seed,fps,target", WHOLE_CLIPS, ids=_WHOLE_IDS)
def test_whole_body_knee_jump_within_the_sources(request, measured_whole, kind, seed, fps, target):
    _whole_gap(request, "knee", kind, seed, target)
    _, fm = measured_whole[_whole_id(kind, seed, fps, target)]
    assert fm["knee_jump_result_deg"] <= fm["knee_jump_source_deg"] + 1.0, (fm["knee_jump_result_at"], fm["knee_jump_source_deg"])

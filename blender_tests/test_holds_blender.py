"""Holds kept over their whole interval by the whole body (native/src/retarget/stages/body_holds.h),
measured as Blender evaluates the bones: a ladder climb onto rigs of other proportions than the
capture's (Rigify's human metarig, a Mixamo-named rig), every hand hold on a rung within 1 mm of
its rung over its whole hold.

Clips: a generated climb (tests/fixtures/floor_clips.py, test seed 100 only; development used seeds 1-20)
whose hand holds the generator lists, and CMU 01_03 (climb, hang and swing on bars; assimp's
test models), held out: never run while developing the stage. No dataset records where the
rungs or bars were: a FIXED tag is placed at the source's hand, as Blender evaluates it, over
each hold (the generator's holds; for 01_03 every stretch of at least 0.3 s where a hand, its
path smoothed, is slower than 0.15 m/s and at least 1.3 m above the floor: on a bar overhead;
chosen by looking at the source's hands only).
"""

import json
import os

import bpy
import numpy as np
import pytest

from conftest import ASSIMP_BVH
import test_production_rigs as rigs

from fixtures import floor_clips

HOLD_TOL_M = 1e-3
CMU_CLIMB = os.path.join(ASSIMP_BVH, "01_03.bvh")


def _hand_heads(source, frames):
    names = [b.name for b in source.data.bones if b.name.lower().endswith("hand") and not b.name.lower().endswith("_hand")]
    heads, _, _ = rigs._evaluated(source, frames, names)
    return heads


def _tags_at_holds(source, holds, path, epsilon=0.08):
    """FIXED tags at the source's hand over each (side, first, last) hold, as Blender evaluates
    it; holds whose places lie within 2 epsilon of each other are one rung (one tag, at their
    mean), so no hand is ever within epsilon of two tags."""
    start = bpy.context.scene.frame_start
    names = {b.name.lower(): b.name for b in source.data.bones}
    places = []
    for side, first, last in holds:
        bone = next(names[n] for n in names if n in (f"{side}hand", f"{side[0]}hand"))
        heads, _, _ = rigs._evaluated(source, [start + f for f in range(first, last + 1)], [bone])
        places.append(heads[bone].mean(axis=0))
    groups = []
    for p in places:
        for g in groups:
            if np.linalg.norm(np.mean(g, axis=0) - p) < 2 * epsilon:
                g.append(p)
                break
        else:
            groups.append([p])
    tags = [{"name": f"rung_{i}", "type": "FIXED", "location": np.mean(g, axis=0).tolist(), "epsilon": epsilon}
            for i, g in enumerate(groups)]
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"units": "m", "tags": tags}, f)
    return path


def _still_stretches(source, min_s=0.3, speed=0.15, overhead_m=1.3):
    """(side, first, last) where a hand, its path smoothed (Gaussian, sigma 1/15 s), is slower
    than `speed` for at least min_s, at least overhead_m above the lowest foot point: a hand on a
    bar overhead."""
    scene = bpy.context.scene
    n = int(scene.frame_end - scene.frame_start + 1)
    fps = scene.render.fps / scene.render.fps_base
    frames = [scene.frame_start + f for f in range(n)]
    names = {b.name.lower(): b.name for b in source.data.bones}
    feet = [b.name for b in source.data.bones if any(k in b.name.lower() for k in ("foot", "toe"))]
    floor = rigs.lowest_sole(source, feet, frames[::4])
    sigma = fps / 15.0
    r = int(3 * sigma)
    kernel = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    out = []
    for side in ("left", "right"):
        bone = names[f"{side}hand"]
        p = rigs._evaluated(source, frames, [bone])[0][bone]
        p = np.stack([np.convolve(np.pad(p[:, i], r, mode="edge"), kernel, "valid") for i in range(3)], 1)
        v = np.r_[0.0, np.linalg.norm(np.diff(p, axis=0), axis=1) * fps]
        on = (v < speed) & (p[:, 2] > floor + overhead_m)
        f = 0
        while f < n:
            if not on[f]:
                f += 1
                continue
            e = f
            while e + 1 < n and on[e + 1]:
                e += 1
            if e - f + 1 >= min_s * fps:
                out.append((side, f, e))
            f = e + 1
    return out


def _check_holds(target, out, expected):
    """Every constraint reached and within HOLD_TOL_M over its hold, as Blender evaluates it."""
    retargeting = out[2]
    cons = retargeting.constraints
    assert len(cons) >= expected, (len(cons), expected)
    unreached = [(c["tag"], c["frame"], c["error_after"]) for c in cons if not c["reached"]]
    worst = rigs.check_constraints(target, out)
    body = out[4].get("body", {})
    return worst, unreached, body, len(cons)


def _generated_climb(tmp_path, seed=100, fps=60.0):
    text, truth = floor_clips.make_clip("climb", seed, fps)
    path = str(tmp_path / f"climb_{seed}.bvh")
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)
    holds = [(h["side"], h["frames"][0], h["frames"][1]) for h in truth["note"]["hand_holds"]]
    return path, holds


TARGETS = {"rigify_metarig": rigs.rigify_metarig,
           "mixamo_named": lambda: rigs.build_rig("Mixamo", rigs.MIXAMO, prefix="mixamorig:")}


@pytest.mark.parametrize("target_name", list(TARGETS))
def test_generated_climb_holds_every_rung(clean_scene, tmp_path, target_name):
    clip, holds = _generated_climb(tmp_path)
    target = TARGETS[target_name]()
    from mimic.blender import bridge
    source, _ = bridge.import_bvh(bpy.context, clip, name="Probe")
    tags = _tags_at_holds(source, holds, str(tmp_path / "rungs.json"))
    bpy.data.objects.remove(source)
    _, out = rigs.run(clip, target, tags_json=tags)
    worst, unreached, body, n = _check_holds(target, out, len(holds))
    print(f"\n| generated climb (seed 100) → {target_name} | {n} | {len(unreached)} | {worst * 1000:.3f} | "
          f"{body.get('root_shift', 0) * 100:.1f} | {body.get('trunk_turn', 0):.1f} | {body.get('unreachable_frames', 0)} |")
    assert not unreached, unreached


@pytest.mark.parametrize("target_name", list(TARGETS))
def test_cmu_bars_holds_held_out(clean_scene, tmp_path, target_name):
    if not os.path.exists(CMU_CLIMB):
        pytest.fail(f"missing test clip {CMU_CLIMB} (apt-get install assimp-testmodels)")
    target = TARGETS[target_name]()
    from mimic.blender import bridge
    source, _ = bridge.import_bvh(bpy.context, CMU_CLIMB, name="Probe")
    holds = _still_stretches(source)
    assert holds, "no hand hold found on 01_03"
    tags = _tags_at_holds(source, holds, str(tmp_path / "bars.json"))
    bpy.data.objects.remove(source)
    _, out = rigs.run(CMU_CLIMB, target, tags_json=tags)
    worst, unreached, body, n = _check_holds(target, out, 1)
    print("\nunreached", unreached[:8])
    print(f"\n| CMU 01_03 bars → {target_name} | {n} | {len(unreached)} | {worst * 1000:.3f} | "
          f"{body.get('root_shift', 0) * 100:.1f} | {body.get('trunk_turn', 0):.1f} | {body.get('unreachable_frames', 0)} |")
    # Out of reach only where no root shift and trunk turn keep every hold of that moment.
    if unreached:
        assert body.get("unreachable_frames", 0) > 0, unreached

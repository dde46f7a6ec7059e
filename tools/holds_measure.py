"""Hands and knees on the floor measured from the outputs: the exported BVH (its FK, through the
core's BVH reader), never Mimic's own report (only its two floor heights are read).

For a source clip, the retargeted result and the source's contacts of each hand and knee (a
generator's truth, tools/floor_clips.py, or the core's detector on the source), per limb (the
hand role's and the shin role's joint heads):
* height: over the contact's frames, the largest |result's height above the target's floor -
  s * the source's above its floor|, s = the target's leg length / the source's (rest thigh +
  shin, the transfer's scale);
* travel: the largest horizontal distance of the result's point from where it was at the
  contact's first frame (and the same on the source).

    /usr/bin/python3 tools/holds_measure.py SOURCE.bvh RESULT.bvh REPORT.json [--truth T.json]
"""

import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "addon"))
import _mimic_native as core  # noqa: E402

LIMBS = ("left_hand", "right_hand", "left_knee", "right_knee")
ROLE = {"left_hand": "left_hand", "right_hand": "right_hand", "left_knee": "left_shin", "right_knee": "right_shin"}


def tracks(clip):
    """{limb: (F, 3) model-space metres}, leg length (m)."""
    m = core.detect_bone_map(clip.skeleton, {})["map"]
    pos, _ = core.forward_kinematics(clip.skeleton, clip.motion)
    out = {k: pos[:, clip.skeleton.find(m[ROLE[k]])] for k in LIMBS}
    return out, m


def measure(source_bvh, result_bvh, report, contacts=None):
    source = core.read_bvh(source_bvh, 0.0)
    result = core.read_bvh(result_bvh, source.metres_per_unit)
    src, sm = tracks(source)
    res, rm = tracks(result)
    src_floor, res_floor = report["feet"]["source_floor"], report["feet"]["target_floor"]
    scale = _leg(result, rm) / _leg(source, sm)
    if contacts is None:
        contacts = {k: [list(c) for c in core.detect_floor_contacts(src[k], source.motion.fps, src_floor)] for k in LIMBS}
    rows = {}
    for k in LIMBS:
        h = t = ts = 0.0
        n = 0
        for c in contacts.get(k, []):
            s, e = int(c[0]), int(c[1])
            hs = src[k][s:e + 1, 2] - src_floor
            hr = res[k][s:e + 1, 2] - res_floor
            h = max(h, float(np.abs(hr - scale * hs).max()))
            t = max(t, float(np.linalg.norm(res[k][s:e + 1, :2] - res[k][s, :2], axis=1).max()))
            ts = max(ts, float(np.linalg.norm(src[k][s:e + 1, :2] - src[k][s, :2], axis=1).max()))
            n += 1
        rows[k] = {"contacts": n, "height_m": h, "travel_m": t, "source_travel_m": ts}
    return {"frames": source.motion.num_frames, "fps": source.motion.fps, "scale": scale, "limbs": rows}


def _leg(clip, m):
    p = np.asarray(core.rest_pose(clip.skeleton)[0])
    f = clip.skeleton.find
    return float(np.mean([np.linalg.norm(p[f(m[f"{s}_shin"])] - p[f(m[f"{s}_thigh"])]) +
                          np.linalg.norm(p[f(m[f"{s}_foot"])] - p[f(m[f"{s}_shin"])]) for s in ("left", "right")]))


def truth_contacts(truth):
    return {k: [c[:2] for c in truth["contacts"][k]] for k in LIMBS}


TABLE_HEAD = ("| clip → target | contacts (hands / knees) | largest height error cm, hands / knees "
              "| largest travel cm, hands / knees (source's) |\n|---|---|---|---|")


def row(name, m):
    L = m["limbs"]
    hands, knees = (L["left_hand"], L["right_hand"]), (L["left_knee"], L["right_knee"])
    def mx(rows, key):
        return max(r[key] for r in rows) * 100
    return (f"| {name} | {sum(r['contacts'] for r in hands)} / {sum(r['contacts'] for r in knees)} "
            f"| {mx(hands, 'height_m'):.2f} / {mx(knees, 'height_m'):.2f} "
            f"| {mx(hands, 'travel_m'):.2f} / {mx(knees, 'travel_m'):.2f} "
            f"({mx(hands, 'source_travel_m'):.2f} / {mx(knees, 'source_travel_m'):.2f}) |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source")
    ap.add_argument("result")
    ap.add_argument("report")
    ap.add_argument("--truth", help="a generator's truth JSON (its contacts); default: the core's detector")
    a = ap.parse_args(argv)
    with open(a.report, encoding="utf-8") as f:
        report = json.load(f)
    contacts = None
    if a.truth:
        with open(a.truth, encoding="utf-8") as f:
            contacts = truth_contacts(json.load(f))
    m = measure(a.source, a.result, report, contacts)
    print(TABLE_HEAD)
    print(row(os.path.basename(a.source), m))
    print(json.dumps(m["limbs"], indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Planted feet measured from the outputs: the exported BVH (its FK, through the core's BVH
reader), never Mimic's own report.

For a source clip and the retargeted result:
* skate ratio (docs/method.md's definition): the clip resampled to 20 fps (and at the clip's own
  rate); a step of a sole point is a contact step when the point is below 5 cm above the floor
  at both ends, it skates when it moves more than 2.5 cm horizontally; ratio = skating /
  contact steps over the heel and toe points of both feet;
* planted travel: over each contact of the source (given, e.g. a generator's truth, or found
  by the core's detector on the source), the largest horizontal distance of the result's same
  sole point from where it was at the contact's first frame;
* knee jump: the largest change of a knee angle from one frame to the next;
* floor: the lowest sole point of the result below the target's floor.

    /usr/bin/python3 tools/feet_measure.py SOURCE.bvh RESULT.bvh REPORT.json [--truth T.json]
"""

import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "addon"))
import _mimic_native as core  # noqa: E402

POINTS = ("left_heel", "left_toe", "right_heel", "right_toe")  # core.sole_tracks' row order
SKATE_HEIGHT_M = 0.05
SKATE_STEP_M = 0.025


def skate(tracks, floor, step):
    """(ratio, skating steps, contact steps) over the sole tracks, every `step`-th frame."""
    contact = skating = 0
    for t in tracks:
        if np.isnan(t).any():
            continue
        p = t[::step]
        h = p[:, 2] - floor
        c = (h[:-1] < SKATE_HEIGHT_M) & (h[1:] < SKATE_HEIGHT_M)
        d = np.linalg.norm(p[1:, :2] - p[:-1, :2], axis=1)
        contact += int(c.sum())
        skating += int((c & (d > SKATE_STEP_M)).sum())
    return skating / max(contact, 1), skating, contact


def knee_angles(skeleton, motion):
    pos, _ = core.forward_kinematics(skeleton, motion)
    m = core.detect_bone_map(skeleton, {})["map"]
    out = []
    for side in ("left", "right"):
        a, b, c = (pos[:, skeleton.find(m[f"{side}_{r}"])] for r in ("thigh", "shin", "foot"))
        u, v = b - a, c - b
        out.append(np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), (u * v).sum(axis=1)))
    return out


def knee_jump(skeleton, motion):
    """(largest knee-angle change per frame in radians, its side, its frame)."""
    best = (0.0, None, None)
    for side, angle in zip(("left", "right"), knee_angles(skeleton, motion)):
        d = np.abs(np.diff(angle))
        f = int(d.argmax())
        if d[f] > best[0]:
            best = (float(d[f]), side, f)
    return best


def detected_contacts(tracks, fps, floor):
    """The core's floor contacts of sole tracks (core.sole_tracks): {point: [[start, end], ...]}."""
    return {name: [list(c) for c in core.detect_floor_contacts(tracks[i], fps, floor)]
            for i, name in enumerate(POINTS) if not np.isnan(tracks[i]).any()}


def truth_contacts(truth):
    """A generator's truth ({"contacts": {"left": {"heel": [...], "toe": [...]}, ...}})."""
    return {f"{side}_{k}": [list(c) for c in truth["contacts"][side][k]]
            for side in ("left", "right") for k in ("heel", "toe")}


def planted_travel(tracks, contacts, trim=0):
    """Per contact: (point, start, end, largest horizontal distance from the start position).
    `trim` frames are left off each end (0: the whole contact)."""
    rows = []
    for i, name in enumerate(POINTS):
        for s, e in contacts.get(name, []):
            s, e = s + trim, e - trim
            if e <= s:
                continue
            p = tracks[i][s:e + 1, :2]
            rows.append((name, s, e, float(np.linalg.norm(p - p[0], axis=1).max())))
    return rows


def measure(source_bvh, result_bvh, report, contacts=None):
    """The numbers of one clip. `report`: the CLI's report (for the two floors only);
    `contacts`: the source's contacts, {point: [[start, end], ...]}; None = the core's
    detector on the source."""
    source = core.read_bvh(source_bvh, 0.0)
    result = core.read_bvh(result_bvh, source.metres_per_unit)
    feet = report["feet"]
    src_floor, res_floor = feet["source_floor"], feet["target_floor"]
    src_tracks = core.sole_tracks(source.skeleton, source.motion)
    res_tracks = core.sole_tracks(result.skeleton, result.motion)
    fps = source.motion.fps
    step20 = max(1, int(round(fps / 20.0)))
    if contacts is None:
        contacts = detected_contacts(src_tracks, fps, src_floor)
    travel = planted_travel(res_tracks, contacts)
    src_travel = planted_travel(src_tracks, contacts)
    jump_src, jump_res = knee_jump(source.skeleton, source.motion), knee_jump(result.skeleton, result.motion)
    lowest = min(float(np.nanmin(t[:, 2])) for t in res_tracks if not np.isnan(t).all())
    worst = max(travel, key=lambda r: r[3]) if travel else ("", 0, 0, 0.0)
    return {
        "frames": source.motion.num_frames, "fps": fps,
        "skate20_source": skate(src_tracks, src_floor, step20), "skate20_result": skate(res_tracks, res_floor, step20),
        "skate_clip_source": skate(src_tracks, src_floor, 1), "skate_clip_result": skate(res_tracks, res_floor, 1),
        "contacts": len(travel),
        "travel_max_m": worst[3], "travel_worst": worst[:3],
        "travel_source_max_m": max((r[3] for r in src_travel), default=0.0),
        "travels": travel,
        "knee_jump_source_deg": float(np.degrees(jump_src[0])), "knee_jump_result_deg": float(np.degrees(jump_res[0])),
        "knee_jump_result_at": jump_res[1:],
        "below_floor_m": max(0.0, res_floor - lowest),
    }


def row(name, m):
    """One line of docs/measurements.md's gait table."""
    return (f"| {name} | {m['frames']} @ {m['fps']:g} | {100 * m['skate20_source'][0]:.1f} / {100 * m['skate20_result'][0]:.1f} "
            f"| {100 * m['skate_clip_source'][0]:.1f} / {100 * m['skate_clip_result'][0]:.1f} | {m['contacts']} "
            f"| {100 * m['travel_source_max_m']:.1f} / {100 * m['travel_max_m']:.2f} "
            f"| {m['knee_jump_source_deg']:.1f} / {m['knee_jump_result_deg']:.1f} | {100 * m['below_floor_m']:.2f} |")


TABLE_HEAD = ("| clip | frames @ fps | skate % at 20 fps, source / result | skate % at clip rate, source / result "
              "| contacts | largest planted travel cm, source / result | largest knee jump deg, source / result "
              "| below floor cm |\n|---|---|---|---|---|---|---|---|")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source")
    ap.add_argument("result")
    ap.add_argument("report")
    ap.add_argument("--truth", help="a generator's truth JSON (its contacts); default: the core's detector")
    ap.add_argument("--verbose", action="store_true", help="every contact's travel")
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
    print(f"worst travel {m['travel_worst']}, knee jump at {m['knee_jump_result_at']}")
    if a.verbose:
        for r in m["travels"]:
            print(f"  {r[0]} {r[1]}-{r[2]}: {100 * r[3]:.2f} cm")
    return 0


if __name__ == "__main__":
    sys.exit(main())

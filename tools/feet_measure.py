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


def _tip_joint(skeleton, toe):
    """The end of the toe chain from joint `toe`: (joint, offset in its frame) of the toe tip,
    its end site or the head of the chain's last joint (a Toe_End bone)."""
    parents = list(skeleton.parents)
    j = toe
    while True:
        kids = [c for c, p in enumerate(parents) if p == j]
        if len(kids) != 1:
            break
        j = kids[0]
    if skeleton.has_end_site[j]:
        return j, np.asarray(skeleton.end_sites[j], dtype=float)
    return j, np.zeros(3)


def foot_points(skeleton, motion):
    """{"left_heel", "left_ball", "left_tip", "right_...": (F, 3) metres}: the heel and ball are
    the core's sole points (core.sole_tracks; a rig without toes has no ball), the tip the end
    of the toe chain (the foot's end site without toes)."""
    soles = core.sole_tracks(skeleton, motion)
    m = core.detect_bone_map(skeleton, {})["map"]
    pos, rot = core.forward_kinematics(skeleton, motion)
    out = {}
    for i, side in enumerate(("left", "right")):
        out[f"{side}_heel"] = soles[2 * i]
        if not np.isnan(soles[2 * i + 1]).any():
            out[f"{side}_ball"] = soles[2 * i + 1]
        toe = m.get(f"{side}_toes")
        j, off = _tip_joint(skeleton, skeleton.find(toe) if toe else skeleton.find(m[f"{side}_foot"]))
        if toe or skeleton.has_end_site[j]:
            q = rot[:, j]
            w, v = q[:, :1], q[:, 1:]
            t = 2.0 * np.cross(v, off)
            out[f"{side}_tip"] = pos[:, j] + off + w * t + np.cross(v, t)
    return out


def rest_motion(skeleton, frames=1, fps=30.0):
    return core.Motion.rest(frames, skeleton.num_joints, fps)


def rest_heights(skeleton):
    """Each foot point's height above the lowest point of its own foot in the rig's rest pose
    (the foot standing flat: a rig whose left sole sits 2 mm above its right at rest has both
    on the floor there)."""
    pts = foot_points(skeleton, rest_motion(skeleton, 2))
    low = {side: min(float(p[0, 2]) for k, p in pts.items() if k.startswith(side)) for side in ("left", "right")}
    return {k: float(p[0, 2]) - low[k.split("_")[0]] for k, p in pts.items()}


CONTACT_HEIGHT_M = 0.02   # a source point on the floor: within this of its rest height above the floor ...
CONTACT_SPEED_MPS = 0.25  # ... and slower than this (horizontally)


def point_contacts(track, rest, floor, fps):
    """The frames a point is on the floor by the measure: within CONTACT_HEIGHT_M of its rest
    height above `floor` and horizontally slower than CONTACT_SPEED_MPS (central differences),
    each run's first and last frame left off (its interior). Boolean (F,)."""
    h = track[:, 2] - floor - rest
    v = np.zeros(len(track))
    v[1:-1] = np.linalg.norm(track[2:, :2] - track[:-2, :2], axis=1) * fps / 2.0
    v[0], v[-1] = v[1], v[-2]
    on = (h <= CONTACT_HEIGHT_M) & (v < CONTACT_SPEED_MPS)
    inner = on.copy()
    inner[1:] &= on[:-1]
    inner[:-1] &= on[1:]
    return inner


def foot_floor(source, result, src_floor, res_floor, fps):
    """Per foot point (heel, ball, tip of each foot): the result's lowest height above its floor
    over the clip, and on the source's contact frames (point_contacts) the result's height above
    its floor minus the source's, each relative to its own rig's rest height of that point
    (the source's taken as at least its floor: a point the source puts through its floor is
    held on it). {point: (lowest m, error min m, error max m, contact frames)}."""
    rs, rr = rest_heights(source.skeleton), rest_heights(result.skeleton)
    ps, pr = foot_points(source.skeleton, source.motion), foot_points(result.skeleton, result.motion)
    out = {}
    for k in ps:
        if k not in pr:
            continue
        hs = ps[k][:, 2] - src_floor - rs[k]
        hr = pr[k][:, 2] - res_floor - rr[k]
        on = point_contacts(ps[k], rs[k], src_floor, fps)
        err = hr[on] - np.maximum(hs[on], 0.0)
        out[k] = (float(hr.min()), float(err.min()) if on.any() else 0.0, float(err.max()) if on.any() else 0.0, int(on.sum()))
    return out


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
    points = foot_floor(source, result, src_floor, res_floor, fps)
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
        "points": points,
        "lowest_point_m": min(v[0] for v in points.values()),
        "contact_error_m": (min(v[1] for v in points.values()), max(v[2] for v in points.values())),
    }


def row(name, m):
    """One line of docs/measurements.md's gait table."""
    return (f"| {name} | {m['frames']} @ {m['fps']:g} | {100 * m['skate20_source'][0]:.1f} / {100 * m['skate20_result'][0]:.1f} "
            f"| {100 * m['skate_clip_source'][0]:.1f} / {100 * m['skate_clip_result'][0]:.1f} | {m['contacts']} "
            f"| {100 * m['travel_source_max_m']:.1f} / {100 * m['travel_max_m']:.2f} "
            f"| {m['knee_jump_source_deg']:.1f} / {m['knee_jump_result_deg']:.1f} | {100 * m['below_floor_m']:.2f} |")


def points_row(name, m):
    """One line of docs/feet.md's table: per foot point (both feet together) the lowest height
    above the floor and the contact-frame error range, cm; travel, skate, knee jump."""
    per = {}
    for k, (lowest, lo, hi, _) in m["points"].items():
        p = k.split("_", 1)[1]
        a = per.setdefault(p, [lowest, lo, hi])
        a[0], a[1], a[2] = min(a[0], lowest), min(a[1], lo), max(a[2], hi)
    cells = " | ".join(f"{100 * per[p][0]:+.2f} / {100 * per[p][1]:+.2f} … {100 * per[p][2]:+.2f}" if p in per else "–"
                       for p in ("heel", "ball", "tip"))
    return (f"| {name} | {m['frames']} @ {m['fps']:g} | {cells} | {100 * m['travel_source_max_m']:.1f} / {100 * m['travel_max_m']:.2f} "
            f"| {100 * m['skate20_source'][0]:.1f} / {100 * m['skate20_result'][0]:.1f} "
            f"| {m['knee_jump_source_deg']:.1f} / {m['knee_jump_result_deg']:.1f} |")


POINTS_HEAD = ("| clip → target | frames @ fps | heel: lowest / contact error cm | ball | tip | planted travel cm, source / result "
               "| skate % at 20 fps, source / result | knee jump deg, source / result |\n|---|---|---|---|---|---|---|---|")


TABLE_HEAD = ("| clip | frames @ fps | skate % at 20 fps, source / result | skate % at clip rate, source / result "
              "| contacts | largest planted travel cm, source / result | largest knee jump deg, source / result "
              "| below floor cm |\n|---|---|---|---|---|---|---|---|")


def every_nth_frame(text, n):
    """A BVH's text with every n-th frame kept (frame time n times as long)."""
    head, motion = text.split("MOTION", 1)
    lines = motion.strip().splitlines()
    frame_time = float(lines[1].split(":", 1)[1])
    frames = lines[2:][::n]
    return f"{head}MOTION\nFrames: {len(frames)}\nFrame Time: {frame_time * n:.7f}\n" + "\n".join(frames) + "\n"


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

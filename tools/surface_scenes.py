#!/usr/bin/env python3
"""Generated scenes of a hand or a foot on a tagged figure's surface away from the tag's site,
with the truth from the generator (docs/surfaces.md).

The demo's adult (tools/make_assets.py: its skeleton, standing body, arm and leg IK and sensor
noise) does, per scene, one contact and two near things that are not contacts:
  table:  the right palm on the table top 50+ cm from the table's site (a far corner);
  wall:   the right palm on a wall beside the body;
  ladder: the right hand on a ladder's rail (the ladder is tagged boxes: two rails, four rungs);
  step:   the right foot on a step, away from the step's site;
and in each: a stop 12-15 cm off that surface (beyond its epsilon: no contact) and a pass
within 2 cm of it at speed, stopping far from it (no contact: precision is tested).

Truth per contact: sensor, tag, arrival frame, hold, the point of the surface under the
sensor's clean (noise-free) position and the sensor's distance from the surface there.

Seeds: DEV_SEEDS were used while writing the surface rule; TEST_SEEDS only by the tests.
Run directly, it measures the core's detection on the development seeds with the surface rule
on and off (the measurement behind the default) and prints the table docs/surfaces.md shows:
    python3 tools/surface_scenes.py [--seeds dev|test]
"""

import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import make_assets as ma  # noqa: E402  (puts addon/ on the path and imports the core)

core = ma.core
FPS = ma.FPS
KINDS = ("table", "wall", "ladder", "step")
DEV_SEEDS = (1, 2, 3)
TEST_SEEDS = (201, 202, 203, 204)
SENSORS = ["rHand", "lHand", "rFoot", "lFoot"]
# Ankle above the sole (the rest pose's ankle height) and the wrist above the palm, metres.
ANKLE_HEIGHT = float(ma.OFFSETS[0, 1] + ma.OFFSETS[ma.J("rThigh"), 1] + ma.OFFSETS[ma.J("rShin"), 1]
                     + ma.OFFSETS[ma.J("rFoot"), 1])
WRIST_ABOVE_PALM = 0.035
HOVER_HAND, HOVER_FOOT, PASS_GAP = 0.12, 0.15, 0.02
EPSILON_HAND, EPSILON_FOOT = 0.06, 0.09


# Boxes in BVH model space (Y up, faces +Z, its left +X): (name, centre, half sizes, site).
def _figures(kind):
    if kind == "table":
        return [("table", (0.0, 0.375, 0.57), (0.6, 0.375, 0.35), (0.55, 0.75, 0.88))]
    if kind == "wall":
        return [("wall", (-0.60, 1.2, 0.0), (0.05, 1.2, 1.0), (-0.55, 2.2, 0.9))]
    if kind == "ladder":
        rails = [("rail_right", (-0.25, 1.2, 0.45), (0.015, 1.2, 0.015), (-0.25, 0.0, 0.45)),
                 ("rail_left", (0.15, 1.2, 0.45), (0.015, 1.2, 0.015), (0.15, 0.0, 0.45))]
        rungs = [(f"rung{i}", (-0.05, y, 0.45), (0.185, 0.015, 0.015), (-0.05, y, 0.45))
                 for i, y in enumerate((0.35, 0.7, 1.0, 1.75))]
        return rails + rungs
    if kind == "step":
        return [("step", (-0.05, 0.1, 0.43), (0.3, 0.1, 0.18), (0.25, 0.2, 0.61))]
    raise ValueError(kind)


def nearest_on_box(center, half, p):
    """The point of an axis-aligned box's surface nearest p and p's signed distance (numpy; the
    tests' own geometry, independent of the core's)."""
    center, half, p = (np.asarray(v, dtype=float) for v in (center, half, p))
    q = p - center
    clamped = np.clip(q, -half, half)
    out = q - clamped
    d = np.linalg.norm(out)
    if d > 0:
        return center + clamped, d
    depth = half - np.abs(q)
    a = int(np.argmin(depth))
    on = q.copy()
    on[a] = np.sign(q[a] or 1.0) * half[a]
    return center + on, -float(depth[a])


def _plan(kind, rng):
    """The limb, the lean, and the three events (BVH space): the contact's sensor target and
    surface point, the hover target, the pass's near point and where it stops."""
    u = rng.uniform
    if kind == "table":
        p = np.array([u(-0.32, -0.12), 0.75, u(0.28, 0.38)])
        n = np.array([0.0, 1.0, 0.0])
        hover = np.array([u(-0.32, -0.12), 0.75 + HOVER_HAND + WRIST_ABOVE_PALM, u(0.30, 0.40)])
        near = np.array([u(-0.3, -0.15), 0.75 + WRIST_ABOVE_PALM, u(0.27, 0.31)])  # the palm skims it
        far = near + np.array([0.1, 0.3, -0.12])
        return "arm", 1.0, p, n, hover, near, far
    if kind == "wall":
        p = np.array([-0.55, u(1.15, 1.30), u(0.0, 0.15)])
        n = np.array([1.0, 0.0, 0.0])
        hover = np.array([-0.55 + HOVER_HAND + WRIST_ABOVE_PALM, u(1.15, 1.30), u(0.0, 0.15)])
        near = np.array([-0.55 + PASS_GAP, u(1.15, 1.25), u(0.05, 0.12)])
        far = near + np.array([0.25, 0.1, 0.15])
        return "arm", 0.2, p, n, hover, near, far
    if kind == "ladder":
        p = np.array([-0.25, u(1.20, 1.45), 0.45 - 0.015])  # the rail's face toward the body
        n = np.array([0.0, 0.0, -1.0])
        hover = np.array([-0.25, u(1.20, 1.45), 0.45 - 0.015 - HOVER_HAND - WRIST_ABOVE_PALM])
        near = np.array([-0.25 - 0.015 - PASS_GAP, u(1.25, 1.40), 0.45 - 0.03])
        far = near + np.array([0.05, 0.15, -0.3])
        return "arm", 0.3, p, n, hover, near, far
    if kind == "step":
        p = np.array([u(-0.22, -0.08), 0.2, u(0.32, 0.42)])
        n = np.array([0.0, 1.0, 0.0])
        hover = np.array([u(-0.22, -0.08), 0.2 + HOVER_FOOT + ANKLE_HEIGHT, u(0.32, 0.40)])
        near = np.array([u(-0.22, -0.15), 0.2 + PASS_GAP + 0.025 + ANKLE_HEIGHT, u(0.33, 0.38)])  # the arc dips
        far = np.array([-0.45, 0.3, 0.05])  # raised beside it: on the floor the leg has no reach to spare
        return "leg", 0.0, p, n, hover, near, far
    raise ValueError(kind)


def _segments_path(t, start, segments):
    """(F, 3) path: from `start` (F, 3), minimum-jerk segments (t0, t1, a, b, bump): a + (b - a) s
    + bump sin(pi s); a and b may be (F, 3)."""
    out = start.copy()
    for t0, t1, a, b, bump in segments:
        s = ma.min_jerk(t, t0, t1)[:, None]
        seg = np.broadcast_to(a, out.shape) + (np.broadcast_to(b, out.shape) - np.broadcast_to(a, out.shape)) * s
        seg = seg + np.asarray(bump) * np.sin(np.pi * s)
        out = np.where((t >= t0)[:, None], seg, out)
    return out


def make_scene(kind, seed):
    """One scene: dict of skeleton, motion (noisy, as captured), clean motion, tags (SPEC §6 tags
    JSON, Blender world), sensors, truth (contacts), negatives and the moving sensor's stops (where
it rests: the contact, home, the hover and the pass's end; Blender world)."""
    rng = np.random.default_rng([seed, KINDS.index(kind)])
    limb, lean_amount, p, n, hover, near, far = _plan(kind, rng)
    standoff = WRIST_ABOVE_PALM if limb == "arm" else ANKLE_HEIGHT
    contact_at = p + standoff * n
    reach, back, rest = 0.9, 0.9, 0.6
    holds = {"contact": rng.uniform(0.6, 0.9), "hover": rng.uniform(0.5, 0.7), "pass": 0.4}
    order = ["contact", "hover", "pass"]
    rng.shuffle(order)
    t_events, t_cursor = {}, 0.6
    for e in order:
        t_events[e] = t_cursor
        t_cursor += reach + holds[e] + back + rest
    duration = t_cursor + 0.4
    t = np.arange(int(round(duration * FPS))) / FPS
    F = len(t)
    lean_keys, w_keys = [], []
    for e in order:
        t0 = t_events[e]
        # A pass is near the surface at mid-reach: the body has leant by then.
        lean_in = (t0 - 0.45, t0 + 0.4) if e == "pass" else (t0 - 0.05, t0 + reach)
        # ... and straightens after the hand is on its way back.
        lean_keys += [(*lean_in, lean_amount), (t0 + reach + holds[e] + 0.3, t0 + reach + holds[e] + back + 0.3, 0.0)]
        w_keys += [(t0, t0 + reach, 1.0), (t0 + reach + holds[e], t0 + reach + holds[e] + back, 0.0)]
    lean = ma.blend(t, lean_keys)
    w = ma.blend(t, w_keys)
    local, root = ma.body(t, lean, np.zeros((F, 3)), np.zeros(F), seed_phase=0.1 * seed)
    ma.left_arm_hang(local, root, t)
    pos, _ = ma.fk(local, root)
    if limb == "arm":
        home = pos[:, ma.J("rShldr")] + ma.REST_WRIST_FROM_SHOULDER
        end = ma.J("rHand")
    else:
        home = pos[:, ma.J("rFoot")].copy()
        end = ma.J("rFoot")
    targets = {"contact": contact_at, "hover": hover}
    segments = []
    for e in order:
        t0 = t_events[e]
        t1 = t0 + reach
        t2 = t1 + holds[e]
        if e == "pass":
            mid = 0.5 * (home[frame(t0)] + far)
            segments.append((t0, t1, home, far, near - mid))
            segments.append((t2, t2 + back, far, home, np.zeros(3)))
        else:
            lift = np.array([0.0, 0.08 if limb == "arm" else 0.22, 0.0])
            segments.append((t0, t1, home, targets[e], lift))
            segments.append((t2, t2 + back, targets[e], home, np.zeros(3)))
    target = _segments_path(t, home, segments)
    if limb == "arm":
        hand = ma.slerp_rot(ma.HAND_HANG, ma.HAND_FLAT if kind == "table" else ma.HAND_FORWARD, w)
        pole = ma.unit((1 - w)[:, None] * [-0.4, -0.2, -1.0] + w[:, None] * [-0.9, -0.3, -0.2])
        ma.right_arm(local, root, target, pole, hand)
    else:
        ma.solve_limb(local, root, ma.J("rThigh"), ma.J("rShin"), ma.J("rFoot"), target, np.array([0.0, 0.0, 1.0]),
                      np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
        pos, rot = ma.fk(local, root)
        local[:, ma.J("rFoot")] = np.swapaxes(rot[:, ma.J("rShin")], -1, -2)  # the foot level
    pos, _ = ma.fk(local, root)
    # The contact and the hover are where the path puts them; a pass may cut a corner (the arm
    # straightens), so its truth is what the limb did (measured below).
    for e in ("contact", "hover"):
        lo, hi = frame(t_events[e]), frame(t_events[e] + reach + holds[e] + back)
        reached = np.linalg.norm(pos[lo:hi, end] - target[lo:hi], axis=-1).max()
        if reached > 0.003:
            raise RuntimeError(f"{kind} seed {seed}: the adult misses its {e} by {reached * 1000:.1f} mm")
    figures = _figures(kind)
    tag_of_contact = {"table": "table", "wall": "wall", "ladder": "rail_right", "step": "step"}[kind]
    fig = next(f for f in figures if f[0] == tag_of_contact)
    sensor = "rHand" if limb == "arm" else "rFoot"
    c0 = t_events["contact"] + reach
    arrive, depart = frame(c0), frame(c0 + holds["contact"])
    mid = (arrive + depart) // 2
    surface, dist = nearest_on_box(fig[1], fig[2], pos[mid, end])
    truth = [{"sensor": sensor, "tag": tag_of_contact, "frame": arrive, "hold": [arrive, depart],
              "surface_point": ma.to_blender(surface).tolist(), "standoff": float(dist),
              "site_distance": float(np.linalg.norm(pos[mid, end] - np.asarray(fig[3])))}]
    negatives = []
    epsilon = EPSILON_HAND if limb == "arm" else EPSILON_FOOT
    for e in ("hover", "pass"):
        t0 = t_events[e]
        lo, hi = frame(t0), frame(t0 + reach + holds[e] + back)
        gaps = [nearest_on_box(fig[1], fig[2], pos[f, end])[1] for f in range(lo, hi)]
        stop = [frame(t0 + reach), frame(t0 + reach + holds[e])]
        negatives.append({"kind": e, "sensor": sensor, "tag": tag_of_contact, "closest_m": float(min(gaps)),
                          "frame": lo + int(np.argmin(gaps)), "stop": stop,
                          "stop_point": ma.to_blender(pos[(stop[0] + stop[1]) // 2, end]).tolist()})
        if e == "pass" and not 0.0 < min(gaps) < 0.7 * epsilon:
            raise RuntimeError(f"{kind} seed {seed}: the pass comes {min(gaps) * 100:.1f} cm from the {tag_of_contact}")
    tags = {"units": "m", "tags": [
        {"name": name, "type": "FIXED", "location": _r(ma.to_blender(site)),
         "figure_size": _r(2 * np.array([half[0], half[2], half[1]])), "figure_center": _r(ma.to_blender(center)),
         "epsilon": epsilon}
        for name, center, half, site in figures]}
    noisy, root_n = ma.add_noise(local, root, np.random.default_rng([seed, 99]))
    stops = [ma.to_blender(pos[(arrive + depart) // 2, end]).tolist(), ma.to_blender(home.mean(axis=0)).tolist()]
    stops += [n["stop_point"] for n in negatives]
    return {"kind": kind, "seed": seed, "skeleton": ma.skeleton(), "stops": stops, "motion": ma.to_motion(noisy, root_n),
            "clean": ma.to_motion(local, root), "tags": tags, "sensors": SENSORS, "truth": truth,
            "negatives": negatives, "fps": FPS}


def frame(seconds):
    return ma.frame_of(seconds)


def _r(v):
    return [round(float(x), 5) for x in v]


def write_scene(scene, out_dir):
    """<kind>_<seed>.bvh, its tags JSON and truth JSON in out_dir; returns their paths."""
    os.makedirs(out_dir, exist_ok=True)
    stem = os.path.join(out_dir, f"{scene['kind']}_{scene['seed']}")
    ma.write(stem + ".bvh", scene["skeleton"], scene["motion"])
    with open(stem + ".tags.json", "w", encoding="utf-8") as f:
        json.dump(scene["tags"], f)
    with open(stem + ".truth.json", "w", encoding="utf-8") as f:
        json.dump({"truth": scene["truth"], "negatives": scene["negatives"], "sensors": scene["sensors"],
                   "fps": scene["fps"]}, f, indent=1)
    return {"bvh": stem + ".bvh", "tags": stem + ".tags.json", "truth": stem + ".truth.json"}


MIN_PRECISION = MIN_RECALL = 0.95  # issue 26's bar
MATCH_FRAMES = 12  # 0.1 s at 120 Hz: the arrival within epsilon leads the stop by a few frames


def score(constraints, truth):
    """Greedy matching by sensor, tag and |frame - arrival| <= MATCH_FRAMES: (tp, fp, fn, matches)."""
    used, matches = set(), []
    for t in truth:
        best = None
        for i, c in enumerate(constraints):
            if i in used or c["sensor"] != t["sensor"] or c["tag"] != t["tag"]:
                continue
            if abs(c["frame"] - t["frame"]) <= MATCH_FRAMES and (best is None or
                                                                abs(c["frame"] - t["frame"]) <
                                                                abs(constraints[best]["frame"] - t["frame"])):
                best = i
        if best is not None:
            used.add(best)
            matches.append((t, constraints[best]))
    tp = len(matches)
    return tp, len(constraints) - tp, len(truth) - tp, matches


def load(scene):
    """The scene's clip as the CLI reads it: its BVH (centimetres, Y up) read back into Blender's
    world (Z up, metres), where the tags are."""
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "clip.bvh")
        ma.write(path, scene["skeleton"], scene["motion"])
        return core.read_bvh(path, 0.0)


def detect(scene, surface_contacts=True):
    """The core's constraints for a scene (cli.py's path without Blender)."""
    sys.path.insert(0, ma.REPO)
    sys.modules.setdefault("addon._mimic_native", core)  # one module object, not a second load of the .so
    from addon import pipeline, tags as tags_mod
    source = load(scene)
    specs = tags_mod.parse(scene["tags"], "tags", set(source.skeleton.names))
    clip = pipeline.Clip(source.skeleton, source.motion, f"{scene['kind']}_{scene['seed']}", source.units,
                         source.metres_per_unit, source.channels)
    settings = pipeline.Settings(sensors=scene["sensors"], find_gaze=False, surface_contacts=surface_contacts)
    return pipeline.abstract(clip, specs, settings)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", choices=("dev", "test"), default="dev")
    args = parser.parse_args()
    seeds = DEV_SEEDS if args.seeds == "dev" else TEST_SEEDS
    print("| rule | seeds | contacts | found | false | precision | recall | location vs truth, max mm |")
    print("|---|---|---|---|---|---|---|---|")
    for surface in (False, True):
        tp = fp = fn = 0
        worst = 0.0
        for kind in KINDS:
            for seed in seeds:
                scene = make_scene(kind, seed)
                a = detect(scene, surface)
                t, f, n, matches = score(a.constraints, scene["truth"])
                tp, fp, fn = tp + t, fp + f, fn + n
                for truth, c in matches:
                    if c.get("on_surface"):
                        worst = max(worst, 1000 * float(np.linalg.norm(np.asarray(c["surface_point"]) -
                                                                       truth["surface_point"])))
        precision = tp / (tp + fp) if tp + fp else 1.0
        recall = tp / (tp + fn) if tp + fn else 1.0
        rule = "site and surface" if surface else "site only"
        print(f"| {rule} | {args.seeds} {list(seeds)} | {tp + fn} | {tp} | {fp} | {precision:.2f} | {recall:.2f} | "
              f"{worst:.1f} |")


if __name__ == "__main__":
    main()

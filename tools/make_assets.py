"""Generates the project's own example clip: assets/example_reach.bvh.

An adult (1.75 m, DAZ-style joint names, centimetres, Y up as BVH files are) stands, reaches
forward with the right hand with minimum-jerk timing, holds, and returns; the spine leans
into the reach and the head turns toward the hand. Deterministic, with 1 mm of marker-like
noise on the root so it reads like capture rather than keyframes.

    python3 tools/make_assets.py [--out assets/example_reach.bvh]
"""

import argparse
import os
import sys

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "addon"))
import _mimic_native as core  # noqa: E402

FPS = 120.0

# name, parent, offset (metres, Y up, character faces +Z, its left is +X)
JOINTS = [
    ("hip", None, (0.0, 0.98, 0.0)),
    ("abdomen", "hip", (0.0, 0.10, -0.01)),
    ("chest", "abdomen", (0.0, 0.20, 0.0)),
    ("neck", "chest", (0.0, 0.20, -0.02)),
    ("head", "neck", (0.0, 0.09, 0.02)),
    ("lCollar", "chest", (0.03, 0.16, 0.0)),
    ("lShldr", "lCollar", (0.15, 0.0, 0.0)),
    ("lForeArm", "lShldr", (0.29, 0.0, 0.0)),
    ("lHand", "lForeArm", (0.26, 0.0, 0.0)),
    ("rCollar", "chest", (-0.03, 0.16, 0.0)),
    ("rShldr", "rCollar", (-0.15, 0.0, 0.0)),
    ("rForeArm", "rShldr", (-0.29, 0.0, 0.0)),
    ("rHand", "rForeArm", (-0.26, 0.0, 0.0)),
    ("lThigh", "hip", (0.10, -0.05, 0.0)),
    ("lShin", "lThigh", (0.0, -0.44, 0.0)),
    ("lFoot", "lShin", (0.0, -0.42, 0.0)),
    ("rThigh", "hip", (-0.10, -0.05, 0.0)),
    ("rShin", "rThigh", (0.0, -0.44, 0.0)),
    ("rFoot", "rShin", (0.0, -0.42, 0.0)),
]
END_SITES = {"head": (0.0, 0.20, 0.0), "lHand": (0.18, 0.0, 0.0), "rHand": (-0.18, 0.0, 0.0),
             "lFoot": (0.0, -0.05, 0.15), "rFoot": (0.0, -0.05, 0.15)}


def min_jerk(t, t0, t1):
    """0 -> 1 over [t0, t1] with the minimum-jerk profile 10s^3 - 15s^4 + 6s^5."""
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s * s)


def reach_profile(t):
    """Reach out 0.5-1.3 s, hold until 1.9 s, return by 2.7 s."""
    return min_jerk(t, 0.5, 1.3) - min_jerk(t, 1.9, 2.7)


def build(duration_s=3.2, seed=14):
    names = [j[0] for j in JOINTS]
    parents = [-1 if p is None else names.index(p) for _, p, _ in JOINTS]
    offsets = np.array([o for _, _, o in JOINTS], dtype=float)
    end_sites = np.array([END_SITES.get(n, (0.0, 0.0, 0.0)) for n in names], dtype=float)
    has_end = [n in END_SITES for n in names]
    skeleton = core.Skeleton(names, parents, offsets, np.tile([1.0, 0, 0, 0], (len(names), 1)), end_sites, has_end)

    t = np.arange(int(duration_s * FPS)) / FPS
    frames = len(t)
    s = reach_profile(t)
    deg = np.pi / 180.0
    # Euler angles per joint, "ZXY" order (BVH's usual Zrotation Xrotation Yrotation).
    euler = np.zeros((frames, len(names), 3))
    j = names.index
    # Right arm: from T-pose (-X) to forward (+Z) and a little down; elbow bends as it goes.
    euler[:, j("rShldr"), 0] = (70 - 70 * s) * deg     # about Z: arm hangs down, rises to reach
    euler[:, j("rShldr"), 1] = 25 * deg * s            # about X: the forward arm points a little down
    euler[:, j("rShldr"), 2] = 80 * deg * s            # about Y: -X swings to +Z (forward)
    euler[:, j("rForeArm"), 2] = 35 * deg * (1 - s) + 5 * deg
    euler[:, j("lShldr"), 0] = -70 * deg               # left arm relaxed down
    euler[:, j("lForeArm"), 2] = -10 * deg
    # Spine leans forward into the reach (about X), head looks down-right toward the hand.
    euler[:, j("abdomen"), 1] = 12 * deg * s
    euler[:, j("chest"), 1] = 10 * deg * s
    euler[:, j("head"), 1] = 15 * deg * min_jerk(t, 0.3, 0.9) - 15 * deg * min_jerk(t, 2.0, 2.6)
    euler[:, j("head"), 2] = -20 * deg * min_jerk(t, 0.3, 0.9) + 20 * deg * min_jerk(t, 2.0, 2.6)
    # Knees soften a little during the lean.
    for side in "lr":
        euler[:, j(side + "Thigh"), 1] = -8 * deg * s
        euler[:, j(side + "Shin"), 1] = 14 * deg * s
        euler[:, j(side + "Foot"), 1] = -6 * deg * s

    rotations = core.euler_to_quat(euler.reshape(-1, 3), "ZXY").reshape(frames, len(names), 4)
    translations = np.zeros((frames, len(names), 3))
    rng = np.random.default_rng(seed)
    root = np.zeros((frames, 3))
    root[:, 1] = -0.03 * s                              # hips drop as the knees bend
    root[:, 2] = -0.04 * s                              # and move back to balance the lean
    root += rng.normal(scale=0.001, size=root.shape)    # 1 mm capture noise
    translations[:, 0] = root
    motion = core.Motion(rotations, translations, FPS)
    return skeleton, motion


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(REPO, "assets", "example_reach.bvh"))
    args = parser.parse_args()
    skeleton, motion = build()
    channels = [["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"]] + \
        [["Zrotation", "Xrotation", "Yrotation"]] * (skeleton.num_joints - 1)
    core.write_bvh(args.out, skeleton, motion, channels, metres_per_unit=0.01, z_up=False)
    print(f"wrote {args.out}: {motion.num_frames} frames @ {motion.fps:g} fps, {skeleton.num_joints} joints")


if __name__ == "__main__":
    main()

"""Generates the project's own demo data in assets/: an adult's "drink from a mug" and "touch the
table" as believable motion capture, the tags that go with them, and the older example reach.

    python3 tools/make_assets.py [--out-dir assets] [--seed 1998]

Writes
  adult_drink_from_mug.bvh  stand at a table, glance at the mug, bend over, take it by its handle
                            with the right hand, bring it to the mouth, drink (~1.1 s), put it
                            down on the table, return to rest.
  adult_touch_table.bvh     glance at the table, reach and rest the right palm on its top, hold,
                            return.
  demo_tags.json            the scene both clips share (docs/spec.md §6 tags JSON, Blender world: Z up,
                            metres, the character faces -Y): table_top FIXED, mug_handle MOBILE
                            FREE, mouth SELF on "head".
  demo_truth.json           the ground-truth frames of both clips (grasp, holds, put-down, glance).
  example_reach.bvh         the plain forward reach of the first demo (kept for tools/demo.sh).

The adult is 1.75 m tall with DAZ-friendly joint names like the CMU clips (eyes included, so
the line of sight comes from the rig), written in centimetres, Y up, 120 fps.

How the motion is made: the task geometry (table top 0.75 m, mug handle within comfortable
reach, the mouth on the head) gives the wrist's targets; each movement between them follows
a minimum-jerk profile with a lift over the table edge; the spine leans and the knees soften
with the same profile (feet stay planted by a two-bone leg IK), the head turns to look at the
mug (or the table spot) before the hand sets off and while it travels, and a two-bone arm IK
(shoulder, elbow hinge, forearm twist, wrist) puts the wrist exactly on each target; while the
hand holds the mug it keeps its grip rotation (the mug stays upright) and tips the mug toward
the face only at the mouth. Finally
small Gaussian angle noise on every joint (and the root) makes the joint positions jitter by
1-2 mm RMS at 120 Hz, like a marker-based capture.

Sites: the sensor is the wrist joint (the rHand head, as for any BVH clip). The handle site is
the grasp point, i.e. where the wrist is while the hand holds the handle; the mug's box is the
mug itself (figure_center). The mouth site is where the wrist is while the mug's rim touches the
lips, in front of and to the right of the mouth; the table site is where the palm lands. The
mug is put down nearer the body's middle than it was taken from, so the put-down is within the
table site's epsilon and the pick-up is not. `generate()` also returns the ground-truth frames
(and the noise-free motions) that tests/python/test_assets.py compares with.
"""

import argparse
import json
import os
import sys

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "addon"))
import _mimic_native as core  # noqa: E402

FPS = 120.0
SEED = 1998

# ----------------------------------------------------------------------------------------------
# The adult. BVH model space: metres, Y up, the character faces +Z, its left is +X.
# name, parent, offset in the parent's frame (rest rotations are identity).
JOINTS = [
    ("hip", None, (0.0, 0.98, 0.0)),
    ("abdomen", "hip", (0.0, 0.08, -0.01)),
    ("chest", "abdomen", (0.0, 0.18, 0.0)),
    ("neck", "chest", (0.0, 0.22, -0.01)),
    ("head", "neck", (0.0, 0.08, 0.02)),
    ("leftEye", "head", (0.032, 0.085, 0.085)),
    ("rightEye", "head", (-0.032, 0.085, 0.085)),
    ("lCollar", "chest", (0.03, 0.19, 0.0)),
    ("lShldr", "lCollar", (0.15, 0.0, 0.0)),
    ("lForeArm", "lShldr", (0.29, 0.0, 0.0)),
    ("lHand", "lForeArm", (0.26, 0.0, 0.0)),
    ("rCollar", "chest", (-0.03, 0.19, 0.0)),
    ("rShldr", "rCollar", (-0.15, 0.0, 0.0)),
    ("rForeArm", "rShldr", (-0.29, 0.0, 0.0)),
    ("rHand", "rForeArm", (-0.26, 0.0, 0.0)),
    ("lThigh", "hip", (0.09, -0.06, 0.0)),
    ("lShin", "lThigh", (0.0, -0.44, 0.0)),
    ("lFoot", "lShin", (0.0, -0.42, 0.0)),
    ("rThigh", "hip", (-0.09, -0.06, 0.0)),
    ("rShin", "rThigh", (0.0, -0.44, 0.0)),
    ("rFoot", "rShin", (0.0, -0.42, 0.0)),
]
END_SITES = {"head": (0.0, 0.21, 0.0), "leftEye": (0.0, 0.0, 0.02), "rightEye": (0.0, 0.0, 0.02),
             "lHand": (0.18, 0.0, 0.0), "rHand": (-0.18, 0.0, 0.0),
             "lFoot": (0.0, -0.06, 0.15), "rFoot": (0.0, -0.06, 0.15)}
NAMES = [j[0] for j in JOINTS]
PARENTS = [-1 if p is None else NAMES.index(p) for _, p, _ in JOINTS]
OFFSETS = np.array([o for _, _, o in JOINTS], dtype=float)
J = NAMES.index

# ----------------------------------------------------------------------------------------------
# Task geometry, BVH model space (metres).
TABLE_TOP_Y = 0.75
TABLE_CENTER = np.array([0.0, TABLE_TOP_Y / 2, 0.57])   # the table's box
TABLE_SIZE = np.array([1.2, TABLE_TOP_Y, 0.70])         # near edge 0.22 m in front of the feet
MUG_SIZE = np.array([0.085, 0.11, 0.085])               # diameter, height
MUG_CENTER = np.array([-0.12, TABLE_TOP_Y + MUG_SIZE[1] / 2, 0.45])
# The hand takes the handle (on the mug's right, -X) from behind: the wrist sits 2 cm right of,
# 2.5 cm above and 7.5 cm behind the handle's middle.
HANDLE_CENTER = MUG_CENTER + np.array([-MUG_SIZE[0] / 2 - 0.02, 0.005, 0.0])
GRASP_WRIST = HANDLE_CENTER + np.array([-0.02, 0.025, -0.075])
MUG_FROM_WRIST = MUG_CENTER - GRASP_WRIST               # world offset while the hand keeps its grip
# The palm lands on the table top in front of the body, left of the mug.
PALM_SITE = np.array([-0.04, TABLE_TOP_Y, 0.34])
TOUCH_WRIST = PALM_SITE + np.array([-0.01, 0.035, -0.075])
# The mug goes back down nearer the body's middle, its grasp point 3 cm behind the palm spot.
PUTDOWN_WRIST = np.array([PALM_SITE[0], GRASP_WRIST[1], PALM_SITE[2] - 0.03])
# Drinking (head frame; the head joint is the base of the skull, the lips ~10 cm in front of it):
# the mug's centre 4.5 cm in front of and 3 cm below the lips, turned 90 deg about its axis (the
# handle to the front), then rolled 40 deg to the right and tipped 40 deg toward the face (chosen
# so the wrist stays in its range: ~60 deg flexion, ~33 deg ulnar deviation); the hand keeps its
# grip, so the wrist (MOUTH_WRIST_HEAD, below) sits in front of and to the right of the mouth.
LIPS_HEAD = np.array([0.0, 0.015, 0.10])
MUG_AT_MOUTH_HEAD = LIPS_HEAD + np.array([0.0, -0.03, 0.045])
MUG_TURN_AT_MOUTH, MUG_ROLL_AT_MOUTH, MUG_TIP_AT_MOUTH = np.radians(90.0), np.radians(40.0), np.radians(40.0)
MOUTH_EPSILON = 0.13
TABLE_EPSILON = 0.12
HANDLE_EPSILON = 0.06

# ----------------------------------------------------------------------------------------------
# Timing (seconds). Each movement is one minimum-jerk segment.
DRINK = dict(duration=7.2, glance=(0.20, 0.75), reach=(0.80, 1.70), grasp_hold=(1.70, 2.00),
             lift=(2.00, 3.00), drink=(3.00, 4.10), lower=(4.10, 5.00), release_hold=(5.00, 5.40),
             back=(5.40, 6.40))
TOUCH = dict(duration=4.6, glance=(0.20, 0.75), reach=(0.80, 1.70), hold=(1.70, 2.90), back=(2.90, 3.90))


def min_jerk(t, t0, t1):
    """0 -> 1 over [t0, t1] with the minimum-jerk profile 10s^3 - 15s^4 + 6s^5."""
    s = np.clip((np.asarray(t, dtype=float) - t0) / (t1 - t0), 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s * s)


def frame_of(t):
    return int(round(t * FPS))


# ----------------------------------------------------------------------------------------------
# Rotation helpers (matrices, vectorised over leading axes).
def axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=float)
    angle = np.asarray(angle, dtype=float)
    axis = np.broadcast_to(axis, angle.shape + (3,)) if axis.ndim == 1 else axis
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    C = 1 - c
    return np.stack([np.stack([c + x * x * C, x * y * C - z * s, x * z * C + y * s], -1),
                     np.stack([y * x * C + z * s, c + y * y * C, y * z * C - x * s], -1),
                     np.stack([z * x * C - y * s, z * y * C + x * s, c + z * z * C], -1)], -2)


def rot_x(a):
    return axis_angle([1.0, 0, 0], a)


def rot_y(a):
    return axis_angle([0, 1.0, 0], a)


def rot_z(a):
    return axis_angle([0, 0, 1.0], a)


def rotvec(v):
    """Rotation matrices from rotation vectors (..., 3)."""
    angle = np.linalg.norm(v, axis=-1)
    safe = np.where(angle > 1e-12, angle, 1.0)
    axis = np.where(angle[..., None] > 1e-12, v / safe[..., None], [1.0, 0.0, 0.0])
    return axis_angle(axis, angle)


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def frame_from(a_world, h_world, a_rest, h_rest):
    """The rotation taking the rest axes (a_rest, h_rest) to (a_world, h_world); a, h orthonormal."""
    Wm = np.stack([a_world, h_world, np.cross(a_world, h_world)], -1)
    Rm = np.stack([a_rest, h_rest, np.cross(a_rest, h_rest)], -1)
    return Wm @ np.swapaxes(np.broadcast_to(Rm, Wm.shape), -1, -2)


def quat_from_matrix(R):
    """(..., 3, 3) -> (..., 4) w, x, y, z, w >= 0."""
    m = R
    t = np.trace(m, axis1=-2, axis2=-1)
    q = np.empty(m.shape[:-2] + (4,))
    cands = np.stack([t, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    k = np.argmax(cands, -1)
    # Shepperd's method, branch per element.
    s0 = np.sqrt(np.maximum(1 + t, 1e-300)) * 2
    s1 = np.sqrt(np.maximum(1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2], 1e-300)) * 2
    s2 = np.sqrt(np.maximum(1 + m[..., 1, 1] - m[..., 0, 0] - m[..., 2, 2], 1e-300)) * 2
    s3 = np.sqrt(np.maximum(1 + m[..., 2, 2] - m[..., 0, 0] - m[..., 1, 1], 1e-300)) * 2
    q0 = np.stack([s0 / 4, (m[..., 2, 1] - m[..., 1, 2]) / s0, (m[..., 0, 2] - m[..., 2, 0]) / s0,
                   (m[..., 1, 0] - m[..., 0, 1]) / s0], -1)
    q1 = np.stack([(m[..., 2, 1] - m[..., 1, 2]) / s1, s1 / 4, (m[..., 0, 1] + m[..., 1, 0]) / s1,
                   (m[..., 0, 2] + m[..., 2, 0]) / s1], -1)
    q2 = np.stack([(m[..., 0, 2] - m[..., 2, 0]) / s2, (m[..., 0, 1] + m[..., 1, 0]) / s2, s2 / 4,
                   (m[..., 1, 2] + m[..., 2, 1]) / s2], -1)
    q3 = np.stack([(m[..., 1, 0] - m[..., 0, 1]) / s3, (m[..., 0, 2] + m[..., 2, 0]) / s3,
                   (m[..., 1, 2] + m[..., 2, 1]) / s3, s3 / 4], -1)
    q = np.select([k[..., None] == 0, k[..., None] == 1, k[..., None] == 2], [q0, q1, q2], q3)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def slerp_rot(Ra, Rb, w):
    """Rotation a fraction w of the way from Ra to Rb (w broadcast over frames)."""
    D = np.swapaxes(Ra, -1, -2) @ Rb
    q = quat_from_matrix(D)
    axis = q[..., 1:]
    n = np.linalg.norm(axis, axis=-1, keepdims=True)
    # atan2, not arccos(w): arccos near 1 turns rounding noise into visible, run-dependent digits
    angle = 2 * np.arctan2(n[..., 0], q[..., 0])
    axis = np.where(n > 1e-12, axis / np.maximum(n, 1e-12), [1.0, 0, 0])
    return Ra @ rotvec(axis * (np.asarray(w) * angle)[..., None])


# ----------------------------------------------------------------------------------------------
def skeleton():
    end_sites = np.array([END_SITES.get(n, (0.0, 0.0, 0.0)) for n in NAMES], dtype=float)
    return core.Skeleton(NAMES, PARENTS, OFFSETS, np.tile([1.0, 0, 0, 0], (len(NAMES), 1)), end_sites,
                         [n in END_SITES for n in NAMES])


def fk(local, root):
    """Numpy FK: local rotations (F, J, 3, 3), root translation delta (F, 3) -> world (F,J,3), (F,J,3,3)."""
    F = local.shape[0]
    pos = np.zeros((F, len(NAMES), 3))
    rot = np.zeros((F, len(NAMES), 3, 3))
    for j, p in enumerate(PARENTS):
        if p < 0:
            pos[:, j] = OFFSETS[j] + root
            rot[:, j] = local[:, j]
        else:
            pos[:, j] = pos[:, p] + np.einsum("fab,b->fa", rot[:, p], OFFSETS[j])
            rot[:, j] = rot[:, p] @ local[:, j]
    return pos, rot


def two_bone(shoulder, target, a, b, pole):
    """Elbow/knee position and the two bone directions reaching `target` (all (F, 3)).

    The middle joint bends toward `pole` (a world direction). Distances past the chain's reach
    are clamped (the tests check the targets are met, so clamping never hides a miss)."""
    d_vec = target - shoulder
    d = np.linalg.norm(d_vec, axis=-1)
    u = d_vec / d[:, None]
    d = np.clip(d, abs(a - b) + 1e-4, a + b - 1e-4)
    w = pole - np.sum(pole * u, -1, keepdims=True) * u
    w = unit(w)
    cos_a = (a * a + d * d - b * b) / (2 * a * d)
    sin_a = np.sqrt(np.maximum(0.0, 1 - cos_a ** 2))
    elbow = shoulder + a * (cos_a[:, None] * u + sin_a[:, None] * w)
    du = unit(elbow - shoulder)
    df = unit(shoulder + d[:, None] * u - elbow)
    hinge = unit(np.cross(w, u))  # rotating du about +hinge by the bend angle gives df
    bend = np.arctan2(np.linalg.norm(np.cross(du, df), axis=-1), np.sum(du * df, -1))
    return du, df, hinge, bend


def solve_limb(local, root, upper, middle, end_joint, target, pole, a_rest, h_rest, hand_world=None,
               thumb_rest=(0.0, 0.0, 1.0), flex_only=False):
    """Analytic two-bone IK on one limb in place: `upper` (ball), `middle` (hinge about h_rest) so
    the end joint reaches `target`; with `hand_world` (the end joint's world rotation) the forearm
    also twists so the wrist only flexes and deviates: the forearm's thumb-side axis (thumb_rest:
    +Z in the T pose, palms down) turns to the hand's, which stays well defined however far the
    wrist bends up or down. flex_only keeps the hand's finger direction but turns it about that
    direction so the wrist bends (almost) only in flexion/extension, whose range is large, rather
    than sideways: hand_world's thumb then only picks which way round."""
    pos, rot = fk(local, root)
    a = np.linalg.norm(OFFSETS[middle])
    b = np.linalg.norm(OFFSETS[end_joint])
    du, df, hinge, bend = two_bone(pos[:, upper], target, a, b, pole)
    R_upper = frame_from(du, hinge, a_rest, h_rest)
    local[:, upper] = np.swapaxes(rot[:, PARENTS[upper]], -1, -2) @ R_upper
    R_mid = axis_angle(h_rest, bend)
    if hand_world is not None and flex_only:
        fingers = np.einsum("fab,b->fa", np.broadcast_to(hand_world, R_mid.shape), a_rest)
        hint = np.einsum("fab,b->fa", np.broadcast_to(hand_world, R_mid.shape), np.asarray(thumb_rest))
        # Remove from the thumb hint (made square to the fingers) its part along the forearm's
        # line: what is left is the flexion axis, so the wrist bends without deviating. The
        # removal fades out toward a straight wrist, where that line says nothing.
        thumb = unit(hint - np.sum(hint * fingers, -1, keepdims=True) * fingers)
        line = df - np.sum(df * fingers, -1, keepdims=True) * fingers
        bent = np.linalg.norm(line, axis=-1, keepdims=True)
        line = line / np.maximum(bent, 1e-9)
        alpha = 0.6 * np.minimum(1.0, bent / 0.5) ** 2
        thumb = unit(thumb - alpha * np.sum(thumb * line, -1, keepdims=True) * line)
        hand_world = frame_from(fingers, thumb, a_rest, np.asarray(thumb_rest))
    if hand_world is not None:
        thumb_rest = np.asarray(thumb_rest)
        now = np.einsum("fab,b->fa", R_upper @ R_mid, thumb_rest)
        want = np.einsum("fab,b->fa", np.broadcast_to(hand_world, R_mid.shape), thumb_rest)
        want = unit(want - np.sum(want * df, -1, keepdims=True) * df)
        twist = np.arctan2(np.sum(np.cross(now, want) * df, -1), np.sum(now * want, -1))
        R_mid = R_mid @ axis_angle(a_rest, twist)
    local[:, middle] = R_mid
    if hand_world is not None:
        local[:, end_joint] = np.swapaxes(R_upper @ R_mid, -1, -2) @ hand_world


def hand_frame(fingers, palm, a_rest=np.array([-1.0, 0, 0]), h_rest=np.array([0, 1.0, 0])):
    """World rotation of a hand (right by default: fingers -X, palm -Y at rest) whose fingers
    point along `fingers` and palm faces `palm`."""
    fingers, palm = np.asarray(fingers, dtype=float), np.asarray(palm, dtype=float)
    f = unit(fingers)
    p = unit(palm - np.sum(palm * f, -1, keepdims=True) * f)
    return frame_from(f, -p, a_rest, h_rest)


def look_rotation(forward, roll=0.0):
    """World rotation turning +Z to `forward` with no roll about it (plus `roll` rad), (F, 3)."""
    f = unit(forward)
    yaw = np.arctan2(f[:, 0], f[:, 2])
    pitch = -np.arcsin(np.clip(f[:, 1], -1, 1))
    return rot_y(yaw) @ rot_x(pitch) @ rot_z(np.broadcast_to(roll, yaw.shape))


class Path:
    """A wrist path made of minimum-jerk segments between points (world or head-relative)."""

    def __init__(self, t):
        self.t = t
        self.segments = []  # (t0, t1, start (F,3) or (3,), end, lift metres)

    def move(self, t0, t1, start, end, lift=0.0):
        self.segments.append((t0, t1, start, end, lift))

    def evaluate(self, start):
        out = np.broadcast_to(start, (len(self.t), 3)).copy()
        for t0, t1, a, b, lift in self.segments:
            s = min_jerk(self.t, t0, t1)[:, None]
            a = np.broadcast_to(a, out.shape)
            b = np.broadcast_to(b, out.shape)
            inside = (self.t >= t0)[:, None]
            seg = a + (b - a) * s
            seg[:, 1] += lift * np.sin(np.pi * s[:, 0])
            out = np.where(inside, seg, out)
        return out


def blend(t, keys):
    """Piecewise minimum-jerk blend of a scalar through keys [(t0, t1, value_after)], from 0."""
    v = np.zeros_like(t)
    prev = 0.0
    for t0, t1, value in keys:
        v = v + (value - prev) * min_jerk(t, t0, t1)
        prev = value
    return v


# ----------------------------------------------------------------------------------------------
def body(t, lean, gaze_target, gaze_weight, seed_phase=0.0):
    """Spine, root and legs for a lean profile (0..1), and the head looking at gaze_target
    (F, 3) with weight gaze_weight (0 = straight ahead). Returns local rotations and root."""
    F = len(t)
    deg = np.pi / 180
    local = np.tile(np.eye(3), (F, len(NAMES), 1, 1))
    # Quiet standing: slow sway of the weight and breathing in the chest.
    sway = 0.004 * np.sin(2 * np.pi * 0.23 * t + seed_phase)
    breath = 0.6 * deg * np.sin(2 * np.pi * 0.28 * t + 1.3 + seed_phase)
    root = np.zeros((F, 3))
    root[:, 0] = sway
    root[:, 1] = -0.008 - 0.035 * lean          # knees soften as the trunk bends
    root[:, 2] = -0.05 * lean                   # hips go back to balance the lean
    pelvis = 12 * deg * lean
    local[:, J("hip")] = rot_x(pelvis) @ rot_z(-0.004 * np.sin(2 * np.pi * 0.23 * t + seed_phase))
    local[:, J("abdomen")] = rot_x(14 * deg * lean + 0.3 * breath) @ rot_y(3 * deg * lean)
    local[:, J("chest")] = rot_x(12 * deg * lean + breath) @ rot_y(3 * deg * lean)
    # The reaching side's collar comes forward and down a little with the reach.
    local[:, J("rCollar")] = rot_y(10 * deg * lean) @ rot_z(4 * deg * lean)
    # Legs: ankles stay where they are at rest, the knees point forward.
    rest_pos, _ = fk(np.tile(np.eye(3), (1, len(NAMES), 1, 1)), np.zeros((1, 3)))
    for side in "lr":
        thigh, shin, foot = J(side + "Thigh"), J(side + "Shin"), J(side + "Foot")
        ankle = np.broadcast_to(rest_pos[0, foot], (F, 3))
        solve_limb(local, root, thigh, shin, foot, ankle, np.array([0.0, 0.0, 1.0]),
                   np.array([0.0, -1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
        pos, rot = fk(local, root)
        local[:, foot] = np.swapaxes(rot[:, shin], -1, -2)  # foot flat on the floor
    # Head: look at gaze_target; the neck takes 40 % of the turn.
    pos, rot = fk(local, root)
    chest_w = rot[:, J("chest")]
    ahead = np.einsum("fab,b->fa", chest_w, [0.0, -0.05, 1.0])  # relaxed: 3 deg down from the chest's forward
    # The line of sight starts at the eyes' midpoint, eye_up above and ahead of the head joint in
    # the head's frame, and runs along the head's +Z. With no roll, the sight line passes the
    # target when the target is eye_up from the head joint's forward axis, on the up side: solve
    # the pitch for that in closed form; only the head joint itself still moves with the neck's
    # share of the turn, so a few plain iterations converge.
    eye_up = OFFSETS[J("leftEye"), 1]
    for _ in range(6):
        pos, rot = fk(local, root)
        p = gaze_target - pos[:, J("head")]
        r = np.hypot(p[:, 0], p[:, 2])
        rho = np.hypot(r, p[:, 1])
        elevation = np.arctan2(p[:, 1], r) - np.arcsin(np.clip(eye_up / rho, -1, 1))
        yaw = np.arctan2(p[:, 0], p[:, 2])
        to_target = np.stack([np.cos(elevation) * np.sin(yaw), np.sin(elevation), np.cos(elevation) * np.cos(yaw)], -1)
        direction = unit((1 - gaze_weight)[:, None] * unit(ahead) + gaze_weight[:, None] * to_target)
        head_w = look_rotation(direction)
        neck_w = slerp_rot(chest_w, head_w, 0.4)
        local[:, J("neck")] = np.swapaxes(chest_w, -1, -2) @ neck_w
        local[:, J("head")] = np.swapaxes(neck_w, -1, -2) @ head_w
    return local, root


def left_arm_hang(local, root, t):
    """The free arm hangs relaxed under its shoulder, swinging a little with the body."""
    pos, rot = fk(local, root)
    sh = pos[:, J("lShldr")]
    target = sh + np.array([0.04, -0.53, 0.03]) + 0.01 * np.sin(2 * np.pi * 0.23 * t + 0.5)[:, None] * [0, 0, 1]
    chest_w = rot[:, J("chest")]
    # Left hand: rest axis +X (fingers), palm -Y; elbow hinge -Y (flexion brings the forearm forward).
    hand_w = hand_frame([0.0, -1.0, 0.1], [-1.0, 0.0, 0.0], a_rest=np.array([1.0, 0, 0]))
    solve_limb(local, root, J("lShldr"), J("lForeArm"), J("lHand"), target,
               np.einsum("fab,b->fa", chest_w, [0.3, 0.0, -1.0]), np.array([1.0, 0, 0]), np.array([0, -1.0, 0]),
               hand_world=hand_w)


def right_arm(local, root, target, pole, hand_w):
    solve_limb(local, root, J("rShldr"), J("rForeArm"), J("rHand"), target, pole,
               np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]), hand_world=hand_w, flex_only=True)


# Right-hand key orientations, world (BVH axes): fingers direction, palm normal.
HAND_HANG = hand_frame([0.0, -1.0, 0.1], [1.0, 0.0, 0.0])       # relaxed at the side, palm in
HAND_HANDLE = hand_frame([0.2, -0.55, 1.0], [1.0, 0.1, 0.0])     # fingers through the handle, palm left
# The mug's rotation at the mouth in the head frame, the wrist there and the hand's rotation
# (head frame; times the head's world rotation when used).
MUG_AT_MOUTH_ROT = rot_x(-MUG_TIP_AT_MOUTH) @ rot_z(MUG_ROLL_AT_MOUTH) @ rot_y(MUG_TURN_AT_MOUTH)
MOUTH_WRIST_HEAD = MUG_AT_MOUTH_HEAD + MUG_AT_MOUTH_ROT @ (GRASP_WRIST - MUG_CENTER)
HAND_FLAT = hand_frame([0.1, -0.05, 1.0], [0.0, -1.0, 0.0])     # palm flat on the table
HAND_FORWARD = hand_frame([0.0, -0.2, 1.0], [0.3, -1.0, 0.0])   # the plain forward reach


# Where the right wrist hangs relative to its shoulder when relaxed (world offset, metres).
REST_WRIST_FROM_SHOULDER = np.array([-0.03, -0.54, 0.03])


def add_noise(local, root, rng, sigma_m=0.00105):
    """Small random rotations on every joint and a root jitter: joint positions move by about
    sigma_m per axis. Each joint's angle noise is scaled by its bone length so no joint jitters
    more than the others."""
    F = local.shape[0]
    noisy = local.copy()
    for j in range(len(NAMES)):
        children = [k for k, p in enumerate(PARENTS) if p == j and not NAMES[k].endswith("Eye")]
        if not children:
            continue
        length = max(np.linalg.norm(OFFSETS[k]) for k in children)
        # Spine joints carry the whole upper body: keep their share small.
        scale = 0.12 if NAMES[j] in ("hip", "abdomen", "chest") else 0.2
        noisy[:, j] = local[:, j] @ rotvec(rng.normal(scale=scale * sigma_m / length, size=(F, 3)))
    return noisy, root + rng.normal(scale=0.7 * sigma_m, size=root.shape)


def to_motion(local, root):
    F = local.shape[0]
    q = quat_from_matrix(local)
    trans = np.zeros((F, len(NAMES), 3))
    trans[:, 0] = root
    return core.Motion(np.ascontiguousarray(q), trans, FPS)


# ----------------------------------------------------------------------------------------------
def make_drink(rng):
    T = DRINK
    t = np.arange(int(round(T["duration"] * FPS))) / FPS
    F = len(t)
    lean = blend(t, [(T["reach"][0] - 0.05, T["reach"][1], 1.0), (T["lift"][0], T["lift"][1], 0.1),
                     (T["lower"][0], T["lower"][1], 1.0), (T["back"][0], T["back"][1], 0.0)])
    # Gaze: at the mug from the glance until the mug leaves the table, ahead while drinking, at
    # the put-down spot while lowering, then ahead.
    mug_pos = np.broadcast_to(MUG_CENTER, (F, 3)).copy()
    down_mug = PUTDOWN_WRIST + MUG_FROM_WRIST
    gaze_target = np.where((t < T["drink"][0])[:, None], mug_pos, down_mug)  # switched while looking ahead
    gaze_w = blend(t, [(T["glance"][0], T["glance"][1], 1.0), (T["lift"][0] + 0.1, T["lift"][0] + 0.6, 0.0),
                       (T["lower"][0], T["lower"][0] + 0.6, 1.0), (T["back"][0], T["back"][0] + 0.6, 0.0)])
    local, root = body(t, lean, gaze_target, gaze_w)
    # Head tips back a little while drinking (on top of the look), before the hold begins.
    tip = blend(t, [(T["lift"][0] + 0.5, T["drink"][0], 1.0), (T["drink"][1], T["drink"][1] + 0.5, 0.0)])
    local[:, J("head")] = local[:, J("head")] @ rot_x(-7 * np.pi / 180 * tip)
    local[:, J("neck")] = local[:, J("neck")] @ rot_x(-4 * np.pi / 180 * tip)
    left_arm_hang(local, root, t)

    pos, rot = fk(local, root)
    shoulder = pos[:, J("rShldr")]
    hang = shoulder + REST_WRIST_FROM_SHOULDER
    mouth = pos[:, J("head")] + np.einsum("fab,b->fa", rot[:, J("head")], MOUTH_WRIST_HEAD)
    path = Path(t)
    path.move(*T["reach"], hang, GRASP_WRIST, lift=0.08)
    path.move(T["lift"][0], T["lift"][1], GRASP_WRIST, mouth, lift=0.04)
    # During the drink the wrist rides with the head (it holds the mug to the mouth).
    path.segments.append((T["drink"][0], T["drink"][1], mouth, mouth, 0.0))
    path.move(T["lower"][0], T["lower"][1], mouth, PUTDOWN_WRIST, lift=0.03)
    path.move(T["back"][0], T["back"][1], PUTDOWN_WRIST, hang, lift=0.06)
    target = path.evaluate(hang)

    # Hand orientation, first pass: hanging (palm in, fingers down) -> holding the handle (palm
    # left, fingers forward and down) -> back, the wrist bending mostly in flexion.
    w_grasp = blend(t, [(T["reach"][0], T["reach"][1], 1.0), (T["back"][0], T["back"][1], 0.0)])
    w_mouth = blend(t, [(T["lift"][0], T["lift"][1], 1.0), (T["lower"][0], T["lower"][1], 0.0)])
    pole = unit((1 - w_grasp)[:, None] * [-0.4, -0.2, -1.0] + w_grasp[:, None] *
                ((1 - w_mouth)[:, None] * [-0.8, -0.5, -0.2] + w_mouth[:, None] * [-0.5, -1.0, 0.0]))
    right_arm(local, root, target, pole, slerp_rot(HAND_HANG, HAND_HANDLE, w_grasp))
    # Second pass, while the hand holds the mug: the hand keeps the rotation it took the handle
    # with, so the mug stays upright, except that it tips the mug to the lips (MUG_AT_MOUTH_ROT in
    # the head's frame) while drinking; after the put-down it eases back to the free hand's.
    pos, rot = fk(local, root)
    free = rot[:, J("rHand")]
    held = free[frame_of(T["reach"][1])]
    tip = blend(t, [(T["lift"][0] + 0.3, T["lift"][1], 1.0), (T["lower"][0], T["lower"][1] - 0.3, 0.0)])
    carry = slerp_rot(np.broadcast_to(held, (F, 3, 3)), rot[:, J("head")] @ MUG_AT_MOUTH_ROT @ held, tip)
    after = min_jerk(t, T["release_hold"][1], T["back"][1])
    hand = np.where((t <= T["reach"][1])[:, None, None], free,
                    np.where((t <= T["release_hold"][1])[:, None, None], carry, slerp_rot(carry, free, after)))
    solve_limb(local, root, J("rShldr"), J("rForeArm"), J("rHand"), target, pole,
               np.array([-1.0, 0, 0]), np.array([0, 1.0, 0]), hand_world=hand)
    truth = dict(frames=F, grasp=frame_of(T["reach"][1]), grasp_hold=(frame_of(T["grasp_hold"][0]),
                 frame_of(T["grasp_hold"][1])), mouth_hold=(frame_of(T["drink"][0]), frame_of(T["drink"][1])),
                 put_down=frame_of(T["lower"][1]), release_hold=(frame_of(T["release_hold"][0]),
                 frame_of(T["release_hold"][1])), glance=frame_of(T["glance"][1]),
                 look_down=frame_of(T["lower"][0] + 0.6))
    noisy, root_n = add_noise(local, root, rng)
    return to_motion(noisy, root_n), to_motion(local, root), truth


def make_touch(rng):
    T = TOUCH
    t = np.arange(int(round(T["duration"] * FPS))) / FPS
    F = len(t)
    lean = blend(t, [(T["reach"][0] - 0.05, T["reach"][1], 1.0), (T["back"][0], T["back"][1], 0.0)])
    gaze_target = np.broadcast_to(PALM_SITE, (F, 3))
    gaze_w = blend(t, [(T["glance"][0], T["glance"][1], 1.0), (T["back"][0], T["back"][0] + 0.6, 0.0)])
    local, root = body(t, lean, gaze_target, gaze_w, seed_phase=0.7)
    left_arm_hang(local, root, t)
    pos, rot = fk(local, root)
    hang = pos[:, J("rShldr")] + REST_WRIST_FROM_SHOULDER
    path = Path(t)
    path.move(*T["reach"], hang, TOUCH_WRIST, lift=0.08)
    path.move(*T["back"], TOUCH_WRIST, hang, lift=0.06)
    target = path.evaluate(hang)
    w = blend(t, [(T["reach"][0], T["reach"][1], 1.0), (T["back"][0], T["back"][1], 0.0)])
    hand = slerp_rot(HAND_HANG, HAND_FLAT, w)
    pole = unit((1 - w)[:, None] * [-0.4, -0.2, -1.0] + w[:, None] * [-0.9, -0.3, -0.2])
    right_arm(local, root, target, pole, hand)
    truth = dict(frames=F, touch=frame_of(T["reach"][1]), hold=(frame_of(T["hold"][0]), frame_of(T["hold"][1])),
                 glance=frame_of(T["glance"][1]))
    noisy, root_n = add_noise(local, root, rng)
    return to_motion(noisy, root_n), to_motion(local, root), truth


# ----------------------------------------------------------------------------------------------
def to_blender(v):
    """BVH model space (Y up, faces +Z) -> Blender world (Z up, faces -Y): (x, y, z) -> (x, -z, y)."""
    v = np.asarray(v, dtype=float)
    return np.array([v[0], -v[2], v[1]])


def tags_doc():
    """docs/spec.md §6 tags JSON of the scene (Blender world, metres)."""
    def r(v):
        return [round(float(x), 4) for x in v]
    table_size = np.array([TABLE_SIZE[0], TABLE_SIZE[2], TABLE_SIZE[1]])
    mug_size = np.array([MUG_SIZE[0], MUG_SIZE[2], MUG_SIZE[1]])
    return {"units": "m", "tags": [
        {"name": "table_top", "type": "FIXED", "location": r(to_blender(PALM_SITE)),
         "figure_size": r(table_size), "figure_center": r(to_blender(TABLE_CENTER)), "epsilon": TABLE_EPSILON},
        {"name": "mug_handle", "type": "MOBILE", "status": "FREE", "location": r(to_blender(GRASP_WRIST)),
         "figure_size": r(mug_size), "figure_center": r(to_blender(MUG_CENTER)), "epsilon": HANDLE_EPSILON},
        {"name": "mouth", "type": "SELF", "bone": "head", "offset": r(to_blender(MOUTH_WRIST_HEAD)),
         "epsilon": MOUTH_EPSILON},
    ]}


CHANNELS_ROOT = ["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"]


def write(path, skel, motion):
    channels = [CHANNELS_ROOT] + [["Zrotation", "Xrotation", "Yrotation"]] * (skel.num_joints - 1)
    core.write_bvh(path, skel, motion, channels, metres_per_unit=0.01, z_up=False)


def build_example_reach(duration_s=3.2, seed=14):
    """The first demo's plain forward reach (kept for tools/demo.sh)."""
    t = np.arange(int(duration_s * FPS)) / FPS
    F = len(t)
    s = min_jerk(t, 0.5, 1.3) - min_jerk(t, 1.9, 2.7)
    local, root = body(t, 0.5 * s, np.zeros((F, 3)), np.zeros(F))
    left_arm_hang(local, root, t)
    pos, _ = fk(local, root)
    hang = pos[:, J("rShldr")] + REST_WRIST_FROM_SHOULDER
    reach = pos[:, J("rShldr")] + np.array([0.0, -0.15, 0.5])
    target = hang + (reach - hang) * s[:, None]
    right_arm(local, root, target, np.array([-0.6, -0.8, -0.2]), slerp_rot(HAND_HANG, HAND_FORWARD, s))
    noisy, root_n = add_noise(local, root, np.random.default_rng(seed))
    return to_motion(noisy, root_n)


def generate(out_dir, seed=SEED):
    """Writes every asset into out_dir; returns a dict of paths and ground truth."""
    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(seed)
    skel = skeleton()
    drink, drink_clean, drink_truth = make_drink(rng)
    touch, touch_clean, touch_truth = make_touch(rng)
    paths = {"drink": os.path.join(out_dir, "adult_drink_from_mug.bvh"),
             "touch": os.path.join(out_dir, "adult_touch_table.bvh"),
             "tags": os.path.join(out_dir, "demo_tags.json"),
             "example": os.path.join(out_dir, "example_reach.bvh")}
    write(paths["drink"], skel, drink)
    write(paths["touch"], skel, touch)
    write(paths["example"], skel, build_example_reach())
    doc = tags_doc()
    with open(paths["tags"] + ".tmp", "w", encoding="utf-8") as f:  # one tag a line
        f.write('{"units": "m", "tags": [\n  ' + ",\n  ".join(json.dumps(t) for t in doc["tags"]) + "\n]}\n")
    os.replace(paths["tags"] + ".tmp", paths["tags"])
    paths["truth"] = os.path.join(out_dir, "demo_truth.json")
    with open(paths["truth"] + ".tmp", "w", encoding="utf-8") as f:
        json.dump({"fps": FPS, "note": "ground-truth frames (0-based) of the generated clips",
                   "adult_drink_from_mug.bvh": drink_truth, "adult_touch_table.bvh": touch_truth}, f, indent=2)
        f.write("\n")
    os.replace(paths["truth"] + ".tmp", paths["truth"])
    return {"paths": paths, "drink": drink_truth, "touch": touch_truth, "skeleton": skel,
            "clean": {"drink": drink_clean, "touch": touch_clean}}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", default=os.path.join(REPO, "assets"))
    parser.add_argument("--seed", type=int, default=SEED)
    args = parser.parse_args()
    out = generate(args.out_dir, args.seed)
    for key in ("drink", "touch"):
        print(f"wrote {out['paths'][key]}: {out[key]['frames']} frames @ {FPS:g} fps; truth {out[key]}")
    print(f"wrote {out['paths']['tags']}, {out['paths']['truth']} and {out['paths']['example']}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Synthetic whole-body walking clips (BVH) with ground truth, for testing the planted-feet stage.

`make_gait(kind, seed, fps)` returns (bvh_text, truth) for one of five kinds:

* walk   - straight walking whose speed changes between 0.8 and 1.6 m/s, step lengths varied;
* turn   - walking with 2-4 turns of 30-120 deg over 2-4 steps each (curved path, left and right);
* stop   - walk, stop, stand 0.5-1.5 s shifting the weight, maybe a step back, walk again, stop;
* side   - side steps left and right with a few forward steps between;
* stairs - flat floor, a flight of 4-8 steps up (rise 12-20 cm, tread 25-32 cm), a landing, a
           flight down, flat floor.

Every clip starts and ends standing. The seed varies the body (1.5-1.95 m, proportions a few %),
speeds, timing, turn angles, stair sizes, arm swing, units (odd seeds centimetres, even seeds
metres) and the naming (seed % 3: CMU 3dsMax-friendly, CMU MotionBuilder-friendly, CMU
DAZ-friendly, laid out as the real CMU files in ../shared/data/bvh and assimp's 01_01.bvh).
The BVH is Y up, the character starts facing about +Z, the floor is y = 0.

The motion is built from a footstep plan: per stance heel strike (toe 10-20 deg up, pivot about
the heel sole point) -> foot flat -> heel off -> toe off (foot 25-40 deg down, pivot about the
ball with the toe bone bending so the toe stays flat) -> minimum-jerk swing that clears the
ground and stair nosings; the pelvis follows the support (sway, bob, heading); analytic two-bone
leg IK (hip-ankle distance <= 0.98 of the leg, the pelvis lowered where needed); spine and head
counter-rotation, arms swinging against the legs; low-pass rotation noise on every joint and a
few seeded stance slips (recorded in the truth).

Truth contacts are 0-based inclusive frame intervals of the core's sole points
(native/include/mimic/abstraction/foot_contacts.h): heel = ankle dropped in the rest pose to the sole height,
toe = toe joint dropped likewise, sole height = lowest rest height of toe joint and toe tip.
`check(bvh_text, truth)` reads the BVH back (own reader + FK) and verifies the truth.

Seeds 1-20 are for development; seeds >= 100 are reserved for tests (tests read only those).

    /usr/bin/python3 tools/gait_clips.py OUT_DIR --kinds walk,turn,stop,side,stairs --seeds 1-3 [--fps 120]
"""

import argparse
import json
import math
import os
import sys

import numpy as np

KINDS = ("walk", "turn", "stop", "side", "stairs")
NAMINGS = ("cmu_3dsmax", "cmu_motionbuilder", "cmu_daz")
LEG_REACH = 0.98          # hip-ankle distance at most this fraction of thigh + shin
PRESWING_REACH = 0.945    # ... and at most this from heel-off into mid-swing (the knee flexes before toe-off)
LANDING_REACH = 0.965     # ... and at most this at touchdown (the knee does not snap straight)
MAX_STEP_DEG_120 = 4.7    # the generator slows a clip down until no joint turns more than this per frame
SWING_MARGIN_S = 0.05     # swing frames this close to lift-off / touchdown are not checked for clearance
CLEARANCE_GOAL_M = 0.02   # the generator keeps swing sole points this far above the support ...
MID_SWING_EXTRA_M = 0.02  # ... plus up to this much more in mid-swing
ROLL_END_RATE = 2.0       # normalised pitch rate of the foot at toe-off (the swing continues it)


# ----------------------------------------------------------------------------------------------
# Rotations (batched over leading axes; matrices act on column vectors)

def rot_axis(axis, ang):
    """Rotation matrices about a principal axis ('x', 'y', 'z') by angles (radians, any shape)."""
    ang = np.asarray(ang, dtype=float)
    c, s = np.cos(ang), np.sin(ang)
    o, z = np.ones_like(ang), np.zeros_like(ang)
    if axis == "x":
        m = [[o, z, z], [z, c, -s], [z, s, c]]
    elif axis == "y":
        m = [[c, z, s], [z, o, z], [-s, z, c]]
    else:
        m = [[c, -s, z], [s, c, z], [z, z, o]]
    return np.moveaxis(np.array(m), (0, 1), (-2, -1))


def rotvec_to_matrix(v):
    v = np.asarray(v, dtype=float)
    th = np.linalg.norm(v, axis=-1)[..., None, None]
    k = v / np.maximum(th[..., 0], 1e-12)
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)


def matrix_to_rotvec(R):
    tr = np.trace(R, axis1=-2, axis2=-1)
    th = np.arccos(np.clip((tr - 1) / 2, -1, 1))
    w = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    s = np.sin(th)[..., None]
    return np.where(s > 1e-9, w / (2 * np.maximum(s, 1e-12)), w / 2) * np.where(s > 1e-9, th[..., None], 1.0)


def rot_angle(R):
    """Rotation angle (radians) of matrices R."""
    return np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1))


def blend(Ra, Rb, t):
    """Geodesic interpolation from Ra to Rb by fraction t."""
    t = np.asarray(t, dtype=float)
    return Ra @ rotvec_to_matrix(matrix_to_rotvec(np.swapaxes(Ra, -1, -2) @ Rb) * t[..., None])


def normalize(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def frame(axis, ref):
    """Orthonormal frames (columns: axis, ref made orthogonal to it, their cross product)."""
    a = normalize(axis)
    r = normalize(ref - np.sum(ref * a, -1, keepdims=True) * a)
    return np.stack([a, r, np.cross(a, r)], -1)


def align(axis, ref, rest_axis, rest_ref):
    """World rotation taking a bone's rest (axis, reference) pair onto the target pair."""
    return frame(axis, ref) @ np.swapaxes(frame(np.broadcast_to(rest_axis, np.shape(axis)),
                                                np.broadcast_to(rest_ref, np.shape(axis))), -1, -2)


def euler_from_matrix(R, order):
    """Angles (radians, shape (..., 3), in channel order) with R = R_order[0] R_order[1] R_order[2]."""
    if order == "ZYX":
        a = np.arctan2(R[..., 1, 0], R[..., 0, 0])
        b = np.arcsin(np.clip(-R[..., 2, 0], -1, 1))
        c = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    elif order == "ZXY":
        a = np.arctan2(-R[..., 0, 1], R[..., 1, 1])
        b = np.arcsin(np.clip(R[..., 2, 1], -1, 1))
        c = np.arctan2(-R[..., 2, 0], R[..., 2, 2])
    else:
        raise ValueError(order)
    return np.stack([a, b, c], -1)


def matrix_from_euler(ang, order):
    R = rot_axis(order[0].lower(), ang[..., 0])
    for k in (1, 2):
        R = R @ rot_axis(order[k].lower(), ang[..., k])
    return R


def yaw_dir(psi):
    """Horizontal unit vector of heading psi (0 = +Z, positive towards +X, the left)."""
    psi = np.asarray(psi, dtype=float)
    return np.stack([np.sin(psi), np.zeros_like(psi), np.cos(psi)], -1)


def left_dir(psi):
    psi = np.asarray(psi, dtype=float)
    return np.stack([np.cos(psi), np.zeros_like(psi), -np.sin(psi)], -1)


def minjerk(u):
    """Minimum-jerk rest-to-rest profile 0 -> 1 on u in [0, 1] (clamped outside)."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10 - 15 * u + 6 * u * u)


def hermite_v0(u):
    """Quintic with value 0 at both ends, slope 1 at u = 0, zero slope/curvature elsewhere at the ends."""
    u = np.clip(u, 0.0, 1.0)
    return u - 6 * u ** 3 + 8 * u ** 4 - 3 * u ** 5


def hermite_v1(u):
    """Quintic with value 0 at both ends, slope 1 at u = 1, zero slope/curvature elsewhere at the ends."""
    u = np.clip(u, 0.0, 1.0)
    return -4 * u ** 3 + 7 * u ** 4 - 3 * u ** 5


def cruise_profile(u, ramp=0.35):
    """0 -> 1, starting and ending at rest, speed rising and falling over `ramp` of the time at each
    end (minimum-jerk shaped) with a cruise between: lower peak speed than minjerk (1/(1-ramp) of
    the mean rather than 1.875), as a swinging foot moves."""
    x = np.linspace(0.0, 1.0, 513)
    v = minjerk(x / ramp) * minjerk((1 - x) / ramp)
    h = np.concatenate([[0.0], np.cumsum((v[1:] + v[:-1]) / 2)])
    return np.interp(np.clip(u, 0.0, 1.0), x, h / h[-1])


def roll_profile(u):
    """Heel-off roll 0 -> 1: starts at rest, ends rotating (slope ROLL_END_RATE) into the swing."""
    return minjerk(u) + ROLL_END_RATE * hermite_v1(u)


def gauss_smooth(x, sigma_frames):
    """Gaussian filter along axis 0 with edge values held."""
    if sigma_frames <= 0:
        return x.copy()
    r = int(math.ceil(3 * sigma_frames))
    k = np.exp(-0.5 * (np.arange(-r, r + 1) / sigma_frames) ** 2)
    k /= k.sum()
    pad = np.concatenate([np.repeat(x[:1], r, 0), x, np.repeat(x[-1:], r, 0)], 0)
    flat = pad.reshape(pad.shape[0], -1)
    out = np.stack([np.convolve(flat[:, j], k, mode="valid") for j in range(flat.shape[1])], -1)
    return out.reshape(x.shape)


def max_filter(x, r):
    pad = np.concatenate([np.full(r, x[0]), x, np.full(r, x[-1])])
    win = np.lib.stride_tricks.sliding_window_view(pad, 2 * r + 1)
    return win.max(axis=1)


# ----------------------------------------------------------------------------------------------
# Skeleton and naming

# Canonical roles -> names per convention; None: the convention has no such joint.
NAMES = {
    "cmu_3dsmax": {
        "hips": "Hips", "hipjoint": "{S}HipJoint", "thigh": "{Side}Hip", "shin": "{Side}Knee",
        "foot": "{Side}Ankle", "toe": "{Side}Toe", "spine0": "lowerback", "spine1": "Chest",
        "spine2": "Chest2", "neck0": "lowerneck", "neck1": "Neck", "head": "Head", "collar": "{Side}Collar",
        "uparm": "{Side}Shoulder", "forearm": "{Side}Elbow", "hand": "{Side}Wrist", "hand2": "{s}hand",
        "fingers": "{S}Fingers", "thumb": "{S}Thumb"},
    "cmu_motionbuilder": {
        "hips": "Hips", "hipjoint": "{S}HipJoint", "thigh": "{Side}UpLeg", "shin": "{Side}Leg",
        "foot": "{Side}Foot", "toe": "{Side}ToeBase", "spine0": "LowerBack", "spine1": "Spine",
        "spine2": "Spine1", "neck0": "Neck", "neck1": "Neck1", "head": "Head", "collar": "{Side}Shoulder",
        "uparm": "{Side}Arm", "forearm": "{Side}ForeArm", "hand": "{Side}Hand", "hand2": "{Side}FingerBase",
        "fingers": "{S}Fingers", "thumb": "{S}Thumb"},
    "cmu_daz": {
        "hips": "hip", "hipjoint": "{s}Buttock", "thigh": "{s}Thigh", "shin": "{s}Shin", "foot": "{s}Foot",
        "toe": "{s}Toe", "spine0": None, "spine1": "abdomen", "spine2": "chest", "neck0": None, "neck1": "neck",
        "head": "head", "eye": "{side}Eye", "collar": "{s}Collar", "uparm": "{s}Shldr", "forearm": "{s}ForeArm",
        "hand": "{s}Hand", "hand2": None, "fingers": None, "thumb": None},
}


def joint_name(naming, role, side=None):
    pat = NAMES[naming].get(role)
    if pat is None:
        return None
    if side is None:
        return pat
    return pat.format(S=side[0].upper(), s=side[0], Side=side.capitalize(), side=side)


class Skeleton:
    """Joints in file order: name, parent, rest position (metres, Y up), channel order, role, side."""

    def __init__(self):
        self.names, self.parents, self.rest, self.orders, self.roles, self.sides = [], [], [], [], [], []
        self.end_sites = {}  # joint index -> rest position of its end site

    def add(self, name, parent, pos, order, role, side=None):
        self.names.append(name)
        self.parents.append(parent)
        self.rest.append(np.asarray(pos, dtype=float))
        self.orders.append(order)
        self.roles.append(role)
        self.sides.append(side)
        return len(self.names) - 1

    def find(self, role, side=None):
        for j, (r, s) in enumerate(zip(self.roles, self.sides)):
            if r == role and s == side:
                return j
        return -1


def body_dims(height, rng):
    """Joint heights and lengths (metres) of a standing body, proportions varied a few %."""
    H = height
    leg, trunk, arm, width = (1 + rng.uniform(-0.03, 0.03, 4))
    foot = 1 + rng.uniform(-0.04, 0.04)
    d = dict(H=H)
    d["ankle_h"] = 0.045 * H * foot
    d["ball_h"] = 0.012 * H * foot
    d["heel_ball"] = 0.082 * H * foot      # ankle to ball, horizontal
    d["ball_tip"] = 0.034 * H * foot
    d["shin"] = 0.242 * H * leg
    d["thigh"] = 0.232 * H * leg
    d["hip_w"] = 0.05 * H * width
    hip_y = d["ankle_h"] + d["shin"] + d["thigh"]
    d["hip_y"] = hip_y
    d["root_y"] = hip_y + 0.018 * H
    top = H - d["root_y"]                  # root to head top, shared by trunk, neck, head
    d["spine1_y"] = d["root_y"] + 0.15 * top * trunk
    d["spine2_y"] = d["root_y"] + 0.40 * top * trunk
    d["neck_y"] = d["root_y"] + 0.655 * top
    d["head_y"] = d["root_y"] + 0.82 * top
    d["shoulder_y"] = d["root_y"] + 0.62 * top
    d["shoulder_x"] = 0.118 * H * width
    d["uparm"] = 0.186 * H * arm
    d["forearm"] = 0.150 * H * arm
    d["hand"] = 0.105 * H * arm
    return d


def make_skeleton(naming, d):
    """The rig of one convention, rest pose standing on y = 0 facing +Z (left = +X)."""
    sk = Skeleton()
    H = d["H"]
    daz = naming == "cmu_daz"
    n = lambda role, side=None: joint_name(naming, role, side)
    leg_order = "ZYX" if not daz else "ZXY"
    root = sk.add(n("hips"), -1, (0, d["root_y"], 0), "ZYX", "hips")

    def leg(side):
        sx = 1 if side == "left" else -1
        if daz:
            hj = sk.add(n("hipjoint", side), root, (sx * 0.045 * H, d["root_y"] + 0.012 * H, 0.004 * H),
                        leg_order, "hipjoint", side)
        else:
            hj = sk.add(n("hipjoint", side), root, (0, d["root_y"], 0), leg_order, "hipjoint", side)
        x = sx * d["hip_w"]
        t = sk.add(n("thigh", side), hj, (x, d["hip_y"], 0), leg_order, "thigh", side)
        k = sk.add(n("shin", side), t, (x, d["ankle_h"] + d["shin"], 0), leg_order, "shin", side)
        f = sk.add(n("foot", side), k, (x, d["ankle_h"], 0), leg_order, "foot", side)
        toe = sk.add(n("toe", side), f, (x, d["ball_h"], d["heel_ball"]), leg_order, "toe", side)
        sk.end_sites[toe] = np.array([x, 0.0, d["heel_ball"] + d["ball_tip"]])

    def arm(side, parent):
        sx = 1 if side == "left" else -1
        arm_order = "ZXY" if naming in ("cmu_3dsmax", "cmu_daz") else "ZYX"
        collar_order = "ZXY" if daz else "ZYX"
        cy = d["shoulder_y"] - 0.012 * H
        if daz:
            c = sk.add(n("collar", side), parent, (sx * 0.015 * H, cy, -0.01 * H), collar_order, "collar", side)
        else:
            c = sk.add(n("collar", side), parent, sk.rest[parent].copy(), collar_order, "collar", side)
        sh = np.array([sx * d["shoulder_x"], d["shoulder_y"], -0.01 * H])
        if naming == "cmu_3dsmax":  # this release's rest pose has the arms hanging down
            dirv = np.array([0.0, -1.0, 0.0])
        else:
            dirv = np.array([sx, 0.0, 0.0])
        u = sk.add(n("uparm", side), c, sh, arm_order, "uparm", side)
        el = sh + dirv * d["uparm"]
        fa = sk.add(n("forearm", side), u, el, arm_order, "forearm", side)
        wr = el + dirv * d["forearm"]
        h = sk.add(n("hand", side), fa, wr, arm_order, "hand", side)
        if n("hand2", side) is None:
            sk.end_sites[h] = wr + dirv * d["hand"]
            return
        h2 = sk.add(n("hand2", side), h, wr, arm_order, "hand2", side)
        fi = sk.add(n("fingers", side), h2, wr + dirv * 0.45 * d["hand"], arm_order, "fingers", side)
        sk.end_sites[fi] = wr + dirv * d["hand"]
        th = sk.add(n("thumb", side), h, wr, arm_order, "thumb", side)
        sk.end_sites[th] = wr + dirv * 0.25 * d["hand"] + np.array([0, 0, 0.25 * d["hand"]])

    if daz:
        sp1 = sk.add(n("spine1"), root, (0, d["spine1_y"] + 0.02 * H, -0.004 * H), "ZXY", "spine1")
        sp2 = sk.add(n("spine2"), sp1, (0, d["spine2_y"] + 0.03 * H, -0.008 * H), "ZXY", "spine2")
        nk = sk.add(n("neck1"), sp2, (0, d["neck_y"], -0.012 * H), "ZXY", "neck1")
        hd = sk.add(n("head"), nk, (0, d["head_y"], -0.006 * H), "ZXY", "head")
        for side in ("left", "right"):
            sx = 1 if side == "left" else -1
            e = sk.add(n("eye", side), hd, (sx * 0.019 * H, d["head_y"] + 0.045 * H, 0.05 * H), "ZXY", "eye", side)
            sk.end_sites[e] = sk.rest[e] + np.array([0, 0, 0.01 * H])
        for side in ("right", "left"):
            arm(side, sp2)
        for side in ("right", "left"):
            leg(side)
    else:
        for side in ("left", "right"):
            leg(side)
        sp0 = sk.add(n("spine0"), root, (0, d["root_y"], 0), "ZYX", "spine0")
        sp1 = sk.add(n("spine1"), sp0, (0, d["spine1_y"], -0.004 * H), "ZYX", "spine1")
        sp2 = sk.add(n("spine2"), sp1, (0, d["spine2_y"], -0.008 * H), "ZYX", "spine2")
        n0 = sk.add(n("neck0"), sp2, (0, d["spine2_y"], -0.008 * H), "ZYX", "neck0")
        n1 = sk.add(n("neck1"), n0, (0, d["neck_y"], -0.012 * H), "ZYX", "neck1")
        hd = sk.add(n("head"), n1, (0, d["head_y"], -0.006 * H), "ZYX", "head")
        sk.end_sites[hd] = np.array([0, H, 0.0])
        for side in ("left", "right"):
            arm(side, sp2)
    return sk


# ----------------------------------------------------------------------------------------------
# Footstep plan

class Plan:
    """Footfalls in time order and the terrain; built step by step by the kind planners."""

    def __init__(self, d, rng, psi0=0.0, tempo=1.0):
        self.d, self.rng, self.tempo = d, rng, tempo
        self.width = rng.uniform(0.09, 0.13) * d["H"] / 1.75
        self.toe_out = math.radians(rng.uniform(3, 8))
        self.c = np.zeros(3)          # centre-line point of the last footfall
        self.psi = psi0               # path heading
        self.t = 0.0                  # time of the last event
        self.falls = []
        self.weight_shifts = []       # (t_centre, duration, side_sign, amount)
        self.terrain = []             # (s_start, s_end, height) along +Z; floor 0 elsewhere
        self.slip_p = rng.uniform(0.15, 0.35)
        for side in ("left", "right"):  # standing start: both feet beside the centre
            self._add(side, self.c.copy(), self.psi, t=0.0, land=0.0, land_dur=0.0, swing=0.0)

    def height_at(self, p):
        """Support height (m) under horizontal point(s) p (..., 3)."""
        s = np.asarray(p)[..., 2]
        h = np.zeros(np.shape(s))
        for a, b, y in self.terrain:
            h = np.where((s >= a) & (s < b), y, h)
        return h

    def foot_points(self, heel, psi):
        """Heel point and toe point of a flat foot whose heel point is `heel`."""
        return heel, heel + yaw_dir(psi) * self.d["heel_ball"]

    def _add(self, side, centre, psi, t, land, land_dur, swing, lift_pitch=0.0, slip=None, heel=None):
        sgn = 1 if side == "left" else -1
        fpsi = psi + sgn * self.toe_out
        if heel is None:
            mid = centre + left_dir(psi) * sgn * self.width / 2
            heel = mid - yaw_dir(fpsi) * self.d["heel_ball"] / 2
        heel = np.array(heel, dtype=float)
        pts = np.stack(self.foot_points(heel, fpsi))
        hts = self.height_at(pts)
        heel[1] = hts.max()
        self.falls.append(dict(side=side, t=t, heel=heel, psi=fpsi, body_psi=psi, land=land, land_dur=land_dur,
                               swing=swing, lift_pitch=lift_pitch, lift_dur=0.0,
                               slip=np.zeros(3) if slip is None else slip))

    def last(self, side):
        for f in reversed(self.falls):
            if f["side"] == side:
                return f
        return None

    def step(self, side, forward, lateral=0.0, dpsi=0.0, tau=0.55, ds=None, land=None, lift=None,
             heel_s=None, slip_ok=True):
        """Next footfall of `side`: the centre moves `forward` along the path (turning by dpsi over
        the step) and `lateral` to the left; touchdown `tau` after the last event."""
        d, rng = self.d, self.rng
        prev = self.last(side)
        tau *= self.tempo
        ds = 0.13 * tau if ds is None else ds * self.tempo
        psi1 = self.psi + dpsi
        c1 = self.c + yaw_dir(self.psi + dpsi / 2) * forward + left_dir(self.psi) * lateral
        sgn = 1 if side == "left" else -1
        heel = None
        if heel_s is not None:  # stairs: the heel point at this distance along +Z
            fpsi = psi1 + sgn * self.toe_out
            mid = c1 + left_dir(psi1) * sgn * self.width / 2
            heel = mid - yaw_dir(fpsi) * d["heel_ball"] / 2
            heel[2] = heel_s
            c1[2] = heel_s + d["heel_ball"] / 2
        travel_est = abs(forward) + abs(lateral)
        nominal = 0.38 * d["H"]
        k = float(np.clip(travel_est / nominal, 0.25, 1.0))
        if land is None:
            land = rng.uniform(10, 20) * k if forward > 0.05 else (rng.uniform(-15, -8) if forward < -0.05 else
                                                                     rng.uniform(0, 3))
        if lift is None:
            lift = -rng.uniform(25, 40) * k if abs(forward) > 0.05 else -rng.uniform(3, 10)
        t_lift = self.t + ds
        t_td = self.t + tau
        land_dur = (0.18 * tau if land >= 0 else 0.16) + 0.05 * abs(land) / 20
        slip = None
        if slip_ok and rng.uniform() < self.slip_p:
            a = rng.uniform(0, 2 * math.pi)
            slip = np.array([math.cos(a), 0.0, math.sin(a)]) * rng.uniform(0.003, 0.015)
        # the lifting foot's heel-off roll
        avail = t_lift - (prev["t"] + prev["land_dur"]) - 0.03
        prev["lift_pitch"] = math.radians(lift)
        prev["lift_dur"] = float(np.clip(min(0.45 * tau, avail), 0.0, 0.35))
        if prev["lift_dur"] < 0.06:
            prev["lift_dur"] = max(avail, 0.0) * 0.8
            prev["lift_pitch"] *= prev["lift_dur"] / 0.2
        self._add(side, c1, psi1, t=t_td, land=math.radians(land), land_dur=land_dur, swing=t_td - t_lift,
                  slip=slip, heel=heel)
        self.c, self.psi, self.t = c1, psi1, t_td

    def stand(self, dur):
        self.t += dur

    def shift_weight(self, side, amount, dur):
        self.weight_shifts.append((self.t + dur / 2, dur, 1 if side == "left" else -1, amount))
        self.t += dur


def step_len(d, v, rng):
    return d["H"] * 0.40 * (v / 1.3) ** 0.55 * rng.uniform(0.94, 1.06)


def walk_run(p, v_of_step, n, first_side, dpsi_of_step=None):
    """n alternating walking steps; v_of_step(i) speed (m/s); returns the next side."""
    side = first_side
    for i in range(n):
        v = v_of_step(i)
        ell = step_len(p.d, v, p.rng)
        tau = ell / v
        p.step(side, ell, dpsi=0.0 if dpsi_of_step is None else dpsi_of_step(i), tau=tau)
        side = "right" if side == "left" else "left"
    return side


def start_and_stop(p, side, v):
    """Gait initiation (two short steps) from standing; returns the next side."""
    ell = step_len(p.d, v, p.rng)
    p.step(side, 0.45 * ell, tau=0.62, ds=0.15)
    side = "right" if side == "left" else "left"
    p.step(side, 0.8 * ell, tau=0.58)
    return "right" if side == "left" else "left"


def come_to_stop(p, side, v):
    ell = step_len(p.d, v, p.rng)
    p.step(side, 0.6 * ell, tau=0.58)
    side = "right" if side == "left" else "left"
    p.step(side, 0.0, tau=0.55, land=p.rng.uniform(3, 8))
    return "right" if side == "left" else "left"


def plan_walk(p):
    rng = p.rng
    knots = rng.uniform(0.8, 1.6, 5)
    knots[rng.integers(5)] = rng.uniform(0.8, 1.0)
    knots[rng.integers(5)] = rng.uniform(1.4, 1.6)
    n = int(rng.integers(12, 19))
    speed = lambda i: float(np.interp(i / max(n - 1, 1), np.linspace(0, 1, 5), knots))
    p.stand(rng.uniform(0.4, 0.8))
    side = start_and_stop(p, "right" if rng.uniform() < 0.5 else "left", speed(0))
    side = walk_run(p, speed, n, side)
    come_to_stop(p, side, speed(n - 1))
    p.stand(rng.uniform(0.4, 0.8))
    return "straight walk, speed knots %s m/s" % np.round(knots, 2).tolist()


def plan_turn(p):
    rng = p.rng
    v = rng.uniform(1.0, 1.4)
    p.stand(rng.uniform(0.4, 0.7))
    side = start_and_stop(p, "left", v)
    n_turns = int(rng.integers(2, 5))
    # alternate left and right, keeping the heading within +-72 deg of +Z (the root's Euler order
    # Z Y X has its middle, gimbal-locking angle about the vertical)
    turns, psi = [], math.degrees(p.psi)
    sign = -1 if psi > 0 else 1
    for i in range(n_turns):
        m = min(rng.uniform(30, 120), 72 - sign * psi)
        if m < 30:
            sign = -sign
            m = min(rng.uniform(30, 120), 72 - sign * psi)
        turns.append(sign * m)
        psi += sign * m
        sign = -sign
    notes = []
    for m in turns:
        side = walk_run(p, lambda i: v * rng.uniform(0.95, 1.05), int(rng.integers(2, 4)), side)
        nst = max(int(rng.integers(2, 5)), int(math.ceil(abs(m) / 40)))
        vt = v * rng.uniform(0.8, 0.9)
        side = walk_run(p, lambda i: vt, nst, side, dpsi_of_step=lambda i: math.radians(m) / nst)
        notes.append("%+.0f deg over %d steps" % (m, nst))
    side = walk_run(p, lambda i: v, int(rng.integers(2, 4)), side)
    come_to_stop(p, side, v)
    p.stand(rng.uniform(0.4, 0.7))
    return "turns: " + ", ".join(notes) + " (positive = left)"


def plan_stop(p):
    rng = p.rng
    v1, v2 = rng.uniform(1.0, 1.5, 2)
    p.stand(rng.uniform(0.4, 0.6))
    side = start_and_stop(p, "right" if rng.uniform() < 0.5 else "left", v1)
    side = walk_run(p, lambda i: v1, int(rng.integers(3, 6)), side)
    side = come_to_stop(p, side, v1)
    stand = rng.uniform(0.5, 1.5)
    first = "left" if rng.uniform() < 0.5 else "right"
    p.stand(0.1)
    p.shift_weight(first, rng.uniform(0.4, 0.7), stand * 0.45)
    p.shift_weight("right" if first == "left" else "left", rng.uniform(0.4, 0.7), stand * 0.45)
    note = "stand %.2f s with weight shifts" % stand
    if rng.uniform() < 0.6:
        back = rng.uniform(0.18, 0.3)
        p.step(side, -back, tau=0.6, ds=0.15)
        p.stand(0.25)
        ell = step_len(p.d, v2, rng)
        p.step(side, back + 0.5 * ell, tau=0.65, ds=0.2)
        side = "right" if side == "left" else "left"
        p.step(side, 0.8 * ell, tau=0.6)
        side = "right" if side == "left" else "left"
        note += ", a step back %.2f m with the %s foot" % (back, "left" if side == "left" else "right")
    else:
        side = start_and_stop(p, side, v2)
    side = walk_run(p, lambda i: v2, int(rng.integers(3, 6)), side)
    come_to_stop(p, side, v2)
    p.stand(rng.uniform(0.4, 0.7))
    return "walk %.2f m/s, stop, %s, walk %.2f m/s, stop" % (v1, note, v2)


def plan_side(p):
    rng = p.rng
    p.stand(rng.uniform(0.4, 0.6))
    direction = 1 if rng.uniform() < 0.5 else -1
    notes = []
    for block in range(int(rng.integers(2, 4))):
        lead = "left" if direction > 0 else "right"
        trail = "right" if direction > 0 else "left"
        n = int(rng.integers(2, 4))
        for i in range(n):
            dl = rng.uniform(0.22, 0.4) * p.d["H"] / 1.75
            p.step(lead, 0.0, lateral=direction * dl, tau=rng.uniform(0.55, 0.7), ds=0.12)
            p.step(trail, 0.0, tau=rng.uniform(0.5, 0.65), ds=0.12)
        notes.append("%d side steps %s" % (n, "left" if direction > 0 else "right"))
        nf = int(rng.integers(2, 4))
        v = rng.uniform(0.9, 1.2)
        side = start_and_stop(p, lead, v)
        side = walk_run(p, lambda i: v, nf - 2, side) if nf > 2 else side
        come_to_stop(p, side, v)
        p.stand(rng.uniform(0.2, 0.4))
        notes.append("%d forward steps" % (nf + 2))
        direction = -direction
    p.stand(rng.uniform(0.3, 0.6))
    return ", ".join(notes)


def plan_stairs(p):
    rng, d = p.rng, p.d
    n1 = int(rng.integers(4, 9))
    r1 = rng.uniform(0.12, 0.20)
    T1 = rng.uniform(0.25, 0.32)
    top = n1 * r1
    options = [n for n in range(4, 9) if 0.12 <= top / n <= 0.20]
    n2 = int(rng.choice(options))
    r2 = top / n2
    T2 = float(np.clip(T1 + rng.uniform(-0.03, 0.03), 0.25, 0.32))
    foot_len = d["heel_ball"] + d["ball_tip"]
    m1 = max(0.012, (T1 - foot_len) / 2)
    m2 = max(0.012, (T2 - foot_len) / 2)
    v = rng.uniform(1.0, 1.3)
    p.stand(rng.uniform(0.4, 0.6))
    side = start_and_stop(p, "right", v)
    side = walk_run(p, lambda i: v, int(rng.integers(1, 3)), side)
    # the first riser at s0 (along +Z); the last floor footfall has its toe tip 5-15 cm before it
    s0 = p.c[2] + d["heel_ball"] / 2 + d["ball_tip"] + rng.uniform(0.35, 0.5)
    s_pre = s0 - foot_len - rng.uniform(0.05, 0.15)
    for i in range(1, n1):
        p.terrain.append((s0 + (i - 1) * T1, s0 + i * T1, i * r1))
    s_top = s0 + (n1 - 1) * T1
    land_len = rng.uniform(1.0, 1.6)
    s_L = s_top + land_len
    p.terrain.append((s_top, s_L, top))
    for j in range(1, n2):
        p.terrain.append((s_L + (j - 1) * T2, s_L + j * T2, top - j * r2))
    s_floor = s_L + (n2 - 1) * T2
    # walk to the stairs
    p.step(side, s_pre + d["heel_ball"] / 2 - p.c[2], tau=0.6, heel_s=s_pre)
    side = "right" if side == "left" else "left"
    tau_s = rng.uniform(0.62, 0.78)
    for i in range(1, n1):  # one tread per step, step over step
        p.step(side, 0, tau=tau_s, ds=0.25 * tau_s, land=rng.uniform(2, 6), heel_s=s0 + (i - 1) * T1 + m1)
        side = "right" if side == "left" else "left"
    p.step(side, 0, tau=tau_s, ds=0.25 * tau_s, land=rng.uniform(2, 6), heel_s=s_top + m1)
    side = "right" if side == "left" else "left"
    # across the landing
    last = s_L - foot_len - rng.uniform(0.02, 0.06)
    first = s_top + m1
    k = max(1, int(round((last - first) / 0.55)))
    for i in range(1, k + 1):
        p.step(side, 0, tau=0.6, heel_s=first + (last - first) * i / k)
        side = "right" if side == "left" else "left"
    tau_d = rng.uniform(0.66, 0.8)
    for j in range(1, n2):
        p.step(side, 0, tau=tau_d, ds=0.25 * tau_d, land=-rng.uniform(12, 20), lift=-rng.uniform(10, 20),
               heel_s=s_L + (j - 1) * T2 + m2)
        side = "right" if side == "left" else "left"
    p.step(side, 0, tau=tau_d, ds=0.25 * tau_d, land=-rng.uniform(8, 14), heel_s=s_floor + rng.uniform(0.05, 0.12))
    side = "right" if side == "left" else "left"
    side = walk_run(p, lambda i: v, int(rng.integers(1, 3)), side)
    come_to_stop(p, side, v)
    p.stand(rng.uniform(0.4, 0.6))
    return ("up %d steps rise %.3f tread %.3f m, landing %.2f m, down %d steps rise %.3f tread %.3f m"
            % (n1, r1, T1, land_len, n2, r2, T2))


PLANNERS = dict(walk=plan_walk, turn=plan_turn, stop=plan_stop, side=plan_side, stairs=plan_stairs)


# ----------------------------------------------------------------------------------------------
# Foot trajectories

def foot_geometry(d):
    """Offsets in the foot frame (flat foot = rest): heel point, ball (toe joint), toe point in the
    toe frame, toe tip in the toe frame."""
    heel = np.array([0, -d["ankle_h"], 0.0])
    ball = np.array([0, d["ball_h"] - d["ankle_h"], d["heel_ball"]])
    toe_pt = np.array([0, -d["ball_h"], 0.0])
    tip = np.array([0, -d["ball_h"], d["ball_tip"]])
    return heel, ball, toe_pt, tip


def foot_pose(R_foot, R_toe, ankle, geo):
    """Heel point, toe point, toe tip of feet posed by ankle position and foot/toe rotations."""
    heel, ball, toe_pt, tip = geo
    mv = lambda R, v: np.einsum("...ij,j->...i", R, v)
    b = ankle + mv(R_foot, ball)
    return ankle + mv(R_foot, heel), b + mv(R_toe, toe_pt), b + mv(R_toe, tip)


def foot_rot(psi, pitch):
    """Foot frame from heading and pitch (positive: toe up)."""
    return rot_axis("y", psi) @ rot_axis("x", -np.asarray(pitch))


def ankle_for(pivot_heel, P, psi, pitch, geo):
    """Ankle position keeping the heel point (pivot_heel) or the toe point at P."""
    heel, ball, toe_pt, tip = geo
    R = foot_rot(psi, pitch)
    if pivot_heel:
        return P - R @ heel
    Rt = foot_rot(psi, 0.0)
    return P - Rt @ toe_pt - R @ ball


def foot_trajectories(plan, fps, n_frames):
    """Per foot: ankle (N,3), foot heading/pitch (N,), toe bend (N,), contacts, supports, slips."""
    d = plan.d
    geo = foot_geometry(d)
    t = np.arange(n_frames) / fps
    out = {}
    margin = int(round(SWING_MARGIN_S * fps))
    for side in ("left", "right"):
        falls = [f for f in plan.falls if f["side"] == side]
        ankle = np.zeros((n_frames, 3))
        psi = np.zeros(n_frames)
        pitch = np.zeros(n_frames)
        stance = np.zeros(n_frames)
        contacts = {"heel": [], "toe": []}
        supports = {"heel": [], "toe": []}
        slips = {"heel": [], "toe": []}
        psis = np.unwrap([f["psi"] for f in falls])
        t_end = t[-1] + 1.0
        for i, f in enumerate(falls):
            f["psi"] = psis[i]
            nxt = falls[i + 1] if i + 1 < len(falls) else None
            t_to = nxt["t"] - nxt["swing"] if nxt else t_end
            t_ho = t_to - f["lift_dur"] if nxt else t_end
            t_ff = f["t"] + f["land_dur"]
            f["t_to"], f["t_ho"], f["t_ff"] = t_to, t_ho, t_ff
            m = (t >= f["t"]) & (t <= t_to)
            tt = t[m]
            slip_u = minjerk((tt - f["t"]) / max(t_to - f["t"], 1e-6)) if nxt else minjerk((tt - f["t"]) / 1.5)
            P = f["heel"][None, :] + slip_u[:, None] * f["slip"][None, :]
            toeP = P + yaw_dir(f["psi"]) * d["heel_ball"]
            pt = np.zeros(len(tt))
            heel_piv = np.ones(len(tt), dtype=bool)
            land = (tt < t_ff)
            if f["land_dur"] > 0:
                pt[land] = f["land"] * (1 - minjerk((tt[land] - f["t"]) / f["land_dur"]))
                heel_piv[land] = f["land"] >= 0
            roll = tt > t_ho
            if nxt is not None and f["lift_dur"] > 0:
                pt[roll] = f["lift_pitch"] * roll_profile((tt[roll] - t_ho) / f["lift_dur"])
                heel_piv[roll] = False
            Rf = foot_rot(np.full(len(tt), f["psi"]), pt)
            Rt = foot_rot(np.full(len(tt), f["psi"]), np.zeros(len(tt)))
            a1 = P - np.einsum("nij,j->ni", Rf, geo[0])
            a2 = toeP - np.einsum("nij,j->ni", Rt, geo[2]) - np.einsum("nij,j->ni", Rf, geo[1])
            ankle[m] = np.where(heel_piv[:, None], a1, a2)
            psi[m], pitch[m], stance[m] = f["psi"], pt, 1.0
            # truth intervals (frames), supports, slips
            def frames(a, b):
                return int(math.ceil(a * fps - 1e-9)), min(int(math.floor(b * fps + 1e-9)), n_frames - 1)
            h_start = f["t"] if f["land"] >= 0 else t_ff
            toe_start = f["t"] if f["land"] <= 0 else t_ff
            h_end = t_ho if nxt else t[-1]
            toe_end = t_to if nxt else t[-1]
            span = max(t_to - f["t"], 1e-6) if nxt else 1.5
            for pt_name, a, b in (("heel", h_start, h_end), ("toe", toe_start, toe_end)):
                fa, fb = frames(a, b)
                if fb < fa:
                    continue
                sl = np.linalg.norm(f["slip"]) * (minjerk((b - f["t"]) / span) - minjerk((a - f["t"]) / span))
                contacts[pt_name].append([fa, fb])
                supports[pt_name].append(round(float(f["heel"][1]), 4))
                slips[pt_name].append(round(float(sl), 4))
        # swings
        for i in range(len(falls) - 1):
            f, g = falls[i], falls[i + 1]
            a_fr = int(math.floor(f["t_to"] * fps)) + 1
            b_fr = int(math.ceil(g["t"] * fps)) - 1
            if b_fr < a_fr:
                continue
            _swing(plan, f, g, t, a_fr, b_fr, ankle, psi, pitch, geo, margin)
        # pre-swing: 0 in stance, rising over the heel-off roll, 1 into mid-swing, back to 0 at touchdown
        pre = np.zeros(n_frames)
        for i in range(len(falls) - 1):
            f, g = falls[i], falls[i + 1]
            m = (t > f["t_ho"]) & (t < g["t"])
            up = minjerk((t[m] - f["t_ho"]) / max(f["t_to"] - f["t_ho"], 1e-3))
            down = minjerk((g["t"] - t[m]) / (0.5 * (g["t"] - f["t_to"])))
            pre[m] = up * down
        # landing: rising over the second half of the swing, 1 at touchdown, gone after the loading roll
        landw = np.zeros(n_frames)
        for i in range(1, len(falls)):
            f, g = falls[i - 1], falls[i]
            t0, t1 = 0.5 * (f["t_to"] + g["t"]), g["t_ff"] + 0.12
            m = (t > t0) & (t < t1)
            landw[m] = np.where(t[m] <= g["t"], minjerk((t[m] - t0) / max(g["t"] - t0, 1e-3)),
                                1 - minjerk((t[m] - g["t"]) / (t1 - g["t"])))
        out[side] = dict(ankle=ankle, psi=psi, pitch=pitch, bend=np.maximum(-pitch, 0.0), stance=stance,
                         pre=pre, landw=landw, contacts=contacts, supports=supports, slips=slips, falls=falls)
    return out


def _swing(plan, f, g, t, a_fr, b_fr, ankle, psi, pitch, geo, margin):
    """Fill frames a_fr..b_fr with the swing from f's toe-off pose to g's touchdown pose."""
    d = plan.d
    T0, T1 = f["t_to"], g["t"]
    tt = t[a_fr:b_fr + 1]
    u = (tt - T0) / (T1 - T0)
    P0 = f["heel"] + f["slip"]
    Ts = T1 - T0
    if f["lift_dur"] > 0:  # leaving the heel-off roll: pitch and ankle keep their rates
        th0 = f["lift_pitch"]
        w0 = th0 * ROLL_END_RATE / f["lift_dur"]
        Q = P0 + yaw_dir(f["psi"]) * d["heel_ball"]
        A0 = ankle_for(False, Q, f["psi"], th0, geo)
        v0 = (ankle_for(False, Q, f["psi"], th0 + 1e-4, geo) - A0) / 1e-4 * w0
    else:
        th0, w0, v0 = 0.0, 0.0, np.zeros(3)
        A0 = P0 - geo[0]
    heel_first = g["land"] >= 0  # touchdown pose: pivoting on the heel point, or on the toe point
    A1 = ankle_for(heel_first, g["heel"] if heel_first else g["heel"] + yaw_dir(g["psi"]) * d["heel_ball"],
                   g["psi"], g["land"], geo)
    dy = g["heel"][1] - f["heel"][1]
    lag = 0.0 if abs(dy) < 0.05 else (0.18 if dy > 0 else 0.08)
    uh = (u - lag) / (1 - lag) if dy > 0 else u / (1 - lag)     # up: lift first; down: move first
    uv = u / (1 - lag) if dy > 0 else (u - lag) / (1 - lag)
    sh, sv = cruise_profile(uh), minjerk(uv)
    ps = f["psi"] + (g["psi"] - f["psi"]) * minjerk(u)
    pit = th0 + (g["land"] - th0) * minjerk(u / 0.75) + w0 * Ts * 0.75 * hermite_v0(u / 0.75)
    base = A0[None, :] * (1 - sh[:, None]) + A1[None, :] * sh[:, None]
    base[:, 1] = A0[1] * (1 - sv) + A1[1] * sv
    base += v0[None, :] * Ts * hermite_v0(u)[:, None]
    Rf = foot_rot(ps, pit)
    Rt = foot_rot(ps, np.maximum(pit, 0.0))
    check_m = (np.arange(a_fr, b_fr + 1) >= a_fr + margin) & (np.arange(a_fr, b_fr + 1) <= b_fr - margin)
    # lift the ankle where a sole point or the toe tip would come closer than the goal to the
    # support below it (toe pitched down after toe-off, stair nosings), smoothly, zero at the ends
    taper = minjerk(u / 0.12) * minjerk((1 - u) / 0.12)
    r = max(2, int(round(0.1 * len(u))))
    lift = np.zeros(len(u))
    for _ in range(40):
        A = base.copy()
        A[:, 1] += lift
        hp, tp, tip = foot_pose(Rf, Rt, A, geo)
        clear = np.minimum.reduce([hp[:, 1] - plan.height_at(hp), tp[:, 1] - plan.height_at(tp),
                                   tip[:, 1] - plan.height_at(tip)])
        goal = CLEARANCE_GOAL_M + 0.002 + MID_SWING_EXTRA_M * np.sin(np.pi * u) ** 2
        need = np.where(check_m, np.maximum(goal - clear, 0.0), 0.0)
        if need.max() <= 0.002:
            break
        lift += gauss_smooth(max_filter(need, r), r / 2) * taper
    ankle[a_fr:b_fr + 1] = A
    psi[a_fr:b_fr + 1] = ps
    pitch[a_fr:b_fr + 1] = pit


# ----------------------------------------------------------------------------------------------
# Pelvis

def pelvis_path(plan, feet, fps, n_frames, gait):
    """Root position (N,3) before the reach limit, and pelvis heading (N,)."""
    d = plan.d
    t = np.arange(n_frames) / fps
    num = np.zeros((n_frames, 3))
    den = np.zeros(n_frames)
    head_num = np.zeros(n_frames)
    for side in ("left", "right"):
        F = feet[side]
        w = F["stance"].copy()
        sgn = 1 if side == "left" else -1
        for tc, dur, s, amount in plan.weight_shifts:
            w *= 1 + sgn * s * amount * np.exp(-0.5 * ((t - tc) / (dur / 4)) ** 2)
        centre = F["ankle"] + yaw_dir(F["psi"]) * d["heel_ball"] / 2
        centre[:, 1] = F["ankle"][:, 1] - d["ankle_h"]
        num += w[:, None] * centre
        den += w
        body = np.zeros(n_frames)
        for f in F["falls"]:
            body[t >= f["t"]] = f["body_psi"]
        head_num += w * body
        F["weight"] = w
    den = np.maximum(den, 1e-6)
    target = num / den[:, None]
    heading = head_num / den
    A = gauss_smooth(target, 0.09 * fps)
    B = gauss_smooth(target, 0.3 * fps)
    lam = gait["sway"]
    root = B + lam * (A - B)
    support_h = gauss_smooth(target[:, 1], 0.22 * fps)
    single = gauss_smooth((feet["left"]["stance"] + feet["right"]["stance"] == 1).astype(float), 0.06 * fps)
    speed = np.linalg.norm(np.gradient(B[:, [0, 2]], axis=0), axis=1) * fps
    bob = gait["bob"] * np.clip(speed / 1.2, 0, 1.3) * (single - 0.5)
    stand_y = d["ankle_h"] + LEG_REACH * 0.995 * (d["thigh"] + d["shin"]) + (d["root_y"] - d["hip_y"])
    root[:, 1] = support_h + stand_y - 0.012 * np.clip(speed / 1.2, 0, 1.3) + bob
    heading = gauss_smooth(heading, 0.2 * fps)
    return root, heading, speed


def limit_reach(root, R_pelvis, hip_offsets, ankles, lengths, reach, fps):
    """Lower the root smoothly so that every hip-ankle distance is <= LEG_REACH of the leg."""
    drop = np.zeros(len(root))
    for off, ank, L, frac in zip(hip_offsets, ankles, lengths, reach):
        hip = root + np.einsum("nij,j->ni", R_pelvis, off)
        v = ank - hip
        h2 = v[:, 0] ** 2 + v[:, 2] ** 2
        Rm = frac * L - 1e-4
        need = -np.sqrt(np.maximum(Rm ** 2 - h2, 0.0)) - v[:, 1]
        drop = np.maximum(drop, need)
    drop = np.maximum(drop, 0.0)
    D = np.zeros_like(drop)
    for _ in range(4):
        resid = np.maximum(drop - D, 0.0)
        if resid.max() < 1e-6:
            break
        D += gauss_smooth(max_filter(resid + 2e-4 * (resid > 0), int(0.08 * fps)), 0.04 * fps)
    D = np.maximum(D, drop)
    out = root.copy()
    out[:, 1] -= D
    return out


# ----------------------------------------------------------------------------------------------
# Noise

def smooth_noise(rng, n, dims, std_rad, fps, sigma_s=0.03):
    x = rng.standard_normal((n, dims))
    x = gauss_smooth(x, sigma_s * fps)
    x /= np.maximum(x.std(axis=0, keepdims=True), 1e-9)
    return x * std_rad


# ----------------------------------------------------------------------------------------------
# Whole-body pose

def two_bone_ik(hip, ankle, pole, L1, L2):
    dvec = ankle - hip
    D = np.linalg.norm(dvec, axis=-1)
    dh = dvec / D[:, None]
    p = normalize(pole - np.sum(pole * dh, -1, keepdims=True) * dh)
    cos_a = np.clip((L1 ** 2 + D ** 2 - L2 ** 2) / (2 * L1 * D), -1, 1)
    return hip + L1 * (cos_a[:, None] * dh + np.sqrt(1 - cos_a ** 2)[:, None] * p)


def pose_body(sk, d, plan, feet, gait, fps, n_frames, rng):
    """Global rotations G (N,J,3,3) of every joint and the root position (N,3), metres."""
    J = len(sk.names)
    G = np.tile(np.eye(3), (n_frames, J, 1, 1))
    root, heading, speed = pelvis_path(plan, feet, fps, n_frames, gait)
    noise_std = {j: math.radians(rng.uniform(0.1, 0.4)) for j in range(J)}
    noise = {j: rotvec_to_matrix(smooth_noise(rng, n_frames, 3, noise_std[j], fps)) for j in range(J)}
    # leg phase signal: forward distance of the left ankle minus the right, in the heading frame
    fwd = yaw_dir(heading)
    diff = np.sum((feet["left"]["ankle"] - feet["right"]["ankle"]) * fwd, -1)
    diff = gauss_smooth(diff, 0.04 * fps)
    leg_len = d["thigh"] + d["shin"]
    yaw_osc = -gait["pelvis_yaw"] * diff / leg_len
    wl = gauss_smooth(feet["left"]["weight"], 0.05 * fps)
    wr = gauss_smooth(feet["right"]["weight"], 0.05 * fps)
    roll = gait["pelvis_roll"] * (wl - wr) / np.maximum(wl + wr, 1e-6)
    climb = np.gradient(gauss_smooth(root[:, 1], 0.3 * fps)) * fps
    lean = gait["lean"] + 0.03 * np.clip(speed - 1.0, -0.5, 0.6) + 0.25 * np.clip(climb, 0, 0.5)
    R_pelvis = rot_axis("y", heading + yaw_osc) @ rot_axis("z", roll) @ rot_axis("x", gait["tilt"] + 0.3 * lean)
    R_pelvis = R_pelvis @ noise[0]
    root = root + smooth_noise(rng, n_frames, 3, 0.0008, fps)
    hips = {s: sk.find("thigh", s) for s in ("left", "right")}
    hip_off = {s: sk.rest[hips[s]] - sk.rest[0] for s in hips}
    root = limit_reach(root, R_pelvis, [hip_off["left"], hip_off["right"]],
                       [feet["left"]["ankle"], feet["right"]["ankle"]], [leg_len, leg_len],
                       [np.minimum(LEG_REACH - (LEG_REACH - PRESWING_REACH) * feet[s]["pre"],
                                   LEG_REACH - (LEG_REACH - LANDING_REACH) * feet[s]["landw"])
                        for s in ("left", "right")], fps)
    G[:, 0] = R_pelvis
    for s in ("left", "right"):
        F = feet[s]
        hj, th, sh, ft, toe = (sk.find(r, s) for r in ("hipjoint", "thigh", "shin", "foot", "toe"))
        G[:, hj] = R_pelvis
        hip = root + np.einsum("nij,j->ni", R_pelvis, hip_off[s])
        ank = F["ankle"]
        swivel = smooth_noise(rng, n_frames, 1, noise_std[th], fps)[:, 0]
        pole = yaw_dir(F["psi"] + swivel)
        knee = two_bone_ik(hip, ank, pole, d["thigh"], d["shin"])
        n_t = normalize(np.cross(ank - hip, pole))
        n_rest = np.array([-1.0, 0, 0])
        G[:, th] = align(knee - hip, n_t, sk.rest[sh] - sk.rest[th], n_rest)
        G[:, sh] = align(ank - knee, n_t, sk.rest[ft] - sk.rest[sh], n_rest)
        Rf = foot_rot(F["psi"], F["pitch"])
        # planted feet jitter less (the noise turns the foot about the ankle, moving the sole points)
        calm = 1 - 0.8 * gauss_smooth(F["stance"], 0.03 * fps)
        G[:, ft] = Rf @ blend(np.eye(3)[None], noise[ft], calm)
        G[:, toe] = foot_rot(F["psi"], F["pitch"] + F["bend"]) @ blend(np.eye(3)[None], noise[toe], calm)
        # feet: the ankle is where the plan put it; the foot noise only turns the foot about it
    # trunk
    R_chest = rot_axis("y", heading - gait["chest_counter"] * yaw_osc) @ rot_axis("z", -0.5 * roll) @ \
        rot_axis("x", lean)
    look = gauss_smooth(np.concatenate([heading[int(0.35 * fps):], np.repeat(heading[-1:], int(0.35 * fps))]),
                        0.15 * fps)
    look_pitch = gait["look_down"] + 0.35 * np.clip(np.abs(climb), 0, 0.5)
    R_head = rot_axis("y", look) @ rot_axis("x", look_pitch)
    spine = [sk.find(r) for r in ("spine0", "spine1", "spine2") if sk.find(r) >= 0]
    R_p0 = rot_axis("y", heading + yaw_osc) @ rot_axis("z", roll) @ rot_axis("x", 0.3 * lean)
    for k, j in enumerate(spine):
        G[:, j] = blend(R_p0, R_chest, np.full(n_frames, (k + 1) / len(spine))) @ noise[j]
    necks = [sk.find(r) for r in ("neck0", "neck1") if sk.find(r) >= 0]
    for k, j in enumerate(necks):
        G[:, j] = blend(R_chest, R_head, np.full(n_frames, (k + 1) / (len(necks) + 1))) @ noise[j]
    hd = sk.find("head")
    G[:, hd] = R_head @ noise[hd]
    for s in ("left", "right"):
        e = sk.find("eye", s)
        if e >= 0:
            G[:, e] = G[:, hd]
    # arms: swing against the legs
    body = rot_axis("y", heading - gait["chest_counter"] * yaw_osc)
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        c, u, fa, h = (sk.find(r, s) for r in ("collar", "uparm", "forearm", "hand"))
        G[:, c] = R_chest @ noise[c]
        phi = gait["arm_swing"] * (-sx) * diff / leg_len * np.clip(speed / 1.1, 0.2, 1.4) + gait["arm_fwd"]
        abd = gait["arm_abd"]
        d0 = np.array([sx * math.sin(abd), -math.cos(abd), 0.0])
        Rs = body @ rot_axis("x", -phi) @ rot_axis("x", 0.5 * lean)
        upd = np.einsum("nij,j->ni", Rs, d0)
        hinge = normalize(np.cross(upd, yaw_dir(heading)))
        flex = gait["elbow"] + 0.6 * np.maximum(phi, 0)
        fore = np.einsum("nij,nj->ni", rotvec_to_matrix(hinge * flex[:, None]), upd)
        rest_up = sk.rest[fa] - sk.rest[u]
        rest_fore = sk.rest[h] - sk.rest[fa]
        h_rest = normalize(np.cross(rest_up, np.array([0, 0, 1.0])))
        G[:, u] = align(upd, hinge, rest_up, h_rest) @ noise[u]
        G[:, fa] = align(fore, hinge, rest_fore, h_rest) @ noise[fa]
        G[:, h] = G[:, fa] @ noise[h]
        for r in ("hand2", "fingers", "thumb"):
            j = sk.find(r, s)
            if j >= 0:
                G[:, j] = G[:, h] @ noise[j]
    return G, root


# ----------------------------------------------------------------------------------------------
# BVH writer

def write_bvh(sk, G, root, fps, units):
    J = len(sk.names)
    children = {j: [k for k in range(J) if sk.parents[k] == j] for j in range(J)}
    lines = ["HIERARCHY"]
    axis_name = {"X": "Xrotation", "Y": "Yrotation", "Z": "Zrotation"}

    def emit(j, depth):
        ind = "\t" * depth
        p = sk.parents[j]
        off = (sk.rest[j] - sk.rest[p]) * units if p >= 0 else np.zeros(3)
        lines.append(ind + ("ROOT " if p < 0 else "JOINT ") + sk.names[j])
        lines.append(ind + "{")
        lines.append(ind + "\tOFFSET %.5f %.5f %.5f" % tuple(off))
        rot = " ".join(axis_name[a] for a in sk.orders[j])
        if p < 0:
            lines.append(ind + "\tCHANNELS 6 Xposition Yposition Zposition " + rot)
        else:
            lines.append(ind + "\tCHANNELS 3 " + rot)
        for k in children[j]:
            emit(k, depth + 1)
        if j in sk.end_sites:
            e = (sk.end_sites[j] - sk.rest[j]) * units
            lines.extend([ind + "\tEnd Site", ind + "\t{", ind + "\t\tOFFSET %.5f %.5f %.5f" % tuple(e), ind + "\t}"])
        lines.append(ind + "}")

    emit(0, 0)
    n = len(root)
    cols = [root * units]
    order_walk = []

    def walk(j):
        order_walk.append(j)
        for k in children[j]:
            walk(k)

    walk(0)
    for j in order_walk:
        p = sk.parents[j]
        L = G[:, j] if p < 0 else np.swapaxes(G[:, p], -1, -2) @ G[:, j]
        e = np.degrees(np.unwrap(euler_from_matrix(L, sk.orders[j]), axis=0))
        cols.append(e)
    data = np.concatenate(cols, 1)
    pos_fmt = "%.6f" if units < 10 else "%.4f"
    fmt = " ".join([pos_fmt] * 3 + ["%.4f"] * (data.shape[1] - 3))
    lines += ["MOTION", "Frames: %d" % n, "Frame Time: %.8f" % (1.0 / fps)]
    lines += [fmt % tuple(row) for row in data]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------------
# Generator

def sample_gait(rng, kind):
    return dict(
        sway=rng.uniform(0.3, 0.5),
        bob=rng.uniform(0.015, 0.035),
        pelvis_yaw=math.radians(rng.uniform(5, 9)),
        pelvis_roll=math.radians(rng.uniform(2, 4)),
        tilt=math.radians(rng.uniform(4, 9)),
        lean=math.radians(rng.uniform(2, 6)),
        chest_counter=rng.uniform(0.6, 1.0),
        look_down=math.radians(rng.uniform(4, 10) + (12 if kind == "stairs" else 0)),
        arm_swing=math.radians(rng.uniform(25, 45)),
        arm_fwd=math.radians(rng.uniform(0, 6)),
        arm_abd=math.radians(rng.uniform(6, 12)),
        elbow=math.radians(rng.uniform(12, 25)),
    )


def max_angle_step(sk, G):
    """Largest frame-to-frame change (radians) of any joint's local rotation."""
    P = np.array([p if p >= 0 else j for j, p in enumerate(sk.parents)])
    L = np.swapaxes(G[:, P], -1, -2) @ G
    L[:, 0] = G[:, 0]
    return float(rot_angle(np.swapaxes(L[:-1], -1, -2) @ L[1:]).max())


def make_gait(kind, seed, fps=120.0):
    """One clip: (BVH text, truth dict). See the module docstring."""
    if kind not in KINDS:
        raise ValueError("kind must be one of %s" % (KINDS,))
    naming = NAMINGS[int(seed) % 3]
    units = 100.0 if int(seed) % 2 == 1 else 1.0
    # The same seed again, a little slower, if the fastest swing turned a joint too quickly.
    for tempo in (1.0, 1.05, 1.1, 1.16, 1.23):
        rng = np.random.default_rng([int(seed), KINDS.index(kind), 7919])
        height = rng.uniform(1.5, 1.95)
        d = body_dims(height, rng)
        sk = make_skeleton(naming, d)
        gait = sample_gait(rng, kind)
        for attempt in range(20):
            plan = Plan(d, rng, psi0=math.radians(rng.uniform(-30, 30)) if kind == "turn" else 0.0, tempo=tempo)
            note = PLANNERS[kind](plan)
            if 6.0 <= plan.t <= 15.0:
                break
        duration = float(np.clip(plan.t, 6.0, 15.0))
        n_frames = int(round(duration * fps)) + 1
        feet = foot_trajectories(plan, fps, n_frames)
        G, root = pose_body(sk, d, plan, feet, gait, fps, n_frames, rng)
        if max_angle_step(sk, G) <= math.radians(MAX_STEP_DEG_120 * 120.0 / fps):
            break
    bvh = write_bvh(sk, G, root, fps, units)
    truth = {
        "kind": kind, "seed": int(seed), "fps": float(fps), "frames": n_frames, "units_per_metre": units,
        "naming": naming, "body_height_m": round(float(height), 4), "floor_height_m": 0.0,
        "contacts": {s: feet[s]["contacts"] for s in ("left", "right")},
        "support_heights_m": {s: feet[s]["supports"] for s in ("left", "right")},
        "slips_m": {s: feet[s]["slips"] for s in ("left", "right")},
        "terrain": {"axis": "+Z", "steps": [[round(a, 4), round(b, 4), round(h, 4)] for a, b, h in plan.terrain],
                    "doc": "support height (m) is h for a<=z<b per [a, b, h], else the floor 0; BVH frame, metres"},
        "notes": "%s; body %.2f m; naming %s; %s; step times x%.2f; frames 0-based inclusive; sole points "
                 "as in native/include/mimic/abstraction/foot_contacts.h; swing clearance is not claimed within %.2f s of "
                 "lift-off/touchdown" % (kind, height, naming, note, tempo, SWING_MARGIN_S),
    }
    return bvh, truth


# ----------------------------------------------------------------------------------------------
# Reader, FK and check

def read_bvh(text):
    """Minimal BVH reader: names, parents, offsets, channels, end sites, motion (frames, channels)."""
    tok = text.split()
    i = 0
    names, parents, offsets, channels, ends = [], [], [], [], {}
    stack = []
    last = -1
    while tok[i] != "MOTION":
        w = tok[i]
        if w in ("ROOT", "JOINT"):
            names.append(tok[i + 1])
            parents.append(stack[-1] if stack else -1)
            offsets.append(np.zeros(3))
            channels.append([])
            last = len(names) - 1
            i += 2
        elif w == "End":
            last = ("end", stack[-1])
            i += 2
        elif w == "{":
            stack.append(last)
            i += 1
        elif w == "}":
            stack.pop()
            i += 1
        elif w == "OFFSET":
            v = np.array([float(x) for x in tok[i + 1:i + 4]])
            cur = stack[-1]
            if isinstance(cur, tuple):
                ends[cur[1]] = v
            else:
                offsets[cur] = v
            i += 4
        elif w == "CHANNELS":
            k = int(tok[i + 1])
            channels[stack[-1]] = tok[i + 2:i + 2 + k]
            i += 2 + k
        else:
            i += 1
    n = int(tok[i + 2])
    ft = float(tok[i + 5])
    vals = np.array(tok[i + 6:], dtype=float)
    width = sum(len(c) for c in channels)
    motion = vals[:n * width].reshape(n, width)
    return dict(names=names, parents=parents, offsets=np.array(offsets), channels=channels, ends=ends,
                motion=motion, frame_time=ft)


def fk(b, rotations=True):
    """World positions (N,J,3) and rotations (N,J,3,3) and local rotations, in file units."""
    n = b["motion"].shape[0]
    J = len(b["names"])
    pos = np.zeros((n, J, 3))
    Rg = np.zeros((n, J, 3, 3))
    Rl = np.zeros((n, J, 3, 3))
    col = 0
    for j in range(J):
        ch = b["channels"][j]
        R = np.tile(np.eye(3), (n, 1, 1))
        t = np.zeros((n, 3))
        for k, c in enumerate(ch):
            v = b["motion"][:, col + k]
            if c.endswith("position"):
                t[:, "XYZ".index(c[0])] = v
            else:
                R = R @ rot_axis(c[0].lower(), np.radians(v))
        col += len(ch)
        Rl[:, j] = R
        p = b["parents"][j]
        if p < 0:
            pos[:, j] = b["offsets"][j] + t
            Rg[:, j] = R
        else:
            pos[:, j] = pos[:, p] + np.einsum("nij,j->ni", Rg[:, p], b["offsets"][j])
            Rg[:, j] = Rg[:, p] @ R
    return pos, Rg, Rl


def rest_positions(b):
    J = len(b["names"])
    P = np.zeros((J, 3))
    for j in range(J):
        p = b["parents"][j]
        P[j] = b["offsets"][j] + (P[p] if p >= 0 else 0)
    return P


def terrain_height(truth, p):
    s = p[..., 2]
    h = np.zeros(s.shape)
    for a, bb, y in truth.get("terrain", {}).get("steps", []):
        h = np.where((s >= a) & (s < bb), y, h)
    return h


def check(bvh_text, truth):
    """Verify a clip against its truth; returns (ok, messages, stats)."""
    b = read_bvh(bvh_text)
    upm = truth["units_per_metre"]
    naming = truth["naming"]
    fps = truth["fps"]
    pos, Rg, Rl = fk(b)
    pos = pos / upm
    rest = rest_positions(b) / upm
    idx = {nm: j for j, nm in enumerate(b["names"])}
    msgs = []
    stats = dict(max_stance_travel_m=0.0, max_travel_over_slip_m=-1.0, max_contact_height_err_m=0.0,
                 min_swing_clearance_m=1e9, max_angle_jump_deg=0.0, knee_min_deg=1e9, knee_max_deg=-1e9)
    n = pos.shape[0]
    if n != truth["frames"]:
        msgs.append("frames %d != truth %d" % (n, truth["frames"]))
    margin = int(round(SWING_MARGIN_S * fps))
    for side in ("left", "right"):
        foot = idx[joint_name(naming, "foot", side)]
        toe = idx[joint_name(naming, "toe", side)]
        sole = min(rest[toe][1], (rest[toe] + b["ends"][toe] / upm)[1])
        heel = pos[:, foot] + np.einsum("nij,j->ni", Rg[:, foot], np.array([0, sole - rest[foot][1], 0]))
        toep = pos[:, toe] + np.einsum("nij,j->ni", Rg[:, toe], np.array([0, sole - rest[toe][1], 0]))
        pts = dict(heel=heel, toe=toep)
        in_contact = np.zeros(n, dtype=bool)
        near = np.zeros(n, dtype=bool)
        for name, P in pts.items():
            for k, (a, e) in enumerate(truth["contacts"][side][name]):
                seg = P[a:e + 1]
                travel = np.linalg.norm((seg - seg[0])[:, [0, 2]], axis=1).max()
                slip = truth["slips_m"][side][name][k]
                sup = truth["support_heights_m"][side][name][k]
                herr = np.abs(seg[:, 1] - sup).max()
                stats["max_stance_travel_m"] = max(stats["max_stance_travel_m"], travel)
                stats["max_travel_over_slip_m"] = max(stats["max_travel_over_slip_m"], travel - slip)
                stats["max_contact_height_err_m"] = max(stats["max_contact_height_err_m"], herr)
                if travel > slip + 0.003:
                    msgs.append("%s %s contact %d-%d travels %.4f m > slip %.4f + 3 mm"
                                % (side, name, a, e, travel, slip))
                if herr > 0.01:
                    msgs.append("%s %s contact %d-%d height off support by %.4f m" % (side, name, a, e, herr))
                in_contact[a:e + 1] = True
                near[max(0, a - margin):a] = True
                near[e + 1:e + 1 + margin] = True
        swing = ~in_contact & ~near
        if swing.any():
            cl = np.minimum(heel[:, 1] - terrain_height(truth, heel), toep[:, 1] - terrain_height(truth, toep))[swing]
            stats["min_swing_clearance_m"] = min(stats["min_swing_clearance_m"], float(cl.min()))
            if cl.min() < 0.01:
                f = np.nonzero(swing)[0][np.argmin(cl)]
                msgs.append("%s swing clearance %.4f m at frame %d" % (side, cl.min(), f))
        hipj = idx[joint_name(naming, "thigh", side)]
        kn = idx[joint_name(naming, "shin", side)]
        th = normalize(pos[:, kn] - pos[:, hipj])
        sh = normalize(pos[:, foot] - pos[:, kn])
        knee = np.degrees(np.arccos(np.clip(np.sum(th * sh, -1), -1, 1)))
        stats["knee_min_deg"] = min(stats["knee_min_deg"], float(knee.min()))
        stats["knee_max_deg"] = max(stats["knee_max_deg"], float(knee.max()))
        if knee.min() < 3 or knee.max() > 140:
            msgs.append("%s knee angle range %.1f-%.1f deg outside [3, 140]" % (side, knee.min(), knee.max()))
    jump = np.degrees(rot_angle(np.swapaxes(Rl[:-1], -1, -2) @ Rl[1:]))
    stats["max_angle_jump_deg"] = float(jump.max())
    limit = 5.0 * 120.0 / fps
    if jump.max() > limit:
        f, j = np.unravel_index(np.argmax(jump), jump.shape)
        msgs.append("joint %s jumps %.2f deg at frame %d" % (b["names"][j], jump.max(), f))
    return not msgs, msgs, stats


# ----------------------------------------------------------------------------------------------
# A Mixamo-named target rig

_MIXAMO_PARTS = [("hips", None, (0.0, 0.0, 1.00)), ("spine", "hips", (0.0, 0.01, 1.10)), ("chest", "spine", (0.0, 0.01, 1.24)),
    ("upper_chest", "chest", (0.0, 0.0, 1.36)), ("neck", "upper_chest", (0.0, 0.0, 1.52)),
    ("head", "neck", (0.0, -0.01, 1.62)), ("head_end", "head", (0.0, -0.01, 1.80)),
    ("clavicle_l", "upper_chest", (0.05, 0.0, 1.47)), ("upper_arm_l", "clavicle_l", (0.17, 0.0, 1.46)),
    ("forearm_l", "upper_arm_l", (0.45, 0.01, 1.46)), ("hand_l", "forearm_l", (0.71, 0.0, 1.46)),
    ("hand_end_l", "hand_l", (0.80, 0.0, 1.46)),
    ("thigh_l", "hips", (0.09, 0.0, 0.96)), ("shin_l", "thigh_l", (0.09, -0.01, 0.53)),
    ("foot_l", "shin_l", (0.09, 0.02, 0.09)), ("toes_l", "foot_l", (0.09, -0.11, 0.025)),
    ("toes_end_l", "toes_l", (0.09, -0.19, 0.025))]

_MIXAMO_NAMES = {"hips": "Hips", "spine": "Spine", "chest": "Spine1", "upper_chest": "Spine2", "neck": "Neck",
     "head": "Head", "head_end": "HeadTop_End", "clavicle": "{S}Shoulder", "upper_arm": "{S}Arm",
     "forearm": "{S}ForeArm", "hand": "{S}Hand", "hand_end": "{S}HandMiddle1", "thigh": "{S}UpLeg",
     "shin": "{S}Leg", "foot": "{S}Foot", "toes": "{S}ToeBase", "toes_end": "{S}Toe_End"}
def _mixamo_joints(no_toe_end=False, no_toes=False):
    out = []
    for part, parent, head in _MIXAMO_PARTS:
        sides = ((part[:-2], "Left", 1.0), (part[:-2], "Right", -1.0)) if part.endswith("_l") else ((part, "", 1.0),)
        for base, S, sg in sides:
            if no_toe_end and base == "toes_end": continue
            if no_toes and base in ("toes", "toes_end"): continue
            pb = None if parent is None else (parent[:-2] if parent.endswith("_l") else parent)
            out.append(("mixamorig:" + _MIXAMO_NAMES[base].format(S=S), None if pb is None else "mixamorig:" + _MIXAMO_NAMES[pb].format(S=S),
                        np.array([sg * head[0], head[1], head[2]])))
    return out
def _rig_bvh(js, scale):
    # BVH Y up: (x, y, z)_blender -> (x, z, -y)
    pos = {n: p for n, _, p in js}
    kids = {}
    for n, par, _ in js: kids.setdefault(par, []).append(n)
    yup = lambda v: np.array([v[0], v[2], -v[1]]) * scale
    lines = []
    def emit(n, d):
        par = [p for m, p, _ in js if m == n][0]
        off = yup(pos[n] - (pos[par] if par else np.zeros(3))) if par else yup(pos[n])
        t = "  " * d
        lines.append(f"{t}{'ROOT' if par is None else 'JOINT'} {n}\n{t}{{\n{t}  OFFSET {off[0]:.5f} {off[1]:.5f} {off[2]:.5f}")
        lines.append(f"{t}  CHANNELS {'6 Xposition Yposition Zposition ' if par is None else '3 '}Zrotation Xrotation Yrotation")
        ch = kids.get(n, [])
        if not ch:
            # leaves: 3 cm on along the bone's way (a head up, toes forward); a leaf foot or
            # toe ends where the toe tip is (Toe_End's head)
            tip = np.array(_MIXAMO_PARTS[-1][2]) * np.array([np.sign(pos[n][0]) or 1.0, 1.0, 1.0])
            if n.endswith("Foot") or n.endswith("ToeBase"):
                site = yup(tip - pos[n])
            elif "Head" in n:
                site = yup(np.array([0.0, 0.0, 0.03]))
            elif "Toe_End" in n:
                site = yup(np.array([0.0, -0.03, 0.0]))
            else:
                site = yup(np.array([0.03 * np.sign(pos[n][0]), 0.0, 0.0]))
            lines.append(f"{t}  End Site\n{t}  {{\n{t}    OFFSET {site[0]:.5f} {site[1]:.5f} {site[2]:.5f}\n{t}  }}")
        for c in ch: emit(c, d + 1)
        lines.append(f"{t}}}")
    emit(kids[None][0], 0)
    nch = 6 + 3 * (len(js) - 1)
    root = yup(pos[kids[None][0]])
    frame = " ".join(f"{v:.5f}" for v in root) + " " + " ".join(["0"] * (nch - 3))
    return "HIERARCHY\n" + "\n".join(lines) + f"\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n{frame}\n"


def mixamo_rig_bvh(scale=1.0, toes="end"):
    """A Mixamo-named target rig (mixamorig: names, T-pose, facing -Y in Blender's axes, the
    humanoid of blender_tests/test_production_rigs.py: ankle 9 cm up, ToeBase 2.5 cm up 13 cm
    ahead) as one-frame BVH text, `scale` times 1.94 m tall. toes: "end" (ToeBase + Toe_End),
    "tip" (ToeBase only, its tip the end site), "none" (no toe bones: the foot's end site)."""
    return _rig_bvh(_mixamo_joints(toes == "tip", toes == "none"), scale)


# ----------------------------------------------------------------------------------------------
# CLI

def parse_seeds(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--seeds", default="1-3")
    ap.add_argument("--fps", type=float, default=120.0)
    a = ap.parse_args(argv)
    os.makedirs(a.out_dir, exist_ok=True)
    failed = False
    for kind in a.kinds.split(","):
        for seed in parse_seeds(a.seeds):
            bvh, truth = make_gait(kind, seed, a.fps)
            base = os.path.join(a.out_dir, "%s_%d" % (kind, seed))
            with open(base + ".bvh", "w") as f:
                f.write(bvh)
            with open(base + ".truth.json", "w") as f:
                json.dump(truth, f, indent=1)
            ok, msgs, st = check(bvh, truth)
            print("%s_%d: %s %d frames %.1f s %s; stance travel max %.1f mm (over slip %.1f mm), contact height "
                  "err %.1f mm, swing clearance min %.1f mm, angle jump max %.2f deg, knee %.0f-%.0f deg"
                  % (kind, seed, "ok" if ok else "FAIL", truth["frames"], (truth["frames"] - 1) / a.fps,
                     truth["naming"], 1000 * st["max_stance_travel_m"], 1000 * st["max_travel_over_slip_m"],
                     1000 * st["max_contact_height_err_m"], 1000 * st["min_swing_clearance_m"],
                     st["max_angle_jump_deg"], st["knee_min_deg"], st["knee_max_deg"]))
            for m in msgs[:10]:
                print("  " + m)
            failed = failed or not ok
    if failed:
        print("gait_clips: a check failed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""Generated clips with hands and knees on the floor, and a ladder climb with tagged rungs, with
ground truth, for testing body_holds.h (hands and knees on the floor, holds kept by the whole body).

`make_clip(kind, seed, fps)` returns (bvh_text, truth) for one of:

* pushup - a plank on hands and toes, 3-6 push-ups (the body turns about the toes, elbows bend);
* crawl  - hands and knees, 4-8 crawling steps (diagonal pairs: a hand and the other knee lift
           and move on together, the others stay);
* kneel  - kneeling upright on both knees, leaning forward onto both hands 2-3 times, sitting
           back onto the heels between (knees stay down throughout);
* climb  - a ladder: both feet and hands on rungs, the body climbs 4-7 rungs, one limb moving at
           a time; truth lists each hand hold on a rung (its rung's tag, frames, point).

Bodies, naming and units vary with the seed as in gait_clips.py (its skeletons, noise, BVH
writer): 1.5-1.95 m, proportions a few %, odd seeds centimetres, seed % 3 the naming. The BVH is
Y up, the character faces +Z (climb: the ladder is at +Z), the floor is y = 0.

Truth contacts are 0-based inclusive frame intervals of the hand joint heads (the hand role) and
the knee joint heads (the shin role) resting on the floor, with their heights above it (m).

Seeds 1-20 are for development; seeds >= 100 are reserved for tests (tests read only those).

    /usr/bin/python3 tools/floor_clips.py OUT_DIR --kinds pushup,crawl,kneel,climb --seeds 1-3 [--fps 60]
"""

import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gait_clips as gc  # noqa: E402

KINDS = ("pushup", "crawl", "kneel", "climb")
RUNG_SPACING = 0.28


def _fk_trunk(sk, G, root):
    """Positions (N, J, 3) of every joint whose global rotation is set, from its parent's."""
    N, J = G.shape[0], len(sk.names)
    P = np.zeros((N, J, 3))
    P[:, 0] = root
    for j in range(1, J):
        p = sk.parents[j]
        P[:, j] = P[:, p] + np.einsum("nij,j->ni", G[:, p], sk.rest[j] - sk.rest[p])
    return P


def _hinge_limb(G, sk, upper, lower, end, top, target, pole):
    """Two-bone IK: upper and lower bones of a limb from `top` to `target` bending towards `pole`."""
    L1 = np.linalg.norm(sk.rest[lower] - sk.rest[upper])
    L2 = np.linalg.norm(sk.rest[end] - sk.rest[lower])
    mid = gc.two_bone_ik(top, target, pole, L1, L2)
    n = gc.normalize(np.cross(target - top, pole - top))
    rest_u = sk.rest[lower] - sk.rest[upper]
    rest_l = sk.rest[end] - sk.rest[lower]
    rest_n = gc.normalize(np.cross(rest_u, np.array([0.3, 0.2, 1.0])))
    G[:, upper] = gc.align(mid - top, n, rest_u, rest_n)
    G[:, lower] = gc.align(target - mid, n, rest_l, rest_n)
    return mid


def _direct_leg(G, sk, thigh, shin, foot, hip, knee, ankle):
    """A leg whose knee and ankle are given (the knee at the thigh's length from the hip)."""
    rest_u = sk.rest[shin] - sk.rest[thigh]
    rest_l = sk.rest[foot] - sk.rest[shin]
    n = gc.normalize(np.cross(knee - hip, ankle - knee) + np.array([1e-6, 0, 0]))
    rest_n = np.array([-1.0, 0, 0])
    G[:, thigh] = gc.align(knee - hip, n, rest_u, rest_n)
    G[:, shin] = gc.align(ankle - knee, n, rest_l, rest_n)


def _step(t, t0, t1):
    return gc.minjerk(np.clip((t - t0) / max(t1 - t0, 1e-9), 0.0, 1.0))


class Body:
    def __init__(self, seed, kind):
        self.rng = np.random.default_rng([int(seed), KINDS.index(kind), 104729])
        self.naming = gc.NAMINGS[int(seed) % 3]
        self.units = 100.0 if int(seed) % 2 == 1 else 1.0
        self.height = self.rng.uniform(1.5, 1.95)
        self.d = gc.body_dims(self.height, self.rng)
        self.sk = gc.make_skeleton(self.naming, self.d)
        sk = self.sk
        self.j = {(r, s): sk.find(r, s) for r in ("hipjoint", "thigh", "shin", "foot", "toe", "collar", "uparm",
                                                    "forearm", "hand", "hand2", "fingers", "thumb", "eye")
                  for s in ("left", "right")}
        for r in ("spine0", "spine1", "spine2", "neck0", "neck1", "head"):
            self.j[(r, None)] = sk.find(r)

    def jn(self, role, side=None):
        return self.j[(role, side)]

    def trunk(self, G, R_pelvis, R_chest, R_head, noise):
        G[:, 0] = R_pelvis @ noise[0]
        spine = [self.jn(r) for r in ("spine0", "spine1", "spine2") if self.jn(r) >= 0]
        for k, j in enumerate(spine):
            G[:, j] = gc.blend(R_pelvis, R_chest, np.full(len(G), (k + 1) / len(spine))) @ noise[j]
        necks = [self.jn(r) for r in ("neck0", "neck1") if self.jn(r) >= 0]
        for k, j in enumerate(necks):
            G[:, j] = gc.blend(R_chest, R_head, np.full(len(G), (k + 1) / (len(necks) + 1))) @ noise[j]
        G[:, self.jn("head")] = R_head @ noise[self.jn("head")]
        for s in ("left", "right"):
            if self.jn("eye", s) >= 0:
                G[:, self.jn("eye", s)] = G[:, self.jn("head")]
            G[:, self.jn("hipjoint", s)] = G[:, 0]
            G[:, self.jn("collar", s)] = R_chest @ noise[self.jn("collar", s)]

    def hands_follow(self, G, R_hand, noise):
        for s in ("left", "right"):
            h = self.jn("hand", s)
            G[:, h] = R_hand[s]
            for r in ("hand2", "fingers", "thumb"):
                j = self.jn(r, s)
                if j >= 0:
                    G[:, j] = G[:, h] @ noise[j]


def _noise(body, n, fps, scale=1.0):
    rng = body.rng
    J = len(body.sk.names)
    return {j: gc.rotvec_to_matrix(gc.smooth_noise(rng, n, 3, math.radians(rng.uniform(0.1, 0.3)) * scale, fps))
            for j in range(J)}


def _flat_hand(psi=0.0):
    """A hand lying flat on the floor, fingers forward (+Z): rest direction (+-X) to +Z."""
    return {s: gc.rot_axis("y", np.full(1, psi + (-math.pi / 2 if s == "left" else math.pi / 2)))[0]
            for s in ("left", "right")}


def _hand_offsets(body):
    """Rest hand joint height above the palm when the hand lies flat (metres)."""
    return 0.022 * body.height


def make_pushup(body, fps):
    rng, d, sk = body.rng, body.d, body.sk
    reps = int(rng.integers(3, 7))
    period = rng.uniform(1.4, 2.2)
    settle = rng.uniform(0.5, 0.8)
    T = settle * 2 + reps * period
    n = int(round(T * fps)) + 1
    t = np.arange(n) / fps
    # phase 0 = up (arms straight-ish), 1 = down
    down = np.zeros(n)
    for r in range(reps):
        t0 = settle + r * period
        down += _step(t, t0, t0 + 0.5 * period) - _step(t, t0 + 0.5 * period, t0 + period)
    G = np.tile(np.eye(3), (n, len(sk.names), 1, 1))
    noise = _noise(body, n, fps)
    arm = d["uparm"] + d["forearm"]
    palm = _hand_offsets(body)
    width = d["shoulder_x"] * rng.uniform(1.0, 1.3)
    # Toes on the floor at z = 0: ankle above the toe tip; the body a line from the ankles.
    foot_pitch = math.radians(rng.uniform(55, 70))
    toe_vec = gc.rot_axis("x", np.full(1, foot_pitch))[0] @ np.array([0.0, d["ball_h"] - d["ankle_h"], d["heel_ball"] + d["ball_tip"]])
    ankle_h = -toe_vec[1] + 0.004
    body_len = d["shoulder_y"] - d["ankle_h"]
    sh_up = math.sqrt(max((0.97 * arm) ** 2 - 0.0, 0.0))  # shoulder height, arms near straight
    sh_down = rng.uniform(0.30, 0.40) * arm
    sh_h = sh_up + (sh_down - sh_up) * down + palm
    ang = np.arcsin(np.clip((sh_h - ankle_h) / body_len, -1, 1))  # body angle above horizontal
    ankle_z = -body_len * math.cos(math.asin((sh_up + palm - ankle_h) / body_len))
    R_body = gc.rot_axis("x", math.pi / 2 - ang)  # up (+Y) turned towards +Z by 90 deg - ang
    R_pelvis = R_body @ gc.rot_axis("x", np.full(n, math.radians(rng.uniform(-4, 4))))
    R_chest = R_body
    R_head = R_body @ gc.rot_axis("x", np.full(n, -math.radians(rng.uniform(40, 60))))
    ankle_mid = np.array([0.0, ankle_h, ankle_z])
    body.trunk(G, R_pelvis, R_chest, R_head, noise)
    # root: the pelvis on the line from the ankles, placed so the ankles land where planned
    hip_off = sk.rest[body.jn("thigh", "left")] - sk.rest[0]
    leg = d["thigh"] + d["shin"]
    root = np.zeros((n, 3))
    dirv = np.einsum("nij,j->ni", R_body, np.array([0.0, 1.0, 0.0]))
    root[:] = ankle_mid + dirv * (0.985 * leg) - np.einsum("nij,j->ni", R_pelvis, np.array([0.0, hip_off[1], 0.0]))
    G0 = G.copy()
    P = _fk_trunk(sk, G0, root)
    # hands on the floor below the shoulders (as placed when up)
    hands = {}
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        u = body.jn("uparm", s)
        hz = float(np.median(P[:, u, 2]))
        hands[s] = np.array([sx * width, palm, hz + rng.uniform(-0.02, 0.04)])
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        u, fa, h = body.jn("uparm", s), body.jn("forearm", s), body.jn("hand", s)
        target = np.tile(hands[s], (n, 1))
        pole = P[:, u] + np.array([sx * 0.4, 0.0, -0.6])
        _hinge_limb(G, sk, u, fa, h, P[:, u], target, pole)
    body.hands_follow(G, {s: np.tile(_flat_hand()[s], (n, 1, 1)) for s in ("left", "right")}, noise)
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        th, sh, ft, toe = (body.jn(r, s) for r in ("thigh", "shin", "foot", "toe"))
        hip = P[:, th]
        ankle = np.tile(ankle_mid + np.array([sx * d["hip_w"], 0.0, 0.0]), (n, 1))
        pole = hip + np.einsum("nij,j->ni", R_body, np.array([0.0, 0.0, -1.0]))  # knees towards the floor
        _hinge_limb(G, sk, th, sh, ft, hip, ankle, pole)
        G[:, ft] = gc.rot_axis("x", np.full(n, foot_pitch))  # foot pointing down onto the toes
        G[:, toe] = G[:, ft]
    truth_pts = {("hand", s): hands[s] for s in hands}
    return G, root, truth_pts, {"reps": reps, "period_s": round(period, 3)}


def make_crawl(body, fps):
    rng, d, sk = body.rng, body.d, body.sk
    steps = int(rng.integers(4, 9))
    stride = rng.uniform(0.12, 0.2) * body.height / 1.75
    cycle = rng.uniform(0.9, 1.4)
    settle = rng.uniform(0.5, 0.8)
    T = 2 * settle + steps * cycle / 2
    n = int(round(T * fps)) + 1
    t = np.arange(n) / fps
    noise = _noise(body, n, fps)
    palm = _hand_offsets(body)
    knee_h = 0.03 * body.height
    arm = d["uparm"] + d["forearm"]
    width = d["shoulder_x"]
    # limb s, kind: starts; pair A = left hand + right knee, pair B = right hand + left knee
    sh_h = 0.93 * arm + palm
    hip_h = knee_h + d["thigh"] * 0.985
    trunk_len = d["shoulder_y"] - d["hip_y"]
    hip_z0 = 0.0
    # horizontal trunk with a slight tilt
    tilt = math.asin(np.clip((sh_h - hip_h) / trunk_len, -0.6, 0.6))
    shoulder_z0 = hip_z0 + trunk_len * math.cos(tilt)
    pos = {("hand", "left"): shoulder_z0, ("hand", "right"): shoulder_z0,
           ("knee", "left"): hip_z0, ("knee", "right"): hip_z0}
    tracks = {k: np.zeros(n) for k in pos}
    lift = {k: np.zeros(n) for k in pos}
    swing = 0.42 * cycle
    events = []
    for i in range(steps):
        pair = [("hand", "left"), ("knee", "right")] if i % 2 == 0 else [("hand", "right"), ("knee", "left")]
        t0 = settle + i * cycle / 2
        events.append((t0, t0 + swing, pair))
    for k in pos:
        z = pos[k]
        tracks[k][:] = z
    for t0, t1, pair in events:
        for k in pair:
            s = _step(t, t0, t1)
            tracks[k] += stride * s
            lift[k] += np.sin(np.pi * np.clip((t - t0) / (t1 - t0), 0, 1)) * (0.06 if k[0] == "hand" else 0.035)
    G = np.tile(np.eye(3), (n, len(sk.names), 1, 1))
    hip_z = 0.5 * (tracks[("knee", "left")] + tracks[("knee", "right")])
    sh_z = 0.5 * (tracks[("hand", "left")] + tracks[("hand", "right")]) - 0.02
    ang = np.arctan2(sh_h - hip_h, sh_z - hip_z)
    R_body = gc.rot_axis("x", math.pi / 2 - ang)
    sway = 0.03 * np.sin(np.pi * (t - settle) / (cycle / 2) * 0.5)
    R_pelvis = R_body @ gc.rot_axis("y", np.radians(4) * np.sin(np.pi * (t - settle) / cycle))
    R_chest = R_body @ gc.rot_axis("y", -np.radians(4) * np.sin(np.pi * (t - settle) / cycle))
    R_head = R_body @ gc.rot_axis("x", np.full(n, -math.radians(rng.uniform(40, 60))))
    body.trunk(G, R_pelvis, R_chest, R_head, noise)
    hip_off = sk.rest[body.jn("thigh", "left")] - sk.rest[0]
    root = np.stack([sway, np.full(n, hip_h), hip_z], 1) - np.einsum("nij,j->ni", R_pelvis, np.array([0.0, hip_off[1], 0.0]))
    P = _fk_trunk(sk, G.copy(), root)
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        u, fa, h = body.jn("uparm", s), body.jn("forearm", s), body.jn("hand", s)
        target = np.stack([np.full(n, sx * width), palm + lift[("hand", s)], tracks[("hand", s)]], 1)
        pole = P[:, u] + np.array([sx * 0.4, 0.0, -0.6])
        _hinge_limb(G, sk, u, fa, h, P[:, u], target, pole)
        th, sh, ft, toe = (body.jn(r, s) for r in ("thigh", "shin", "foot", "toe"))
        hip = P[:, th]
        kz = tracks[("knee", s)]
        kx = hip[:, 0]
        # the knee on its track (planted between its steps) at the thigh's length from the hip:
        # its height follows (the kneecap rolls), lifted in the swing
        dz = kz - hip[:, 2]
        drop = np.sqrt(np.maximum(d["thigh"] ** 2 - dz ** 2, 1e-6))
        knee = np.stack([kx, np.minimum(hip[:, 1] - drop + lift[("knee", s)], hip[:, 1] - 0.05), kz], 1)
        knee = hip + gc.normalize(knee - hip) * d["thigh"]
        ankle = knee + np.stack([np.zeros(n), np.full(n, 0.06 * body.height * 0.3),
                                 np.full(n, -d["shin"] * 0.995)], 1)
        ankle[:, 1] = knee[:, 1] + 0.02
        ankle = knee + gc.normalize(ankle - knee) * d["shin"]
        _direct_leg(G, sk, th, sh, ft, hip, knee, ankle)
        G[:, ft] = gc.rot_axis("x", np.full(n, math.radians(160)))
        G[:, toe] = G[:, ft]
    body.hands_follow(G, {s: np.tile(_flat_hand()[s], (n, 1, 1)) for s in ("left", "right")}, noise)
    return G, root, None, {"steps": steps, "stride_m": round(stride, 3)}


def make_kneel(body, fps):
    rng, d, sk = body.rng, body.d, body.sk
    leans = int(rng.integers(2, 4))
    settle = rng.uniform(0.6, 0.9)
    down_s, hold_s, up_s, sit_s = rng.uniform(0.7, 1.0), rng.uniform(0.6, 1.2), rng.uniform(0.7, 1.0), rng.uniform(0.8, 1.2)
    per = down_s + hold_s + up_s + sit_s
    T = 2 * settle + leans * per
    n = int(round(T * fps)) + 1
    t = np.arange(n) / fps
    noise = _noise(body, n, fps)
    palm = _hand_offsets(body)
    knee_h = 0.03 * body.height
    lean = np.zeros(n)   # 0 upright, 1 on the hands
    sit = np.zeros(n)    # 0 upright kneeling, 1 sitting back on the heels
    for i in range(leans):
        t0 = settle + i * per
        lean += _step(t, t0, t0 + down_s) - _step(t, t0 + down_s + hold_s, t0 + down_s + hold_s + up_s)
        t1 = t0 + down_s + hold_s + up_s
        sit += _step(t, t1, t1 + 0.5 * sit_s) - _step(t, t1 + 0.5 * sit_s, t1 + sit_s)
    G = np.tile(np.eye(3), (n, len(sk.names), 1, 1))
    # the thigh turns back about the knee when sitting; the trunk leans forward onto the hands
    thigh_ang = np.radians(rng.uniform(-5, 5)) - sit * np.radians(rng.uniform(55, 70)) + lean * np.radians(20)
    knees = {s: np.array([(1 if s == "left" else -1) * d["hip_w"], knee_h, 0.0]) for s in ("left", "right")}
    hip_mid = np.stack([np.zeros(n), knee_h + d["thigh"] * np.cos(thigh_ang), -d["thigh"] * np.sin(thigh_ang)], 1)
    trunk_ang = lean * np.radians(rng.uniform(80, 88)) + np.radians(rng.uniform(0, 6))
    R_pelvis = gc.rot_axis("x", trunk_ang * 0.8)
    R_chest = gc.rot_axis("x", trunk_ang)
    R_head = R_chest @ gc.rot_axis("x", -0.6 * trunk_ang)
    body.trunk(G, R_pelvis, R_chest, R_head, noise)
    hip_off = sk.rest[body.jn("thigh", "left")] - sk.rest[0]
    root = hip_mid - np.einsum("nij,j->ni", R_pelvis, np.array([0.0, hip_off[1], 0.0]))
    P = _fk_trunk(sk, G.copy(), root)
    arm = d["uparm"] + d["forearm"]
    hands = {}
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        u, fa, h = body.jn("uparm", s), body.jn("forearm", s), body.jn("hand", s)
        full = lean > 0.999
        sh_at = P[full, u].mean(axis=0) if full.any() else P[-1, u]
        dy = sh_at[1] - palm
        if dy > 0.9 * arm:
            raise ValueError("kneel: the floor out of the body's own reach")
        floor_pt = np.array([sx * d["shoulder_x"] * 1.05, palm, sh_at[2] + math.sqrt((0.9 * arm) ** 2 - dy ** 2) * 0.6])
        hands[s] = floor_pt
        hang = P[:, u] + np.array([sx * 0.05, -0.9 * arm, 0.08])
        w = gc.minjerk(np.clip(lean * 1.15, 0, 1))[:, None]
        target = hang * (1 - w) + floor_pt * w
        pole = P[:, u] + np.array([sx * 0.4, -0.2, -0.6])
        _hinge_limb(G, sk, u, fa, h, P[:, u], target, pole)
        th, sh, ft, toe = (body.jn(r, s) for r in ("thigh", "shin", "foot", "toe"))
        knee = np.tile(knees[s], (n, 1)).astype(float)
        knee[:, 0] = P[:, th, 0]
        kd = P[:, th] - knee
        knee = P[:, th] - gc.normalize(kd) * d["thigh"]  # the thigh's length from the hip, on the line
        ankle = knee + np.array([0.0, 0.04, -d["shin"]])
        ankle = knee + gc.normalize(ankle - knee) * d["shin"]
        _direct_leg(G, sk, th, sh, ft, P[:, th], knee, ankle)
        G[:, ft] = gc.rot_axis("x", np.full(n, math.radians(160)))
        G[:, toe] = G[:, ft]
    flat = _flat_hand()
    Rh = {}
    for s in ("left", "right"):
        w = np.clip(lean * 1.15, 0, 1)
        Rh[s] = gc.blend(G[:, body.jn("forearm", s)], np.tile(flat[s], (n, 1, 1)), w)
    body.hands_follow(G, Rh, noise)
    return G, root, None, {"leans": leans}


def make_climb(body, fps):
    """Ladder at z = ladder_z (the character faces it, +Z); rungs every RUNG_SPACING from 0.28."""
    rng, d, sk = body.rng, body.d, body.sk
    climbs = int(rng.integers(4, 8))
    move_s = rng.uniform(0.5, 0.8)
    pause_s = rng.uniform(0.15, 0.35)
    settle = rng.uniform(0.6, 0.9)
    ladder_z = 0.30 * body.height / 1.75
    width = rng.uniform(0.2, 0.24)
    rung_y = lambda k: RUNG_SPACING * (k + 1)
    arm = d["uparm"] + d["forearm"]
    # start: feet on rung 0, hands on the rungs near shoulder height and one above
    foot_k = {"left": 1, "right": 0}
    low = int(round((rung_y(0) + 1.12 * body.height / 1.75) / RUNG_SPACING)) - 1
    hand_k = {"left": low, "right": low + 1}
    order = []
    for c in range(climbs):
        order += [("hand", "left" if c % 2 == 0 else "right"), ("foot", "right" if c % 2 == 0 else "left")]
    T = 2 * settle + len(order) * (move_s + pause_s)
    n = int(round(T * fps)) + 1
    t = np.arange(n) / fps
    rung_at = {(k, s): np.zeros(n) for k in ("hand", "foot") for s in ("left", "right")}
    holds = {(k, s): [] for k in ("hand", "foot") for s in ("left", "right")}
    cur = {("hand", s): float(hand_k[s]) for s in ("left", "right")}
    cur.update({("foot", s): float(foot_k[s]) for s in ("left", "right")})
    off = {("hand", s): np.zeros(n) for s in ("left", "right")}
    off.update({("foot", s): np.zeros(n) for s in ("left", "right")})
    for key in rung_at:
        rung_at[key][:] = cur[key]
    hold_start = {key: 0 for key in rung_at}
    for i, key in enumerate(order):
        t0 = settle + i * (move_s + pause_s)
        t1 = t0 + move_s
        # the other hand is a rung higher or lower: climb past it
        step = 2.0 if key[0] == "hand" else 1.0
        if key[0] == "hand":
            other = ("hand", "right" if key[1] == "left" else "left")
            step = cur[other] + 1.0 - cur[key]
        else:
            other = ("foot", "right" if key[1] == "left" else "left")
            step = max(1.0, cur[other] + 1.0 - cur[key])
        s = _step(t, t0, t1)
        rung_at[key] += step * s
        off[key] += np.sin(np.pi * np.clip((t - t0) / (t1 - t0), 0, 1)) * 0.08
        f0, f1 = int(math.ceil(t0 * fps)), int(math.floor(t1 * fps))
        holds[key].append((hold_start[key], f0 - 1, cur[key]))
        hold_start[key] = f1 + 1
        cur[key] += step
    for key in rung_at:
        holds[key].append((hold_start[key], n - 1, cur[key]))
    G = np.tile(np.eye(3), (n, len(sk.names), 1, 1))
    noise = _noise(body, n, fps)
    # the body rises with the feet: hips above the mean foot rung
    low_foot = RUNG_SPACING * (np.minimum(rung_at[("foot", "left")], rung_at[("foot", "right")]) + 1)
    low_hand = RUNG_SPACING * (np.minimum(rung_at[("hand", "left")], rung_at[("hand", "right")]) + 1)
    from_feet = low_foot + 0.80 * (d["thigh"] + d["shin"]) + d["ankle_h"]
    from_hands = low_hand - (d["shoulder_y"] - d["hip_y"]) + 0.2 * arm
    hip_y = gc.gauss_smooth(np.minimum(from_feet, from_hands), 0.15 * fps)
    sway = 0.025 * np.sin(2 * np.pi * t / (2 * (move_s + pause_s)))
    lean = np.radians(rng.uniform(4, 10))
    R_pelvis = gc.rot_axis("x", np.full(n, lean)) @ gc.rot_axis("z", np.radians(3) * np.sin(np.pi * t / (move_s + pause_s)))
    R_chest = gc.rot_axis("x", np.full(n, lean * 0.5))
    R_head = gc.rot_axis("x", np.full(n, -math.radians(rng.uniform(5, 20))))
    body.trunk(G, R_pelvis, R_chest, R_head, noise)
    hip_off = sk.rest[body.jn("thigh", "left")] - sk.rest[0]
    hip_z = ladder_z - rng.uniform(0.30, 0.36) * body.height / 1.75
    root = np.stack([sway, hip_y, np.full(n, hip_z)], 1) - np.einsum("nij,j->ni", R_pelvis, np.array([0.0, hip_off[1], 0.0]))
    P = _fk_trunk(sk, G.copy(), root)
    grip = 0.025 * body.height / 1.75  # hand joint above and before the rung's axis
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        u, fa, h = body.jn("uparm", s), body.jn("forearm", s), body.jn("hand", s)
        hy = RUNG_SPACING * (rung_at[("hand", s)] + 1) + grip + off[("hand", s)] * 0.3
        target = np.stack([np.full(n, sx * width), hy, ladder_z - 0.03 - off[("hand", s)]], 1)
        reach = np.linalg.norm(target - P[:, u], axis=1)
        if reach.max() > 0.985 * arm:
            f = int(reach.argmax()); raise ValueError("climb: hand out of reach %.3f of %.3f at %d of %d: hand %s shoulder %s" % (reach.max(), arm, f, n, target[f].round(2), P[f, u].round(2)))
        pole = P[:, u] + np.array([sx * 0.5, -0.6, -0.3])
        _hinge_limb(G, sk, u, fa, h, P[:, u], target, pole)
        th, sh, ft, toe = (body.jn(r, s) for r in ("thigh", "shin", "foot", "toe"))
        fy = RUNG_SPACING * (rung_at[("foot", s)] + 1) + d["ankle_h"] + off[("foot", s)] * 0.5
        ankle = np.stack([np.full(n, sx * width * 0.8), fy, ladder_z - d["heel_ball"] * 0.6 - off[("foot", s)]], 1)
        leg = np.linalg.norm(ankle - P[:, th], axis=1)
        if leg.max() > 0.99 * (d["thigh"] + d["shin"]):
            raise ValueError("climb: foot out of the body's own reach %.3f" % (leg.max() / (d["thigh"] + d["shin"])))
        pole = P[:, th] + np.array([0.0, 0.3, 1.0])
        _hinge_limb(G, sk, th, sh, ft, P[:, th], ankle, pole)
        G[:, ft] = np.tile(np.eye(3), (n, 1, 1))
        G[:, toe] = G[:, ft]
    Rh = {s: gc.rot_axis("y", np.full(n, -math.pi / 2 if s == "left" else math.pi / 2)) @
          gc.rot_axis("x", np.full(n, math.radians(60))) for s in ("left", "right")}
    body.hands_follow(G, Rh, noise)
    tags = []
    hold_truth = []
    for s in ("left", "right"):
        sx = 1 if s == "left" else -1
        for f0, f1, k in holds[("hand", s)]:
            if f1 - f0 < int(0.2 * fps):
                continue
            name = "rung_%d_%s" % (int(k), s[0])
            loc = [sx * width, RUNG_SPACING * (int(k) + 1), ladder_z - 0.03]  # BVH frame (Y up), metres
            tags.append({"name": name, "type": "FIXED", "location_bvh_m": loc})
            hold_truth.append({"side": s, "tag": name, "frames": [int(f0), int(f1)]})
    return G, root, None, {"rungs_climbed": climbs, "ladder_z_m": ladder_z, "tags": tags, "hand_holds": hold_truth,
                           "grip_m": grip}


MAKERS = {"pushup": make_pushup, "crawl": make_crawl, "kneel": make_kneel, "climb": make_climb}


def floor_contacts(sk, G, root, fps, joint, height_tol=0.08, speed_tol=0.03, min_s=0.15):
    """Truth contacts of one joint head: frames within height_tol of the floor and slower than
    speed_tol (unsmoothed, exact positions), runs of at least min_s."""
    P = _fk_trunk(sk, G, root)[:, joint]
    v = np.zeros(len(P))
    v[1:] = np.linalg.norm(np.diff(P, axis=0), axis=1) * fps
    v[0] = v[1] if len(v) > 1 else 0.0
    on = (P[:, 1] < height_tol) & (v < speed_tol)
    out = []
    f = 0
    while f < len(on):
        if not on[f]:
            f += 1
            continue
        e = f
        while e + 1 < len(on) and on[e + 1]:
            e += 1
        if (e - f + 1) >= min_s * fps:
            out.append([int(f), int(e), round(float(np.median(P[f:e + 1, 1])), 4)])
        f = e + 1
    return out


def make_clip(kind, seed, fps=60.0):
    if kind not in KINDS:
        raise ValueError("kind must be one of %s" % (KINDS,))
    for attempt in range(10):
        body = Body(int(seed) * 17 + attempt if attempt else int(seed), kind)
        try:
            G, root, _, note = MAKERS[kind](body, fps)
            break
        except ValueError:
            continue
    else:
        raise ValueError("%s seed %s: no body could make the clip" % (kind, seed))
    sk = body.sk
    bvh = gc.write_bvh(sk, G, root, fps, body.units)
    contacts = {}
    for s in ("left", "right"):
        contacts["%s_hand" % s] = floor_contacts(sk, G, root, fps, body.jn("hand", s))
        contacts["%s_knee" % s] = floor_contacts(sk, G, root, fps, body.jn("shin", s))
    truth = {"kind": kind, "seed": int(seed), "fps": float(fps), "frames": int(len(root)), "units_per_metre": body.units,
             "naming": body.naming, "body_height_m": round(float(body.height), 4), "floor_height_m": 0.0,
             "contacts": contacts, "note": note,
             "joints": {"left_hand": sk.names[body.jn("hand", "left")], "right_hand": sk.names[body.jn("hand", "right")],
                        "left_knee": sk.names[body.jn("shin", "left")], "right_knee": sk.names[body.jn("shin", "right")]}}
    return bvh, truth


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--fps", type=float, default=60.0)
    a = ap.parse_args(argv)
    os.makedirs(a.out_dir, exist_ok=True)
    for kind in a.kinds.split(","):
        for seed in gc.parse_seeds(a.seeds):
            bvh, truth = make_clip(kind, seed, a.fps)
            base = os.path.join(a.out_dir, "%s_%03d" % (kind, seed))
            with open(base + ".bvh", "w") as f:
                f.write(bvh)
            with open(base + ".json", "w") as f:
                json.dump(truth, f, indent=1)
            print(base + ".bvh", {k: len(v) for k, v in truth["contacts"].items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Bone geometry for building a Blender armature from a native skeleton (bpy-free).

Blender bones need a tail; a BVH joint only has a head. Tails follow Blender's own importer:
the single child's head, else the mean of the children's heads, else the End Site, else the
parent's direction. Tails do not change any posed head position, only how bones look.
"""

import numpy as np

MIN_BONE_LENGTH_M = 0.01  # shorter bones are lengthened along their direction (Blender drops zero-length bones)


def bone_tails(heads, parents, end_sites_ms, has_end_site):
    """heads (J, 3) model-space metres; end_sites_ms (J, 3) end-site offsets already in model space.

    Returns tails (J, 3), every bone at least MIN_BONE_LENGTH_M long.
    """
    heads = np.asarray(heads, dtype=np.float64)
    count = len(heads)
    children = [[] for _ in range(count)]
    for j in range(1, count):
        children[parents[j]].append(j)
    tails = np.empty_like(heads)
    for j in range(count):
        kids = [k for k in children[j] if np.linalg.norm(heads[k] - heads[j]) > 1e-9]
        if len(kids) == 1:
            tail = heads[kids[0]]
        elif kids:
            tail = heads[kids].mean(axis=0)
            if np.linalg.norm(tail - heads[j]) < MIN_BONE_LENGTH_M:
                # e.g. hips between legs and spine: point at the child farthest away
                far = max(kids, key=lambda k: np.linalg.norm(heads[k] - heads[j]))
                tail = heads[far]
        elif has_end_site[j] and np.linalg.norm(end_sites_ms[j]) > 1e-9:
            tail = heads[j] + end_sites_ms[j]
        elif parents[j] >= 0 and np.linalg.norm(heads[j] - heads[parents[j]]) > 1e-9:
            direction = heads[j] - heads[parents[j]]
            tail = heads[j] + 0.5 * direction
        else:
            tail = heads[j] + np.array([0.0, 0.0, 0.1])
        direction = tail - heads[j]
        length = np.linalg.norm(direction)
        if length < MIN_BONE_LENGTH_M:
            direction = direction / length if length > 1e-12 else np.array([0.0, 0.0, 1.0])
            tail = heads[j] + direction * MIN_BONE_LENGTH_M
        tails[j] = tail
    return tails


def continuous_quaternions(quats):
    """Flip signs along axis 0 so consecutive quaternions share a hemisphere.

    quats (F, J, 4) (w, x, y, z). Linear key interpolation between q and -q would pass through
    zero; keeping dot(q[f], q[f-1]) >= 0 keeps every joint's curves continuous.
    """
    quats = np.array(quats, dtype=np.float64, copy=True)
    if len(quats) < 2:
        return quats
    dots = np.einsum("fjc,fjc->fj", quats[1:], quats[:-1])
    flips = np.cumprod(np.where(dots < 0.0, -1.0, 1.0), axis=0)
    quats[1:] *= flips[:, :, None]
    return quats


def rotate(quats, vectors):
    """Rotate vectors (..., 3) by unit quaternions (..., 4) (w, x, y, z)."""
    quats = np.asarray(quats, dtype=np.float64)
    vectors = np.asarray(vectors, dtype=np.float64)
    w = quats[..., :1]
    xyz = quats[..., 1:]
    t = 2.0 * np.cross(xyz, vectors)
    return vectors + w * t + np.cross(xyz, t)


def matrices_to_quaternions(rotations):
    """(N, 3, 3) rotation matrices -> (N, 4) unit quaternions (w, x, y, z), Shepperd's method."""
    m = np.asarray(rotations, dtype=np.float64)
    out = np.empty((len(m), 4))
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    for i, r in enumerate(m):
        # Pick the largest of w, x, y, z to divide by: stable for every rotation.
        candidates = [trace[i], r[0, 0], r[1, 1], r[2, 2]]
        k = int(np.argmax(candidates))
        if k == 0:
            s = 2.0 * np.sqrt(max(1.0 + trace[i], 1e-300))
            q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
        elif k == 1:
            s = 2.0 * np.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 1e-300))
            q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
        elif k == 2:
            s = 2.0 * np.sqrt(max(1.0 + r[1, 1] - r[0, 0] - r[2, 2], 1e-300))
            q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
        else:
            s = 2.0 * np.sqrt(max(1.0 + r[2, 2] - r[0, 0] - r[1, 1], 1e-300))
            q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
        q = np.asarray(q)
        out[i] = q / np.linalg.norm(q)
    return out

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
    """(N, 3, 3) rotation matrices -> (N, 4) unit quaternions (w, x, y, z).

    Shepperd's method, vectorised: each row divides by the largest of |w|, |x|, |y|, |z|,
    which is stable for every rotation (including 180-degree turns).
    """
    m = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    m00, m01, m02 = m[:, 0, 0], m[:, 0, 1], m[:, 0, 2]
    m10, m11, m12 = m[:, 1, 0], m[:, 1, 1], m[:, 1, 2]
    m20, m21, m22 = m[:, 2, 0], m[:, 2, 1], m[:, 2, 2]
    # Four candidate quaternions, each scaled by 4 times one of its components.
    cands = np.stack([
        np.stack([1 + m00 + m11 + m22, m21 - m12, m02 - m20, m10 - m01], axis=-1),
        np.stack([m21 - m12, 1 + m00 - m11 - m22, m01 + m10, m02 + m20], axis=-1),
        np.stack([m02 - m20, m01 + m10, 1 - m00 + m11 - m22, m12 + m21], axis=-1),
        np.stack([m10 - m01, m02 + m20, m12 + m21, 1 - m00 - m11 + m22], axis=-1),
    ], axis=1)
    diag = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], axis=-1)
    best = np.argmax(diag, axis=1)
    q = cands[np.arange(len(m)), best]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def quat_multiply(a, b):
    """Hamilton product of (..., 4) quaternions (w, x, y, z)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conjugate(q):
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quaternions_to_matrices(q):
    """(..., 4) unit quaternions (w, x, y, z) -> (..., 3, 3) rotation matrices."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def unscaled(m):
    """A 4x4 transform with the scale taken out of its axes (a rigid frame, same translation)."""
    out = np.array(m, dtype=np.float64, copy=True)
    out[:3, :3] /= np.linalg.norm(out[:3, :3], axis=0)
    return out

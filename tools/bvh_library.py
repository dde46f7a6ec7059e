"""A mocap library made from the real CMU clips in ../shared/data: cut segments, shifted roots.

    python3 tools/bvh_library.py OUT_DIR [--count 200] [--frames 240]

Each clip is a segment of one CMU clip (starts spread over the clip) whose root is moved
sideways by a few centimetres per copy, so every file differs and every one is real motion.
Used by tools/bench_batch.py and the batch tests; the clips are never copied into the repository.
"""

import argparse
import os

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED_BVH = os.path.join(os.path.dirname(REPO), "shared", "data", "bvh")
SOURCES = ("cmu_14_37_drink_soda.bvh", "cmu_14_04_drink_soda_screw_cap.bvh",
           "cmu_14_30_stepstool_hand_on_chin.bvh", "cmu_131_01_start_walk_stop.bvh")


def split_bvh(path):
    """(hierarchy text up to 'MOTION\\n', frame time line, [frame lines])."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    head, motion = text.split("MOTION", 1)
    lines = motion.strip("\r\n").splitlines()
    frame_time = next(line for line in lines if line.strip().startswith("Frame Time"))
    first = lines.index(frame_time) + 1
    return head + "MOTION\n", frame_time.strip(), [line for line in lines[first:] if line.strip()]


def write_clip(path, head, frame_time, frames, root_shift=0.0):
    """A BVH of `frames` (lines); root_shift is added to the root's first position channel."""
    if root_shift:
        shifted = []
        for line in frames:
            values = line.split()
            values[0] = f"{float(values[0]) + root_shift:.5f}"
            shifted.append(" ".join(values))
        frames = shifted
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"{head}Frames: {len(frames)}\n{frame_time}\n")
        f.write("\n".join(frames) + "\n")


def make_library(out_dir, count, frames=240, sources=SOURCES):
    """`count` clips of `frames` frames each in out_dir, round-robin over `sources`; returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    parsed = [split_bvh(os.path.join(SHARED_BVH, s)) for s in sources]
    per_source = [0] * len(parsed)
    paths = []
    for i in range(count):
        s = i % len(parsed)
        head, frame_time, rows = parsed[s]
        k = per_source[s]
        per_source[s] += 1
        starts = max(1, (len(rows) - frames) // 60)  # segment starts 60 frames (0.5 s) apart
        start = (k % starts) * 60
        shift = (k // starts) * 2.0  # a further copy of the same segment: root 2 units sideways
        name = f"{os.path.splitext(sources[s])[0]}_{start:04d}_{k:03d}.bvh"
        path = os.path.join(out_dir, name)
        write_clip(path, head, frame_time, rows[start:start + frames], shift)
        paths.append(path)
    return paths


def write_broken(path, source=SOURCES[0]):
    """A clip cut off in the middle of its hierarchy: the BVH reader refuses it naming the line."""
    head, _, _ = split_bvh(os.path.join(SHARED_BVH, source))
    with open(path, "w", encoding="utf-8") as f:
        f.write(head[:len(head) // 2])
    return path


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out")
    p.add_argument("--count", type=int, default=200)
    p.add_argument("--frames", type=int, default=240)
    a = p.parse_args()
    print("\n".join(make_library(a.out, a.count, a.frames)))

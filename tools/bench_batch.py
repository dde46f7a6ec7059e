"""Batch throughput: a generated library of real clips through addon/batch.py.

    python3 tools/bench_batch.py [--count 200] [--frames 480] [--workers 0 1 2] [--no-plots] [--blender] [--keep DIR]

Makes COUNT clips from the CMU clips in ../shared/data (tests/fixtures/bvh_library.py: cut segments,
shifted roots), then runs the same batch (derived nine-year-old target, a mouth tag on each rig's
head bone) with `--workers 0` (a plain loop in one process, no Dask), 1 and 2 (LocalCluster), each
from scratch (--force). Reports wall time, clips/s, frames/s, the cluster's start-up and, against
the loop, the Dask overhead per task: (wall with 1 worker - loop wall - start-up) / COUNT.
The machine's load average is printed with each row: on a shared machine, read them with it.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(REPO, "tests"))  # a tool using a test fixture: the clip library
from fixtures import bvh_library  # noqa: E402

TAGS = {"daz": {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "head",
                                        "offset": [0, -0.10, 0.01], "epsilon": 0.15}]},
        "cmu": {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "Head",
                                        "offset": [0, -0.10, 0.01], "epsilon": 0.15}]}}


def load_average():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=200)
    p.add_argument("--frames", type=int, default=480)
    p.add_argument("--workers", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--blender", action="store_true", help="the batch inside Blender (Blender workers, result.blend)")
    p.add_argument("--keep", help="make the library and outputs here (kept) instead of a temporary folder")
    a = p.parse_args()
    root = a.keep or tempfile.mkdtemp(prefix="mimic-bench-batch-")
    try:
        clips = os.path.join(root, "clips")
        paths = bvh_library.make_library(clips, a.count, a.frames)
        for path in paths:  # the 3dsMax-named walk names its head 'Head'
            kind = "cmu" if "131_01" in path else "daz"
            with open(os.path.splitext(path)[0] + ".tags.json", "w") as f:
                json.dump(TAGS[kind], f)
        print(f"library: {len(paths)} clips of {a.frames} frames (120 Hz) in {clips}; load average {load_average()}")
        results = {}
        for workers in a.workers:
            out = os.path.join(root, f"out-{workers}")
            script = os.path.join(REPO, "addon", "batch.py")
            run = (["blender", "-b", "--factory-startup", "--python-exit-code", "1", "-P", script, "--"] if a.blender
                   else ["/usr/bin/python3", script])
            cmd = run + [clips, "--out", out, "--target-age", "9", "--workers", str(workers), "--force",
                         "--no-progress"]
            if a.no_plots:
                cmd.append("--no-plots")
            start = time.perf_counter()
            r = subprocess.run(cmd, capture_output=True, text=True)
            wall = time.perf_counter() - start
            if r.returncode != 0 or not os.path.exists(os.path.join(out, "summary.json")):
                print(r.stderr[-3000:])
                raise SystemExit(f"batch with --workers {workers} exited {r.returncode}")
            with open(os.path.join(out, "summary.json")) as f:
                summary = json.load(f)
            jobs = summary["jobs"]
            frames = sum(j["frames"] for j in jobs)
            job_seconds = sum(j["seconds"] for j in jobs)
            results[workers] = (wall, summary["cluster"].get("start_s", 0.0), job_seconds)
            label = "plain loop (no Dask)" if workers == 0 else f"Dask LocalCluster, {workers} worker(s)"
            print(f"{label:>34}: {wall:7.1f} s wall, {len(jobs) / wall:6.2f} clips/s, {frames / wall:8.0f} frames/s; "
                  f"mean job {job_seconds / len(jobs) * 1000:.0f} ms; load average after {load_average()}")
        if 0 in results and 1 in results:
            (loop, _, loop_jobs), (one, start, one_jobs) = results[0], results[1]
            # Outside the jobs: start-up, hashing, summaries (both), and Dask's scheduling, transfer and
            # result handling (Dask only). The jobs' own time moves with the machine's load; this does less.
            outside = ((one - one_jobs) - (loop - loop_jobs)) / a.count
            print(f"Dask, 1 worker against the loop: cluster start-up {start:.1f} s; wall difference "
                  f"{(one - loop) / a.count * 1000:.0f} ms per task, of which outside the jobs "
                  f"{outside * 1000:.0f} ms per task (start-up included)")
        for workers in (w for w in results if w > 1):
            base, name = (results[1][0], "1-worker") if 1 in results else (results[0][0], "loop's")
            print(f"{workers} workers: {base / results[workers][0]:.2f}x the {name} rate "
                  f"(cluster start-up {results[workers][1]:.1f} s)")
    finally:
        if not a.keep:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()

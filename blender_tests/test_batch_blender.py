"""addon/batch.py inside Blender: 2 Blender worker processes (Dask workers whose jobs run on
Blender's main thread), 20 real clips (CMU segments) and one broken clip, one worker killed by PID
mid-run. Each good clip gets result.blend too; reports and BVHs equal cli.py's for the clip alone
(checked here on 5 clips, one per source clip and a second walk, each a Blender start-up;
tests/python/test_batch.py checks all 20 without Blender)."""

import glob
import json
import os
import signal
import subprocess
import time

import bpy

from conftest import BLENDER, REPO

from fixtures import bvh_library, processes

BATCH = os.path.join(REPO, "addon", "batch.py")
CLI = os.path.join(REPO, "addon", "cli.py")
FRAMES = 180
MOUTH = {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.10, 0.01],
                                 "epsilon": 0.15}]}


def blender(script, *args):
    return [*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P", script, "--", *args]


def in_flight(out):
    """The pids of the workers running a job now (batch.py names a job's .partial-<pid>- folder)."""
    return {int(os.path.basename(p).split("-")[1]) for p in glob.glob(os.path.join(out, "*", "*", ".partial-*"))}


def stamps(out):
    return {(c, t): os.stat(os.path.join(out, c, t, ".mimic-job.json")).st_mtime_ns
            for c in os.listdir(out) if os.path.isdir(os.path.join(out, c))
            for t in os.listdir(os.path.join(out, c)) if os.path.exists(os.path.join(out, c, t, ".mimic-job.json"))}


def test_batch_in_blender(tmp_path, mimic):
    clips = tmp_path / "clips"
    paths = bvh_library.make_library(str(clips), 16, FRAMES, bvh_library.SOURCES[:3])
    walk = bvh_library.make_library(str(clips), 4, FRAMES, bvh_library.SOURCES[3:])
    for path in walk:
        tags = json.loads(json.dumps(MOUTH))
        tags["tags"][0]["bone"] = "Head"  # the 3dsMax-named walk: its own tags file beside it
        with open(os.path.splitext(path)[0] + ".tags.json", "w") as f:
            json.dump(tags, f)
    broken = bvh_library.write_broken(str(clips / "broken_clip.bvh"))
    tags = tmp_path / "tags.json"
    tags.write_text(json.dumps(MOUTH))
    out = tmp_path / "out"
    cmd = blender(BATCH, str(clips), "--out", str(out), "--target-age", "9", "--tags", str(tags), "--workers", "2")

    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed, deadline = None, time.time() + 300
    while proc.poll() is None and time.time() < deadline:
        if killed is None and out.is_dir() and len(stamps(str(out))) >= 3:
            workers = processes.children_running(proc.pid, "--blender-worker")
            busy = [pid for pid in in_flight(str(out)) if pid in workers]  # mid-job, by its .partial-<pid>-
            if len(workers) == 2 and busy:
                killed = busy[0]
                os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=300)
    first = time.perf_counter() - start
    print(f"\nbatch in Blender: {first:.1f} s, worker {killed} killed")
    assert proc.returncode == 2, stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    first_totals = summary["totals"]
    rows = {r["clip"]: r for r in summary["jobs"]}
    assert len(rows) == 21 and [r["status"] for r in rows.values()].count("ok") == 20
    assert rows["broken_clip"]["status"] == "refused"
    assert rows["broken_clip"]["message"].startswith(broken + ":line")
    assert killed in summary["cluster"]["worker_pids"] and summary["cluster"]["blender_worker_restarts"] >= 1
    assert sum(r.get("interrupted_attempts", 0) for r in rows.values()) >= 1
    loads = {}
    for r in rows.values():
        if "worker" in r:
            loads.setdefault(r["worker"]["pid"], set()).add(r["worker"]["loaded_at"])
    assert all(len(v) == 1 for v in loads.values()) and sum(map(len, loads.values())) < 20

    # Outputs equal cli.py's, in Blender, for the clip alone (reports without their timing_s).
    for path in [paths[0], paths[1], paths[2], walk[0], walk[1]]:
        name = os.path.splitext(os.path.basename(path))[0]
        job = out / name / "age-9"
        assert (job / "result.blend").is_file()
        clip_tags = os.path.splitext(path)[0] + ".tags.json"
        r = subprocess.run(blender(CLI, "--bvh", path, "--target-age", "9", "--tags",
                                   clip_tags if os.path.exists(clip_tags) else str(tags),
                                   "--export-bvh", str(tmp_path / "alone.bvh"),
                                   "--report", str(tmp_path / "alone.json"), "--out", str(tmp_path / "alone.blend")),
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        assert (job / "result.bvh").read_bytes() == (tmp_path / "alone.bvh").read_bytes(), name
        got, alone = json.loads((job / "report.json").read_text()), json.loads((tmp_path / "alone.json").read_text())
        got.pop("timing_s"), alone.pop("timing_s")
        assert got == alone, name
    for r in rows.values():
        if r["status"] == "ok":
            assert (out / r["clip"] / "age-9" / "result.blend").is_file()
    page = (out / "index.html").read_text()
    assert all(f"<td>{name}</td>" in page for name in rows)
    assert all(f"href='{r['clip']}/age-9/result.blend'" in page for r in rows.values() if r["status"] == "ok")
    csv_clips = [line.split(",")[0] for line in (out / "summary.csv").read_text().splitlines()[1:]]
    assert sorted(csv_clips) == sorted(rows)

    # The .blend holds the baked child.
    name = os.path.splitext(os.path.basename(paths[0]))[0]
    bpy.ops.wm.open_mainfile(filepath=str(out / name / "age-9" / "result.blend"))
    assert bpy.data.objects["Child"].animation_data.action.name == f"{name}.mimic"

    # A rerun does no work.
    before = stamps(str(out))
    start = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    again = time.perf_counter() - start
    rerun = json.loads((out / "summary.json").read_text())
    totals = rerun["totals"]
    print(f"rerun in Blender: {again:.2f} s wall, {totals['seconds']:.2f} s in batch.py "
          f"(first run {first_totals['seconds']:.1f} s in batch.py)")
    assert r.returncode == 2
    assert totals["ran"] == 0, [(j["clip"], j["status"], j.get("message")) for j in rerun["jobs"] if j.get("ran")]
    assert stamps(str(out)) == before
    # Blender's own start-up and exit (3-4 s on the 2-core CI machine, with or without work) is
    # not the batch's: the 10% bound is on the time batch.py reports, from its first line on.
    assert totals["seconds"] < 0.1 * first_totals["seconds"]

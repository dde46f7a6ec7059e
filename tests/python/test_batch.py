"""addon/batch.py without Blender, on a LocalCluster of 2 workers: 20 real clips (segments of the
CMU clips in ../shared/data) and one broken clip.

The tests share one output folder and run in order: the first batch (a worker killed by PID in the
middle), then a rerun, then a rerun after a changed setting.
"""

import csv
import glob
import json
import os
import signal
import subprocess
import time

import pytest

from conftest import REPO

from fixtures import bvh_library, processes

BATCH = os.path.join(REPO, "addon", "batch.py")
CLI = os.path.join(REPO, "addon", "cli.py")
PY = "/usr/bin/python3"
FRAMES = 180  # 1.5 s at 120 Hz: short clips keep the suite quick
MOUTH_DAZ = {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.10, 0.01],
                                     "epsilon": 0.15}]}
MOUTH_CMU = {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "Head", "offset": [0, -0.10, 0.01],
                                     "epsilon": 0.15}]}


def without_timing(report):
    report = dict(report)
    report.pop("timing_s")  # the report's only timing field: seconds per stage
    return report


def in_flight(out):
    """The pids of the workers running a job now (batch.py names a job's .partial-<pid>- folder)."""
    return {int(os.path.basename(p).split("-")[1]) for p in glob.glob(os.path.join(out, "*", "*", ".partial-*"))}


def stamps(out):
    found = {}
    for clip in os.listdir(out):
        for target in (os.listdir(os.path.join(out, clip)) if os.path.isdir(os.path.join(out, clip)) else []):
            path = os.path.join(out, clip, target, ".mimic-job.json")
            if os.path.exists(path):
                found[(clip, target)] = os.stat(path).st_mtime_ns
    return found


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """20 clips: 15 from the DAZ-named clips (global mouth tags on 'head'), 5 segments of the walk
    (3dsMax names: its own <clip>.tags.json beside it, mouth on 'Head'), and one broken clip."""
    root = tmp_path_factory.mktemp("batch")
    clips = root / "clips"
    daz = bvh_library.make_library(str(clips), 15, FRAMES, bvh_library.SOURCES[:3])
    walk = bvh_library.make_library(str(clips), 5, FRAMES, bvh_library.SOURCES[3:])
    for path in walk:
        with open(os.path.splitext(path)[0] + ".tags.json", "w") as f:
            json.dump(MOUTH_CMU, f)
    broken = bvh_library.write_broken(str(clips / "broken_clip.bvh"))
    tags = root / "tags.json"
    tags.write_text(json.dumps(MOUTH_DAZ))
    return {"root": root, "clips": str(clips), "daz": daz, "walk": walk, "broken": broken, "tags": str(tags),
            "out": str(root / "out")}


def batch_args(lib, *extra):
    return [PY, BATCH, lib["clips"], "--out", lib["out"], "--target-age", "9", "--tags", lib["tags"],
            "--workers", "2", "--retries", "3", *extra]


def load_summary(lib):
    with open(os.path.join(lib["out"], "summary.json")) as f:
        return json.load(f)


@pytest.fixture(scope="module")
def first_run(library):
    """The batch, with one of its two worker processes killed (SIGKILL, by PID) after 3 jobs are done."""
    start = time.perf_counter()
    proc = subprocess.Popen(batch_args(library), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed = None
    deadline = time.time() + 120
    while proc.poll() is None and time.time() < deadline:
        if killed is None and os.path.isdir(library["out"]) and len(stamps(library["out"])) >= 3:
            workers = processes.children_running(proc.pid, "spawn_main")
            busy = [pid for pid in in_flight(library["out"]) if pid in workers]  # mid-job, by its .partial-<pid>-
            if len(workers) >= 2 and busy:
                killed = busy[0]
                os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=180)
    seconds = time.perf_counter() - start
    print(f"\nfirst batch: {seconds:.1f} s, worker {killed} killed; stderr tail: {stderr[-600:]}")
    return {"code": proc.returncode, "stdout": stdout, "stderr": stderr, "seconds": seconds, "killed": killed,
            "summary": load_summary(library)}


def test_exit_2_and_broken_clip_listed_with_its_message(library, first_run):
    assert first_run["code"] == 2, first_run["stderr"][-2000:]
    rows = {r["clip"]: r for r in first_run["summary"]["jobs"]}
    broken = rows["broken_clip"]
    assert broken["status"] == "refused"
    assert broken["message"].startswith(library["broken"] + ":line")  # the BVH reader's one line, naming the file
    assert "\n" not in broken["message"]
    assert f"refused: broken_clip -> age-9: {broken['message']}" in first_run["stderr"]
    assert [r["status"] for r in rows.values()].count("ok") == 20


def test_killed_worker_loses_no_clip(library, first_run):
    assert first_run["killed"] is not None, "no worker was found to kill"
    summary = first_run["summary"]
    assert first_run["killed"] in summary["cluster"]["worker_pids"]
    rows = summary["jobs"]
    assert len(rows) == 21 and sum(r["status"] == "ok" for r in rows) == 20
    for r in rows:
        if r["status"] == "ok":
            for name in ("result.bvh", "report.json", ".mimic-job.json"):
                assert os.path.isfile(os.path.join(library["out"], r["clip"], "age-9", name))
    # The job the killed worker was running left its temporary folder; its re-run found it.
    assert sum(r.get("interrupted_attempts", 0) for r in rows) >= 1
    assert not any(n.startswith(".partial-") for r in rows for n in os.listdir(os.path.join(library["out"],
                                                                                          r["clip"], "age-9")))


def test_native_module_loaded_once_per_worker(first_run):
    loads = {}
    for r in first_run["summary"]["jobs"]:
        if "worker" in r:
            loads.setdefault(r["worker"]["pid"], set()).add(r["worker"]["loaded_at"])
    assert len(loads) >= 2  # the killed worker and its replacement or the other one
    assert all(len(v) == 1 for v in loads.values()), loads
    assert sum(len(v) for v in loads.values()) < 20  # not once per clip


def test_every_good_clip_identical_to_cli_alone(library, first_run, tmp_path):
    checked = 0
    for r in first_run["summary"]["jobs"]:
        if r["status"] != "ok":
            continue
        path = r["clip_path"]
        sidecar = os.path.splitext(path)[0] + ".tags.json"
        tags = sidecar if os.path.exists(sidecar) else library["tags"]
        bvh, report = tmp_path / f"{r['clip']}.bvh", tmp_path / f"{r['clip']}.json"
        cli = subprocess.run([PY, CLI, "--bvh", path, "--target-age", "9", "--tags", tags, "--export-bvh", str(bvh),
                              "--report", str(report)], capture_output=True, text=True, timeout=120)
        assert cli.returncode == 0, cli.stderr
        job = os.path.join(library["out"], r["clip"], "age-9")
        assert open(os.path.join(job, "result.bvh"), "rb").read() == bvh.read_bytes(), r["clip"]
        got = json.load(open(os.path.join(job, "report.json")))
        assert without_timing(got) == without_timing(json.loads(report.read_text())), r["clip"]
        checked += 1
    assert checked == 20
    walk = [r for r in first_run["summary"]["jobs"] if r["clip_path"] in library["walk"]]
    assert len(walk) == 5 and all(r["constraints"] >= 0 and r["frames"] == FRAMES for r in walk)


def test_summary_files_and_index_list_every_clip(library, first_run):
    out = library["out"]
    names = {os.path.splitext(os.path.basename(p))[0] for p in library["daz"] + library["walk"] + [library["broken"]]}
    with open(os.path.join(out, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["clip", "target", "status", "message", "frames", "constraints", "worst_error_after_m",
                             "skate_ratio", "seconds"]
    assert {r["clip"] for r in rows} == names and len(rows) == 21
    for r in rows:
        if r["status"] == "ok":
            assert int(r["frames"]) == FRAMES and float(r["seconds"]) > 0 and r["skate_ratio"] != ""
            if int(r["constraints"]):
                assert float(r["worst_error_after_m"]) < 1e-3
    page = open(os.path.join(out, "index.html")).read()
    for name in names:
        assert f"<td>{name}</td>" in page
    for r in first_run["summary"]["jobs"]:
        for name in (("result.bvh", "report.json", "log.txt") if r["status"] == "ok" else ("log.txt",)):
            assert f"href='{r['clip']}/age-9/{name}'" in page
    assert "result.blend" not in page  # only Blender batches write one
    figures = [f for r in first_run["summary"]["jobs"] for f in r.get("figures", [])]
    assert figures and page.count("<img ") == len(figures)
    for r in first_run["summary"]["jobs"]:
        for f in r.get("figures", []):
            assert open(os.path.join(out, r["clip"], r["target"], f), "rb").read(4) == b"\x89PNG"
    manifest = json.load(open(os.path.join(out, "manifest.json")))
    assert len(manifest["jobs"]) == 21
    job = manifest["jobs"][f"{rows[0]['clip']}/age-9"]
    assert len(job["inputs"]["clip"][1]) == 64 and job["settings"]["target"] == ["--target-age", "9.0"]


def test_rerun_does_no_work(library, first_run):
    before = stamps(library["out"])
    start = time.perf_counter()
    r = subprocess.run(batch_args(library), capture_output=True, text=True, timeout=120)
    seconds = time.perf_counter() - start
    print(f"\nrerun: {seconds:.2f} s against {first_run['seconds']:.1f} s")
    assert r.returncode == 2, r.stderr  # the broken clip is still refused
    summary = load_summary(library)
    assert summary["totals"]["ran"] == 0 and summary["totals"]["skipped"] == 21
    assert stamps(library["out"]) == before
    assert seconds < 0.1 * first_run["seconds"]


def test_changed_setting_reruns_exactly_the_affected_clips(library, first_run):
    """The global tags file changes (a larger mouth epsilon) and one walk clip is edited: the 15 clips
    and the broken one that use the global tags run again, and the edited clip; the other 4 walk
    clips (their own tags files) do not."""
    before = stamps(library["out"])
    doc = json.loads(json.dumps(MOUTH_DAZ))
    doc["tags"][0]["epsilon"] = 0.16
    with open(library["tags"], "w") as f:
        json.dump(doc, f)
    head, frame_time, rows = bvh_library.split_bvh(library["walk"][0])
    bvh_library.write_clip(library["walk"][0], head, frame_time, rows, root_shift=1.0)  # one clip edited
    r = subprocess.run(batch_args(library), capture_output=True, text=True, timeout=180)
    assert r.returncode == 2, r.stderr
    summary = load_summary(library)
    ran = {row["clip_path"] for row in summary["jobs"] if row["ran"]}
    assert ran == set(library["daz"]) | {library["walk"][0], library["broken"]}
    after = stamps(library["out"])
    for (clip, target), mtime in before.items():
        row = next(x for x in summary["jobs"] if x["clip"] == clip)
        assert (after[(clip, target)] != mtime) == (row["clip_path"] in ran), clip

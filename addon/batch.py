"""Many clips onto many targets on Dask (docs/spec.md §6): every clip x target is one cli.py job.

    python3 addon/batch.py CLIPS... --out DIR [--target-age 9 12 | --target-stature 1.33 | --target-bvh RIG...
        | --target-file hero.blend:Hero robot.glb (Blender)] [--export-fbx] [--export-glb] (Blender)
        [--tags tags.json] [--bone-map map.json] [--workers N | --scheduler tcp://HOST:8786] [--retries K]
    blender -b --python-exit-code 1 -P addon/batch.py -- CLIPS... --out DIR ...     (also writes result.blend)

CLIPS are files, folders (every .bvh, .fbx, .glb, .gltf below them) or globs; an FBX or glTF file
(inside Blender) is one clip per animation, DIR/<file>/<animation>/. Targets: --target-age,
--target-stature, --target-bvh, --target-file hero.blend[:Object] / .fbx / .glb (inside Blender),
each several times. Per clip and target:
DIR/<clip>/<target>/{result.bvh, report.json, plots/, log.txt} (+ result.blend in Blender, + result.fbx,
result.glb with --export-fbx, --export-glb), exactly
what `cli.py --bvh CLIP --export-bvh ... --report ... --plots ...` writes for that clip alone: each
job runs cli.run_checked() in a worker process that loaded the add-on and its native module once.
A `<clip>.tags.json` beside a clip is that clip's tags file instead of --tags.

Nothing is lost: a job writes into a temporary folder inside its job folder, renames its outputs
into place, and writes its stamp (DIR/<clip>/<target>/.mimic-job.json: the job's key, the hash of
every input and the settings, the output sizes) last. A rerun skips every job whose stamp key and
outputs match, so an interrupted batch resumes and a changed setting re-runs exactly the jobs it
touches. A worker that dies mid-job has the job re-run on another (up to --retries times).
DIR/manifest.json records every job's inputs and settings; DIR/summary.json, summary.csv and
index.html the results. Exit 0 when every job succeeded, 2 when any clip was refused (its one-line
message is in the summary), 1 on an internal error.

Workers of an existing cluster load the add-on with `--preload <repo>/addon/batch.py` and MIMIC_ADDON=<repo>/addon
in their environment (plain python3 workers) or are Blender processes started with
`blender -b -P addon/batch.py -- --blender-worker tcp://HOST:8786` (Blender batches).
"""

import argparse
import csv
import fcntl
import glob
import hashlib
import html
import importlib.util
import io
import json
import os
import queue
import shutil
import subprocess
import sys
import tempfile
import threading
import time

_STARTED = time.perf_counter()  # the batch's own time in summary.json starts here (before the add-on loads)
from concurrent.futures import Executor, Future
from contextlib import redirect_stderr, redirect_stdout

try:
    import bpy
except ImportError:
    bpy = None

# Dask runs a --preload file from a copy in its worker folder: MIMIC_ADDON names the add-on there.
HERE = os.environ.get("MIMIC_ADDON") or os.path.dirname(os.path.abspath(__file__))
STAMP = ".mimic-job.json"
FORMAT = 1
OUTPUTS = ("result.bvh", "report.json", "log.txt")
BLEND = "result.blend"
EXPORTS = {"fbx": "result.fbx", "glb": "result.glb"}  # --export-fbx / --export-glb: the target for engines
CLIP_EXTENSIONS = (".bvh", ".fbx", ".glb", ".gltf")
ANIMATIONS = ".mimic-animations.json"  # in --out: the animations of each FBX / glTF clip, by the file's hash
SUMMARY_FIELDS = ("clip", "target", "status", "message", "frames", "constraints", "worst_error_after_m",
                  "skate_ratio", "seconds")

_loaded_at = None  # when this worker process loaded the add-on and its native module (once per process)


class BatchError(Exception):
    """The batch's own bad input (no clips, an unreadable tags file): one line, exit 2."""


# --------------------------------------------------------------------------- worker side

def _load_mimic():
    """The add-on package and its native module, once per process, found by cli.py's own loader
    (`cli._load_package`, run from the add-on folder HERE): the copy Blender has from that folder
    (an extension `bl_ext.<repo>.mimic` or the legacy add-on `mimic`), else an add-on `mimic`
    already loaded, else that folder loaded as `mimic`."""
    global _loaded_at
    if __package__:  # imported from the package (a Dask worker running mimic.batch._task)
        cli = importlib.import_module(f"{__package__}.cli")
    else:  # run as a script (the batch's own process, a worker's --preload)
        if not os.path.isfile(os.path.join(HERE, "cli.py")):
            raise RuntimeError(f"the Mimic add-on is not in {HERE}: set MIMIC_ADDON=<repo>/addon for the workers")
        spec = importlib.util.spec_from_file_location("_mimic_cli_loader", os.path.join(HERE, "cli.py"))
        cli = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(cli)
    package = cli._load_package()
    if _loaded_at is None:
        importlib.import_module(f"{package.__name__}.core.native")  # the compiled core, kept for every later job
        _loaded_at = time.time()
    return package


def _schema():
    """The add-on's settings_schema (bpy-free; imported without loading the core)."""
    return importlib.import_module(f"{__package__ or _load_mimic().__name__}.core.settings_schema")


def _require(name, purpose, instead):
    """Import the third-party package NAME, or refuse the batch in one line naming it (exit 2)."""
    try:
        return importlib.import_module(name)
    except ImportError:
        raise BatchError(f"{purpose} needs the Python package '{name}', which this Python ({sys.executable}) "
                         f"lacks: pip install {name}, or {instead}") from None


def dask_setup(worker=None):
    """Dask preload hook (`dask worker ADDR --preload addon/batch.py`): make 'mimic' importable."""
    _load_mimic()


def _replace_dir(src, dst):
    if os.path.isdir(dst):
        old = f"{dst}.old-{os.getpid()}"
        os.replace(dst, old)
        os.replace(src, dst)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(src, dst)


def _write_text_atomic(path, text):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def _row_from_report(data):
    errors = [c["error_after"] for c in data["constraints"] if c.get("error_after") is not None]
    feet = data.get("feet")
    return {"frames": data["input"]["frames"], "constraints": len(data["constraints"]),
            "gaze": len(data["gaze"]), "worst_error_after_m": max(errors) if errors else None,
            "skate_ratio": feet["skate"]["result"]["ratio"] if feet else None,
            "warnings": len(data["warnings"])}


def run_job(spec):
    """One clip x target, as cli.py would run it alone; returns its summary row.

    A refusal (MimicError, exit 2) is a result, recorded with its message; anything else raises,
    so Dask retries it and the batch reports an internal error."""
    cli = importlib.import_module(f"{_load_mimic().__name__}.cli")
    start = time.perf_counter()
    job_dir = spec["job_dir"]
    os.makedirs(job_dir, exist_ok=True)
    # One attempt of a job at a time: a retry waits while an attempt whose worker the scheduler
    # already counts as dead still runs (its lock goes with its process), so their outputs never
    # interleave and the stamp is the last attempt's.
    lock = os.open(os.path.join(job_dir, ".lock"), os.O_CREAT | os.O_RDWR, 0o644)
    try:
        fcntl.flock(lock, fcntl.LOCK_EX)
        return _run_job_locked(cli, spec, start, job_dir)
    finally:
        os.close(lock)


def _run_job_locked(cli, spec, start, job_dir):
    stamp = os.path.join(job_dir, STAMP)
    if os.path.exists(stamp):
        os.remove(stamp)  # outputs are about to change: no stamp until they are all in place
    # A .partial- folder left here is an attempt whose worker died mid-job: this is its re-run.
    interrupted = [n for n in os.listdir(job_dir) if n.startswith(".partial-")]
    for name in interrupted + [n for n in os.listdir(job_dir) if n.startswith("plots.old-")]:
        shutil.rmtree(os.path.join(job_dir, name), ignore_errors=True)
    tmp = tempfile.mkdtemp(prefix=f".partial-{os.getpid()}-", dir=job_dir)  # the worker's pid: who died mid-job
    try:
        argv = list(spec["argv"]) + ["--export-bvh", os.path.join(tmp, "result.bvh"),
                                     "--report", os.path.join(tmp, "report.json")]
        if spec["plots"]:
            argv += ["--plots", os.path.join(tmp, "plots")]
        if spec["blender"]:
            argv += ["--out", os.path.join(tmp, BLEND)]
        exports = [EXPORTS[fmt] for fmt in spec.get("exports", ())]
        for name in exports:
            argv += [f"--export-{name.split('.')[1]}", os.path.join(tmp, name)]
        out, err = io.StringIO(), io.StringIO()
        with redirect_stdout(out), redirect_stderr(err):
            code, message = cli.run_checked(argv)
        if message:
            err.write(message + "\n")
        # The log names the outputs where they end up, not the temporary folder they were written in.
        log = f"$ cli.py {' '.join(argv)}\n{out.getvalue()}{err.getvalue()}".replace(tmp, job_dir)
        row = {"clip": spec["clip"], "target": spec["target"], "clip_path": spec["clip_path"]}
        produced = {}
        if code == 0:
            with open(os.path.join(tmp, "report.json"), encoding="utf-8") as f:
                row.update(_row_from_report(json.load(f)))
            names = ["result.bvh", "report.json"] + ([BLEND] if spec["blender"] else []) + exports
            for name in names:
                os.replace(os.path.join(tmp, name), os.path.join(job_dir, name))
            if spec["plots"] and os.path.isdir(os.path.join(tmp, "plots")):
                _replace_dir(os.path.join(tmp, "plots"), os.path.join(job_dir, "plots"))
                row["figures"] = sorted(f"plots/{n}" for n in os.listdir(os.path.join(job_dir, "plots")))
            else:
                shutil.rmtree(os.path.join(job_dir, "plots"), ignore_errors=True)
                row["figures"] = []
            row.update(status="ok", message="")
        elif code == 2:
            lines = [line for line in err.getvalue().splitlines() if line.strip()]
            text = message or (lines[-1] if lines else "refused")
            row.update(status="refused", message=text[len("mimic: "):] if text.startswith("mimic: ") else text,
                       figures=[])
            for name in ("result.bvh", "report.json", BLEND, *EXPORTS.values()):  # a stale result would contradict the summary
                if os.path.exists(os.path.join(job_dir, name)):
                    os.remove(os.path.join(job_dir, name))
            shutil.rmtree(os.path.join(job_dir, "plots"), ignore_errors=True)
        else:
            last = (err.getvalue().strip().splitlines() or [""])[-1]
            raise RuntimeError(f"{spec['clip']} -> {spec['target']}: cli exited {code}: {last}")
        _write_text_atomic(os.path.join(job_dir, "log.txt"), log)
        for name in os.listdir(job_dir):
            if not name.startswith("."):
                path = os.path.join(job_dir, name)
                if os.path.isfile(path):
                    produced[name] = os.path.getsize(path)
        row["files"] = sorted(produced)
        row["seconds"] = time.perf_counter() - start
        row["interrupted_attempts"] = len(interrupted)
        row["worker"] = {"pid": os.getpid(), "host": os.uname().nodename, "loaded_at": _loaded_at}
        _write_text_atomic(stamp, json.dumps({"key": spec["key"], "row": row, "outputs": produced}, indent=1))
        return row
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


class MainThreadExecutor(Executor):
    """Runs a Dask worker's tasks on the main thread (bpy must be called from there)."""

    def __init__(self):
        self._queue = queue.Queue()

    def submit(self, fn, *args, **kwargs):
        future = Future()
        self._queue.put((future, fn, args, kwargs))
        return future

    def shutdown(self, wait=True, **_):
        self._queue.put(None)

    def serve(self):
        while True:
            item = self._queue.get()
            if item is None:
                return
            future, fn, args, kwargs = item
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(fn(*args, **kwargs))
            except BaseException as exc:  # handed to Dask, which reports or retries it
                future.set_exception(exc)


def blender_worker(address):
    """A Dask worker inside Blender: its event loop on a thread, the jobs on Blender's main thread."""
    import asyncio

    distributed = _require("distributed", "a Blender worker", "run the batch with --workers 0")
    _load_mimic()
    executor = MainThreadExecutor()

    def serve_dask():
        async def main():
            async with distributed.Worker(address, nthreads=1, executor=executor, resources={"blender": 1},
                                          death_timeout=60) as worker:
                await worker.finished()
        try:
            asyncio.run(main())
        finally:
            executor.shutdown()
    threading.Thread(target=serve_dask, name="dask-worker", daemon=True).start()
    executor.serve()
    return 0


class BlenderWorkers:
    """N Blender processes serving as Dask workers; a dead one is started again while the batch runs."""

    def __init__(self, address, count, log_dir):
        self.log_dir = log_dir  # each worker's Blender output, appended: <out>/.mimic-workers/worker-<n>.log
        os.makedirs(log_dir, exist_ok=True)
        anim = importlib.import_module(f"{_load_mimic().__name__}.blender.anim")
        # This same Blender: its binary, or this Python with the bpy module (no Blender start-up).
        self.command = [*anim.blender_command(os.path.join(HERE, "batch.py")), "--blender-worker", address]
        self.procs = [self._start(i) for i in range(count)]
        self.stopping = False
        self.restarts = 0
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _start(self, i):
        with open(os.path.join(self.log_dir, f"worker-{i}.log"), "ab") as log:
            return subprocess.Popen(self.command, stdout=log, stderr=subprocess.STDOUT)

    def _watch(self):
        while not self.stopping:
            for i, p in enumerate(self.procs):
                if p.poll() is not None and not self.stopping:
                    self.procs[i] = self._start(i)
                    self.restarts += 1
            time.sleep(0.5)

    def stop(self):
        self.stopping = True
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


# --------------------------------------------------------------------------- client side

class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise BatchError(message)


def parse_args(argv):
    p = _Parser(prog="mimic-batch", description="Retarget many clips onto many targets on Dask.")
    p.add_argument("clips", nargs="*", help="clip files (.bvh; .fbx, .glb, .gltf inside Blender: one clip per "
                                            "animation), folders (every clip file below) or globs")
    p.add_argument("--out", help="output folder")
    p.add_argument("--target-age", type=float, nargs="+", action="extend", default=[], help="derived targets, years")
    p.add_argument("--target-stature", type=float, nargs="+", action="extend", default=[],
                   help="derived targets, metres")
    p.add_argument("--target-bvh", nargs="+", action="extend", default=[], help="target rigs from BVH hierarchies")
    p.add_argument("--target-file", nargs="+", action="extend", default=[],
                   help="target characters from files: hero.blend[:Object], .fbx, .glb, .gltf (inside Blender)")
    p.add_argument("--export-fbx", action="store_true", help="also write result.fbx per job: the target with the "
                                                             "retargeted action (inside Blender)")
    p.add_argument("--export-glb", action="store_true", help="also write result.glb per job (inside Blender)")
    p.add_argument("--tags", help="tags JSON for every clip (a <clip>.tags.json beside a clip wins)")
    p.add_argument("--bone-map", help="bone-map JSON (see cli.py)")
    p.add_argument("--no-plots", action="store_true", help="no figures (faster; index.html shows numbers only)")
    p.add_argument("--workers", type=int, help="worker processes of the embedded LocalCluster (default: cores); "
                                                "0 runs the jobs one after another in this process, without Dask")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://HOST:8786")
    p.add_argument("--retries", type=int, default=3,
                   help="times a job is re-run after its worker died or it raised (default 3)")
    p.add_argument("--force", action="store_true", help="run every job even if its outputs are up to date")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--blender-worker", help=argparse.SUPPRESS)
    p.add_argument("--bvh-scale", help="as in cli.py")
    _schema().add_arguments(p, pass_through=True)  # cli.py's tuning options, passed to every job as given
    args = p.parse_args(argv)
    if args.blender_worker:
        return args
    if not args.clips:
        raise BatchError("give at least one clip, folder or glob")
    if not args.out:
        raise BatchError("--out DIR is required")
    if args.workers is not None and args.scheduler:
        raise BatchError("--workers and --scheduler exclude each other")
    if args.workers is not None and args.workers < 0:
        raise BatchError(f"--workers must be 0 or more, got {args.workers}")
    if args.retries < 0:
        raise BatchError(f"--retries must be 0 or more, got {args.retries}")
    return args


def find_clips(patterns):
    """Absolute paths of the clips: files, folders (every .bvh, .fbx, .glb, .gltf below, sorted) and
    globs; in order, no repeats."""
    found = []
    for pattern in patterns:
        if os.path.isdir(pattern):
            hits = sorted(h for h in glob.glob(os.path.join(pattern, "**", "*"), recursive=True)
                          if os.path.isfile(h) and os.path.splitext(h)[1].lower() in CLIP_EXTENSIONS)
        elif os.path.isfile(pattern):
            hits = [pattern]
        else:
            hits = sorted(h for h in glob.glob(pattern, recursive=True) if os.path.isfile(h))
            if not hits:
                raise BatchError(f"{pattern}: no such clip, folder or matching file")
        found += [os.path.abspath(h) for h in hits]
    return list(dict.fromkeys(found))


def clip_names(paths):
    """A folder name per clip: its file name, with its parent folder's (then a number) when two collide."""
    stems = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    names = []
    for path, stem in zip(paths, stems):
        name = stem if stems.count(stem) == 1 else f"{os.path.basename(os.path.dirname(path))}_{stem}"
        base, n = name, 2
        while name in names:
            name, n = f"{base}_{n}", n + 1
        names.append(name)
    return names


_hashes = {}  # path -> sha256, once per batch


def sha256(path):
    """Hex sha256 of a file's bytes (None for no file); BatchError naming an unreadable one."""
    if path is None:
        return None
    if path not in _hashes:
        h = hashlib.sha256()
        try:
            with open(path, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    h.update(block)
        except OSError as err:
            raise BatchError(f"{path}: cannot read ({err.strerror})") from None
        _hashes[path] = h.hexdigest()
    return _hashes[path]


def code_fingerprint():
    """The add-on's code and native module: a rebuilt core re-runs every job (batch.py itself excluded)."""
    h = hashlib.sha256()
    for name in sorted(os.listdir(HERE)):
        if name != "batch.py" and (name.endswith(".py") or name.endswith(".so") or name.endswith(".json")):
            h.update(name.encode())
            h.update(sha256(os.path.join(HERE, name)).encode())
    return h.hexdigest()


def targets_of(args):
    """[(folder name, cli arguments, input files)] in the order given; default: a nine-year-old."""
    targets = [(f"age-{a:g}", ["--target-age", repr(a)], []) for a in args.target_age]
    targets += [(f"stature-{s:g}", ["--target-stature", repr(s)], []) for s in args.target_stature]
    rigs = [os.path.abspath(r) for r in args.target_bvh]
    for path, name in zip(rigs, clip_names(rigs)):
        targets.append((f"rig-{name}", ["--target-bvh", path], [path]))
    if args.target_file:
        from .blender.scene_files import split_object
        specs = [split_object(t) for t in args.target_file]
        paths = [os.path.abspath(p) for p, _ in specs]
        # Folder names keep the extension (hero.blend and hero.glb are two characters).
        names = [os.path.basename(p) if [os.path.basename(q) for q in paths].count(os.path.basename(p)) == 1
                 else f"{os.path.basename(os.path.dirname(p))}_{os.path.basename(p)}" for p in paths]
        for (path, obj), name in zip(specs and zip(paths, [o for _, o in specs]), names):
            folder = f"file-{name}" + (f"-{_safe(obj)}" if obj else "")
            targets.append((folder, ["--target-file", path + (f":{obj}" if obj else "")], [path]))
    if not targets:
        targets = [("age-9", ["--target-age", "9.0"], [])]
    names = [t[0] for t in targets]
    for n in names:
        if names.count(n) > 1:
            raise BatchError(f"target {n} is given twice")
    return targets


def _safe(name):
    """A file or folder name for an animation or object name (path separators and dots replaced)."""
    out = "".join(c if c.isalnum() or c in "-_ " else "_" for c in name).strip()
    return out or "_"


def clip_animations(paths, out, blender):
    """[(path, folder name, animation or None)] for every clip: a BVH is one clip; an FBX or glTF
    file one per animation (folder "<file>/<animation>"). FBX takes are seen by importing the file
    (in this Blender) once: they are kept in --out by the file's hash, so a rerun imports nothing."""
    cache_path = os.path.join(out, ANIMATIONS)
    try:
        with open(cache_path, encoding="utf-8") as f:
            cache = json.load(f)
    except (OSError, ValueError):
        cache = {}
    listed = []
    changed = False
    for path, name in zip(paths, clip_names(paths)):
        ext = os.path.splitext(path)[1].lower()
        if ext == ".bvh":
            listed.append((path, name, None))
            continue
        if not blender:
            raise BatchError(f"{path}: {ext} clips are read by Blender's importer: run the batch inside Blender "
                             f"(blender -b -P addon/batch.py -- ..., or a bpy-module Python)")
        digest = sha256(path)
        if digest not in cache:
            mimic = _load_mimic()
            scene_files = importlib.import_module(f"{mimic.__name__}.blender.scene_files")
            errors = importlib.import_module(f"{mimic.__name__}.core.errors")
            try:
                cache[digest] = [a for a, _ in scene_files.animations(bpy.context, path)]
            except errors.MimicError as err:
                cache[digest] = {"refused": str(err)}
            changed = True
        found = cache[digest]
        if isinstance(found, dict) or not found:  # the job says why (cli.py refuses the file in one line)
            listed.append((path, name, None))
            continue
        listed += [(path, f"{name}/{_safe(a)}", a) for a in found]
    if changed:
        _write_text_atomic(cache_path, json.dumps(cache, indent=1) + "\n")
    return listed


def plan(args, blender):
    """Every clip x target job with its key (a hash of every input and setting)."""
    clips = find_clips(args.clips)
    if not clips:
        raise BatchError(f"no clips (.bvh, .fbx, .glb, .gltf) in {' '.join(args.clips)}")
    if not blender:
        for flag, value in (("--target-file", args.target_file), ("--export-fbx", args.export_fbx),
                            ("--export-glb", args.export_glb)):
            if value:
                raise BatchError(f"{flag} needs Blender: blender -b -P addon/batch.py -- ... (or a bpy-module Python)")
    out = os.path.abspath(args.out)
    common = (["--bvh-scale", args.bvh_scale] if args.bvh_scale is not None else []) + _schema().pass_through(args)
    bone_map = os.path.abspath(args.bone_map) if args.bone_map else None
    if bone_map:
        common += ["--bone-map", bone_map]
    code = code_fingerprint()
    exports = [fmt for fmt in EXPORTS if getattr(args, f"export_{fmt}")]
    jobs = []
    for path, name, animation in clip_animations(clips, out, blender):
        sidecar = os.path.splitext(path)[0] + ".tags.json"
        tags = sidecar if os.path.isfile(sidecar) else (os.path.abspath(args.tags) if args.tags else None)
        if os.path.splitext(path)[1].lower() == ".bvh":
            clip_args = ["--bvh", path]
        else:
            clip_args = ["--clip", path] + (["--animation", animation] if animation is not None else [])
        for target, target_args, target_inputs in targets_of(args):
            argv = clip_args + target_args + (["--tags", tags] if tags else []) + common
            inputs = {"clip": [path, sha256(path)], "tags": [tags, sha256(tags)],
                      "bone_map": [bone_map, sha256(bone_map)]}
            inputs.update({"target_file" if "--target-file" in target_args else "target_bvh": [p, sha256(p)]
                           for p in target_inputs})
            # Files enter the key by their hash (inputs), not their path: a moved library is still done.
            settings = {"target": [target_args[0]] + target_args[1].split(":")[1:] if target_inputs else target_args,
                        "options": [a for a in common if a != bone_map], "plots": not args.no_plots,
                        "blender": blender}
            if animation is not None:
                settings["animation"] = animation
            if exports:
                settings["exports"] = exports
            keyed = {"format": FORMAT, "code": code, "settings": settings,
                     "inputs": {k: v[1] for k, v in inputs.items()}}
            key = hashlib.sha256(json.dumps(keyed, sort_keys=True).encode()).hexdigest()
            jobs.append({"clip": name, "target": target, "clip_path": path, "argv": argv, "key": key,
                         "job_dir": os.path.join(out, name, target), "plots": not args.no_plots,
                         "blender": blender, "exports": exports, "inputs": inputs, "settings": settings})
    return jobs


def up_to_date(job):
    """The job's stamp row if its outputs are complete and its inputs and settings unchanged, else None."""
    try:
        with open(os.path.join(job["job_dir"], STAMP), encoding="utf-8") as f:
            stamp = json.load(f)
    except (OSError, ValueError):
        return None
    if stamp.get("key") != job["key"]:
        return None
    for name, size in stamp.get("outputs", {}).items():
        path = os.path.join(job["job_dir"], name)
        if not os.path.isfile(path) or os.path.getsize(path) != size:
            return None
    row = stamp["row"]
    for figure in row.get("figures", []):
        if not os.path.isfile(os.path.join(job["job_dir"], figure)):
            return None
    return row


def _task(spec):
    return run_job(spec)


class _Progress:
    def __init__(self, total, enabled):
        self.counts = {"ok": 0, "refused": 0, "error": 0}
        self.bar = None
        if enabled and total:
            tqdm = _require("tqdm", "the progress bar", "--no-progress").tqdm
            self.bar = tqdm(total=total, unit="job", file=sys.stderr, dynamic_ncols=True, mininterval=0.5)

    def update(self, status):
        self.counts[status] += 1
        if self.bar:
            self.bar.set_postfix(ok=self.counts["ok"], refused=self.counts["refused"], error=self.counts["error"],
                                 refresh=False)
            self.bar.update(1)

    def close(self):
        if self.bar:
            self.bar.close()


def execute(jobs, args, blender, on_row):
    """Run the jobs on Dask; on_row(job, row) as each finishes. Returns cluster facts for the summary."""
    import logging

    dask = _require("dask", "running the jobs on Dask", "--workers 0 to run them here, one after another")
    distributed = _require("distributed", "running the jobs on Dask",
                           "--workers 0 to run them here, one after another")
    if not args.no_progress:
        _require("tqdm", "the progress bar", "--no-progress")  # refused before the cluster starts
    dask.config.set({"distributed.scheduler.allowed-failures": args.retries,
                     "distributed.admin.tick.limit": "60s"})
    started = time.perf_counter()
    cluster = workers = None
    os.environ["MIMIC_ADDON"] = HERE  # inherited by the LocalCluster's worker processes (see dask_setup)
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "warning")  # their logging: no INFO lines per preload
    if args.scheduler:
        client = distributed.Client(args.scheduler, timeout="30s")
        info = {"scheduler": args.scheduler}
    elif blender:
        n = args.workers or os.cpu_count() or 1
        cluster = distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1",
                                           dashboard_address=None, silence_logs=logging.ERROR)
        client = distributed.Client(cluster)
        workers = BlenderWorkers(cluster.scheduler_address, n,
                                 os.path.join(os.path.abspath(args.out), ".mimic-workers"))
        client.wait_for_workers(n, timeout=180)
        info = {"local_cluster": n, "blender_workers": True}
    else:
        n = args.workers or os.cpu_count() or 1
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.ERROR,
                                           preload=[os.path.join(HERE, "batch.py")])
        client = distributed.Client(cluster)
        info = {"local_cluster": n}
    info["worker_pids"] = sorted(client.run(os.getpid).values())
    info["start_s"] = time.perf_counter() - started  # cluster and workers up, add-on loaded on them
    if not args.no_progress:
        print(f"mimic-batch: {len(jobs)} jobs on {len(info['worker_pids'])} workers", file=sys.stderr)
    progress = _Progress(len(jobs), not args.no_progress)
    try:
        resources = {"blender": 1} if blender else None
        futures = {client.submit(_task, {k: v for k, v in job.items() if k not in ("inputs", "settings")},
                                 key=f"mimic-{job['clip']}-{job['target']}-{job['key'][:12]}",
                                 retries=args.retries, resources=resources, pure=False): job for job in jobs}
        for future in distributed.as_completed(futures):
            job = futures[future]
            try:
                row = future.result()
            except Exception as exc:  # raised every retry, or its workers kept dying: internal error
                text = str(exc).strip().splitlines()[-1:] or [""]
                row = _error_row(job, f"{type(exc).__name__}: {text[0]}")
            row["ran"] = True
            progress.update(row["status"])
            on_row(job, row)
    finally:
        progress.close()
        client.close()
        if workers:
            info["blender_worker_restarts"] = workers.restarts
            workers.stop()
        if cluster:
            cluster.close()
    return info


def _error_row(job, message):
    """The summary row of a job that ended in an internal error."""
    return {"clip": job["clip"], "target": job["target"], "clip_path": job["clip_path"], "status": "error",
            "message": message, "figures": []}


def run_here(jobs, args, on_row):
    """--workers 0: the same jobs in a plain loop in this process (no Dask; the benchmark's baseline)."""
    progress = _Progress(len(jobs), not args.no_progress)
    try:
        for job in jobs:
            try:
                row = run_job({k: v for k, v in job.items() if k not in ("inputs", "settings")})
            except Exception as exc:
                row = _error_row(job, f"{type(exc).__name__}: {exc}")
            row["ran"] = True
            progress.update(row["status"])
            on_row(job, row)
    finally:
        progress.close()
    return {"in_process": True, "worker_pids": [os.getpid()]}


def _fmt(value, scale=1.0, digits=2):
    return "" if value is None else f"{value * scale:.{digits}f}"


def write_summaries(out, rows, info, seconds):
    totals = {s: sum(r["status"] == s for r in rows) for s in ("ok", "refused", "error")}
    totals.update(jobs=len(rows), ran=sum(bool(r.get("ran")) for r in rows),
                  skipped=sum(not r.get("ran") for r in rows), seconds=seconds,
                  frames=sum(r.get("frames") or 0 for r in rows if r.get("ran")))
    doc = {"totals": totals, "cluster": info, "jobs": rows}
    _write_text_atomic(os.path.join(out, "summary.json"), json.dumps(doc, indent=1) + "\n")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(SUMMARY_FIELDS)
    for r in rows:
        w.writerow(["" if r.get(f) is None else r.get(f) for f in SUMMARY_FIELDS])
    _write_text_atomic(os.path.join(out, "summary.csv"), buf.getvalue())
    _write_text_atomic(os.path.join(out, "index.html"), index_html(rows, totals))
    return totals


def index_html(rows, totals):
    """A static page: every clip x target with its status, numbers, outputs and figures."""
    e = html.escape
    head = ("<!doctype html><html><head><meta charset='utf-8'><title>Mimic batch</title><style>"
            "body{font-family:sans-serif;margin:1em}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:3px 6px;vertical-align:top;font-size:13px}"
            "th{background:#eee}.ok{background:#dfd}.refused{background:#fed}.error{background:#fcc}"
            "img{height:110px;margin:1px}td.n{text-align:right}</style></head><body>")
    parts = [head, "<h1>Mimic batch</h1>",
             f"<p>{totals['jobs']} jobs: {totals['ok']} ok, {totals['refused']} refused, {totals['error']} errors; "
             f"{totals['ran']} run now, {totals['skipped']} up to date.</p>",
             "<table><tr><th>clip</th><th>target</th><th>status</th><th>message</th><th>frames</th>"
             "<th>constraints</th><th>gaze</th><th>worst error after (mm)</th><th>skate ratio (%)</th>"
             "<th>seconds</th><th>files</th><th>figures</th></tr>"]
    for r in rows:
        base = f"{r['clip']}/{r['target']}"
        files = " ".join(f"<a href='{e(base)}/{e(n)}'>{e(n)}</a>" for n in r.get("files", []))
        figures = "".join(f"<a href='{e(base)}/{e(f)}'><img src='{e(base)}/{e(f)}' alt='{e(f)}'></a>"
                          for f in r.get("figures", []))
        parts.append(f"<tr class='{e(r['status'])}'><td>{e(r['clip'])}</td><td>{e(r['target'])}</td>"
                     f"<td>{e(r['status'])}</td><td>{e(r.get('message') or '')}</td>"
                     f"<td class='n'>{r.get('frames') or ''}</td><td class='n'>{_fmt(r.get('constraints'), 1, 0)}</td>"
                     f"<td class='n'>{_fmt(r.get('gaze'), 1, 0)}</td>"
                     f"<td class='n'>{_fmt(r.get('worst_error_after_m'), 1000, 3)}</td>"
                     f"<td class='n'>{_fmt(r.get('skate_ratio'), 100, 1)}</td>"
                     f"<td class='n'>{_fmt(r.get('seconds'), 1, 2)}</td><td>{files}</td><td>{figures}</td></tr>")
    parts.append("</table></body></html>\n")
    return "\n".join(parts)


def write_manifest(out, jobs, rows_by_job):
    doc = {"format": FORMAT, "written": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "jobs": {}}
    for job in jobs:
        row = rows_by_job.get(id(job), {})
        doc["jobs"][f"{job['clip']}/{job['target']}"] = {
            "key": job["key"], "inputs": job["inputs"], "settings": job["settings"], "status": row.get("status")}
    _write_text_atomic(os.path.join(out, "manifest.json"), json.dumps(doc, indent=1) + "\n")


def run(argv, start=None):
    start = time.perf_counter() if start is None else start
    args = parse_args(argv)
    if args.blender_worker:
        return blender_worker(args.blender_worker)
    blender = bpy is not None
    out = os.path.abspath(args.out)
    if os.path.exists(out) and not os.path.isdir(out):
        raise BatchError(f"--out {args.out}: exists and is not a folder")
    os.makedirs(out, exist_ok=True)
    jobs = plan(args, blender)
    rows_by_job = {}
    todo = []
    for job in jobs:
        row = None if args.force else up_to_date(job)
        if row is None:
            todo.append(job)
        else:
            rows_by_job[id(job)] = dict(row, ran=False)
    if not args.no_progress:
        print(f"mimic-batch: {len(jobs)} jobs, {len(jobs) - len(todo)} up to date, {len(todo)} to run",
              file=sys.stderr)
    info = {}
    if todo:
        last_manifest = [0.0]

        def on_row(job, row):
            rows_by_job[id(job)] = row
            if time.perf_counter() - last_manifest[0] > 2.0:
                write_manifest(out, jobs, rows_by_job)
                last_manifest[0] = time.perf_counter()
        info = execute(todo, args, blender, on_row) if args.workers != 0 else run_here(todo, args, on_row)
    write_manifest(out, jobs, rows_by_job)
    rows = [rows_by_job[id(job)] for job in jobs]
    totals = write_summaries(out, rows, info, time.perf_counter() - start)
    for r in rows:
        if r["status"] != "ok":
            print(f"mimic-batch: {r['status']}: {r['clip']} -> {r['target']}: {r['message']}", file=sys.stderr)
    print(f"mimic-batch: {totals['ok']} ok, {totals['refused']} refused, {totals['error']} errors "
          f"({totals['ran']} run, {totals['skipped']} up to date) in {totals['seconds']:.1f} s; "
          f"{os.path.join(out, 'index.html')}")
    if totals["error"]:
        return 1
    return 2 if totals["refused"] else 0


def main(argv=None, started=None):
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    try:
        return run(argv, started)
    except BatchError as err:
        print(f"mimic-batch: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    # Run as a script: load the add-on (as 'mimic' unless Blender has it) and run its batch module,
    # so the jobs handed to Dask are named mimic.batch._task (workers import it; see dask_setup),
    # not __main__'s copy.
    package = _load_mimic().__name__
    status = importlib.import_module(f"{package}.batch").main(started=_STARTED)
    if bpy is not None:  # `python batch.py` in a bpy-module environment (a worker) must end, too
        importlib.import_module(f"{package}.blender.anim").end_process(status, __file__)
    sys.exit(status)

"""In-Blender benchmark of Abstract & Retarget, against the constraint-and-bake approach.

    tools/blender VERSION -b --factory-startup --python-exit-code 1 -P tools/bench_blender.py -- \
        [--sizes 1000,10000,100000] [--baseline-max 1000] [--rigify-sizes 10000] [--out FILE.md]
    tools/bench_every_blender.sh [the same arguments]   every supported Blender -> tools/bench_results.md

Long clips: the three real CMU clips in ../shared/data/bvh that share one 43-joint hierarchy
(14_04, 14_30, 14_37; 3,838 frames together) concatenated, then repeated, until each size; each
piece's root is shifted on the floor so it starts where the previous one stopped (the poses
still change at the joins, as between takes). Every size runs in its own Blender process, so
its peak memory (RSS high-water mark, after the import and the first Abstract & Retarget,
including Blender's own copy of the new action) is its own.

In each process, timed: the Import BVH (Mimic) operator, then the real Abstract & Retarget
operator (3 sensors: both hands and the head; 10 tags) onto a nine-year-old derived from the
source, split by the report's stages: read (the source action's curves), abstract, map,
bake (write the child's action and the carried copies), measure (Blender evaluates the new
action, copying it into its depsgraph, and the errors are measured on it). "file to baked" is
the import plus Abstract & Retarget, as the operators return (bpy.ops' own depsgraph update
after each included). Then, re-run in the same session: a second Abstract & Retarget (the action
is replaced in place) and a second import of the same file.

The floor is Blender's own share, measured in another fresh Blender process: an action with the
same curves and key counts as the imported source action, made with fcurves.new,
keyframe_points.add and foreach_set alone (keys linear, sorted, their handles recalculated, the
action tagged once, as the add-on writes them), then the depsgraph's copy of it when an object
plays it (view_layer.update()); then the same for the target's action. No work of Mimic's is in
it: nothing written to Blender through its Python API can be faster.

The baseline is what Blender retargeting add-ons do (Rokoko, Expy Kit, KeeMap): a Copy Rotation
constraint on every mapped target bone (and Copy Location on the hips) toward the source, then
a visual-keying nla.bake. It runs only up to --baseline-max frames: it grows faster than
linearly. Rows above that size compare with the baseline's rate at its largest size, which only
flatters the baseline (its rate falls as clips grow).
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import bpy
import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(os.path.dirname(REPO), "shared", "data", "bvh")
CLIPS = ["cmu_14_04_drink_soda_screw_cap.bvh", "cmu_14_30_stepstool_hand_on_chin.bvh", "cmu_14_37_drink_soda.bvh"]
FRAME_TIME = 0.00833333


def _split(path):
    text = open(path).read()
    at = text.index("Frame Time:")
    header = text[:text.index("MOTION")]
    rows = np.array([[float(v) for v in line.split()] for line in text[text.index("\n", at) + 1:].splitlines()
                     if line.strip()])
    return header, rows


def concatenated_bvh(path, frames):
    """The real clips end to end, repeated to `frames` frames; root X/Z continuous at the joins."""
    pieces = [_split(os.path.join(DATA, name)) for name in CLIPS]
    header = pieces[0][0]
    if any(h != header for h, _ in pieces):
        raise SystemExit("bench: the clips no longer share one hierarchy")
    names = header.split("CHANNELS", 1)[1].split("\n", 1)[0].split()[1:]
    x, z = names.index("Xposition"), names.index("Zposition")
    out, total, at = [], 0, np.zeros(2)
    while total < frames:
        for _, rows in pieces:
            rows = rows.copy()
            rows[:, [x, z]] += at - rows[0, [x, z]]
            at = rows[-1, [x, z]]
            out.append(rows)
            total += len(rows)
    data = np.concatenate(out)[:frames]
    with open(path, "w") as f:
        f.write(f"{header}MOTION\nFrames: {frames}\nFrame Time: {FRAME_TIME}\n")
        np.savetxt(f, data, fmt="%.6g")


def load_mimic():
    """The add-on from this repository, registered: loaded by cli.py's own loader."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("_mimic_cli_loader", os.path.join(REPO, "addon", "cli.py"))
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    mimic = cli._load_package()
    if not hasattr(bpy.types.Scene, "mimic"):
        mimic.register()
    return mimic


def ten_tags():
    """A mouth on the head plus nine FIXED/MOBILE sites with boxes around the body (10 tags)."""
    from mimic.core import tags
    specs = [tags.TagSpec(name="mouth", type="SELF", bone="head", offset=(0.0, -0.10, 0.01), epsilon=0.15)]
    for i in range(9):
        angle = 2 * np.pi * i / 9
        loc = (0.5 * np.cos(angle), -0.5 * np.sin(angle), 0.8 + 0.05 * i)
        specs.append(tags.TagSpec(name=f"site{i}", type="FIXED" if i % 3 else "MOBILE", location=loc,
                                  figure_center=loc, figure_size=(0.2, 0.2, 0.2), epsilon=0.05))
    return specs


def baseline_run(context, adult, child, frames):
    """Copy Rotation / Copy Location constraints + visual-keying nla.bake. Returns seconds."""
    from mimic.blender import anim, bridge
    from mimic.core.native import core
    src_map = core.detect_bone_map(bridge.skeleton_from_armature(adult)[0])["map"]
    tgt_map = core.detect_bone_map(bridge.skeleton_from_armature(child)[0])["map"]
    for o in context.selected_objects:
        o.select_set(False)
    child.select_set(True)
    context.view_layer.objects.active = child
    bpy.ops.object.mode_set(mode="POSE")
    for role, bone in tgt_map.items():
        if role not in src_map:
            continue
        pb = child.pose.bones[bone]
        con = pb.constraints.new("COPY_ROTATION")
        con.target, con.subtarget = adult, src_map[role]
        if role == "hips":
            loc = pb.constraints.new("COPY_LOCATION")
            loc.target, loc.subtarget = adult, src_map[role]
        anim.select_bone(child, bone)
    start = time.perf_counter()
    bpy.ops.nla.bake(frame_start=1, frame_end=frames, only_selected=True, visual_keying=True,
                     clear_constraints=True, use_current_action=False, bake_types={"POSE"})
    elapsed = time.perf_counter() - start
    bpy.ops.object.mode_set(mode="OBJECT")
    return elapsed


def rigify_control_rig(context):
    """Rigify's human metarig, generated into its control rig (706 bones); the metarig removed."""
    import addon_utils
    addon_utils.enable("rigify", default_set=True)
    bpy.ops.object.armature_human_metarig_add()
    meta = context.object
    bpy.ops.object.mode_set(mode="OBJECT")
    assert bpy.ops.pose.rigify_generate() == {"FINISHED"}
    rig = context.view_layer.objects.active
    bpy.data.objects.remove(meta)
    return rig


def key_counts(obj):
    from mimic.blender import anim
    return [len(fc.keyframe_points) for fc in anim.fcurves(obj)]


def key_floor(context, counts, name):
    """Blender's cost for an action of curves with these key counts: (seconds to make the curves
    and keys with foreach_set alone, seconds for the depsgraph's copy of it)."""
    linear = np.ones(max(counts), dtype=np.int32)  # 'LINEAR'
    cos = []
    for n in counts:
        co = np.zeros(2 * n, dtype=np.float32)
        co[0::2] = np.arange(1, n + 1, dtype=np.float32)
        cos.append(co)
    from mimic.blender import anim
    obj = bpy.data.objects.new(name, None)
    context.collection.objects.link(obj)
    start = time.perf_counter()
    action = bpy.data.actions.new(name)
    curves = anim.curves_for_writing(obj, action)  # the slot and channelbag, as the add-on writes
    for i, co in enumerate(cos):
        fc = curves.new(f'["floor_{i}"]', 0, "floor")
        fc.keyframe_points.add(len(co) // 2)
        fc.keyframe_points.foreach_set("co", co)
        fc.keyframe_points.foreach_set("interpolation", linear[:len(co) // 2])
        fc.keyframe_points.sort()
        fc.keyframe_points.handles_recalc()
    action.update_tag(refresh={"TIME"})
    t_keys = time.perf_counter() - start
    start = time.perf_counter()
    context.view_layer.update()
    return t_keys, time.perf_counter() - start


def floor_run(path):
    """Runs in a fresh Blender: the floor of the source's action, then of the target's."""
    counts = json.load(open(path))
    load_mimic()  # key_floor writes through the add-on's anim module, as the add-on does
    context = bpy.context
    src = key_floor(context, counts["source"], "floor_source")
    tgt = key_floor(context, counts["target"], "floor_target")
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print("FLOOR " + json.dumps({"source": src, "target": tgt, "peak_mb": peak_mb}), flush=True)


def one_size(frames, baseline, rigify=False):
    """Runs in a fresh Blender: prints one JSON line with this size's numbers."""
    load_mimic()
    from mimic.blender import bridge, tag_objects
    from mimic.core import pipeline
    context = bpy.context
    path = os.path.join(tempfile.mkdtemp(), f"concatenated_{frames}.bvh")
    concatenated_bvh(path, frames)
    start = time.perf_counter()
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    t_import = time.perf_counter() - start
    adult = context.scene.mimic.source
    tag_objects.add_tag_objects(context, ten_tags(), adult)
    if rigify:
        child = rigify_control_rig(context)
    else:
        child_skeleton, _ = pipeline.make_target(pipeline.Clip(bridge.skeleton_from_armature(adult)[0], None), age=9)
        child = bridge.create_armature(context, "Child", child_skeleton)
    context.scene.mimic.source, context.scene.mimic.target = adult, child
    start = time.perf_counter()
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    t_run = time.perf_counter() - start
    report = json.loads(context.scene.mimic.last_report)
    counts = {"source": key_counts(adult), "target": key_counts(child)}
    keys = sum(counts["target"])
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # import + first run
    start = time.perf_counter()  # again, as when an animator re-runs after editing a constraint
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    t_again = time.perf_counter() - start
    timing_again = json.loads(context.scene.mimic.last_report)["timing_s"]
    start = time.perf_counter()
    assert bpy.ops.mimic.import_bvh(filepath=path, use_as_source=False) == {"FINISHED"}
    t_import_again = time.perf_counter() - start
    row = {"frames": frames, "target": "Rigify control rig" if rigify else "child", "import": t_import, "run": t_run,
           "again": t_again, "import_again": t_import_again, "timing": report["timing_s"], "timing_again": timing_again,
           "keys": keys, "source_keys": sum(counts["source"]), "counts": counts,
           "constraints": len(report["constraints"]), "gaze": len(report["gaze"]),
           "worst_mm": max((c["error_after"] for c in report["constraints"] if c["error_after"] is not None),
                           default=0.0) * 1000}
    row["baseline"] = baseline_run(context, adult, child, frames) if baseline else None
    row["peak_mb"] = peak_mb
    print("BENCH " + json.dumps(row), flush=True)


def table(rows):
    """Three tables: the first run by stage, the re-run in the same session, Blender's floor."""
    first = ["| frames | target | import s | read s | abstract s | map s | bake s | measure s | Abstract & Retarget s "
             "| file to baked s | floor s | peak RSS MB | constraint-and-bake s | ratio | keys (source + target) |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    again = ["| frames | target | import s | read s | abstract s | map s | bake s | measure s | Abstract & Retarget s "
             "| file to baked s |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    floor = ["| frames | target | source keys | keys with foreach_set s | depsgraph copy s | target keys "
             "| keys with foreach_set s | depsgraph copy s | floor s | file to baked s | Mimic's share s "
             "| file to baked ÷ floor | peak RSS MB, Mimic / floor |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    base_rate = None
    for r in rows:
        t, ta, fl = r["timing"], r["timing_again"], r["floor"]
        rate = r["frames"] / r["run"]
        if r.get("target") != "child" and not r["baseline"]:
            base = "not run | -"
        elif r["baseline"]:
            base_rate = r["frames"] / r["baseline"]
            base = f"{r['baseline']:.1f} | {rate / base_rate:.0f}x"
        elif base_rate:
            base = f"not run | ≥ {rate / base_rate:.0f}x (against its {rows[0]['frames']:,}-frame rate)"
        else:
            base = "not run | -"
        floor_s = sum(fl["source"]) + sum(fl["target"])
        total = r["import"] + r["run"]
        name = f"| {r['frames']:,} | {r.get('target', 'child')} |"
        first.append(f"{name} {r['import']:.3f} | {t['read']:.3f} | {t['abstract']:.3f} | {t['map']:.3f} | "
                     f"{t['bake']:.3f} | {t['measure']:.3f} | {r['run']:.3f} | {total:.3f} | {floor_s:.3f} | "
                     f"{r['peak_mb']:,.0f} | {base} | {r['source_keys']:,} + {r['keys']:,} |")
        again.append(f"{name} {r['import_again']:.3f} | {ta['read']:.3f} | {ta['abstract']:.3f} | {ta['map']:.3f} | "
                     f"{ta['bake']:.3f} | {ta['measure']:.3f} | {r['again']:.3f} | {r['import_again'] + r['again']:.3f} |")
        floor.append(f"{name} {r['source_keys']:,} | {fl['source'][0]:.3f} | {fl['source'][1]:.3f} | {r['keys']:,} | "
                     f"{fl['target'][0]:.3f} | {fl['target'][1]:.3f} | {floor_s:.3f} | {total:.3f} | {total - floor_s:.3f} | "
                     f"{total / floor_s:.2f} | {r['peak_mb']:,.0f} / {fl['peak_mb']:,.0f} |")
    return ("First run (each size in a fresh Blender):\n\n" + "\n".join(first) +
            "\n\nRun again in the same session (a second Abstract & Retarget, then a second import of the file):\n\n" +
            "\n".join(again) + "\n\nBlender's floor (a fresh Blender: the same curves and key counts made with "
            "foreach_set alone, then the depsgraph's copy; source action first, then the target's):\n\n" + "\n".join(floor))


SUMMARY_HEADER = ("| Blender | file to baked s | Blender's floor s | file to baked ÷ floor | peak RSS MB at the largest "
                  "size, Mimic / floor | growth to the largest size, Mimic / floor | constraint-and-bake s at the "
                  "smallest size | load average (start, end) |\n|---|---:|---:|---:|---:|---:|---:|---:|")


def summary_row(rows, blender, load):
    """One row of every size onto the child, for the table of all Blender versions: sizes joined by
    " / " (smallest first); growth is the largest size's time over the one before it."""
    rows = sorted((r for r in rows if r.get("target", "child") == "child"), key=lambda r: r["frames"])
    total = [r["import"] + r["run"] for r in rows]
    floor = [sum(r["floor"]["source"]) + sum(r["floor"]["target"]) for r in rows]

    def joined(values, fmt):
        return " / ".join(format(v, fmt) for v in values)

    growth = (f"{total[-1] / total[-2]:.1f}x / {floor[-1] / floor[-2]:.1f}x "
              f"({rows[-2]['frames']:,} to {rows[-1]['frames']:,})") if len(rows) > 1 else "-"
    base = f"{rows[0]['baseline']:.1f}" if rows and rows[0]["baseline"] else "not run"
    sizes = ",".join(str(r["frames"]) for r in rows)
    return (f"| {blender} | {joined(total, '.3f')} | {joined(floor, '.3f')} | {joined([t / f for t, f in zip(total, floor)], '.2f')} "
            f"| {rows[-1]['peak_mb']:,.0f} / {rows[-1]['floor']['peak_mb']:,.0f} | {growth} | {base} | {load[0]:.2f}, "
            f"{load[1]:.2f} |"), sizes


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--sizes", default="1000,10000,100000")
    p.add_argument("--baseline-max", type=int, default=1000)
    p.add_argument("--rigify-sizes", default="10000", help="sizes also run onto a generated Rigify control rig")
    p.add_argument("--out")
    p.add_argument("--one", type=int, help=argparse.SUPPRESS)  # internal: run one size here
    p.add_argument("--baseline", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--rigify", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--floor-of", help=argparse.SUPPRESS)  # internal: key counts (JSON file) to measure
    args = p.parse_args(argv)
    if args.one:
        one_size(args.one, args.baseline, args.rigify)
        return
    if args.floor_of:
        floor_run(args.floor_of)
        return
    load_mimic()
    from mimic.blender import anim
    load_before = os.getloadavg()[0]
    rows = []
    runs = [(int(s), False) for s in args.sizes.split(",") if s] + [(int(s), True) for s in args.rigify_sizes.split(",") if s]
    for frames, rigify in runs:
        cmd = [*anim.blender_command(__file__),
               "--one", str(frames)] + (["--baseline"] if frames <= args.baseline_max and not rigify else []) + (
               ["--rigify"] if rigify else [])
        done = subprocess.run(cmd, capture_output=True, text=True)
        line = next((l for l in done.stdout.splitlines() if l.startswith("BENCH ")), None)
        if done.returncode != 0 or line is None:
            sys.stderr.write(done.stdout[-2000:] + done.stderr[-2000:])
            raise SystemExit(f"bench: the {frames}-frame run failed")
        rows.append(json.loads(line[6:]))
        r = rows[-1]
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(r.pop("counts"), f)
        cmd = [*anim.blender_command(__file__),
               "--floor-of", f.name]
        done = subprocess.run(cmd, capture_output=True, text=True)
        os.unlink(f.name)
        line = next((l for l in done.stdout.splitlines() if l.startswith("FLOOR ")), None)
        if done.returncode != 0 or line is None:
            sys.stderr.write(done.stdout[-2000:] + done.stderr[-2000:])
            raise SystemExit(f"bench: the floor of the {frames}-frame run failed")
        r["floor"] = json.loads(line[6:])
        print(f"bench: {frames} frames onto the {r['target']}: Abstract & Retarget {r['run']:.3f} s, {r['constraints']} constraints, "
              f"{r['gaze']} gaze, worst error {r['worst_mm']:.3f} mm, peak {r['peak_mb']:.0f} MB; import {r['import']:.3f} s, "
              f"file to baked {r['import'] + r['run']:.3f} s, floor {sum(r['floor']['source']) + sum(r['floor']['target']):.3f} s"
              + (f", constraint-and-bake {r['baseline']:.1f} s" if r["baseline"] else ""), flush=True)
    text = table(rows)
    load_after = os.getloadavg()[0]
    load = f"load average (1 min) {load_before:.2f} at the start, {load_after:.2f} at the end"
    form = "binary" if bpy.app.binary_path else "bpy module"
    blender = f"{bpy.app.version_string} ({form})"
    summary, sizes = summary_row(rows, blender, (load_before, load_after))
    print(f"Blender {blender}")
    print(text)
    print(load)
    print(f"SUMMARY {sizes} {summary}")  # one row of tools/bench_every_blender.sh's table
    if args.out:
        with open(args.out, "w") as f:
            f.write(f"Blender {blender}, {os.cpu_count()} cores. Clip: CMU 14_04 + 14_30 + 14_37 "
                    f"(43 joints) concatenated to each size; 3 sensors, 10 tags; target: a nine-year-old derived from "
                    f"the source. Made by `tools/bench_blender.py`; each size in its own Blender process; {load}.\n\n"
                    f"Sizes {sizes.replace(',', ' / ')} frames, onto the child:\n\n{SUMMARY_HEADER}\n{summary}\n\n{text}\n")


main()
load_mimic()
from mimic.blender import anim  # noqa: E402
anim.end_process(0, __file__)  # a bpy-module run must end, too (bpy 4.5 hangs at exit after a save)

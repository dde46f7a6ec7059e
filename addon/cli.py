"""Mimic's batch entry point (SPEC §6), with or without Blender.

    blender -b [scene.blend] --python-exit-code 1 -P addon/cli.py -- \\
        [--source Adult | --bvh clip.bvh] [--target Child | --target-bvh rig.bvh | --target-age 9 |
        --target-stature 1.33] [--tags tags.json] [--out result.blend] [--export-bvh result.bvh]
        [--report report.json] [--plots DIR]
    python3 addon/cli.py --bvh clip.bvh --target-age 9 --tags tags.json --export-bvh out.bvh --report r.json

Exit codes: 0 success, 2 bad input (one line on stderr naming the culprit), 1 internal error.
Every output is written to a temporary file and renamed; on bad input nothing is written.
"""

import argparse
import importlib.util
import os
import sys
import time

try:
    import bpy
except ImportError:
    bpy = None


def _load_package():
    """The add-on package as 'mimic': the registered add-on if Blender has it, else this folder."""
    if "mimic" in sys.modules:
        return sys.modules["mimic"]
    here = os.path.dirname(os.path.abspath(__file__))
    spec = importlib.util.spec_from_file_location(
        "mimic", os.path.join(here, "__init__.py"), submodule_search_locations=[here])
    module = importlib.util.module_from_spec(spec)
    sys.modules["mimic"] = module
    spec.loader.exec_module(module)
    return module


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors are bad input too: one line, exit 2
        print(f"mimic: {message}", file=sys.stderr)
        raise SystemExit(2)


def parse_args(argv):
    p = _Parser(prog="mimic", description="Abstract and retarget motion capture keeping its spatial constraints.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--source", help="source armature in the opened .blend (needs Blender)")
    src.add_argument("--bvh", help="BVH clip to import as the source")
    p.add_argument("--bvh-scale", type=float, default=0.0, help="metres per BVH unit (default: detect)")
    tgt = p.add_mutually_exclusive_group()
    tgt.add_argument("--target", help="target armature in the opened .blend (needs Blender)")
    tgt.add_argument("--target-bvh", help="target rig from a BVH hierarchy")
    tgt.add_argument("--target-age", type=float, help="derive the target from the source for this age (years)")
    tgt.add_argument("--target-stature", type=float, help="derive the target from the source for this stature (m)")
    p.add_argument("--tags", help="tag sites from JSON (SPEC §6)")
    p.add_argument("--sensors", help="comma-separated source bones to track (default: both hands and the head)")
    p.add_argument("--epsilon", type=float, default=0.15, help="default proximity threshold, metres")
    p.add_argument("--smoothing", type=float, default=0.055, help="trajectory smoothing width, seconds")
    p.add_argument("--mode", choices=("warp", "profile"), default="warp", help="interpolation between constraints")
    p.add_argument("--no-gaze", action="store_true", help="do not look for gaze constraints")
    p.add_argument("--out", help="write the resulting .blend here (needs Blender)")
    p.add_argument("--export-bvh", help="write the target's motion as BVH (input clip's units)")
    p.add_argument("--report", help="write the report JSON here")
    p.add_argument("--plots", help="write the report's PNG plots into this directory")
    args = p.parse_args(argv)
    in_blender = bpy is not None
    if not in_blender:
        for flag, value in (("--source", args.source), ("--target", args.target), ("--out", args.out)):
            if value:
                p.error(f"{flag} needs Blender: blender -b scene.blend -P addon/cli.py -- ...")
        if not args.bvh:
            p.error("--bvh is required without Blender")
    if not (args.bvh or args.source):
        p.error("give --bvh clip.bvh or --source ARMATURE")
    if args.bvh_scale < 0:
        p.error(f"--bvh-scale must be positive, got {args.bvh_scale}")
    if args.epsilon <= 0:
        p.error(f"--epsilon must be positive, got {args.epsilon}")
    if args.smoothing <= 0:
        p.error(f"--smoothing must be positive, got {args.smoothing}")
    return args


def _settings(args):
    from mimic import pipeline
    return pipeline.Settings(sensors=args.sensors.split(",") if args.sensors else None, epsilon=args.epsilon,
                             smoothing_s=args.smoothing, mode=args.mode, find_gaze=not args.no_gaze)


def _check_outputs(args):
    from mimic.errors import MimicError
    for path in (args.out, args.export_bvh, args.report):
        if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise MimicError(f"{path}: output directory does not exist")
    if args.plots and os.path.exists(args.plots) and not os.path.isdir(args.plots):
        raise MimicError(f"--plots {args.plots}: exists and is not a directory")


def _target_skeleton(args, clip):
    from mimic import pipeline
    from mimic.native import call, core
    if args.target_bvh:
        rig = call(core.read_bvh, args.target_bvh, args.bvh_scale)
        return rig.skeleton, f"rig of {os.path.basename(args.target_bvh)}"
    if args.target_stature is not None:
        skeleton, info = pipeline.make_target(clip, stature=args.target_stature)
    else:
        skeleton, info = pipeline.make_target(clip, age=9.0 if args.target_age is None else args.target_age)
    return skeleton, f"derived, stature {info['stature']:.2f} m"


def write_outputs(args, clip, abstraction, retargeting, target_skeleton, timing):
    """Report, plots and BVH: everything that needs no bpy."""
    from mimic import pipeline, plots, report
    from mimic.native import call, core
    if args.plots:
        start = time.perf_counter()
        os.makedirs(args.plots, exist_ok=True)
        for path in plots_for(args.plots, clip, abstraction, retargeting, target_skeleton):
            print(f"mimic: wrote {path}")
        timing["plots"] = time.perf_counter() - start
    if args.export_bvh and retargeting is not None:
        call(core.write_bvh, args.export_bvh, target_skeleton, retargeting.motion, [], clip.metres_per_unit)
        print(f"mimic: wrote {args.export_bvh}")
    data = pipeline.report(clip, abstraction, retargeting, timing)
    if args.report:
        report.write_json(args.report, data)
        print(f"mimic: wrote {args.report}")
    return data


def plots_for(directory, clip, abstraction, retargeting, target_skeleton):
    """Fig. 2 per tracked sensor with constraints, Fig. 4 per constrained target sensor."""
    import numpy as np
    from mimic import plots
    from mimic.native import call, core
    raw = abstraction.raw
    paths = []
    sites = np.asarray(raw["tag_sites"])
    fps = clip.motion.fps
    for s, sensor in enumerate(abstraction.sensors):
        own = [c for c in abstraction.constraints if c["sensor"] == sensor]
        if not own and sensor not in [abstraction.source_map.get(r) for r in ("left_hand", "right_hand")]:
            continue
        pos = np.asarray(raw["sensor_positions"][s])
        distances = {t.name: np.linalg.norm(sites[:, i] - pos, axis=1) for i, t in enumerate(abstraction.tags)}
        extrema = raw["sensor_extrema"][s]
        path = os.path.join(directory, f"proximity_{sensor}.png")
        plots.proximity(path, fps, sensor, distances, np.asarray(extrema["frame"]),
                        [dict(c, hold=list(c["hold"])) for c in own],
                        {t.name: (t.epsilon or abstraction.raw.get("default_epsilon", 0.15)) for t in abstraction.tags})
        paths.append(path)
    if retargeting is not None:
        after, _ = call(core.forward_kinematics, target_skeleton, retargeting.motion)
        before, _ = call(core.forward_kinematics, target_skeleton, retargeting.mapped)
        source, _ = call(core.forward_kinematics, clip.skeleton, clip.motion)
        for effector in sorted({c["effector"] for c in retargeting.constraints}):
            j = target_skeleton.find(effector)
            own = [c for c in retargeting.constraints if c["effector"] == effector]
            sj = clip.skeleton.find(own[0]["sensor"])
            points = [(c["goal_location"], f"{c['tag']} @ {c['frame']}") for c in own]
            path = os.path.join(directory, f"trajectory_{effector}.png")
            plots.trajectory(path, effector, before[:, j], after[:, j], points, source=source[:, sj])
            paths.append(path)
    return paths


def run_without_blender(args):
    from mimic import pipeline, tags
    from mimic.native import call, core
    timing = {}
    start = time.perf_counter()
    source = call(core.read_bvh, args.bvh, args.bvh_scale)
    timing["read"] = time.perf_counter() - start
    for warning in source.warnings:
        print(f"mimic: warning: {warning}", file=sys.stderr)
    clip = pipeline.Clip(source.skeleton, source.motion, os.path.splitext(os.path.basename(args.bvh))[0],
                         source.units, source.metres_per_unit, source.channels)
    tag_specs = tags.load_json(args.tags, set(clip.skeleton.names)) if args.tags else []
    settings = _settings(args)
    target, description = _target_skeleton(args, clip)
    abstraction = pipeline.abstract(clip, tag_specs, settings)
    retargeting = pipeline.retarget(clip, abstraction, target, settings)
    data = write_outputs(args, clip, abstraction, retargeting, target, timing)
    print_summary(data, description)
    return 0


def print_summary(data, target_description):
    print(f"mimic: {data['input']['frames']} frames @ {data['input']['fps']:g} fps ({data['input']['units']}); "
          f"target {target_description}")
    print(f"{'id':>3} {'frame':>6} {'hold':>11} {'sensor':>10} {'tag':>14} {'type':>6} "
          f"{'before mm':>10} {'after mm':>9}")
    for c in data["constraints"]:
        before = "-" if c["error_before"] is None else f"{c['error_before'] * 1000:.1f}"
        after = "-" if c["error_after"] is None else f"{c['error_after'] * 1000:.2f}"
        hold = f"{c['hold'][0]}-{c['hold'][1]}"
        print(f"{c['id']:>3} {c['frame']:>6} {hold:>11} {c['sensor']:>10} {c['tag']:>14} {c['type']:>6} "
              f"{before:>10} {after:>9}")
    for g in data["gaze"]:
        before = "-" if g["error_before_deg"] is None else f"{g['error_before_deg']:.1f}"
        after = "-" if g["error_after_deg"] is None else f"{g['error_after_deg']:.2f}"
        print(f"gaze {g['id']:>2} frame {g['frame']:>6} at {g['tag']}: error before {before} deg, after {after} deg")
    for w in data["warnings"]:
        print(f"mimic: warning: {w}")


def run(argv):
    args = parse_args(argv)
    _check_outputs(args)
    if bpy is None:
        return run_without_blender(args)
    from mimic import scene
    return scene.run_cli(args)


def main(argv=None):
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    _load_package()
    from mimic.errors import MimicError
    try:
        return run(argv)
    except MimicError as err:
        print(f"mimic: {err}", file=sys.stderr)
        return 2
    except SystemExit as exit_request:
        return int(exit_request.code or 0)


if __name__ == "__main__":
    sys.exit(main())

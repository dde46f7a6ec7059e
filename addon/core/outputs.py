"""What a batch run writes besides the .blend: report, plots, BVH; and its summary table.

bpy-free; used by cli.py with and without Blender.
"""

import os
import sys
import time

import numpy as np

from . import bone_map_file, pipeline, report, settings_schema
from .native import call, core


def settings_from_args(args):
    """The run's Settings; reads --bone-map (MimicError naming the file and key at fault)."""
    maps = bone_map_file.load(args.bone_map) if args.bone_map else bone_map_file.BoneMapFile()
    return pipeline.Settings(**settings_schema.from_args(args), source_map=maps.source, target_map=maps.target,
                             bone_map_file=args.bone_map)


def target_skeleton(args, clip):
    if args.target_bvh:
        rig = call(core.read_bvh, args.target_bvh, args.bvh_scale)
        return rig.skeleton, f"rig of {os.path.basename(args.target_bvh)}"
    if args.target_stature is not None:
        skeleton, info = pipeline.make_target(clip, stature=args.target_stature)
    else:
        skeleton, info = pipeline.make_target(clip, age=9.0 if args.target_age is None else args.target_age)
    return skeleton, f"derived, stature {info['stature']:.2f} m"


def write_outputs(args, clip, abstraction, retargeting, target_skeleton, timing, data=None):
    """Report, plots and BVH: everything that needs no bpy."""
    if args.plots and not _have_matplotlib():
        print("mimic: warning: --plots: matplotlib is not installed in this Python; no figures written",
              file=sys.stderr)
    elif args.plots:
        start = time.perf_counter()
        os.makedirs(args.plots, exist_ok=True)
        for path in plots_for(args.plots, clip, abstraction, retargeting, target_skeleton):
            print(f"mimic: wrote {path}")
        timing["plots"] = time.perf_counter() - start
    if args.export_bvh and retargeting is not None:
        call(core.write_bvh, args.export_bvh, target_skeleton, retargeting.motion, [], clip.metres_per_unit)
        print(f"mimic: wrote {args.export_bvh}")
    if data is None:
        data = pipeline.report(clip, abstraction, retargeting, timing)
    else:
        data["timing_s"].update(timing)
    if args.report:
        report.write_json(args.report, data)
        print(f"mimic: wrote {args.report}")
    return data


def _have_matplotlib():
    """The figures' one dependency beyond numpy; official Blender builds do not bundle it."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def plots_for(directory, clip, abstraction, retargeting, target_skeleton):
    """Fig. 2 per tracked sensor with constraints, Fig. 4 per constrained target sensor."""
    from . import plots  # matplotlib: imported only when figures are asked for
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
                        abstraction.epsilons)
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
        if c.get("surface_moved_m"):
            print(f"{'':>3} out of reach at the source's point of {c['tag']}: kept {c['surface_moved_m'] * 100:.1f} cm "
                  f"away on its surface, at the nearest point the target reaches")
    for g in data["gaze"]:
        before = "-" if g["error_before_deg"] is None else f"{g['error_before_deg']:.1f}"
        after = "-" if g["error_after_deg"] is None else f"{g['error_after_deg']:.2f}"
        print(f"gaze {g['id']:>2} frame {g['frame']:>6} at {g['tag']}: error before {before} deg, after {after} deg")
    feet = data.get("feet")
    if feet:
        sk = feet["skate"]
        print(f"feet: skate ratio at {feet['skate_fps']:g} fps source {sk['source']['ratio'] * 100:.1f}% naive "
              f"{sk['naive']['ratio'] * 100:.1f}% result {sk['result']['ratio'] * 100:.1f}%; largest knee jump source "
              f"{feet['knee_jump_deg']['source']:.1f} deg result {feet['knee_jump_deg']['result']:.1f} deg")
    clear = data.get("clearance")
    if clear:
        print(f"clearance: hand frames inside tagged figures {clear['frames_inside_before']} before, "
              f"{clear['frames_inside_after']} after ({clear['waypoints']} waypoints)")
    misses = report.near_miss_lines(data)
    if misses:
        print("near misses (tags with no constraint: the closest approach of each sensor):")
        for line in misses:
            print(f"  {line}")
    for w in data["warnings"]:
        print(f"mimic: warning: {w}")

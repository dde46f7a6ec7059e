"""In-Blender benchmark of Abstract & Retarget, against the constraint-and-bake approach.

    blender -b --factory-startup --python-exit-code 1 -P tools/bench_blender.py -- [--sizes 1000,10000,100000]
        [--baseline-max 2000] [--out bench.md]

Long clips are the real CMU drink clip (../shared/data/bvh/cmu_14_37_drink_soda.bvh, 43 joints)
tiled to each size and written as BVH. For each size it times, in one Blender process:
BVH import (Mimic's importer), then read (source motion from its action), abstract (3 sensors,
10 tags), map (retarget onto a nine-year-old child) and bake (write the target's action).
The baseline is what Blender retargeting add-ons do: a Copy Rotation constraint on every target
bone (and Copy Location on the root) toward the source, then a visual-keying nla.bake; it runs
only up to --baseline-max frames (it grows superlinearly) and its rate is compared with ours.
"""

import argparse
import os
import resource
import sys
import tempfile
import time

import bpy
import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLIP = os.path.join(os.path.dirname(REPO), "shared", "data", "bvh", "cmu_14_37_drink_soda.bvh")


def tiled_bvh(path, frames):
    text = open(CLIP).read()
    at = text.index("Frame Time:")
    body = [line for line in text[text.index("\n", at) + 1:].splitlines() if line.strip()]
    # Ping-pong the clip so joins are continuous (no pops that would create spurious events).
    cycle = body + body[::-1]
    head = text[:text.index("Frames:")]
    with open(path, "w") as f:
        f.write(f"{head}Frames: {frames}\nFrame Time: 0.00833333\n")
        f.write("\n".join(cycle[i % len(cycle)] for i in range(frames)))
        f.write("\n")


def load_mimic():
    if "mimic" in sys.modules:
        if not hasattr(bpy.types.Scene, "mimic"):
            sys.modules["mimic"].register()
        return sys.modules["mimic"]
    import importlib.util
    spec = importlib.util.spec_from_file_location("mimic", os.path.join(REPO, "addon", "__init__.py"),
                                                  submodule_search_locations=[os.path.join(REPO, "addon")])
    mimic = importlib.util.module_from_spec(spec)
    sys.modules["mimic"] = mimic
    spec.loader.exec_module(mimic)
    mimic.register()
    return mimic


def ten_tags(adult):
    """A mouth on the head plus nine FIXED/MOBILE sites around the body (3 sensors x 10 tags)."""
    from mimic import tags
    specs = [tags.TagSpec(name="mouth", type="SELF", bone="head", offset=(0.0, -0.10, 0.01), epsilon=0.15)]
    for i in range(9):
        angle = 2 * np.pi * i / 9
        loc = (0.5 * np.cos(angle), -0.5 * np.sin(angle), 0.8 + 0.05 * i)
        specs.append(tags.TagSpec(name=f"site{i}", type="FIXED" if i % 3 else "MOBILE", location=loc,
                                  figure_center=loc, figure_size=(0.2, 0.2, 0.2), epsilon=0.05))
    return specs


def mimic_run(context, bvh_path):
    from mimic import bridge, pipeline, scene
    t = {}
    start = time.perf_counter()
    adult, _ = bridge.import_bvh(context, bvh_path)
    t["import"] = time.perf_counter() - start
    context.scene.mimic.source = adult
    scene.add_tag_objects(context, ten_tags(adult), adult)
    clip0 = pipeline.Clip(*bridge.read_source(context, adult)[:2])
    child_skeleton, _ = pipeline.make_target(clip0, age=9)
    child = bridge.create_armature(context, "Child", child_skeleton)
    context.scene.mimic.target = child

    start = time.perf_counter()
    clip = scene._source_clip(context, adult)
    t["read"] = time.perf_counter() - start
    start = time.perf_counter()
    tag_specs = bridge.scene_tags(context, adult)
    abstraction = pipeline.abstract(clip, tag_specs, pipeline.Settings())
    t["abstract"] = time.perf_counter() - start
    start = time.perf_counter()
    target_skeleton, _ = bridge.skeleton_from_armature(child)
    retargeting = pipeline.retarget(clip, abstraction, target_skeleton, pipeline.Settings())
    t["map"] = time.perf_counter() - start
    start = time.perf_counter()
    bridge.bake_world_motion(child, target_skeleton, retargeting.motion, f"{clip.name}.mimic", clip.frame_start)
    t["bake"] = time.perf_counter() - start
    t["total"] = t["read"] + t["abstract"] + t["map"] + t["bake"]
    return t, adult, child, len(abstraction.constraints)


def baseline_run(context, adult, child, frames):
    """Copy Rotation / Copy Location constraints + visual-keying nla.bake (as Rokoko, Expy Kit, KeeMap)."""
    from mimic import bridge
    from mimic.native import core
    src_map = core.detect_bone_map(bridge.skeleton_from_armature(adult)[0])["map"]
    tgt_map = core.detect_bone_map(bridge.skeleton_from_armature(child)[0])["map"]
    view_layer = context.view_layer
    for o in context.selected_objects:
        o.select_set(False)
    child.select_set(True)
    view_layer.objects.active = child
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
        pb.bone.select = True
    start = time.perf_counter()
    bpy.ops.nla.bake(frame_start=1, frame_end=frames, only_selected=True, visual_keying=True,
                     clear_constraints=True, use_current_action=False, bake_types={"POSE"})
    elapsed = time.perf_counter() - start
    bpy.ops.object.mode_set(mode="OBJECT")
    return elapsed


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--sizes", default="1000,10000,100000")
    p.add_argument("--baseline-max", type=int, default=2000)
    p.add_argument("--out")
    args = p.parse_args(argv)
    load_mimic()
    rows = []
    tmp = tempfile.mkdtemp()
    for frames in [int(s) for s in args.sizes.split(",")]:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        load_mimic()
        path = os.path.join(tmp, f"tiled_{frames}.bvh")
        tiled_bvh(path, frames)
        t, adult, child, found = mimic_run(bpy.context, path)
        base = baseline_run(bpy.context, adult, child, frames) if frames <= args.baseline_max else None
        peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        rows.append((frames, t, base, peak_mb, found))
        print(f"bench: {frames} frames done: total {t['total']:.3f} s" + (f", baseline {base:.1f} s" if base else ""),
              flush=True)
    lines = ["| frames | import s | read s | abstract s | map s | bake s | Abstract & Retarget s | frames/s | "
             "constraint-and-bake s | its frames/s | ratio | peak RSS MB |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for frames, t, base, peak, found in rows:
        rate = frames / t["total"]
        base_cells = (f"{base:.2f} | {frames / base:.1f} | {rate / (frames / base):.0f}x" if base else "not run | - | -")
        lines.append(f"| {frames} | {t['import']:.3f} | {t['read']:.3f} | {t['abstract']:.3f} | {t['map']:.3f} | "
                     f"{t['bake']:.3f} | {t['total']:.3f} | {rate:,.0f} | {base_cells} | {peak:.0f} |")
    table = "\n".join(lines)
    print(table)
    if args.out:
        with open(args.out, "w") as f:
            f.write(f"Blender {bpy.app.version_string}, clip: CMU 14_37 (43 joints) tiled; 3 sensors, 10 tags, "
                    f"target: nine-year-old derived from the source.\n\n{table}\n")


main()

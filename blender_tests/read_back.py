"""Re-imports an exported FBX or GLB in a Blender of its own, as an animator opens it:
   tools/blender VERSION -b --factory-startup --python-exit-code 1 -P blender_tests/read_back.py -- FILE FRAMES BONES OUT
FRAMES and BONES are JSON lists; OUT gets {"fps", "frame_start", "frame_end", "clip", "heads": {bone: [[x, y, z] per
frame]}} with the heads as Blender evaluates the re-imported armature (test_production_rigs._evaluated).
The sidebar's round trip reads its exports here: in the process that had run the sidebar's operators,
Debian's Blender 4.3 segfaulted inside its glTF importer (view_layer.update) in 2 of 3 full runs."""

import importlib.util
import json
import os
import sys

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.join(HERE, "..", "tests")]  # test_production_rigs and its fixtures
path, frames, bones, out = sys.argv[sys.argv.index("--") + 1:]
spec = importlib.util.spec_from_file_location("_mimic_cli_loader", os.path.join(HERE, "..", "addon", "cli.py"))
cli = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cli)
cli._load_package()
from mimic.blender import scene_files  # noqa: E402  (the package is loaded just above)

import test_production_rigs as rigs  # noqa: E402

arm, clip, fps = scene_files.import_clip(bpy.context, path)
heads, _, _ = rigs._evaluated(arm, json.loads(frames), json.loads(bones))
with open(out, "w", encoding="utf-8") as f:
    json.dump({"fps": fps, "clip": clip, "frame_start": bpy.context.scene.frame_start,
               "frame_end": bpy.context.scene.frame_end,
               "heads": {n: [list(map(float, p)) for p in v] for n, v in heads.items()}}, f)

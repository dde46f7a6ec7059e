"""Mimic's batch entry point, with or without Blender.

    blender -b [scene.blend] --python-exit-code 1 -P addon/cli.py -- --bvh clip.bvh --out result.blend
    python3 addon/cli.py --bvh clip.bvh --export-bvh out.bvh

Exit codes: 0 success, 2 bad input (one line on stderr naming the culprit), 1 internal error.
Outputs are written to a temporary file and renamed, so a failed run never leaves half a file.
"""

import argparse
import importlib.util
import os
import sys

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
    def error(self, message):  # argparse's own usage errors are bad input too: one line, exit 2
        print(f"mimic: {message}", file=sys.stderr)
        raise SystemExit(2)


def parse_args(argv):
    p = _Parser(prog="mimic", description="Import, abstract and retarget motion capture (Mimic).")
    p.add_argument("--bvh", help="BVH clip to import as the source")
    p.add_argument("--bvh-scale", type=float, default=0.0,
                   help="metres per BVH unit (default: detect cm/m/mm/inch/CMU units from body size)")
    p.add_argument("--out", help="write the resulting .blend here (needs Blender)")
    p.add_argument("--export-bvh", help="write the result as BVH (in the input clip's units)")
    args = p.parse_args(argv)
    if args.bvh is None:
        p.error("--bvh is required")
    if args.bvh_scale < 0:
        p.error(f"--bvh-scale must be positive, got {args.bvh_scale}")
    if args.out and bpy is None:
        p.error("--out writes a .blend and needs Blender: blender -b -P addon/cli.py -- ...")
    return args


def _replace_atomically(write, path):
    """write(tmp_path) then rename over path: an existing result survives any failure."""
    path = os.path.abspath(path)
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def run(argv):
    args = parse_args(argv)
    from mimic.errors import MimicError
    from mimic.native import call, core

    for path in (args.out, args.export_bvh):
        if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise MimicError(f"{path}: output directory does not exist")

    if bpy is not None:
        from mimic import bridge
        obj, clip = bridge.import_bvh(bpy.context, args.bvh, args.bvh_scale)
        for warning in clip.warnings:
            print(f"mimic: warning: {warning}", file=sys.stderr)
        print(f"mimic: imported {args.bvh}: {clip.motion.num_frames} frames, {clip.skeleton.num_joints} joints, "
              f"units {clip.units} -> armature '{obj.name}'")
        if args.out:
            _replace_atomically(lambda tmp: bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True), args.out)
            print(f"mimic: wrote {args.out}")
    else:
        clip = call(core.read_bvh, args.bvh, args.bvh_scale)
        for warning in clip.warnings:
            print(f"mimic: warning: {warning}", file=sys.stderr)
    if args.export_bvh:
        call(core.write_bvh, args.export_bvh, clip.skeleton, clip.motion, clip.channels, clip.metres_per_unit)
        print(f"mimic: wrote {args.export_bvh}")
    return 0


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

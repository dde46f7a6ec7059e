"""Mimic's batch entry point (docs/spec.md §6), with or without Blender.

    blender -b [scene.blend] --python-exit-code 1 -P addon/cli.py -- \\
        [--source Adult | --bvh clip.bvh | --clip clip.{bvh,fbx,glb,gltf} [--animation NAME]]
        [--target Child | --target-bvh rig.bvh | --target-file hero.{blend[:Object],fbx,glb,gltf} |
        --target-age 9 | --target-stature 1.33] [--tags tags.json] [--bone-map map.json] [--out result.blend]
        [--export-bvh result.bvh] [--export-fbx result.fbx] [--export-glb result.glb] [--report report.json]
        [--plots DIR]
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


_package = None  # the add-on package this file belongs to, once found or loaded (see _load_package)


def _load_package():
    """The add-on package this file belongs to, imported once per process.

    Blender may have it already, from this folder: as an extension (`bl_ext.<repo>.mimic`) or as
    the legacy add-on `mimic`; that copy is used, so the native module is imported once (pybind11
    refuses to register its types a second time). Else an add-on `mimic` loaded from another
    folder is used (a second copy's native module could not load beside its own), else this
    folder is loaded as `mimic`."""
    global _package
    if _package is not None:
        return _package
    here = os.path.realpath(os.path.dirname(os.path.abspath(__file__)))
    for module in list(sys.modules.values()):
        path = getattr(module, "__dict__", {}).get("__path__") or ()
        if isinstance(path, (list, tuple)) and any(os.path.realpath(p) == here for p in path):
            _package = module
            return module
    if "mimic" not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            "mimic", os.path.join(here, "__init__.py"), submodule_search_locations=[here])
        module = importlib.util.module_from_spec(spec)
        # Loaded here, not enabled as an add-on: Blender's add-on check (addon_utils.check, run by
        # read_factory_settings for every add-on on its path) reads this field and, when a "mimic"
        # add-on is installed, warns of a name collision without it.
        module.__addon_enabled__ = False
        sys.modules["mimic"] = module
        spec.loader.exec_module(module)
    _package = sys.modules["mimic"]
    return _package


def _module(name):
    """The add-on's module NAME: mimic.NAME, or bl_ext.<repo>.mimic.NAME in an extension."""
    return importlib.import_module(f"{_load_package().__name__}.{name}")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors are bad input too: one line, exit 2
        print(f"mimic: {message}", file=sys.stderr)
        raise SystemExit(2)


def parse_args(argv):
    schema = _module("core.settings_schema")
    p = _Parser(prog="mimic", description="Abstract and retarget motion capture keeping its spatial constraints.")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--source", help="source armature in the opened .blend (needs Blender)")
    src.add_argument("--bvh", help="BVH clip to import as the source")
    src.add_argument("--clip", help="clip file: .bvh, or .fbx / .glb / .gltf (those need Blender)")
    p.add_argument("--animation", help="the animation of a --clip file that holds several (FBX takes, glTF animations)")
    p.add_argument("--bvh-scale", type=float, default=0.0, help="metres per BVH unit (default: detect)")
    tgt = p.add_mutually_exclusive_group()
    tgt.add_argument("--target", help="target armature in the opened .blend (needs Blender)")
    tgt.add_argument("--target-bvh", help="target rig from a BVH hierarchy")
    tgt.add_argument("--target-file", help="target armature from a file: hero.blend[:Object], .fbx, .glb, .gltf "
                                           "(needs Blender; the object named when the file has several)")
    tgt.add_argument("--target-age", type=float, help="derive the target from the source for this age (years)")
    tgt.add_argument("--target-stature", type=float, help="derive the target from the source for this stature (m)")
    p.add_argument("--tags", help="tag sites from JSON (docs/spec.md §6)")
    p.add_argument("--bone-map", help='bone-map JSON: {"mimic_bone_map": 1, "source": {role: bone}, '
                                      '"target": {role: bone}} (either side optional; see addon/core/bone_map_file.py)')
    schema.add_arguments(p)  # --sensors, --epsilon, ... (settings_schema.FIELDS)
    p.add_argument("--out", help="write the resulting .blend here (needs Blender)")
    p.add_argument("--export-bvh", help="write the target's motion as BVH (input clip's units)")
    p.add_argument("--export-fbx", help="write the target with the retargeted action as FBX (needs Blender)")
    p.add_argument("--export-glb", help="write the target with the retargeted action as GLB (needs Blender)")
    p.add_argument("--report", help="write the report JSON here")
    p.add_argument("--plots", help="write the report's PNG plots into this directory")
    args = p.parse_args(argv)
    if args.clip and os.path.splitext(args.clip)[1].lower() == ".bvh":
        args.bvh, args.clip = args.clip, None  # a BVH clip is read alike with or without Blender
    in_blender = bpy is not None
    if not in_blender:
        for flag, value in (("--source", args.source), ("--target", args.target), ("--out", args.out),
                            ("--clip", args.clip), ("--target-file", args.target_file),
                            ("--export-fbx", args.export_fbx), ("--export-glb", args.export_glb)):
            if value:
                p.error(f"{flag} needs Blender: blender -b -P addon/cli.py -- ... (or a bpy-module Python)")
        if not args.bvh:
            p.error("--bvh is required without Blender")
    if not (args.bvh or args.source or args.clip):
        p.error("give --clip FILE (.bvh, .fbx, .glb, .gltf), --bvh clip.bvh or --source ARMATURE")
    if args.animation and not args.clip:
        p.error("--animation picks an animation of a --clip .fbx / .glb / .gltf file")
    if args.bvh_scale < 0:
        p.error(f"--bvh-scale must be positive, got {args.bvh_scale}")
    schema.check_args(args, p.error)
    return args


def _check_outputs(args):
    MimicError = _module("core.errors").MimicError
    for path in (args.out, args.export_bvh, args.export_fbx, args.export_glb, args.report):
        if path and not os.path.isdir(os.path.dirname(os.path.abspath(path))):
            raise MimicError(f"{path}: output directory does not exist")
        if path and os.path.isdir(path):
            raise MimicError(f"{path}: is a directory, expected a file name")
    for flag, path, ext in (("--export-fbx", args.export_fbx, ".fbx"), ("--export-glb", args.export_glb, ".glb")):
        if path and os.path.splitext(path)[1].lower() != ext:
            raise MimicError(f"{flag} {path}: the file name must end in {ext}")
    if args.plots and os.path.exists(args.plots) and not os.path.isdir(args.plots):
        raise MimicError(f"--plots {args.plots}: exists and is not a directory")


def run_without_blender(args):
    outputs, pipeline, tags, native = (_module(n) for n in ("core.outputs", "core.pipeline", "core.tags", "core.native"))
    call, core = native.call, native.core
    timing = {}
    start = time.perf_counter()
    source = call(core.read_bvh, args.bvh, args.bvh_scale)
    timing["read"] = time.perf_counter() - start
    for warning in source.warnings:
        print(f"mimic: warning: {warning}", file=sys.stderr)
    clip = pipeline.Clip(source.skeleton, source.motion, os.path.splitext(os.path.basename(args.bvh))[0],
                         source.units, source.metres_per_unit, source.channels)
    tag_specs = tags.load_json(args.tags, set(clip.skeleton.names)) if args.tags else []
    settings = outputs.settings_from_args(args)
    target, description = outputs.target_skeleton(args, clip)
    abstraction = pipeline.abstract(clip, tag_specs, settings)
    target_name = os.path.splitext(os.path.basename(args.target_bvh))[0] if args.target_bvh else None
    retargeting = pipeline.retarget(clip, abstraction, target, settings, target_name=target_name)
    data = outputs.write_outputs(args, clip, abstraction, retargeting, target, timing)
    outputs.print_summary(data, description)
    return 0


def run_in_blender(args):
    """The work inside Blender; returns the exit code (MimicError propagates).

    Inputs are all read and checked before the first output is written.
    """
    bridge, outputs, tag_objects, tags = (_module(n) for n in ("blender.bridge", "core.outputs", "blender.tag_objects", "core.tags"))
    mimic_scene = _module("blender.scene")
    MimicError = _module("core.errors").MimicError
    if not bpy.data.filepath:
        # No scene given: start from an empty one rather than the default cube, camera and light.
        bpy.ops.wm.read_factory_settings(use_empty=True)
        if not hasattr(bpy.types.Scene, "mimic"):
            _load_package().register()
    context = bpy.context
    scene = context.scene
    timing = {}
    settings = outputs.settings_from_args(args)
    scene_files = _module("blender.scene_files")
    if args.clip:
        start = time.perf_counter()
        source, _, _ = scene_files.import_clip(context, os.path.abspath(args.clip), args.animation)
        timing["import"] = time.perf_counter() - start
    elif args.bvh:
        start = time.perf_counter()
        source, clip_in = bridge.import_bvh(context, args.bvh, args.bvh_scale, source_map=settings.source_map,
                                             map_origin=settings.bone_map_file)
        timing["import"] = time.perf_counter() - start
        for warning in clip_in.warnings:
            print(f"mimic: warning: {warning}", file=sys.stderr)  # as without Blender
    else:
        source = scene.objects.get(args.source)
        if source is None or source.type != "ARMATURE":
            raise MimicError(f"--source '{args.source}' is not an armature in {bpy.data.filepath or 'the scene'}")
    scene.mimic.source = source
    if args.tags:
        tag_objects.add_tag_objects(context, tags.load_json(args.tags, {b.name for b in source.data.bones}), source)
    if args.target_file:
        target = scene_files.import_target(context, args.target_file)
        description = f"armature '{target.name}' of {os.path.basename(args.target_file)}"
    elif args.target:
        target = scene.objects.get(args.target)
        if target is None or target.type != "ARMATURE":
            raise MimicError(f"--target '{args.target}' is not an armature in {bpy.data.filepath or 'the scene'}")
        description = f"armature '{target.name}'"
    else:
        skeleton, description = outputs.target_skeleton(args, mimic_scene.source_clip(context, source))
        name = os.path.splitext(os.path.basename(args.target_bvh))[0] if args.target_bvh else "Child"
        target = bridge.create_armature(context, name, skeleton)
    scene.mimic.target = target
    clip, abstraction, retargeting, target_skeleton, data = mimic_scene.retarget(context, settings, use_stored=False,
                                                                           keep_mapped=True)
    outputs.write_outputs(args, clip, abstraction, retargeting, target_skeleton, timing, data)
    for fmt, path in (("fbx", args.export_fbx), ("glb", args.export_glb)):
        if path:
            start = time.perf_counter()
            scene_files.export_target(context, target, path, fmt)
            timing[f"export_{fmt}"] = time.perf_counter() - start
            print(f"mimic: wrote {path}")
    if args.out:
        _save_blend(args.out)
        print(f"mimic: wrote {args.out}")
    outputs.print_summary(data, description)
    return 0


def _save_blend(path):
    path = os.path.abspath(path)
    tmp = f"{path}.tmp-{os.getpid()}.blend"
    try:
        bpy.ops.wm.save_as_mainfile(filepath=tmp, copy=True)
        os.replace(tmp, path)
    finally:
        for leftover in (tmp, tmp + "1"):
            if os.path.exists(leftover):
                os.remove(leftover)


def run(argv):
    args = parse_args(argv)
    _check_outputs(args)
    if bpy is None:
        return run_without_blender(args)
    if not hasattr(bpy.types.Scene, "mimic"):  # e.g. blender --factory-startup: register for this run
        _load_package().register()
    return run_in_blender(args)


def python_problem():
    """Why this Python cannot run Mimic without Blender (None if it can): numpy missing, or the
    native module built for another Python version than this one (a pyenv or conda python3
    first on PATH)."""
    import glob
    import sysconfig
    here = os.path.dirname(os.path.abspath(__file__))
    this = f"Python {sys.version_info.major}.{sys.version_info.minor} ({sys.executable})"
    built = sorted(os.path.basename(p) for p in glob.glob(os.path.join(here, "_mimic_native*.so")))
    if not built:
        return f"the native module is not built in {here}: run tools/setup.sh"
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ""
    if f"_mimic_native{suffix}" not in built:
        return (f"{this} cannot load the native module, which is built for another Python "
                f"({built[0]}): run it with the Python it was built for, e.g. /usr/bin/python3 addon/cli.py ..., "
                f"or inside Blender: blender -b -P addon/cli.py -- ...")
    try:
        import numpy  # noqa: F401
    except ImportError:
        return (f"{this} has no numpy: run /usr/bin/python3 addon/cli.py ... (Debian's python3 with python3-numpy), "
                f"or inside Blender: blender -b -P addon/cli.py -- ...")
    return None


def run_checked(argv):
    """The whole job of `cli.py ARGV` in this process: (exit code, one-line refusal or None).

    Usage errors print their own line on stderr and return (2, None). batch.py runs every clip x
    target through this, so what it writes is what cli.py writes for that clip alone."""
    MimicError = _module("core.errors").MimicError
    try:
        return run(argv), None
    except MimicError as err:
        return 2, f"mimic: {err}"
    except OSError as err:  # an output that cannot be written (permissions, disk full): the file is named
        return 2, f"mimic: {err.filename or 'output'}: cannot write ({err.strerror or err})"
    except SystemExit as exit_request:
        return int(exit_request.code or 0), None


def main(argv=None):
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    if bpy is None:
        problem = python_problem()
        if problem:
            print(f"mimic: {problem}", file=sys.stderr)
            return 2
    code, message = run_checked(argv)
    if message:
        print(message, file=sys.stderr)
    return code


if __name__ == "__main__":
    status = main()
    if bpy is not None:  # `python addon/cli.py` in a bpy-module environment must end, too
        _module("blender.anim").end_process(status, __file__)
    sys.exit(status)

"""Blender's command line for Blender as a Python module (bpy from PyPI): tools/blender runs
`<venv>/bin/python tools/bpy_blender.py [Blender's arguments]` for a "bpy" version.

Takes the arguments the project uses, with Blender's meaning, in Blender's order:
  -b / --background            (the module is always in the background)
  --factory-startup            start from factory settings (as the module does)
  -noaudio, --enable-autoexec  accepted, nothing to do
  file.blend                   open it
  --python-exit-code N         exit with N when a script raises
  -P / --python FILE           run the script as __main__ (sys.argv is the whole command line)
  --python-expr EXPR           run the expression
  --command extension ...      Blender's extension command line (validate, install-file, ...)
  --version                    print "Blender X.Y.Z"
  -- args...                   left to the scripts, as in Blender
Anything else is refused with exit 2 and a line naming it. A script's sys.exit(N) ends the run
with N, as in Blender. The process ends with os._exit after flushing stdout and stderr, as the
binary ends without finalizing Python: the module's own teardown can hang at interpreter exit
(seen with bpy 4.5 after an add-on was registered).
"""

import os
import runpy
import sys
import traceback


def _usage(message):
    print(f"tools/blender (bpy module): {message}", file=sys.stderr)
    raise SystemExit(2)


def _parse(argv):
    actions, exit_code, i = [], 0, 0
    while i < len(argv):
        arg = argv[i]
        if arg == "--":
            break
        if arg in ("-b", "--background", "--factory-startup", "-noaudio", "--enable-autoexec", "-y"):
            pass
        elif arg == "--version":
            actions.append(("version", None))
        elif arg == "--python-exit-code":
            i += 1
            if i >= len(argv) or not argv[i].isdigit():
                _usage("--python-exit-code needs a number")
            exit_code = int(argv[i])
        elif arg in ("-P", "--python", "--python-expr"):
            i += 1
            if i >= len(argv):
                _usage(f"{arg} needs an argument")
            actions.append(("expr" if arg == "--python-expr" else "script", argv[i]))
        elif arg in ("-c", "--command"):
            actions.append(("command", argv[i + 1:]))
            break
        elif arg.endswith(".blend") and not arg.startswith("-"):
            actions.append(("open", arg))
        else:
            _usage(f"argument '{arg}' is not one this runner knows (see tools/bpy_blender.py)")
        i += 1
    return actions, exit_code


def _command(args):
    """`blender --command extension ...` (4.2+): Blender's own extension command line."""
    if not args or args[0] != "extension":
        _usage("--command: only 'extension' is supported")
    import addon_utils
    bl_pkg = addon_utils.enable("bl_pkg", default_set=False)  # Blender's own `--command extension`
    if bl_pkg is None:
        _usage("this Blender has no extensions add-on (bl_pkg)")
    return bl_pkg.cli_extension(args[1:])


def main():
    argv = sys.argv[1:]
    actions, exit_code = _parse(argv)
    # Scripts read Blender's whole command line (cli.py takes what follows "--").
    sys.argv = [os.environ.get("MIMIC_BLENDER_NAME", "blender")] + argv
    import bpy
    for kind, value in actions:
        try:
            if kind == "version":
                print(f"Blender {bpy.app.version_string}")
            elif kind == "open":
                bpy.ops.wm.open_mainfile(filepath=os.path.abspath(value))
            elif kind == "command":
                code = _command(value)
                sys.stdout.flush()
                raise SystemExit(code or 0)
            elif kind == "expr":
                exec(compile(value, "<string>", "exec"), {"__name__": "__main__"})
            else:
                runpy.run_path(value, run_name="__main__")
        except SystemExit:
            raise
        except BaseException:
            traceback.print_exc()
            if exit_code:
                sys.stdout.flush()
                raise SystemExit(exit_code)
    return 0


def _run():
    try:
        code = main()
    except SystemExit as request:
        code = request.code
        if code is not None and not isinstance(code, int):
            print(code, file=sys.stderr)
            code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code or 0)


if __name__ == "__main__":
    _run()

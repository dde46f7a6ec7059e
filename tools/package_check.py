"""The in-Blender half of tools/package_test.sh: enables the installed Mimic, checks that it
registers, runs the installed copy's cli.py on the demo's drink clip in this process, and checks
that the add-on and its native module were imported once, under the expected name.

    blender -b --factory-startup --python-exit-code 1 -P tools/package_check.py -- MODE FOLDER [cli.py args]

MODE: "extension" (installed with `--command extension install-file -r user_default`, enabled
here as bl_ext.user_default.mimic), "legacy" (the zip installed here with
bpy.ops.preferences.addon_install, FOLDER being the zip, enabled as mimic) or "plain" (the
extension installed, not enabled: cli.py loads its folder as mimic itself). Every check that
fails raises (exit 1 with --python-exit-code 1); on success prints lines starting "package:".
"""

import os
import runpy
import sys

import addon_utils
import bpy

args = sys.argv[sys.argv.index("--") + 1:]
mode, given, cli_args = args[0], args[1], args[2:]
user = os.path.realpath(os.environ["BLENDER_USER_RESOURCES"])
for kind in ("SCRIPTS", "CONFIG", "EXTENSIONS"):  # nothing may be written outside the temporary folder
    where = os.path.realpath(bpy.utils.user_resource(kind))
    assert where.startswith(user + os.sep), (kind, where, user)

if mode == "legacy":
    assert bpy.ops.preferences.addon_install(filepath=given) == {"FINISHED"}
    folder, name = os.path.join(bpy.utils.user_resource("SCRIPTS"), "addons", "mimic"), "mimic"
else:
    folder, name = given, "bl_ext.user_default.mimic" if mode == "extension" else "mimic"
folder = os.path.realpath(folder)
assert os.path.isfile(os.path.join(folder, "cli.py")) and not os.path.islink(folder), folder
if mode != "plain":
    mod = addon_utils.enable(name, default_set=True)
    assert mod is not None, f"{name} did not enable"
    assert os.path.realpath(os.path.dirname(mod.__file__)) == folder, mod.__file__
    assert hasattr(bpy.types.Scene, "mimic") and hasattr(bpy.ops.mimic, "abstract_retarget"), \
        "the panel's properties or the operators are not registered"
    print(f"package: {mode}: {name} enabled from {folder}; Scene.mimic and mimic.abstract_retarget registered")

sys.argv = [sys.argv[0], "--"] + cli_args  # what cli.py reads: the arguments after "--"
try:
    runpy.run_path(os.path.join(folder, "cli.py"), run_name="__main__")
    code = 0
except SystemExit as done:
    code = done.code or 0
assert code == 0, f"the installed cli.py exited {code}"
natives = sorted(n for n, m in sys.modules.items() if m is not None and n.split(".")[-1] == "_mimic_native")
assert natives == [f"{name}._mimic_native"], natives  # one import of the native module, the add-on's
assert os.path.realpath(os.path.dirname(sys.modules[natives[0]].__file__)) == folder
packages = sorted(n for n, m in sys.modules.items() if n.split(".")[-1] == "mimic" and hasattr(m, "__path__"))
assert packages == [name], packages
print(f"package: {mode}: cli.py ran in {name}, native module imported once "
      f"({os.path.basename(sys.modules[natives[0]].__file__)})")

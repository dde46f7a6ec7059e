"""cli.py under a python3 that cannot run Mimic (issue 19): one line saying what it needs and
how to run it, exit 2, instead of a traceback and exit 1."""

import os
import shutil
import subprocess

from conftest import REPO

ADDON = os.path.join(REPO, "addon")
ARGS = ["--bvh", os.path.join(REPO, "assets", "example_reach.bvh"), "--target-age", "9"]


def _one_line(r):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("mimic: ") and "Traceback" not in r.stderr, r.stderr
    return lines[0]


def test_python_without_numpy_is_told_what_it_needs():
    # -S: Debian's python3 without its site-packages, so without numpy (as a bare pyenv python3).
    r = subprocess.run(["/usr/bin/python3", "-S", os.path.join(ADDON, "cli.py"), *ARGS],
                       capture_output=True, text=True, timeout=60)
    line = _one_line(r)
    assert "no numpy" in line and "/usr/bin/python3 addon/cli.py" in line and "blender -b" in line


def test_module_built_for_another_python_is_named(tmp_path):
    # The add-on's Python files beside a module built for another version (a conda python3.12
    # first on PATH meets a cpython-311 module the same way).
    addon = tmp_path / "addon"
    shutil.copytree(ADDON, addon, ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    (addon / "_mimic_native.cpython-39-x86_64-linux-gnu.so").write_bytes(b"")
    r = subprocess.run(["/usr/bin/python3", str(addon / "cli.py"), *ARGS], capture_output=True, text=True,
                       timeout=60)
    line = _one_line(r)
    assert "built for another Python" in line and "cpython-39" in line and "Python 3." in line

"""The add-on's folders by what they touch (docs/architecture.md): every module of `mimic.core`
imports in a Python without bpy and imports nothing from `mimic.blender` or `mimic.ui`; the
Blender side imports nothing from the UI."""

import ast
import os
import subprocess
import sys

from conftest import REPO

ADDON = os.path.join(REPO, "addon")


def _modules(folder):
    return sorted(f[:-3] for f in os.listdir(os.path.join(ADDON, folder)) if f.endswith(".py") and f != "__init__.py")


def test_core_imports_without_bpy():
    names = [f"mimic.core.{m}" for m in _modules("core") if m != "plots"]  # plots needs matplotlib only
    code = ("import sys\n"
            "class _NoBpy:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] in ('bpy', 'mathutils', 'bpy_extras'):\n"
            "            raise ImportError('bpy-free core imported ' + name)\n"
            "sys.meta_path.insert(0, _NoBpy())\n"
            "import fixtures, importlib\n"
            f"for n in {names!r}: importlib.import_module(n)\n"
            "print(' '.join(m for m in sys.modules if m.startswith('mimic.')))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "PYTHONPATH": os.path.join(REPO, "tests")})
    assert r.returncode == 0, r.stderr[-2000:]
    loaded = r.stdout.split()
    assert set(names) <= set(loaded), loaded
    assert not [m for m in loaded if m.startswith(("mimic.blender", "mimic.ui"))], loaded


def _imported_folders(folder, module):
    tree = ast.parse(open(os.path.join(ADDON, folder, f"{module}.py")).read())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level:
            parts = (node.module or "").split(".")
            if node.level == 2:
                found.add(parts[0] if parts[0] else "")
            if node.level == 1 and not node.module:
                found.add(folder)
    return found


def test_layers_import_only_downwards():
    allowed = {"core": {"core", ""}, "blender": {"core", "blender", ""}, "ui": {"core", "blender", "ui", ""}}
    for folder, ok in allowed.items():
        for module in _modules(folder):
            wrong = _imported_folders(folder, module) - ok
            assert not wrong, f"addon/{folder}/{module}.py imports from {sorted(wrong)}"

"""pytest inside headless Blender: the add-on is registered once for the session."""

import os

import bpy
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED_DATA = os.path.join(os.path.dirname(REPO), "shared", "data")
ASSIMP_BVH = "/usr/share/assimp/models/BVH"
# The Blender these tests run in, as a command line (tools/blender VERSION; blender_tests/run.sh
# sets the version): subprocesses run the same Blender.
BLENDER = [os.path.join(REPO, "tools", "blender"), os.environ.get("MIMIC_BLENDER_VERSION", "")]


def _load_addon():
    import addon_utils
    # Installed as <user scripts>/addons/mimic -> <repo>/addon by tools/install_addon.sh.
    mod = addon_utils.enable("mimic", default_set=False)
    if mod is None:
        raise RuntimeError("add-on 'mimic' not found: run tools/install_addon.sh")
    if os.path.realpath(os.path.dirname(mod.__file__)) != os.path.realpath(os.path.join(REPO, "addon")):
        raise RuntimeError(f"'mimic' resolves to {mod.__file__}, not this repository's addon/")
    return mod


@pytest.fixture(scope="session")
def mimic():
    return _load_addon()


@pytest.fixture
def clean_scene(mimic):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    # read_factory_settings unregisters add-ons enabled for the session; enable again.
    _load_addon()
    yield bpy.context

"""Plain-python tests of the native bindings (no bpy): import the module from addon/."""

import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHARED_DATA = os.path.join(os.path.dirname(REPO), "shared", "data")
sys.path.insert(0, os.path.join(REPO, "addon"))
import _mimic_native  # noqa: E402,F401  first, under its top-level name (addon/native.py then reuses it)

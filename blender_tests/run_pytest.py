"""Entry point: blender -b --factory-startup --python-exit-code 1 -P blender_tests/run_pytest.py -- [pytest args]"""

import os
import sys

import pytest

here = os.path.dirname(os.path.abspath(__file__))
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main(["-q", "-p", "no:cacheprovider", here] + argv)
if code != 0:
    raise SystemExit(f"blender tests failed (pytest exit code {code})")

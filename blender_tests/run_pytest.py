"""Entry point: blender -b --factory-startup --python-exit-code 1 -P blender_tests/run_pytest.py -- [pytest args]"""

import os
import sys

import pytest

here = os.path.dirname(os.path.abspath(__file__))
argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main(["-q", "-p", "no:cacheprovider", here] + argv)
if code != 0:
    print(f"blender tests failed (pytest exit code {code})", file=sys.stderr)
# The process ends here, its outputs flushed, before Blender's own exit: Blender 4.3's interpreter
# shutdown crashed (segfault in PyDict_Clear) after test_files_blender.py's GLB test in 3 of 4
# runs, on this session's main as well as before it, once every test had passed.
sys.stdout.flush()
sys.stderr.flush()
os._exit(1 if code != 0 else 0)

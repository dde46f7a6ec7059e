"""Loads the compiled core (_mimic_native, built by CMake into this folder).

Every module imports the core through here so that a missing build gives one clear message.
Native InputError (a ValueError) is re-raised as MimicError by `call`.
"""

import os
import sys

from .errors import MimicError

# A host that put this folder on sys.path (the binding tests, feet_measure) may have loaded the
# core as top-level `_mimic_native`: that is this module, and a second copy under the package's
# name fails to initialise (pybind11 registers its exceptions once per process), so reuse it.
_loaded = sys.modules.get("_mimic_native")
if _loaded is not None and os.path.dirname(os.path.abspath(getattr(_loaded, "__file__", ""))) == os.path.dirname(
        os.path.abspath(__file__)):
    sys.modules[f"{__package__}._mimic_native"] = _loaded
try:
    from . import _mimic_native as core
except ImportError as exc:  # pragma: no cover - only without a build
    raise ImportError(
        "Mimic's native module is not built: run `cmake -S . -B build && cmake --build build` "
        "in the repository (it writes addon/_mimic_native*.so)") from exc


def call(fn, *args, **kwargs):
    """Run a native function, turning its InputError into MimicError (same message)."""
    try:
        return fn(*args, **kwargs)
    except core.InputError as exc:
        raise MimicError(str(exc)) from None

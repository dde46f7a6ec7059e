"""Loads the compiled core (_mimic_native, built by CMake into this folder).

Every module imports the core through here so that a missing build gives one clear message.
Native InputError (a ValueError) is re-raised as MimicError by `call`.
"""

from .errors import MimicError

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

"""Loads the compiled core (_mimic_native, built by CMake into the package folder addon/).

Every module imports the core through here so that a missing build gives one clear message.
Native InputError (a ValueError) is re-raised as MimicError by `call`.
"""

from .errors import MimicError

# The module is imported under one name only, the package's (`mimic._mimic_native`): a second copy
# under another name fails to initialise (pybind11 registers its exceptions once per process).
try:
    from .. import _mimic_native as core
except ImportError as exc:  # pragma: no cover - only without a build
    raise ImportError(
        f"Mimic's native module did not load ({exc}): build it with `cmake -S . -B build && cmake --build build` "
        "in the repository (it writes addon/_mimic_native*.so)") from exc


def call(fn, *args, **kwargs):
    """Run a native function, turning its InputError into MimicError (same message)."""
    try:
        return fn(*args, **kwargs)
    except core.InputError as exc:
        raise MimicError(str(exc)) from None

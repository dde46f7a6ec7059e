"""Reading and writing the add-on's JSON files (tags, bone maps, reports), bpy-free.

Reading names the file in a one-line MimicError; writing goes through a temporary file and a
rename, so a reader never sees half a file.
"""

import json
import os

from .errors import MimicError


def read(path, what="JSON"):
    """The parsed document at `path`; MimicError "<path>: cannot read (...)" / "not valid <what> (...)"."""
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as err:
        raise MimicError(f"{path}: cannot read ({err.strerror})") from None
    except ValueError as err:  # JSONDecodeError, UnicodeDecodeError, integers past 4300 digits
        raise MimicError(f"{path}: not valid JSON ({err})") from None
    except RecursionError:
        raise MimicError(f"{path}: not valid {what} (nested too deeply)") from None


def write_atomic(path, data, sort_keys=False):
    """Write JSON-ready `data` via a temporary file beside `path` and rename (never half a file)."""
    path = os.path.abspath(path)
    tmp = f"{path}.tmp-{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, sort_keys=sort_keys)
            f.write("\n")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)

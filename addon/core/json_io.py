"""Reading and writing the add-on's JSON files (tags, bone maps, reports), bpy-free.

Reading names the file in a one-line MimicError; writing goes through a temporary file and a
rename, so a reader never sees half a file.
"""

import json
import os

from .errors import MimicError

# Deeper than this is no document of Mimic's: refused the same on every Python (3.11's parser
# raises RecursionError on a few thousand levels, 3.13's parses them).
MAX_DEPTH = 64
_TOO_DEEP = object()


def _too_deep(doc):
    stack = [(doc, 1)]
    while stack:
        value, depth = stack.pop()
        if depth > MAX_DEPTH:
            return True
        children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
        stack.extend((child, depth + 1) for child in children if isinstance(child, (dict, list)))
    return False


def read(path, what="JSON"):
    """The parsed document at `path`; MimicError "<path>: cannot read (...)" / "not valid <what> (...)"."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as err:
        raise MimicError(f"{path}: cannot read ({err.strerror})") from None
    except ValueError as err:  # JSONDecodeError, UnicodeDecodeError, integers past 4300 digits
        raise MimicError(f"{path}: not valid JSON ({err})") from None
    except RecursionError:
        doc = _TOO_DEEP
    if doc is _TOO_DEEP or _too_deep(doc):
        raise MimicError(f"{path}: not valid {what} (nested too deeply)")
    return doc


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

"""The report (docs/spec.md §6): plain JSON-ready data, written atomically; schema in report_schema.json.

The sections that are core report structs (feet, body, clearance; a goal's and a gaze goal's
errors) are made from the bound classes by the schema alone: a property annotated "x-native"
takes that attribute (dotted path; "" = the object itself; default: the property's own name
inside a native section), "x-native-keys" names the core's list of names (a module attribute,
e.g. BODY_POINT_NAMES) that indexes the native arrays, "x-native-unit": "rad" turns radians
into the report's degrees and "x-native-when" names the field that says whether a section is
written. A report field is so named in its C++ struct and in report_schema.json only.
"""

import functools
import json
import math
import operator
import os

import numpy as np

from . import json_io

SCHEMA_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "report_schema.json")


def clean(value):
    """JSON-safe copy: numpy scalars/arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if hasattr(value, "tolist"):
        return clean(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(path, data):
    """Write data as JSON via a temporary file and rename (never half a file)."""
    json_io.write_atomic(path, clean(data))


def load_schema():
    with open(SCHEMA_PATH, encoding="utf-8") as f:
        return json.load(f)


@functools.lru_cache(maxsize=1)
def _schema():
    return load_schema()


class _Row:
    """Element i of every array field of a native struct (a limb of BodyContactReport)."""

    def __init__(self, obj, i):
        self._obj, self._i = obj, i

    def __getattr__(self, name):
        return getattr(self._obj, name)[self._i]


def _getter(key, node):
    """How a property reads its native value from its parent's (attribute path; "" = the parent)."""
    path = node.get("x-native", key)
    return operator.attrgetter(path) if path else (lambda obj: obj)


def _kind(node):
    kind = node.get("type")
    return next(k for k in kind if k != "null") if isinstance(kind, list) else kind


@functools.lru_cache(maxsize=None)
def _converter(path):
    """The converter of the schema node at `path` (a tuple of keys from the schema's root),
    made once: native value -> report value."""
    node = _schema()
    for key in path:
        node = node[key]
    if "x-native-keys" in node:
        from .native import core  # the core's names of the indexed points
        props = node.get("properties", {})
        parts = [(i, name, _converter(path + (("properties", name) if name in props else ("additionalProperties",))))
                 for i, name in enumerate(getattr(core, node["x-native-keys"]))]
        return lambda v: {name: conv(v[i] if isinstance(v, (list, tuple)) else _Row(v, i)) for i, name, conv in parts}
    kind = _kind(node)
    if kind == "object":
        parts = [(k, _getter(k, sub), _converter(path + ("properties", k))) for k, sub in node["properties"].items()]
        return lambda v: {k: conv(get(v)) for k, get, conv in parts}
    if kind == "array":
        item = _converter(path + ("items",))
        return lambda v: [item(x) for x in v]
    if kind == "number" and node.get("x-native-unit") == "rad":
        return lambda v: float(np.degrees(v))
    return {"integer": int, "number": float, "boolean": bool}.get(kind, lambda v: v)


def _native(obj, key, node):
    return _getter(key, node)(obj)


def _convert(value, node, path):
    return _converter(path)(value)


def native_sections(result):
    """The report's top-level sections made from core report structs: {name: section} for each
    schema property with "x-native" (an attribute of `result`), in the schema's order."""
    out = {}
    for key, node in _schema()["properties"].items():
        if "x-native" in node:
            obj = _native(result, key, node)
            if "x-native-when" not in node or getattr(obj, node["x-native-when"]):
                out[key] = _convert(obj, node, ("properties", key))
    return out


def native_fields(obj, section):
    """The fields of a core struct that an item of the report's `section` (an array: "constraints",
    "gaze") takes: {report name: value} for its properties annotated "x-native"."""
    props = _schema()["properties"][section]["items"]["properties"]
    return {k: _convert(_native(obj, k, sub), sub, ("properties", section, "items", "properties", k))
            for k, sub in props.items() if "x-native" in sub}


def near_miss_lines(report):
    """Short lines for the report's near misses (tags that got no constraint), closest first: who
    came how close to what, when, against which threshold, and what to change. bpy-free: the
    CLI prints them and the sidebar shows them."""
    lines = []
    for m in report.get("near_misses") or []:
        d, eps = 100.0 * m["distance_m"], 100.0 * m["threshold_m"]
        surface = m.get("to_surface", False)
        # A surface's threshold is the smaller of the run's surface gap and the tag's epsilon.
        where, limit = (" from its surface", "surface threshold") if surface else ("", "epsilon")
        knob = f"the surface gap and the {m['tag']}'s epsilon" if surface else f"the {m['tag']}'s epsilon"
        head = f"{m['sensor']} \u2192 {m['tag']}: {d:.1f} cm{where} at frame {m['frame']} ({limit} {eps:g} cm)"
        if not m.get("stopped", True):
            fix = f"{m['sensor']} never stops in this clip, so no threshold makes a contact"
        elif m["distance_m"] >= m["threshold_m"]:
            fix = f"raise {knob} above {d:.1f} cm or move it"
        else:
            fix = f"within it, but at that stop {m['sensor']} touched another tag or was carrying one"
        lines.append(f"{head}: {fix}")
    return lines

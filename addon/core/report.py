"""The report (docs/spec.md §6): plain JSON-ready data, written atomically; schema in report_schema.json."""

import json
import math
import os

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

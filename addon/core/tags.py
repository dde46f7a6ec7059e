"""Tag sites (paper §3.3, docs/spec.md §2) as plain data, from tags JSON or from the Blender scene.

bpy-free: the bridge turns tagged objects into TagSpec; the CLI reads JSON into TagSpec.
World space is Blender's (Z up, metres).
"""

import math
import os
from dataclasses import dataclass

from . import json_io
from .errors import MimicError
from .native import core

TYPES = tuple(core.ENUM_NAMES["tag_type"])          # SELF, FIXED, MOBILE
STATUSES = tuple(core.ENUM_NAMES["mobile_status"])  # FREE, CONSTRAINED
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


@dataclass
class TagSpec:
    """One tag site with its figure.

    name: unique. type: SELF / FIXED / MOBILE. status: MOBILE only, at the first frame.
    epsilon: proximity threshold in metres, or None for the scene default.
    SELF: bone (source bone name) and offset (metres, world axes at the rig's rest pose,
    relative to the bone's head; moves rigidly with the bone).
    FIXED / MOBILE: location (world, first frame).
    Figure: an oriented box, centre (world), axes (3x3, columns = box axes in world) and
    size (full extents along those axes, metres); size None means no figure (no gaze hits).
    """

    name: str
    type: str
    status: str = "FREE"
    epsilon: float | None = None
    bone: str | None = None
    offset: tuple = (0.0, 0.0, 0.0)
    location: tuple | None = None
    figure_center: tuple | None = None
    figure_axes: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    figure_size: tuple | None = None
    source: str = ""  # where it came from, for messages: "tags.json" or "object 'Mug'"

    def where(self):
        return (f"{self.source}: " if self.source else "") + f"tag '{self.name}'"


def _finite(v):
    """float(v) for a JSON number that is finite as a float, else None (bools, NaN, 1e999, 10**400)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        f = float(v)  # json reads integers of any length; float() refuses those past 1e308
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _vector(value, what, tag, scale=1.0):
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise MimicError(f"{tag}: {what} must be a list of three numbers")
    out = []
    for v in value:
        f = _finite(v)
        if f is None or not math.isfinite(f * scale):
            raise MimicError(f"{tag}: {what} must be a list of three finite numbers")
        out.append(f * scale)
    return tuple(out)


def validate(tags, bone_names=None):
    """Checks every TagSpec; SELF bones must be in bone_names when given. Raises MimicError."""
    seen = set()
    for t in tags:
        where = t.where()
        if not t.name:
            raise MimicError(f"a tag has no name ({t.source})")
        if t.name in seen:
            raise MimicError(f"{where}: duplicate tag name")
        seen.add(t.name)
        if t.type not in TYPES:
            raise MimicError(f"{where}: unknown type {t.type!r} (expected SELF, FIXED or MOBILE)")
        if t.status not in STATUSES:
            raise MimicError(f"{where}: unknown status {t.status!r} (expected FREE or CONSTRAINED)")
        if t.status == "CONSTRAINED" and t.type != "MOBILE":
            raise MimicError(f"{where}: only MOBILE tags can start CONSTRAINED")
        if t.epsilon is not None and (not math.isfinite(t.epsilon) or t.epsilon <= 0):
            raise MimicError(f"{where}: epsilon must be a positive number of metres, got {t.epsilon}")
        if t.type == "SELF":
            if not t.bone:
                raise MimicError(f"{where}: a SELF tag needs the source bone it sits on")
            if bone_names is not None and t.bone not in bone_names:
                raise MimicError(f"{where}: bone '{t.bone}' is not in the source armature")
        elif t.location is None:
            raise MimicError(f"{where}: a {t.type} tag needs a location")
        if t.figure_size is not None and min(t.figure_size) <= 0:
            raise MimicError(f"{where}: figure_size must be positive")
    return tags


def load_json(path, bone_names=None):
    """Reads docs/spec.md §6's tags JSON. Raises MimicError naming the file and the tag at fault."""
    return parse(json_io.read(path, "tags JSON"), path, bone_names)


def parse(doc, path="tags JSON", bone_names=None):
    if not isinstance(doc, dict):
        raise MimicError(f"{path}: expected an object with 'units' and 'tags'")
    units = doc.get("units", "m")
    if not isinstance(units, str) or units not in UNITS:
        raise MimicError(f"{path}: unknown units {units!r} (expected one of {', '.join(UNITS)})")
    scale = UNITS[units]
    entries = doc.get("tags")
    if not isinstance(entries, list):
        raise MimicError(f"{path}: 'tags' must be a list")
    known = {"name", "type", "status", "epsilon", "bone", "offset", "location", "figure_size", "figure_center"}
    tags = []
    for i, e in enumerate(entries):
        if not isinstance(e, dict):
            raise MimicError(f"{path}: tags[{i}] must be an object")
        name = e.get("name")
        if not isinstance(name, str) or not name:
            raise MimicError(f"{path}: tags[{i}] has no name")
        if not name.isprintable():
            raise MimicError(f"{path}: tags[{i}] name {name!r} holds control characters")
        where = f"{path}: tag '{name}'"
        unknown = sorted(set(e) - known)
        if unknown:
            raise MimicError(f"{where}: unknown field '{unknown[0]}'")
        kind = e.get("type")
        if not isinstance(kind, str):
            raise MimicError(f"{where}: missing type (SELF, FIXED or MOBILE)")
        epsilon = e.get("epsilon")
        if epsilon is not None:
            if isinstance(epsilon, bool) or not isinstance(epsilon, (int, float)):
                raise MimicError(f"{where}: epsilon must be a number")
            if _finite(epsilon) is None:
                raise MimicError(f"{where}: epsilon must be a positive finite number of metres")
            epsilon = float(epsilon) * scale
        status = e.get("status", "FREE")
        bone = e.get("bone")
        if bone is not None and not isinstance(bone, str):
            raise MimicError(f"{where}: bone must be a bone name")
        t = TagSpec(name=name, type=kind, status=status if isinstance(status, str) else repr(status),
                    epsilon=epsilon, bone=bone, source=path)
        if "offset" in e:
            t.offset = _vector(e["offset"], "offset", where, scale)
        if "location" in e:
            t.location = _vector(e["location"], "location", where, scale)
        if "figure_size" in e:
            t.figure_size = _vector(e["figure_size"], "figure_size", where, scale)
            t.figure_center = t.location
        if "figure_center" in e:
            t.figure_center = _vector(e["figure_center"], "figure_center", where, scale)
        tags.append(t)
    return validate(tags, bone_names)


BOX_FACES = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))


@dataclass
class PropBox:
    """A prop to build for a FIXED or MOBILE tag: a box mesh of the tag's figure, its origin the
    tag site (the contact point), so that tagging the mesh gives the tag back. corners: the
    box's 8 corners relative to the origin (world axes, metres), the vertices of BOX_FACES."""

    name: str
    type: str
    origin: tuple
    corners: list


def prop_boxes(tags):
    """The props of a tags JSON (Demo Props): one PropBox per FIXED or MOBILE tag with a figure,
    in the file's order. SELF tags sit on the body and have no prop."""
    out = []
    for t in tags:
        if t.type == "SELF" or t.location is None or t.figure_size is None:
            continue
        centre = t.figure_center if t.figure_center is not None else t.location
        axes = t.figure_axes  # the box's axes in world, one a row
        corners = []
        for sx in (-0.5, 0.5):
            for sy in (-0.5, 0.5):
                for sz in (-0.5, 0.5):
                    local = (sx * t.figure_size[0], sy * t.figure_size[1], sz * t.figure_size[2])
                    corners.append(tuple(centre[i] - t.location[i] + sum(axes[k][i] * local[k] for k in range(3))
                                         for i in range(3)))
        out.append(PropBox(t.name, t.type, tuple(t.location), corners))
    return out


def demo_tags_path():
    """The walkthrough's tags JSON: assets/demo_tags.json of the repository the add-on is linked
    from (tools/setup.sh links addon/ into Blender's add-ons)."""
    addon = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))  # addon/core/tags.py
    return os.path.join(os.path.dirname(addon), "assets", "demo_tags.json")

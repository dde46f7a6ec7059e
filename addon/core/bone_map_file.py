"""Bone-map files: which bone plays which humanoid role on the source and on the target rig.

    {"mimic_bone_map": 1,
     "source": {"left_hand": "lHand", "hips": "hip", ...},
     "target": {"left_hand": "hand_l", ...}}

Either side may be left out. Roles are the core's (`bone_roles()`: "hips", "left_upper_arm",
"right_index_2", ...). A bone "" forces the role unmapped; the panel writes only the bones it
shows. Whether a bone exists is checked where the armature is known (pipeline.bone_map), and
that error names this file. bpy-free: used by cli.py and by the panel's Load / Save operators.
"""

from dataclasses import dataclass, field

from . import json_io
from .errors import MimicError
from .native import core

VERSION = 1
VERSION_KEY = "mimic_bone_map"
SIDES = ("source", "target")


@dataclass
class BoneMapFile:
    source: dict = field(default_factory=dict)  # role -> bone name
    target: dict = field(default_factory=dict)
    path: str = ""


def load(path):
    """The file's maps; MimicError naming the file and the key at fault."""
    return parse(json_io.read(path, "bone map JSON"), path)


def parse(doc, path="bone map JSON"):
    if not isinstance(doc, dict):
        raise MimicError(f"{path}: expected an object with '{VERSION_KEY}': {VERSION} and 'source' and/or 'target'")
    for key in doc:
        if key != VERSION_KEY and key not in SIDES:
            raise MimicError(f"{path}: unknown key {key!r} (expected '{VERSION_KEY}', 'source', 'target')")
    version = doc.get(VERSION_KEY)
    if version is None:
        raise MimicError(f"{path}: '{VERSION_KEY}' is missing (expected {VERSION})")
    if version != VERSION or isinstance(version, bool):
        raise MimicError(f"{path}: '{VERSION_KEY}' is {version!r}; this Mimic reads version {VERSION}")
    roles = set(core.bone_roles())
    maps = {}
    for side in SIDES:
        entries = doc.get(side, {})
        if not isinstance(entries, dict):
            raise MimicError(f"{path}: '{side}' must be an object of role: bone name")
        owner = {}
        for role, bone in entries.items():
            if role not in roles:
                raise MimicError(f"{path}: {side}: unknown role {role!r} (roles are e.g. 'hips', 'left_hand', "
                                 f"'left_index_1')")
            if not isinstance(bone, str):
                raise MimicError(f"{path}: {side}.{role}: the bone must be a string, got {type(bone).__name__}")
            if bone and bone in owner:
                raise MimicError(f"{path}: {side}: bone {bone!r} is given two roles ({owner[bone]!r}, {role!r})")
            owner[bone] = role
        maps[side] = dict(entries)
    return BoneMapFile(source=maps["source"], target=maps["target"], path=str(path))


def save(path, source=None, target=None):
    """Write the maps (sides that are None or empty are left out), atomically, keys sorted."""
    doc = {VERSION_KEY: VERSION}
    for side, entries in zip(SIDES, (source, target)):
        if entries:
            doc[side] = {str(role): str(bone) for role, bone in entries.items()}
    parse(doc, path)  # never write a file this module would refuse to read
    json_io.write_atomic(path, doc, sort_keys=True)

"""The animation API's differences between Blender versions: the one module that checks
Blender's version (every other module calls these functions).

* Before 4.4 an action holds its F-curves itself (`Action.fcurves`, `Action.groups`).
* From 4.4 (slotted actions) F-curves live in a channelbag: action -> layer -> keyframe strip ->
  channelbag of one slot, and an object plays the slot `animation_data.action_slot` names. An
  action assigned without a slot does not animate, so every write here makes the slot of the
  object explicit and assigns it. 5.0 removed the legacy `Action.fcurves` / `groups` / `id_root`.
* Selecting a bone for an operator: `Bone.select` before 5.0, `PoseBone.select` from 5.0.
* Blender as a binary or as a Python module (bpy from PyPI): how to start another of the same.
* The glTF importer's action names (one per animation from 4.4, one per animation and object before).
* Reading keys in bulk: foreach_get on keyframe_points goes through Blender's API one key at a
  time (about 0.1 us per key and property); keyframe_arrays reads the keys' own array instead
  (every supported version keeps a curve's keys in one array of DNA BezTriple), checked against
  the API on each curve and read with foreach_get where the check fails.
"""

import ctypes
import os
import sys

import bpy
import numpy as np

SLOTTED = bpy.app.version >= (4, 4, 0)  # actions with slots, layers, strips and channelbags
POSE_BONE_SELECT = bpy.app.version >= (5, 0, 0)  # selection state moved from Bone to PoseBone


def _played_slot(action, obj):
    """The action's slot obj plays, else the one named after obj, else None."""
    ad = obj.animation_data
    if ad is not None and ad.action == action and ad.action_slot is not None:
        return ad.action_slot
    return next((s for s in action.slots if s.target_id_type == "OBJECT" and s.name_display == obj.name), None)


def _slot_for(action, obj):
    """The action's slot for obj (_played_slot), made when there is none."""
    return _played_slot(action, obj) or action.slots.new(id_type="OBJECT", name=obj.name)


def _channelbag(action, slot, create):
    """The channelbag of `slot` in the action's first keyframe strip (made when create)."""
    if not action.layers:
        if not create:
            return None
        action.layers.new("Layer")
    layer = action.layers[0]
    if not layer.strips:
        if not create:
            return None
        layer.strips.new(type="KEYFRAME")
    return layer.strips[0].channelbag(slot, ensure=create)


def play(obj, action):
    """Assign `action` to obj so that it animates obj (on 4.4+ through obj's own slot)."""
    if obj.animation_data is None:
        obj.animation_data_create()
    ad = obj.animation_data
    if not SLOTTED:
        action.id_root = "OBJECT"
        ad.action = action
        return
    slot = _slot_for(action, obj)
    ad.action = action
    ad.action_slot = slot


def play_imported(obj, action):
    """Assign an action an importer made so that it animates obj: on 4.4+ through the action's slot
    for obj (named after obj, else its only object slot: FBX's importer names a take's slot after
    the take), made when there is neither."""
    if SLOTTED:
        slots = [s for s in action.slots if s.target_id_type in ("OBJECT", "UNSPECIFIED")]
        own = next((s for s in slots if s.name_display == obj.name), None) or (slots[0] if len(slots) == 1 else None)
        if own is not None:
            if obj.animation_data is None:
                obj.animation_data_create()
            obj.animation_data.action = action
            obj.animation_data.action_slot = own
            return
    play(obj, action)


class Curves:
    """Where obj's F-curves of one action are written: new(data_path, index, group) -> FCurve,
    clear(). Made by curves_for_writing, which also assigns the action to obj."""

    def __init__(self, action, obj, assign=True):
        self.action = action
        if assign:
            play(obj, action)
        self._bag = None
        if SLOTTED:
            slot = obj.animation_data.action_slot if assign else _slot_for(action, obj)
            self._bag = _channelbag(action, slot, create=True)
        self._groups = {}

    def clear(self):
        container = self._bag if SLOTTED else self.action
        container.fcurves.clear()
        for group in list(container.groups):
            container.groups.remove(group)
        self._groups.clear()

    def new(self, data_path, index, group):
        if not SLOTTED:
            return self.action.fcurves.new(data_path, index=index, action_group=group)
        fc = self._bag.fcurves.new(data_path, index=index)
        g = self._groups.get(group)
        if g is None:
            g = self._bag.groups.get(group) or self._bag.groups.new(group)
            self._groups[group] = g
        fc.group = g
        return fc


def curves_for_writing(obj, action, assign=True):
    """Assign action to obj (its own slot on 4.4+) and return the Curves to write its keys in
    (assign=False: the curves for obj's slot, the action left unassigned)."""
    return Curves(action, obj, assign)


def all_fcurves(action):
    """Every F-curve of the action, whichever slot it animates (a list)."""
    if not SLOTTED:
        return list(action.fcurves)
    return [fc for layer in action.layers for strip in layer.strips for bag in strip.channelbags
            for fc in bag.fcurves]


def fcurves(obj, action=None):
    """The F-curves of `action` (default: the one obj plays) that animate obj: the channelbag of
    the slot obj plays on 4.4+ (of obj's own slot when obj does not play `action`); empty when
    there are none."""
    if action is None:
        action = obj.animation_data.action if obj.animation_data else None
    if action is None:
        return ()
    if not SLOTTED:
        return action.fcurves
    slot = _played_slot(action, obj)
    if slot is None:
        return ()
    bag = _channelbag(action, slot, create=False)
    return bag.fcurves if bag is not None else ()


def played_action(obj):
    """The action obj plays, or None (on 4.4+ only when a slot is assigned: without one it does not animate)."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return None
    if SLOTTED and ad.action_slot is None:
        return None
    return ad.action


def gltf_action_name(animation, obj_name):
    """The name Blender's glTF importer gives the action of glTF animation `animation` on object
    obj_name: the animation's own from 4.4 (one action per animation, a slot per object),
    "<animation>_<object>" before (an action per animation and object)."""
    return animation if SLOTTED else f"{animation}_{obj_name}"


def select_bone(obj, name, state=True):
    """Select (or deselect) a bone for operators that act on selected bones."""
    if POSE_BONE_SELECT:
        obj.pose.bones[name].select = state
    else:
        obj.data.bones[name].select = state


def blender_command(script):
    """The command line that runs `script` in a new process of this same Blender, followed by
    "--" (the script's own arguments go after it): the binary in the background, or this
    Python with the bpy module (no binary; the script imports bpy itself)."""
    if bpy.app.binary_path:
        return [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "-P", script, "--"]
    return [sys.executable, script, "--"]


def end_process(code, script):
    """End a script's run with exit status `code`. Where `script` is the program this Python was
    started with (`python addon/cli.py ...` in a bpy-module environment), the process ends before
    C++ static destructors run, as the binary ends: after a .blend was saved, bpy 4.5's
    file-closing thread waits in one forever. A script run by another (Blender's -P, runpy)
    leaves the ending to it (tools/bpy_blender.py ends the same way)."""
    started = next((a for a in getattr(sys, "orig_argv", [])[1:] if not a.startswith("-")), None)
    if bpy.app.binary_path or started is None or os.path.realpath(started) != os.path.realpath(script):
        sys.exit(code)
    sys.stdout.flush()
    sys.stderr.flush()
    ctypes.CDLL(None).fflush(None)  # Blender's own printf output too
    os._exit(code)


# DNA's BezTriple (DNA_curve_types.h), the same in 4.3 to 5.3: float vec[3][3] (the key at vec[1],
# bytes 12-20), tilt, weight, radius, then char ipo (the interpolation's enum value) at byte 48;
# 72 bytes in all. raw_keys checks the layout on every curve before it trusts it.
_BEZTRIPLE_BYTES = 72
_CO_BYTES = slice(12, 20)
_IPO_BYTE = 48


def raw_keys(fc):
    """(co (n, 2) float32, interpolation (n,) int32) of the curve's keys, copied from their array
    in Blender's memory; None when the curve has no keys or its keys are not laid out as this
    module expects (checked on the first and last key against the API, and by their distance)."""
    points = fc.keyframe_points
    count = len(points)
    if count == 0:
        return None
    first, last = points[0], points[count - 1]
    base = first.as_pointer()
    if not base or last.as_pointer() - base != (count - 1) * _BEZTRIPLE_BYTES:
        return None
    raw = np.frombuffer((ctypes.c_char * (count * _BEZTRIPLE_BYTES)).from_address(base),
                        dtype=np.uint8).reshape(count, _BEZTRIPLE_BYTES)
    co = raw[:, _CO_BYTES].copy().view(np.float32)
    interpolation = raw[:, _IPO_BYTE].astype(np.int32)
    del raw  # nothing of Blender's memory is kept
    for i, key in ((0, first), (count - 1, last)):
        if tuple(co[i]) != tuple(np.float32(key.co)) or interpolation[i] != _interpolation_value(key.interpolation):
            return None
    return co, interpolation


_INTERPOLATION_VALUES = {}


def _interpolation_value(name):
    """The enum value of a Keyframe.interpolation name (as foreach_get gives it)."""
    if not _INTERPOLATION_VALUES:
        items = bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
        _INTERPOLATION_VALUES.update((item.identifier, item.value) for item in items)
    return _INTERPOLATION_VALUES[name]


def keyframe_arrays(fc):
    """(co (n, 2) float32 frames and values, interpolation (n,) int32 enum values) of an F-curve's
    keys: raw_keys, else foreach_get."""
    keys = raw_keys(fc)
    if keys is not None:
        return keys
    points = fc.keyframe_points
    co = np.empty(2 * len(points), dtype=np.float32)  # the keys' own type: no per-item conversion
    points.foreach_get("co", co)
    interpolation = np.empty(len(points), dtype=np.int32)
    points.foreach_get("interpolation", interpolation)
    return co.reshape(-1, 2), interpolation

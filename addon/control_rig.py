"""Generated control rigs as targets (Rigify's): the humanoid is read from the rig's original
bones, mapped like any skeleton, and keyed on the controls an animator animates.

A generated rig's deforming bones follow mechanism bones through constraints, so keys on them
would be overridden. Its ORG- bones keep the metarig's rest frames: Mimic maps onto those (in
their logical hierarchy, not under the mechanism bones they hang from in Blender), then solves
each control so that the bone it moves lands where the mapped bone is.

The solve assumes that a control's Blender parent moves rigidly with the nearest keyed control
above it (or stays at rest). That holds for Rigify's mechanism once the switch properties keyed
here are set (limbs in FK, no rotation follow, poles on, IK and pole parents at the root, neck
and head following their own chain) and the tweak and secondary controls rest; Blender's own
evaluation checks it after the bake (`follow_error`), and the report's constraint errors are
Blender's evaluation too.
"""

from dataclasses import dataclass, field

import bpy
import numpy as np

from . import bridge, rig_geometry
from .errors import MimicError
from .native import call, core

SIDES = (".L", ".R")


@dataclass(frozen=True)
class Follow:
    """Control `control` moves rigidly with original bone `bone` (as they are at rest); with
    `aim`, it is turned (least rotation) so that its tail points at that bone's head."""
    control: str
    bone: str
    aim: str = None
    location: bool = False  # key location as well (the control is free to move)


@dataclass(frozen=True)
class Pole:
    """An IK pole target placed in the plane of the chain upper-lower-end, in front of the
    middle joint, as far from it as at rest."""
    control: str
    upper: str
    lower: str
    end: str


@dataclass(frozen=True)
class ControlRigSpec:
    name: str
    signature: tuple       # bones whose presence identifies the rig
    prefix: str            # of the original bones
    follows: tuple
    poles: tuple
    at_rest: tuple         # controls keyed at their rest pose
    properties: tuple      # (bone, property, value) keyed once


def _sided(pattern_pairs):
    return tuple(Follow(c + s, b + s, location=loc) for s in SIDES for c, b, loc in pattern_pairs)


RIGIFY = ControlRigSpec(
    name="Rigify",
    signature=("torso", "ORG-spine", "upper_arm_parent.L", "upper_arm_fk.L"),
    prefix="ORG-",
    follows=(
        # The torso carries the body with the spine's second bone, so the lower spine's FK
        # control rests and the rig's half-following pivot bone does too.
        Follow("torso", "ORG-spine.001", location=True),
        Follow("spine_fk.001", "ORG-spine.001"),
        Follow("spine_fk", "ORG-spine"),
        Follow("spine_fk.002", "ORG-spine.002"),
        Follow("spine_fk.003", "ORG-spine.003"),
        # One neck control spans both neck bones: it points from the neck's base to the head.
        Follow("neck", "ORG-spine.004", aim="ORG-spine.006"),
        Follow("head", "ORG-spine.006"),
    ) + _sided((
        ("shoulder", "ORG-shoulder", False), ("upper_arm_fk", "ORG-upper_arm", False),
        ("forearm_fk", "ORG-forearm", False), ("hand_fk", "ORG-hand", False),
        ("thigh_fk", "ORG-thigh", False), ("shin_fk", "ORG-shin", False), ("foot_fk", "ORG-foot", False),
        ("toe_fk", "ORG-toe", False),
        ("hand_ik", "ORG-hand", True), ("foot_ik", "ORG-foot", True), ("toe_ik", "ORG-toe", False),
    )),
    poles=tuple(Pole(p + s, u + s, l + s, e + s) for s in SIDES for p, u, l, e in (
        ("upper_arm_ik_target", "ORG-upper_arm", "ORG-forearm", "ORG-hand"),
        ("thigh_ik_target", "ORG-thigh", "ORG-shin", "ORG-foot"))),
    at_rest=("hips", "chest"),
    properties=(("torso", "neck_follow", 1.0), ("torso", "head_follow", 1.0), ("torso", "torso_parent", 1)) + tuple(
        (limb + s, prop, value) for s in SIDES for limb in ("upper_arm_parent", "thigh_parent")
        for prop, value in (("IK_FK", 1.0), ("FK_limb_follow", 0.0), ("pole_vector", 1),
                            ("IK_parent", 1), ("pole_parent", 1))),
)

SPECS = (RIGIFY,)


@dataclass
class ControlRig:
    """A detected control rig: what Mimic maps onto (`bones`, their logical `parents`) and what
    it keys (the spec's entries whose bones the rig has, parents first)."""
    obj: object
    spec: ControlRigSpec
    bones: list            # original bone names, parents first
    parents: list          # logical parent name or None, per bone
    follows: list
    poles: list
    at_rest: list
    properties: list = field(default_factory=list)
    has_end: list = field(default_factory=list)  # per bone: its tail is an end site

    @property
    def keyed_bones(self):
        return [f.control for f in self.follows] + [p.control for p in self.poles] + list(self.at_rest)


COPIES = ControlRigSpec(name="Control", signature=(), prefix="", follows=(), poles=(), at_rest=(), properties=())


def detect(obj, keep=()):
    """The ControlRig for an armature generated by a known rigging system, or for one whose
    humanoid bones copy other bones (a hand-made control rig); None for a plain skeleton.
    keep: bone-map override bones (read as humanoid bones)."""
    bones = obj.data.bones
    for spec in SPECS:
        if all(name in bones for name in spec.signature):
            return _read(obj, spec)
    return _read_copies(obj, keep)


def _active_constraints(pose_bone):
    return [c for c in pose_bone.constraints if not c.mute and c.influence > 0.0]


def _copy_chain_end(obj, name):
    """The bone a constraint-driven bone follows through full world-space Copy Transforms, each
    the only active constraint on its bone (the control an animator moves), or None if anything
    else moves it."""
    pose = obj.pose.bones
    seen = {name}
    source = _copied_from(pose[name]) if len(_active_constraints(pose[name])) == 1 else None
    while source is not None and source not in seen:
        if not bridge.constraint_driven(obj, [source]):
            return source
        if len(_active_constraints(pose[source])) != 1:
            return None
        seen.add(source)
        source = _copied_from(pose[source])
    return None


def _read_copies(obj, keep):
    bones = bridge.humanoid_bones(obj, keep)
    names = [b.name for b in bones]
    driven = bridge.constraint_driven(obj, names)
    if not driven:
        return None
    follows = []
    for name in names:
        if name not in driven:
            follows.append(Follow(name, name))
            continue
        control = _copy_chain_end(obj, name)
        if control is None or control in names:
            bridge.refuse_constraint_driven(obj, [name])
        follows.append(Follow(control, name))
    rig = ControlRig(obj, COPIES, names, [b.parent.name if b.parent else None for b in bones], follows, [], [])
    rig.has_end = [len(b.children) == 0 for b in bones]
    return rig


def _logical_parents(obj, names):
    """Each original bone's parent among the original bones: the nearest one above it in
    Blender's hierarchy, else the one whose tail meets its head (a spine bone that hangs from a
    mechanism chain), else None."""
    bones = obj.data.bones
    chosen = set(names)
    size = max(b.length for b in bones)
    tails = {n: np.array(bones[n].tail_local) for n in names}
    out = {}
    for name in names:
        bone = bones[name].parent
        while bone is not None and bone.name not in chosen:
            bone = bone.parent
        if bone is not None:
            out[name] = bone.name
            continue
        head = np.array(bones[name].head_local)
        near = [(float(np.linalg.norm(tails[n] - head)), n) for n in names if n != name]
        dist, best = min(near) if near else (np.inf, None)
        out[name] = best if dist < 1e-4 * size else None
    return out


def _depth_first(names, parents):
    children = {}
    for n in names:
        children.setdefault(parents[n], []).append(n)
    ordered, stack = [], list(reversed(children.get(None, [])))
    while stack:
        n = stack.pop()
        ordered.append(n)
        stack.extend(reversed(children.get(n, [])))
    return ordered


def _read(obj, spec):
    bones = obj.data.bones
    originals = [b.name for b in bones if b.name.startswith(spec.prefix)]
    logical = _logical_parents(obj, originals)
    order = _depth_first(originals, logical)
    index = {n: i for i, n in enumerate(order)}
    count = len(order)
    detection = call(core.Skeleton, order, [index[logical[n]] if logical[n] else -1 for n in order],
                     np.zeros((count, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (count, 1)), np.zeros((count, 3)),
                     [False] * count)
    found = call(core.detect_bone_map, detection, {})
    wanted = set(found["map"].values())
    if not wanted:
        raise MimicError(f"{spec.name} rig '{obj.name}': no humanoid among its {spec.prefix} bones")
    included = set()
    for name in wanted:
        while name is not None and name not in included:
            included.add(name)
            name = logical[name]
    roots = [n for n in included if logical[n] is None]
    if len(roots) != 1:
        raise MimicError(f"{spec.name} rig '{obj.name}': its {spec.prefix} humanoid bones hang from "
                         f"{len(roots)} roots ({', '.join(sorted(roots))})")
    names = [n for n in order if n in included]
    have = set(names)
    follows = [f for f in spec.follows if f.control in bones and f.bone in have and (f.aim is None or f.aim in have)]
    poles = [p for p in spec.poles if p.control in bones and {p.upper, p.lower, p.end} <= have]
    if spec.follows[0] not in follows:
        raise MimicError(f"{spec.name} rig '{obj.name}': control '{spec.follows[0].control}' is missing")
    pose = obj.pose.bones
    properties = [(b, p, v) for b, p, v in spec.properties if b in pose and p in pose[b].keys()]
    rig = ControlRig(obj, spec, names, [logical[n] for n in names], follows, poles,
                     [b for b in spec.at_rest if b in bones], properties)
    parents = set(rig.parents)
    rig.has_end = [n not in parents for n in names]
    return rig


def skeleton(rig):
    """The native Skeleton (world space, metres) Mimic maps onto: the original bones in their
    logical hierarchy. Returns (skeleton, scale) as bridge.skeleton_from_armature."""
    bones = [rig.obj.data.bones[n] for n in rig.bones]
    return bridge.skeleton_of_bones(rig.obj, bones, rig.parents, rig.has_end)


# --- Solving the controls ----------------------------------------------------------------

# Rigid frames are (rotation (..., 4) w,x,y,z, translation (..., 3)) pairs: per frame, a bone's
# head and axes in armature space; vectorised over frames.

def _compose(a, b):
    return rig_geometry.quat_multiply(a[0], b[0]), a[1] + rig_geometry.rotate(a[0], b[1])


def _inverse(a):
    q = rig_geometry.quat_conjugate(a[0])
    return q, -rig_geometry.rotate(q, a[1])


def _rest(obj, name):
    """A bone's rest frame in armature space."""
    m = np.array(obj.data.bones[name].matrix_local, dtype=np.float64)
    return rig_geometry.matrices_to_quaternions(m[None, :3, :3])[0], m[:3, 3].copy()


def _copied_from(pose_bone):
    """The bone a pose bone copies its world transform from (its first full, world-space Copy
    Transforms), or None."""
    for c in pose_bone.constraints:
        if (c.type == "COPY_TRANSFORMS" and not c.mute and c.influence == 1.0 and c.mix_mode == "REPLACE"
                and c.owner_space == "WORLD" and c.target_space == "WORLD" and c.target == pose_bone.id_data
                and c.subtarget):
            return c.subtarget
    return None


def _moved_by(obj, name, keyed):
    """The keyed control that moves bone `name` (not counting itself) and the bone under it on
    the way, or (None, None): up the parents, through world-space copies (an ORG- bone copying a
    control)."""
    pose = obj.pose.bones
    below, bone = name, pose[name].parent
    while bone is not None:
        if bone.name in keyed:
            return bone.name, below
        source = _copied_from(bone)
        below, bone = bone.name, (pose[source] if source else bone.parent)
    return None, None


def _solve_order(obj, follows):
    """Follows with every control after the keyed control that moves it: [(follow, above)]."""
    keyed = {f.control for f in follows}
    above = {f.control: _moved_by(obj, f.control, keyed)[0] for f in follows}
    done, ordered, pending = set(), [], list(follows)
    while pending:
        ready = [f for f in pending if above[f.control] is None or above[f.control] in done]
        if not ready:
            raise MimicError(f"control rig '{obj.name}': controls move each other in a loop "
                             f"({', '.join(f.control for f in pending[:4])})")
        for f in ready:
            ordered.append((f, above[f.control]))
            done.add(f.control)
        pending = [f for f in pending if f.control not in done]
    return ordered


def _targets(rig, skeleton_ws):
    """(control names, core.solve_controls dicts): the follows in solve order, the poles, the
    controls at rest; rest frames and offsets read from the armature."""
    obj = rig.obj
    names, targets = [], []

    def placed(name, above, key_location):
        """What every control needs: what moves its parent, and its location axes."""
        bone = obj.data.bones[name]
        rest = _rest(obj, name)
        parent = rest if above is None else _compose(_inverse(_rest(obj, above)), rest)
        axes = np.array([1.0, 0.0, 0.0, 0.0])
        if not bone.use_local_location:  # location in the parent's axes: the bone's rest frame in its parent's
            axes = (rest if bone.parent is None else _compose(_inverse(_rest(obj, bone.parent.name)), rest))[0]
        names.append(name)
        return {"above": names.index(above) if above is not None else -1, "parent_rotation": parent[0],
                "parent_translation": parent[1], "location_axes": axes,
                "key_location": "never" if bone.use_connect else key_location}

    for f, above in _solve_order(obj, rig.follows):
        offset = _compose(_inverse(_rest(obj, f.bone)), _rest(obj, f.control))
        t = placed(f.control, above, "always" if f.location else "if-moved")
        t.update(kind="follow", joint=skeleton_ws.find(f.bone), offset_rotation=offset[0], offset_translation=offset[1])
        if f.aim is not None:
            t["aim_joint"] = skeleton_ws.find(f.aim)
        targets.append(t)
    keyed = {f.control for f in rig.follows}
    for p in rig.poles:
        rest = _rest(obj, p.control)
        offset = _compose(_inverse(_rest(obj, p.upper)), rest)
        t = placed(p.control, _moved_by(obj, p.control, keyed)[0], "always")
        t.update(kind="pole", upper=skeleton_ws.find(p.upper), lower=skeleton_ws.find(p.lower),
                 end=skeleton_ws.find(p.end), distance=float(np.linalg.norm(rest[1] - _rest(obj, p.lower)[1])),
                 rest_rotation=rest[0], offset_rotation=offset[0], offset_translation=offset[1])
        targets.append(t)
    for name in rig.at_rest:
        names.append(name)
        targets.append({"kind": "rest"})
    return names, targets


def control_keys(rig, skeleton_ws, motion, frame_start, key_tolerance, exact_frames=()):
    """(control names, core.curve_keys output): rotation for every control, location for those
    free to move (torso, IK controls, poles) and any other the solve moves beyond round-off.
    exact_frames: clip frames every control keys exactly."""
    names, targets = _targets(rig, skeleton_ws)
    scale, world_q, world_t = bridge._world_similarity(rig.obj)
    bases = call(core.solve_controls, skeleton_ws, motion, scale, world_q, world_t, targets)
    exact = [sorted(exact_frames)] * len(names) if exact_frames else []
    keys = call(core.curve_keys, bases, float(frame_start), 1.0, key_tolerance, key_tolerance, exact_frames=exact)
    return names, keys


def write(rig, action_name, names, keys, frame_start):
    """Bake the control keys and the switch properties (one constant key each) as a new action."""
    action = bridge.write_action(rig.obj, action_name, names, keys)
    bridge.write_property_keys(action, rig.properties, frame_start)
    return action


def mapped_heads(rig, skeleton_ws, motion, frames):
    """{original bone a control follows: its mapped heads (len(frames), 3), world space} at clip
    frames: what Blender must show on the baked controls when the solve's assumptions hold."""
    followed = sorted({f.bone for f in rig.follows})
    pos, _ = call(core.forward_kinematics, skeleton_ws, motion, [int(f) for f in frames])
    return {name: pos[:, skeleton_ws.find(name)] for name in followed}

"""Production rigs as animators bring them, built here in code: a Mixamo character through an
FBX round trip (scale 0.01, 90 degrees about X, automatic bone orientation on and off), an
Unreal-style rig (`root` at the origin, `pelvis` above it, twist and IK bones), an A-pose copy
of a T-pose rig with every arm roll turned by 90 degrees, and Rigify's human metarig.

Everything is measured as Blender shows it: bone heads from the depsgraph (frame_set and the
evaluated pose), never from the core's FK.

Tag placement (no dataset records where the bottle or the table were): CMU 14_37 with a SELF
"mouth" site from Add Mouth Site; the project's own "touch the table" clip with its FIXED table
(`assets/demo_tags.json`).
"""

import math
import os

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

from fixtures import gait_clips

from conftest import REPO, SHARED_DATA

DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
TOUCH = os.path.join(REPO, "assets", "adult_touch_table.bvh")
TOUCH_TAGS = os.path.join(REPO, "assets", "demo_tags.json")
CONTACT_TOL_M = 1e-3    # constraint error where reachable, as Blender evaluates the bones
REPORT_TOL_M = 1e-4     # the report's error_after against that evaluation
FLOOR_TOL_M = 0.03      # the lowest sole point over the clip against the source's floor
DIRECTION_TOL_DEG = 1.0

# The humanoid of the Mixamo-named rigs (tests/fixtures/gait_clips.py): (part, parent, head) in metres.
_PARTS = gait_clips.MIXAMO_PARTS
_ARM_PARTS = ("upper_arm", "forearm", "hand", "hand_end")

MIXAMO = gait_clips.MIXAMO_NAMES
UNREAL = {"hips": "pelvis", "spine": "spine_01", "chest": "spine_02", "upper_chest": "spine_03", "neck": "neck_01",
          "head": "head", "head_end": None, "clavicle": "clavicle_{s}", "upper_arm": "upperarm_{s}",
          "forearm": "lowerarm_{s}", "hand": "hand_{s}", "hand_end": "middle_01_{s}", "thigh": "thigh_{s}",
          "shin": "calf_{s}", "foot": "foot_{s}", "toes": "ball_{s}", "toes_end": None}


def _joints(naming, a_pose=False):
    """[(name, parent name, head (3,) m, part)] for both sides."""
    out = []
    for part, parent, head in _PARTS:
        sides = ((part[:-2], "L", 1.0), (part[:-2], "R", -1.0)) if part.endswith("_l") else ((part, "", 1.0),)
        for base, side, sign in sides:
            pattern = naming[base]
            if pattern is None:
                continue
            name = pattern.format(S={"L": "Left", "R": "Right"}.get(side, ""), s=side.lower())
            parent_name = None
            if parent is not None:
                pbase = parent[:-2] if parent.endswith("_l") else parent
                parent_name = naming[pbase].format(S={"L": "Left", "R": "Right"}.get(side, ""), s=side.lower())
            p = np.array([sign * head[0], head[1], head[2]])
            if a_pose and base in _ARM_PARTS:
                shoulder = np.array([sign * 0.17, 0.0, 1.46])
                turn = np.array(Matrix.Rotation(sign * math.radians(45.0), 3, "Y"))
                p = shoulder + turn @ (p - shoulder)
            out.append((name, parent_name, p, base))
    return out


def build_rig(name, naming, prefix="", a_pose=False, arm_roll_deg=0.0, root_bone=False, extras=False,
              space=Matrix.Identity(4)):
    """An armature object with the humanoid's bones (tails at the child's head); `space` maps
    the table's metres (Z up) into armature space."""
    joints = _joints(naming, a_pose)
    heads = {n: h for n, _, h, _ in joints}
    children = {}
    for n, parent, _, _ in joints:
        children.setdefault(parent, []).append(n)
    heads = {n: np.array(space @ Vector(h)) for n, h in heads.items()}
    data = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, data)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    bones = {}
    if root_bone:
        root = data.edit_bones.new(prefix + "root")
        root.head, root.tail = (0.0, 0.0, 0.0), (0.0, 0.3, 0.0)
        bones[None] = root
    for n, parent, _, part in joints:
        head = heads[n]
        eb = data.edit_bones.new(prefix + n)
        eb.head = Vector(head)
        kids = children.get(n, [])
        if part == "hips":
            kids = [k for k in kids if k == naming["spine"]]
        if kids:
            eb.tail = Vector(heads[kids[0]])
        else:
            direction = head - heads[parent] if parent else np.array(space.to_3x3() @ Vector((0.0, 0.0, 0.1)))
            eb.tail = Vector(head + 0.5 * direction)
        if part in _ARM_PARTS:
            eb.roll = math.radians(arm_roll_deg)
        if parent in bones:
            eb.parent = bones[parent]
        elif parent is None and root_bone:
            eb.parent = bones[None]
        bones[n] = eb
    if extras:  # Unreal's twist and IK bones: deforming leaves and non-deforming roots
        for side in ("l", "r"):
            twist = data.edit_bones.new(f"upperarm_twist_01_{side}")
            arm = bones[f"upperarm_{side}"]
            twist.head, twist.tail, twist.parent = arm.head, arm.head.lerp(arm.tail, 0.5), arm
        for ik in ("ik_foot_root", "ik_hand_root"):
            eb = data.edit_bones.new(ik)
            eb.head, eb.tail, eb.use_deform = (0.0, 0.0, 0.0), (0.0, 0.2, 0.0), False
            eb.parent = bones[None] if root_bone else None
        gun = data.edit_bones.new("ik_hand_gun")
        gun.head, gun.tail, gun.use_deform = bones["hand_r"].head, bones["hand_r"].tail, False
        gun.parent = data.edit_bones["ik_hand_root"]
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


def mixamo_by_fbx(tmp_path, automatic_bone_orientation):
    """A Mixamo-style character as Mixamo files come in: built in centimetres with Y up
    (object rotated 90 degrees about X, scale 0.01), written by Blender's FBX exporter and read
    back by its importer."""
    rig = build_rig("MixamoSrc", MIXAMO, prefix="mixamorig:",
                    space=Matrix.Rotation(-math.pi / 2, 4, "X") @ Matrix.Scale(100.0, 4))
    rig.rotation_euler = (math.pi / 2, 0.0, 0.0)
    rig.scale = (0.01, 0.01, 0.01)
    bpy.context.view_layer.update()
    path = str(tmp_path / "mixamo.fbx")
    for o in bpy.context.selected_objects:
        o.select_set(False)
    rig.select_set(True)
    bpy.ops.export_scene.fbx(filepath=path, use_selection=True, object_types={"ARMATURE"}, add_leaf_bones=False)
    bpy.data.objects.remove(rig)
    before = set(bpy.data.objects)
    bpy.ops.import_scene.fbx(filepath=path, automatic_bone_orientation=automatic_bone_orientation)
    obj = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"][0]
    obj.name = "Mixamo"
    bpy.context.view_layer.update()
    assert np.allclose(obj.scale, 0.01) and abs(obj.rotation_euler.x - math.pi / 2) < 1e-5
    hips = obj.matrix_world @ obj.data.bones["mixamorig:Hips"].head_local
    assert abs(hips.z - 1.0) < 1e-4
    return obj


def rigify_metarig():
    import addon_utils
    addon_utils.enable("rigify", default_set=True)
    bpy.ops.object.armature_human_metarig_add()
    obj = bpy.context.object
    obj.name = "Metarig"
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


# --- Runs and measurements -----------------------------------------------------------------

def _evaluated(obj, frames, bone_names):
    """World heads and rotations of bones as Blender evaluates them: {name: ((F,3), [Quaternion])}."""
    scene = bpy.context.scene
    heads = {n: np.empty((len(frames), 3)) for n in bone_names}
    tails = {n: np.empty((len(frames), 3)) for n in bone_names}
    rots = {n: [] for n in bone_names}
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        world = obj.matrix_world
        for n in bone_names:
            pb = obj.pose.bones[n]
            m = world @ pb.matrix
            heads[n][i] = m.translation
            tails[n][i] = world @ pb.tail
            rots[n].append(m.to_quaternion())
    return heads, tails, rots


def run(source_clip, target, tags_json=None, mouth=False):
    """Import the clip as the source, tag, retarget onto `target`; return (source, the output
    of scene.retarget). Objects of an earlier run (its source, tags and results) are removed."""
    from mimic.blender import bridge, scene, tag_objects
    from mimic.core import tags
    context = bpy.context
    for obj in [o for o in bpy.data.objects if o != target]:
        bpy.data.objects.remove(obj)
    context.scene.mimic.bone_map.clear()  # the last source's bones
    source, _ = bridge.import_bvh(context, source_clip, name="Source")
    if mouth:
        tag_objects.add_mouth_site(context, source)
    if tags_json:
        tag_objects.add_tag_objects(context, tags.load_json(tags_json, {b.name for b in source.data.bones}), source)
    context.scene.mimic.source = source
    context.scene.mimic.target = target
    out = scene.retarget(context, use_stored=False)
    return source, out


def check_constraints(target, out, bone=lambda name: name):
    """Every reached constraint: the target's hand bone as Blender evaluates it within 1 mm of
    the constraint at its frame and over its hold; the report's error_after is that evaluation.
    bone: the bone to evaluate for a constraint's effector and relative bone (a control rig's
    deforming bone for the original one Mimic mapped)."""
    clip, _, retargeting, _, data = out
    start = bpy.context.scene.frame_start
    by_id = {c["id"]: c for c in data["constraints"]}
    checked = 0
    worst = 0.0
    for c in retargeting.constraints:
        if not c["reached"]:
            continue
        frames = sorted({c["frame"], *range(c["hold"][0], c["hold"][1] + 1)})
        effector, rel = bone(c["effector"]), bone(c["relative_to"])
        names = [effector] + ([rel] if rel else [])
        heads, _, rots = _evaluated(target, [f + start for f in frames], names)
        errors = {}
        for i, f in enumerate(frames):
            if rel:
                goal = heads[rel][i] + np.array(rots[rel][i] @ Vector(c["offset"]))
            else:
                goal = np.asarray(c["goal_location"])
            errors[f] = float(np.linalg.norm(heads[effector][i] - goal))
        assert max(errors.values()) <= CONTACT_TOL_M, (c["tag"], max(errors.items(), key=lambda kv: kv[1]))
        measured = max(errors[f] for f in {c["frame"], *c["hold"]})
        assert abs(by_id[c["id"]]["error_after"] - measured) <= REPORT_TOL_M, (c["tag"], by_id[c["id"]]["error_after"], measured)
        worst = max(worst, max(errors.values()))
        checked += 1
    assert checked > 0, "no reachable constraint to check"
    return worst


def lowest_sole(obj, bone_names, frames):
    """The lowest head or tail of the bones over the frames, as Blender evaluates them."""
    heads, tails, _ = _evaluated(obj, frames, bone_names)
    return min(float(min(heads[n][:, 2].min(), tails[n][:, 2].min())) for n in bone_names)


def check_floor(source, target, out, target_feet):
    """The target's lowest foot point over the clip against the source's, both measured alike:
    the lowest head or tail of the foot and toe bones, as Blender evaluates them (toe tips
    included): within 3 cm."""
    clip = out[0]
    start = bpy.context.scene.frame_start
    frames = [start + f for f in range(0, clip.motion.num_frames, 4)]
    source_feet = [b.name for b in source.data.bones if any(k in b.name.lower() for k in ("foot", "toe"))]
    floor = lowest_sole(source, source_feet, frames)
    low = lowest_sole(target, target_feet, frames)
    assert abs(low - floor) <= FLOOR_TOL_M, (low, floor)
    return low - floor


def only_role_bones_keyed(target, out):
    from mimic.blender import anim
    return {fc.data_path.split('"')[1] for fc in anim.fcurves(target)}


# --- Tests -----------------------------------------------------------------------------------

@pytest.mark.parametrize("automatic", [True, False], ids=["auto_orient", "no_auto_orient"])
def test_mixamo_fbx_round_trip(clean_scene, tmp_path, automatic):
    target = mixamo_by_fbx(tmp_path, automatic)
    source, out = run(DRINK, target, mouth=True)
    worst = check_constraints(target, out)
    off = check_floor(source, target, out, ["mixamorig:LeftToeBase", "mixamorig:RightToeBase",
                                            "mixamorig:LeftFoot", "mixamorig:RightFoot"])
    print(f"\nmixamo fbx (automatic orientation {automatic}): worst constraint {worst * 1000:.4f} mm, "
          f"floor offset {off * 100:.2f} cm")
    assert out[4]["input"]["bone_map"]["hips"][1] == "mixamorig:Hips"


def test_mixamo_fixed_table_touch(clean_scene, tmp_path):
    target = mixamo_by_fbx(tmp_path, True)
    source, out = run(TOUCH, target, tags_json=TOUCH_TAGS)
    worst = check_constraints(target, out)
    assert any(c["type"] == "FIXED" and c["reached"] for c in out[2].constraints)
    print(f"\nmixamo table touch: worst constraint {worst * 1000:.4f} mm")


def test_unreal_rig_root_above_pelvis(clean_scene):
    target = build_rig("Unreal", UNREAL, root_bone=True, extras=True)
    source, out = run(DRINK, target, mouth=True)
    worst = check_constraints(target, out)
    off = check_floor(source, target, out, ["ball_l", "ball_r", "foot_l", "foot_r"])
    keyed = only_role_bones_keyed(target, out)
    assert not keyed & {"ik_foot_root", "ik_hand_root", "ik_hand_gun", "upperarm_twist_01_l", "upperarm_twist_01_r"}
    assert "root" in keyed and "pelvis" in keyed
    print(f"\nunreal: worst constraint {worst * 1000:.4f} mm, floor offset {off * 100:.2f} cm, {len(keyed)} bones keyed")
    source2, out2 = run(TOUCH, target, tags_json=TOUCH_TAGS)
    check_constraints(target, out2)


def test_a_pose_rolled_copy_moves_like_the_t_pose(clean_scene):
    t_rig = build_rig("TPose", MIXAMO)
    source, out_t = run(DRINK, t_rig, mouth=True)
    a_rig = build_rig("APose", MIXAMO, a_pose=True, arm_roll_deg=90.0)
    check_constraints(t_rig, out_t)
    bpy.context.scene.mimic.target = a_rig
    from mimic.blender import scene
    out_a = scene.retarget(bpy.context, use_stored=False)
    check_constraints(a_rig, out_a)
    start = bpy.context.scene.frame_start
    frames = [start + f for f in range(out_t[0].motion.num_frames)]
    names = [b.name for b in t_rig.data.bones]
    ht, tt, _ = _evaluated(t_rig, frames, names)
    ha, ta, _ = _evaluated(a_rig, frames, names)
    worst, worst_bone = 0.0, None
    for n in names:
        dt = tt[n] - ht[n]
        da = ta[n] - ha[n]
        cos = np.einsum("ij,ij->i", dt, da) / (np.linalg.norm(dt, axis=1) * np.linalg.norm(da, axis=1))
        angle = float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max())
        if angle > worst:
            worst, worst_bone = angle, n
    print(f"\nworst bone {worst_bone}")
    print(f"\nT-pose vs A-pose rolled copy: largest world bone direction difference {worst:.4f} deg")
    assert worst <= DIRECTION_TOL_DEG


def test_rigify_metarig(clean_scene):
    target = rigify_metarig()
    source, out = run(DRINK, target, mouth=True)
    worst = check_constraints(target, out)
    off = check_floor(source, target, out, ["toe.L", "toe.R", "foot.L", "foot.R"])
    data = out[4]
    assert data["input"]["bone_map"]["left_upper_arm"][1] == "upper_arm.L"
    assert data["input"]["bone_map"]["head"][1] == "spine.006"
    keyed = only_role_bones_keyed(target, out)
    assert not keyed & {"breast.L", "breast.R", "heel.02.L", "heel.02.R", "pelvis.L", "pelvis.R"}
    assert not any(k.startswith(("lip", "brow", "lid", "jaw", "nose", "cheek", "ear")) for k in keyed)
    print(f"\nrigify metarig: worst constraint {worst * 1000:.4f} mm, floor offset {off * 100:.2f} cm, "
          f"{len(keyed)} of {len(target.data.bones)} bones keyed")
    source2, out2 = run(TOUCH, target, tags_json=TOUCH_TAGS)
    check_constraints(target, out2)


def rigify_control_rig():
    meta = rigify_metarig()
    bpy.context.view_layer.objects.active = meta
    assert bpy.ops.pose.rigify_generate() == {"FINISHED"}
    rig = bpy.context.view_layer.objects.active
    assert rig is not meta and rig.type == "ARMATURE"
    bpy.data.objects.remove(meta)
    return rig


def _deforming(name):
    """The DEF- bone a Rigify original (ORG-) bone drives: what the mesh follows."""
    return "DEF-" + name[4:] if name and name.startswith("ORG-") else name


@pytest.mark.parametrize("placed", [False, True], ids=["at_origin", "moved_turned_scaled"])
def test_rigify_control_rig_keys_controls(clean_scene, placed):
    rig = rigify_control_rig()
    if placed:  # the object transform drops out
        rig.location, rig.rotation_euler, rig.scale = (1.0, -2.0, 0.0), (0.0, 0.0, math.radians(30.0)), (1.2,) * 3
    source, out = run(DRINK, rig, mouth=True)
    data = out[4]
    worst = check_constraints(rig, out, bone=_deforming)
    feet = [f"DEF-{p}.{s}" for p in ("foot", "toe") for s in "LR"]
    off = check_floor(source, rig, out, feet)
    from mimic.blender import anim
    keyed = {fc.data_path.split('"')[1] for fc in anim.fcurves(rig)}
    assert not any(n.split("-")[0] in ("DEF", "ORG", "MCH") for n in keyed), sorted(keyed)
    for control in ("torso", "hips", "chest", "neck", "head", "upper_arm_fk.L", "forearm_fk.R", "hand_fk.L",
                    "thigh_fk.R", "shin_fk.L", "foot_fk.R", "toe_fk.L", "hand_ik.L", "foot_ik.R",
                    "upper_arm_ik_target.L", "thigh_ik_target.R"):
        assert control in keyed, control
    ik_fk = {fc.data_path: fc for fc in anim.fcurves(rig) if fc.data_path.endswith('["IK_FK"]')}
    assert len(ik_fk) == 4 and all(fc.evaluate(1) == 1.0 for fc in ik_fk.values())  # FK
    assert not any(w.startswith("Rigify rig") for w in data["warnings"]), data["warnings"]
    assert data["input"]["target_preset"] == "rigify", data["input"]
    # Switching every limb to IK keeps its hand and foot where FK put them.
    clip = out[0]
    start = bpy.context.scene.frame_start
    frames = [start + f for f in range(0, clip.motion.num_frames, 25)]
    ends = [f"DEF-{p}.{s}" for p in ("hand", "foot") for s in "LR"]
    fk_heads, _, _ = _evaluated(rig, frames, ends)
    for fc in ik_fk.values():
        fc.keyframe_points[0].co.y = 0.0
        fc.update()
    ik_heads, _, _ = _evaluated(rig, frames, ends)
    drift = max(float(np.linalg.norm(ik_heads[n] - fk_heads[n], axis=1).max()) for n in ends)
    assert drift <= CONTACT_TOL_M, drift
    print(f"\nrigify control rig: worst constraint {worst * 1000:.4f} mm, floor offset {off * 100:.2f} cm, "
          f"IK/FK switch moves hands and feet {drift * 1000:.3f} mm, {len(keyed)} bones keyed")
    if placed:
        return  # 1.2 times the size, the character's hand no longer reaches the demo's table top
    for fc in ik_fk.values():
        fc.keyframe_points[0].co.y = 1.0
        fc.update()
    _, out2 = run(TOUCH, rig, tags_json=TOUCH_TAGS)
    worst2 = check_constraints(rig, out2, bone=_deforming)
    print(f"rigify control rig, table touch: worst constraint {worst2 * 1000:.4f} mm")


def add_copy_controls(obj, free_hands=True):
    """A hand-made control rig over obj's bones: a non-deforming CTRL_<bone> at each humanoid
    bone (parented like it, the hands straight to the controls' root when free_hands) that the
    bone follows through a world-space Copy Transforms."""
    from mimic.blender import bridge
    names = [b.name for b in bridge.humanoid_bones(obj)]
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    edit = obj.data.edit_bones
    for n in names:
        src = edit[n]
        ctrl = edit.new("CTRL_" + n)
        ctrl.head, ctrl.tail, ctrl.roll, ctrl.use_deform = src.head, src.tail, src.roll, False
    for n in names:
        parent = edit[n].parent
        if free_hands and n.startswith("hand_"):
            parent = edit[names[0]]
        if parent is not None:
            edit["CTRL_" + n].parent = edit["CTRL_" + parent.name]
    bpy.ops.object.mode_set(mode="OBJECT")
    for n in names:
        con = obj.pose.bones[n].constraints.new("COPY_TRANSFORMS")
        con.target, con.subtarget = obj, "CTRL_" + n
    return names


def test_copy_transforms_control_rig_keys_its_controls(clean_scene):
    target = build_rig("Controlled", UNREAL, root_bone=True)
    names = add_copy_controls(target)
    source, out = run(DRINK, target, mouth=True)
    worst = check_constraints(target, out)
    off = check_floor(source, target, out, ["ball_l", "ball_r", "foot_l", "foot_r"])
    keyed = only_role_bones_keyed(target, out)
    assert keyed and all(n.startswith("CTRL_") for n in keyed), sorted(keyed)
    assert {"CTRL_hand_l", "CTRL_pelvis", "CTRL_root"} <= keyed
    print(f"\ncopy-transforms control rig: worst constraint {worst * 1000:.4f} mm, floor offset {off * 100:.2f} cm, "
          f"{len(keyed)} of {len(names)} controls keyed")


def test_unknown_constraint_on_a_target_bone_is_refused(clean_scene):
    from mimic.blender import bridge, scene
    from mimic.core.errors import MimicError
    target = build_rig("Tracked", UNREAL, root_bone=True)
    add_copy_controls(target)
    con = target.pose.bones["lowerarm_l"].constraints.new("DAMPED_TRACK")
    con.target, con.subtarget = target, "CTRL_hand_l"
    source, _ = bridge.import_bvh(bpy.context, DRINK, name="Source")
    bpy.context.scene.mimic.source, bpy.context.scene.mimic.target = source, target
    before = set(bpy.data.actions)
    with pytest.raises(MimicError, match=r"^target 'Tracked': bone 'lowerarm_l' is driven by constraints"):
        scene.retarget(bpy.context, use_stored=False)
    assert set(bpy.data.actions) == before and target.animation_data is None

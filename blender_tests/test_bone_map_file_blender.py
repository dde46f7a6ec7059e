"""The Bone Map panel's Load / Save operators on a scene: a file loaded into the list and saved
back is the same file; a refused file changes nothing; the panel names the rigs' presets."""

import os

import bpy
import numpy as np
import pytest

from conftest import SHARED_DATA

DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")


def _scene_with_rigs(context):
    from mimic.blender import bridge
    from mimic.core.native import core
    clip = core.read_bvh(DRINK, 0.0)
    s = context.scene.mimic
    s.source = bridge.create_armature(context, "Adult", clip.skeleton)
    bones = (("root", ""), ("pelvis", "root"), ("spine_01", "pelvis"), ("spine_02", "spine_01"),
             ("spine_03", "spine_02"), ("neck_01", "spine_03"), ("head", "neck_01"), ("clavicle_l", "spine_03"),
             ("upperarm_l", "clavicle_l"), ("lowerarm_l", "upperarm_l"), ("hand_l", "lowerarm_l"),
             ("thigh_l", "pelvis"), ("calf_l", "thigh_l"), ("foot_l", "calf_l"), ("ball_l", "foot_l"))
    names = [n for n, _ in bones]
    parents = [names.index(p) if p else -1 for _, p in bones]
    offsets = np.tile([0.0, 0.0, 0.1], (len(bones), 1))
    rotations = np.tile([1.0, 0.0, 0.0, 0.0], (len(bones), 1))
    ue4 = core.Skeleton(names, parents, offsets, rotations)
    s.target = bridge.create_armature(context, "Mannequin", ue4)
    return s


def test_load_then_save_is_identical(clean_scene, tmp_path):
    from mimic.core import bone_map_file
    from mimic.ui import panels
    s = _scene_with_rigs(clean_scene)
    assert panels.preset_label(s.source) == "CMU BVH (DAZ-friendly)"
    assert panels.preset_label(s.target) == "Unreal Mannequin (UE4)"
    original = str(tmp_path / "in.json")
    bone_map_file.save(original, {"left_hand": "lHand", "neck": "neck", "hips": "hip"},
                       {"left_hand": "hand_l", "left_toes": "ball_l"})
    s.bone_map.add().role = "chest"  # replaced by the load
    assert bpy.ops.mimic.load_bone_map(filepath=original) == {"FINISHED"}
    rows = {i.role: (i.source_bone, i.target_bone) for i in s.bone_map}
    assert rows == {"hips": ("hip", ""), "left_hand": ("lHand", "hand_l"), "left_toes": ("", "ball_l"),
                    "neck": ("neck", "")}
    saved = str(tmp_path / "out.json")
    assert bpy.ops.mimic.save_bone_map(filepath=saved) == {"FINISHED"}
    assert open(saved).read() == open(original).read()


def test_refused_file_changes_nothing(clean_scene, tmp_path):
    s = _scene_with_rigs(clean_scene)
    item = s.bone_map.add()
    item.role, item.source_bone = "hips", "hip"
    bad = tmp_path / "bad.json"
    bad.write_text('{"mimic_bone_map": 1, "source": {"elbow": "lHand"}}')
    with pytest.raises(RuntimeError, match=r"bad\.json: source: unknown role 'elbow'"):
        bpy.ops.mimic.load_bone_map(filepath=str(bad))
    assert [(i.role, i.source_bone) for i in s.bone_map] == [("hips", "hip")]

"""Import BVH (Mimic): posed bones in Blender land where the native forward kinematics says."""

import os
import time

import bpy
import numpy as np
import pytest

from conftest import ASSIMP_BVH, SHARED_DATA

POSITION_TOL_M = 1e-4  # 0.1 mm, world space

CLIPS = [os.path.join(SHARED_DATA, "bvh", name) for name in (
    "cmu_14_37_drink_soda.bvh", "cmu_14_04_drink_soda_screw_cap.bvh",
    "cmu_14_30_stepstool_hand_on_chin.bvh", "cmu_131_01_start_walk_stop.bvh")] + [
    os.path.join(ASSIMP_BVH, name) for name in ("01_01.bvh", "01_03.bvh", "Boxing_Toes.bvh")]


def test_addon_registers_and_unregisters(mimic):
    assert hasattr(bpy.types, "MIMIC_PT_main")
    assert bpy.types.MIMIC_PT_main.bl_category == "Mimic"
    assert hasattr(bpy.ops.mimic, "import_bvh")
    mimic.unregister()
    assert not hasattr(bpy.types.Scene, "mimic")
    assert not hasattr(bpy.types, "MIMIC_PT_main")
    mimic.register()
    assert hasattr(bpy.types.Scene, "mimic")


@pytest.mark.parametrize("path", CLIPS, ids=os.path.basename)
def test_import_matches_native_fk_every_frame_and_joint(clean_scene, path):
    from mimic.blender import bridge
    from mimic.core.native import core
    assert os.path.exists(path), f"missing test clip {path}"
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    obj = bpy.context.scene.mimic.source
    assert obj is not None and obj.type == "ARMATURE"
    clip = core.read_bvh(path)
    expected, _ = core.forward_kinematics(clip.skeleton, clip.motion)
    assert [b.name for b in obj.pose.bones] == clip.skeleton.names
    assert bpy.context.scene.frame_end - bpy.context.scene.frame_start + 1 == clip.motion.num_frames
    got = bridge.evaluated_heads(bpy.context, obj, range(clip.motion.num_frames))
    error = np.linalg.norm(got - expected, axis=2)
    worst = np.unravel_index(np.argmax(error), error.shape)
    print(f"\n{os.path.basename(path)}: {clip.motion.num_frames} frames x {clip.skeleton.num_joints} joints, "
          f"max |Blender - native FK| = {error.max() * 1000:.4f} mm at frame {worst[0]}, "
          f"bone {clip.skeleton.names[worst[1]]}")
    assert error.max() < POSITION_TOL_M


def test_import_time_of_760_frame_clip(clean_scene):
    path = os.path.join(SHARED_DATA, "bvh", "cmu_14_04_drink_soda_screw_cap.bvh")
    start = time.perf_counter()
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    elapsed = time.perf_counter() - start
    from mimic.blender import anim
    curves = anim.fcurves(bpy.context.scene.mimic.source)
    counts = [len(fc.keyframe_points) for fc in curves]
    print(f"\nimport of 760 frames x 43 joints: {elapsed:.3f} s ({sum(counts)} keys, "
          f"{counts.count(1)} of {len(counts)} curves constant)")
    # Every rotation component and the root's location. Keys where linear interpolation needs
    # them (bridge.KEY_TOLERANCE), one for a component that never changes; moving curves span
    # the clip. The pose itself is checked every frame, against the file, above.
    assert len(counts) == 43 * 4 + 3
    for fc in curves:
        if len(fc.keyframe_points) > 1:
            assert tuple(fc.range()) == (1.0, 760.0)
    assert counts.count(1) > 0 and sum(counts) < 760 * len(counts) / 2


def test_bad_file_reports_line_and_adds_nothing(clean_scene, tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Qrotation\n")
    before = (len(bpy.data.objects), len(bpy.data.armatures), len(bpy.data.actions))
    with pytest.raises(RuntimeError, match=r"broken\.bvh:line 5: unknown channel 'Qrotation'"):
        bpy.ops.mimic.import_bvh(filepath=str(bad))
    assert (len(bpy.data.objects), len(bpy.data.armatures), len(bpy.data.actions)) == before
    with pytest.raises(RuntimeError, match="cannot open"):
        bpy.ops.mimic.import_bvh(filepath=str(tmp_path / "missing.bvh"))


def test_unit_override_scales_the_rig(clean_scene):
    path = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
    assert bpy.ops.mimic.import_bvh(filepath=path, unit_scale=0.02) == {"FINISHED"}
    obj = bpy.context.scene.mimic.source
    assert obj["mimic_bvh_units"] == "override"
    heads = np.array([b.head_local for b in obj.data.bones])
    assert 2.5 < heads[:, 2].max() - heads[:, 2].min() < 3.5  # 152 cm body at 2 cm per unit


def test_undo_support_declared():
    assert "UNDO" in bpy.types.MIMIC_OT_import_bvh.bl_options


def test_tag_buttons_write_the_spec_properties(clean_scene):
    from mimic.blender import bridge
    mug = bpy.data.objects.new("Mug", None)
    table = bpy.data.objects.new("Table", None)
    for o in (mug, table):
        bpy.context.collection.objects.link(o)
        o.select_set(True)
    bpy.context.view_layer.objects.active = mug
    assert bpy.ops.mimic.tag_selected(tag_type="MOBILE") == {"FINISHED"}
    assert mug["mimic_tag"] == "MOBILE" and mug["mimic_status"] == "FREE"
    table.select_set(True)
    mug.select_set(False)
    assert bpy.ops.mimic.tag_selected(tag_type="FIXED") == {"FINISHED"}
    specs = {t.name: t for t in bridge.scene_tags(bpy.context, None)}
    assert specs["Table"].type == "FIXED" and specs["Mug"].type == "MOBILE"
    table["mimic_tag"] = "FURNITURE"
    from mimic.core.errors import MimicError
    with pytest.raises(MimicError, match="object 'Table': mimic_tag 'FURNITURE' is not SELF, FIXED or MOBILE"):
        bridge.scene_tags(bpy.context, None)
    assert bpy.ops.mimic.tag_selected(tag_type="NONE") == {"FINISHED"}
    assert "mimic_tag" not in table.keys()

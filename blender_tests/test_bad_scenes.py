"""Scenes that are legal in Blender but awkward for Mimic, through the real operators: what a
user gets for zero-length or missing bones, a one-frame range, a sensor that never moves,
armature objects that are rotated, scaled or parented, and a scene fps that is not the clip's.
Every failure reports one line naming the armature or bone, and changes nothing."""

import json
import math
import os

import bpy
import numpy as np
import pytest

from conftest import REPO, SHARED_DATA
from test_bad_input_blender import assert_unchanged, record, snapshot

DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
CORPUS = os.path.join(REPO, "tests", "bad_input")
CONTACT_TOL_M = 1e-3  # docs/spec.md §7


def _error(op):
    with pytest.raises(RuntimeError) as info:
        op()
    text = str(info.value).strip()
    record("scene", os.environ.get("PYTEST_CURRENT_TEST", "").split("::")[-1].split(" ")[0], result="CANCELLED",
           message=text)
    assert text.startswith("Error: ") and "\n" not in text, text
    return text[len("Error: "):]


def _finished(message):
    record("scene", os.environ.get("PYTEST_CURRENT_TEST", "").split("::")[-1].split(" ")[0], result="FINISHED",
           message=message)


def _drink_scene():
    """The CMU drink clip as the source with a SELF mouth site, and a nine-year-old target."""
    from mimic.blender import bridge, tag_objects
    from mimic.core import pipeline, tags
    assert bpy.ops.mimic.import_bvh(filepath=DRINK) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    mouth = tags.TagSpec(name="mouth", type="SELF", bone="head", offset=(0.0, -0.10, 0.01), epsilon=0.15)
    tag_objects.add_tag_objects(bpy.context, [mouth], adult)
    clip = pipeline.Clip(*bridge.read_source(bpy.context, adult)[:2])
    child = bridge.create_armature(bpy.context, "Child", pipeline.make_target(clip, age=9)[0])
    bpy.context.scene.mimic.source = adult
    bpy.context.scene.mimic.target = child
    return adult, child


@pytest.fixture
def drink(clean_scene):
    return _drink_scene()


def _run_and_report():
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    return json.loads(bpy.context.scene.mimic.last_report)


def test_zero_length_target_bone_is_named(drink):
    """A zero-length hand: Blender 4.x deletes a bone whose tail meets its head when edit mode
    ends, so it becomes a missing hand (refused, naming the target and the roles it lacks);
    5.x keeps it about 2e-6 long (refused, naming the bone)."""
    adult, child = drink
    bpy.context.view_layer.objects.active = child
    bpy.ops.object.mode_set(mode="EDIT")
    hand = child.data.edit_bones["lHand"]
    hand.tail = hand.head
    bpy.ops.object.mode_set(mode="OBJECT")
    before = snapshot()
    message = _error(bpy.ops.mimic.abstract_retarget)
    if "lHand" in child.data.bones:
        assert child.data.bones["lHand"].length < 1e-5
        assert message == "bone 'lHand' of 'Child' has zero length", message
    else:
        assert message.startswith("target 'Child' armature: cannot find bones for ") and "left_hand" in message, message
    assert_unchanged(before, snapshot())


def test_bone_map_naming_a_missing_bone_is_named(drink):
    adult, child = drink
    s = bpy.context.scene.mimic
    item = s.bone_map.add()
    item.role, item.target_bone = "left_hand", "NoSuchHand"
    before = snapshot()
    message = _error(bpy.ops.mimic.abstract_retarget)
    assert message == ("target 'Child' armature: bone map override for 'left_hand' names joint 'NoSuchHand', "
                       "which the skeleton does not have"), message
    assert_unchanged(before, snapshot())


def test_zero_rotation_quaternion_in_the_source_action_is_named(drink):
    """An all-zero rotation key (hand-edited curves) cannot be a rotation: refused, naming the
    bone, the armature and the action; nothing is changed."""
    from mimic.blender import anim
    adult, child = drink
    action = adult.animation_data.action
    path = f'pose.bones["{adult.pose.bones[5].name}"].rotation_quaternion'
    for index in range(4):
        fc = anim.fcurves(adult).find(path, index=index)
        fc.keyframe_points.insert(10 + bpy.context.scene.frame_start, 0.0)
    before = snapshot()
    assert _error(bpy.ops.mimic.abstract_retarget) == (
        f"bone '{adult.pose.bones[5].name}' of '{adult.name}' has a zero rotation quaternion in action '{action.name}'")
    assert_unchanged(before, snapshot())


def test_one_frame_range_is_refused_naming_the_clip(drink):
    """The source's range is its action's (a manual frame range when the action has one), not
    the scene's."""
    action = drink[0].animation_data.action
    action.use_frame_range = True
    action.frame_start = action.frame_end = bpy.context.scene.frame_start
    before = snapshot()
    assert _error(bpy.ops.mimic.abstract_retarget) == (
        "cmu_14_37_drink_soda: the clip has 1 frame; Mimic needs at least 2")
    assert_unchanged(before, snapshot())


def test_sensor_that_never_moves_gives_a_clean_empty_result(clean_scene):
    """No speed extrema, so no constraints: the run succeeds, bakes the mapped pose, no warning
    is needed (nothing was refused or approximated)."""
    from mimic.blender import bridge
    from mimic.core import pipeline
    assert bpy.ops.mimic.import_bvh(filepath=os.path.join(CORPUS, "still.bvh")) == {"FINISHED"}
    still = bpy.context.scene.mimic.source
    table = bpy.data.objects.new("table_top", None)
    bpy.context.collection.objects.link(table)
    table["mimic_tag"] = "FIXED"
    table.location = (-0.55, -0.3, 1.15)
    clip = pipeline.Clip(*bridge.read_source(bpy.context, still)[:2])
    child = bridge.create_armature(bpy.context, "Child", pipeline.make_target(clip, age=9)[0])
    bpy.context.scene.mimic.source, bpy.context.scene.mimic.target = still, child
    report = _run_and_report()
    assert report["constraints"] == [] and report["gaze"] == []
    assert child.animation_data.action.name == "still.mimic"
    assert len(bpy.context.scene.mimic.constraints) == 0
    _finished("0 constraints, 0 gaze, action still.mimic baked, no warning")


def _world_contact_error(report):
    kept = [c for c in report["constraints"] if c["error_after"] is not None]
    assert kept, report["constraints"]
    return max(c["error_after"] for c in kept), [(c["frame"], c["sensor"], c["tag"]) for c in kept]


def test_rotated_moved_scaled_and_parented_armatures_work_in_world_space(drink):
    """Reference run at the origin, then the source turned 90 degrees, moved and scaled 1.1x, the
    target scaled 1.25x and parented to a turned, moved Empty: the same constraints are found and
    the baked contact error (measured on Blender's evaluated world pose) stays under 1 mm."""
    adult, child = drink
    reference_error, reference = _world_contact_error(_run_and_report())
    adult.rotation_euler = (0.0, 0.0, math.radians(90))
    adult.location = (2.0, -1.0, 0.3)
    adult.scale = (1.1, 1.1, 1.1)
    rig = bpy.data.objects.new("Rig", None)
    bpy.context.collection.objects.link(rig)
    rig.location = (-1.0, 3.0, 0.5)
    rig.rotation_euler = (0.0, 0.0, math.radians(-40))
    child.parent = rig
    child.scale = (1.25, 1.25, 1.25)
    bpy.context.view_layer.update()
    error, found = _world_contact_error(_run_and_report())
    print(f"\ncontact error at the origin {reference_error * 1000:.3f} mm; turned, moved, scaled, parented "
          f"{error * 1000:.3f} mm; constraints {found}")
    assert found == reference
    assert error < CONTACT_TOL_M
    # The child's baked hand is where the report says, in world space.
    c = next(c for c in json.loads(bpy.context.scene.mimic.last_report)["constraints"] if c["error_after"] is not None)
    bpy.context.scene.frame_set(c["frame"] + bpy.context.scene.frame_start)
    hand = child.matrix_world @ child.pose.bones["lHand"].head
    assert np.linalg.norm(np.array(hand) - np.array(c["location"])) < CONTACT_TOL_M
    _finished(f"same constraints {found}; baked contact error {error * 1000:.4f} mm "
              f"(at the origin {reference_error * 1000:.4f} mm)")


def test_non_uniform_scale_is_refused_naming_the_armature(drink):
    adult, child = drink
    child.scale = (1.0, 1.4, 1.0)
    bpy.context.view_layer.update()
    before = snapshot()
    message = _error(bpy.ops.mimic.abstract_retarget)
    assert message.startswith("armature 'Child' has non-uniform scale"), message
    assert_unchanged(before, snapshot())


def test_scene_fps_other_than_the_clips_keeps_the_clip_timing(drink):
    """Imported at 120 fps, then the scene is set to 30 fps: the keys are still the capture's
    frames, so Mimic times the clip at 120 fps (same constraints as at 120), and says so."""
    reference_error, reference = _world_contact_error(_run_and_report())
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 30, 1.0
    report = _run_and_report()
    error, found = _world_contact_error(report)
    print(f"\nscene at 30 fps: constraints {found} (at 120 fps: {reference}); warnings {report['warnings'][:1]}")
    assert found == reference and error < CONTACT_TOL_M
    assert report["input"]["fps"] == 120
    _finished(f"constraints {found} as at 120 fps, error {error * 1000:.4f} mm; fps in report "
              f"{report['input']['fps']:g}; warning: {report['warnings'][0]}")
    assert report["warnings"][0] == ("armature 'cmu_14_37_drink_soda': the scene runs at 30 fps, the clip was "
                                     "captured at 120 fps; Mimic times it at 120 fps (frames stay one to one)")

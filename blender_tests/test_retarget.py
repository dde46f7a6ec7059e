"""Abstract & Retarget through the real operators on the CMU drink clip: adult -> nine-year-old.

Tag placement (no dataset records where the bottle was): a SELF "mouth" Empty parented to the
adult's head bone, 10 cm in front of the head joint and 1 cm up at the rest pose.
"""

import json
import os

import bpy
import numpy as np
import pytest

from conftest import SHARED_DATA

DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
CONTACT_TOL_M = 1e-3  # docs/spec.md §7: constraint error <= 1 mm where reachable


def _keys(obj):
    from mimic.blender import anim
    out = {}
    for fc in anim.fcurves(obj):
        co = np.empty(2 * len(fc.keyframe_points))
        fc.keyframe_points.foreach_get("co", co)
        out[(fc.data_path, fc.array_index)] = co
    return out


@pytest.fixture
def drink_scene(clean_scene):
    from mimic.blender import bridge, tag_objects
    from mimic.core import pipeline, tags
    assert bpy.ops.mimic.import_bvh(filepath=DRINK) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    mouth = tags.TagSpec(name="mouth", type="SELF", bone="head", offset=(0.0, -0.10, 0.01), epsilon=0.15)
    tag_objects.add_tag_objects(bpy.context, [mouth], adult)
    clip = pipeline.Clip(*bridge.read_source(bpy.context, adult)[:2])
    child_skeleton, info = pipeline.make_target(clip, age=9)
    child = bridge.create_armature(bpy.context, "Child", child_skeleton)
    bpy.context.scene.mimic.target = child
    bpy.context.scene.mimic.source = adult
    return adult, child


def _child_hand_and_goal(adult, child, frame, constraint_id):
    """Blender-evaluated child's left hand at a clip frame, and where it must be: the detected
    constraint location (the adult's hand relative to its head, paper §4) carried to the
    child's head by core.map_offset, on the child's pose as Blender evaluates it."""
    from mimic.blender import bridge, scene as mimic_scene
    from mimic.core import pipeline
    from mimic.core.native import core
    src, _ = bridge.skeleton_from_armature(adult)
    tgt, _ = bridge.skeleton_from_armature(child)
    clip = mimic_scene.source_clip(bpy.context, adult)
    abstraction = pipeline.abstract(clip, bridge.scene_tags(bpy.context, adult), pipeline.Settings())
    c = next(c for c in abstraction.constraints if c["id"] == constraint_id)
    assert c["bone"] == "head"
    offset_tgt = core.map_offset(src, tgt, "head", np.asarray(c["location"]))
    scene = bpy.context.scene
    scene.frame_set(frame + scene.frame_start)
    child_head = np.array(child.matrix_world) @ np.array(child.pose.bones["head"].matrix)
    child_head[:3, :3] /= np.linalg.norm(child_head[:3, :3], axis=0)  # offsets are metres: a rigid frame
    goal = (child_head @ np.append(offset_tgt, 1.0))[:3]
    hand = np.array(child.matrix_world) @ np.append(np.array(child.pose.bones["lHand"].head), 1.0)
    return hand[:3], goal


def test_abstract_finds_the_drink_and_retarget_bakes_it(drink_scene):
    adult, child = drink_scene
    before = _keys(adult)
    assert bpy.ops.mimic.abstract() == {"FINISHED"}
    s = bpy.context.scene.mimic
    assert [(c.sensor, c.tag, c.type) for c in s.constraints] == [("lHand", "mouth", "SELF")]
    c = s.constraints[0]
    assert c.hold_start < c.frame <= c.hold_end
    assert any(m.name.startswith("mimic 0 lHand>mouth") for m in bpy.context.scene.timeline_markers)
    assert bpy.ops.mimic.retarget() == {"FINISHED"}
    action = child.animation_data.action
    assert action.name == f"{adult.animation_data.action.name}.mimic"
    worst = 0.0
    for frame in range(c.hold_start, c.hold_end + 1, 4):
        hand, mouth = _child_hand_and_goal(adult, child, frame, c.cid)
        worst = max(worst, np.linalg.norm(hand - mouth))
    hand, mouth = _child_hand_and_goal(adult, child, c.frame, c.cid)
    print(f"\nchild's hand to its mouth in Blender: {np.linalg.norm(hand - mouth) * 1000:.3f} mm at frame {c.frame}, "
          f"worst over hold {c.hold_start}-{c.hold_end}: {worst * 1000:.3f} mm; "
          f"naive copy {c.error_before * 1000:.1f} mm")
    assert np.linalg.norm(hand - mouth) < CONTACT_TOL_M
    assert worst < CONTACT_TOL_M
    assert c.error_before > 0.01
    # the source is untouched
    after = _keys(adult)
    assert before.keys() == after.keys()
    assert all(np.array_equal(before[k], after[k]) for k in before)


def test_rerun_replaces_and_edits_are_used(drink_scene):
    adult, child = drink_scene
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    counts = (len(bpy.data.actions), len(bpy.data.objects))
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    assert (len(bpy.data.actions), len(bpy.data.objects)) == counts
    s = bpy.context.scene.mimic
    frame = s.constraints[0].frame
    s.constraints[0].enabled = False
    assert bpy.ops.mimic.retarget() == {"FINISHED"}
    hand, mouth = _child_hand_and_goal(adult, child, frame, s.constraints[0].cid)
    assert np.linalg.norm(hand - mouth) > 0.01  # without the constraint: the naive miss
    assert s.constraints[0].enabled is False


def test_undo_restores_the_scene(drink_scene):
    adult, child = drink_scene
    bpy.ops.ed.undo_push(message="before Mimic")
    names = sorted(a.name for a in bpy.data.actions)
    assert "UNDO" in bpy.types.MIMIC_OT_abstract_retarget.bl_options
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    # Headless, bpy.ops does not push the step the UI pushes after an UNDO operator: push it here.
    bpy.ops.ed.undo_push(message="Abstract & Retarget")
    assert sorted(a.name for a in bpy.data.actions) != names
    bpy.ops.ed.undo()
    assert sorted(a.name for a in bpy.data.actions) == names


def test_bad_input_reports_and_changes_nothing(drink_scene):
    adult, child = drink_scene
    bpy.data.objects["mouth"]["mimic_tag"] = "MOUTH"
    actions = sorted(a.name for a in bpy.data.actions)
    with pytest.raises(RuntimeError, match="object 'mouth': mimic_tag 'MOUTH' is not SELF, FIXED or MOBILE"):
        bpy.ops.mimic.abstract_retarget()
    assert sorted(a.name for a in bpy.data.actions) == actions
    bpy.data.objects["mouth"]["mimic_tag"] = "SELF"
    bpy.data.objects["mouth"]["mimic_epsilon"] = -1.0
    with pytest.raises(RuntimeError, match="object 'mouth': mimic_epsilon must be positive"):
        bpy.ops.mimic.abstract()
    bpy.data.objects["mouth"]["mimic_epsilon"] = 0.15
    bpy.data.objects["mouth"]["mimic_figure"] = "Nowhere"
    with pytest.raises(RuntimeError, match="mimic_figure 'Nowhere' is not an object"):
        bpy.ops.mimic.abstract()
    del bpy.data.objects["mouth"]["mimic_figure"]
    bpy.data.objects["mouth"].parent = None
    with pytest.raises(RuntimeError, match="a SELF site must be parented to a bone of the source"):
        bpy.ops.mimic.abstract()
    bpy.context.scene.mimic.target = adult
    assert not bpy.ops.mimic.retarget.poll()


def test_mouth_helper_finds_the_drink(clean_scene):
    assert bpy.ops.mimic.import_bvh(filepath=DRINK) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    assert bpy.ops.mimic.add_mouth() == {"FINISHED"}
    mouth = bpy.data.objects["mouth"]
    assert mouth.parent == adult and mouth.parent_bone == "head" and mouth["mimic_tag"] == "SELF"
    bpy.context.scene.frame_set(1)
    head = np.array(adult.matrix_world) @ np.array(adult.pose.bones["head"].matrix)
    local = np.linalg.inv(head) @ np.append(np.array(mouth.matrix_world.translation), 1.0)
    assert 0.03 < np.linalg.norm(local[:3]) < 0.2  # on the face, not across the room
    assert bpy.ops.mimic.add_mouth() == {"FINISHED"}  # again: replaced, not duplicated
    assert len([o for o in bpy.data.objects if o.name.startswith("mouth")]) == 1
    assert bpy.ops.mimic.abstract() == {"FINISHED"}
    found = [(c.sensor, c.tag) for c in bpy.context.scene.mimic.constraints]
    print(f"\nmouth helper site: {found}")
    assert found == [("lHand", "mouth")]



@pytest.mark.parametrize("transform", ["move", "turn", "scale", "all"])
def test_moved_rotated_scaled_target_still_meets_the_constraint(drink_scene, transform):
    """The bake writes pose values straight into the target's own space: the object's transform
    must not move the contact."""
    from mathutils import Matrix
    adult, child = drink_scene
    parts = {"move": Matrix.Translation((2.0, -0.5, 0.0)), "turn": Matrix.Rotation(np.radians(40.0), 4, "Z"),
             "scale": Matrix.Scale(1.3, 4)}
    parts["all"] = parts["move"] @ parts["turn"] @ parts["scale"]
    child.matrix_world = parts[transform]
    bpy.context.view_layer.update()
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    c = bpy.context.scene.mimic.constraints[0]
    worst = max(np.linalg.norm(np.subtract(*_child_hand_and_goal(adult, child, f, c.cid)))
                for f in range(c.hold_start, c.hold_end + 1, 8))
    native = json.loads(bpy.context.scene.mimic.last_report)["constraints"][0]["error_after_native"]
    print(f"\n{transform}: worst hand-to-mouth over the hold {worst * 1000:.4f} mm; report {c.error_after * 1000:.4f} mm "
          f"(core's FK {native * 1000:.4f} mm)")
    assert worst < CONTACT_TOL_M


WALK = os.path.join(SHARED_DATA, "bvh", "cmu_131_01_start_walk_stop.bvh")


def test_plant_feet_switch_changes_only_the_legs(clean_scene):
    from mimic.blender import anim, bridge
    from mimic.core import pipeline
    assert bpy.ops.mimic.import_bvh(filepath=WALK) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    clip = pipeline.Clip(*bridge.read_source(bpy.context, adult)[:2])
    child_skeleton, _ = pipeline.make_target(clip, age=9)
    child = bridge.create_armature(bpy.context, "Child", child_skeleton)
    s = bpy.context.scene.mimic
    s.target, s.source = child, adult
    assert s.plant_feet and s.clearance  # on by default
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    scene = bpy.context.scene
    frames = np.arange(scene.frame_start, scene.frame_end + 1, dtype=np.float64)

    def sampled(obj):  # every curve at every frame (keys are kept only where needed)
        return {(fc.data_path, fc.array_index): bridge.curve_samples(fc, frames) for fc in anim.fcurves(obj)}
    planted = sampled(child)
    s.plant_feet = False
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    free = sampled(child)
    assert planted.keys() == free.keys()

    def differs(bone):
        return max(float(np.max(np.abs(planted[k] - free[k]))) for k in planted if f'"{bone}"' in k[0])
    legs = max(differs(b) for b in ("LeftHip", "LeftKnee", "RightHip", "RightKnee"))
    arms = max(differs(b) for b in ("LeftShoulder", "LeftElbow", "RightShoulder", "RightElbow"))
    print(f"\nplant feet on vs off: legs differ by up to {legs:.3f}, arms by {arms:.2e} (rotation keys)")
    assert legs > 1e-2
    assert arms < 1e-6

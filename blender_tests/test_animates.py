"""What Blender shows moves: after Import BVH and after Abstract & Retarget, the armatures' bones
(and the carried mug's copy) move between frames as Blender's own evaluation places them.

On Blender 4.4+ an action assigned without its slot does not animate while every curve and
report still says it is right; these tests read nothing but the depsgraph."""

import os

import bpy
import numpy as np

from conftest import REPO, SHARED_DATA

DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
MOVES_M = 0.01  # a hand moves more than this between the frames compared


def evaluated_heads(obj, frame):
    """World heads of every pose bone at a scene frame, from the evaluated object."""
    bpy.context.scene.frame_set(frame)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    world = np.array(evaluated.matrix_world)
    heads = np.array([tuple(pb.head) for pb in evaluated.pose.bones])
    return heads @ world[:3, :3].T + world[:3, 3]


def evaluated_location(obj, frame):
    bpy.context.scene.frame_set(frame)
    return np.array(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).matrix_world.translation)


def make_child(adult):
    from mimic.blender import bridge
    from mimic.core import pipeline
    clip = pipeline.Clip(*bridge.read_source(bpy.context, adult)[:2])
    child = bridge.create_armature(bpy.context, "Child", pipeline.make_target(clip, age=9)[0])
    bpy.context.scene.mimic.source = adult
    bpy.context.scene.mimic.target = child
    return child


def largest_motion(obj, first, last):
    return float(np.linalg.norm(evaluated_heads(obj, last) - evaluated_heads(obj, first), axis=1).max())


def test_imported_and_retargeted_armatures_move_as_blender_evaluates_them(clean_scene):
    from mimic.blender import tag_objects
    from mimic.core import tags
    assert bpy.ops.mimic.import_bvh(filepath=DRINK) == {"FINISHED"}
    scene = bpy.context.scene
    adult = scene.mimic.source
    first, last = scene.frame_start, scene.frame_start + 200
    assert largest_motion(adult, first, last) > MOVES_M, "the imported armature does not move"
    tag_objects.add_tag_objects(bpy.context, tags.load_json(os.path.join(REPO, "assets", "demo_tags.json")), adult)
    child = make_child(adult)
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    assert largest_motion(child, first, last) > MOVES_M, "the retargeted target does not move"
    assert largest_motion(adult, first, last) > MOVES_M, "the source stopped moving after the retarget"


def test_carried_copies_move_and_follow_again_on_a_rerun(clean_scene):
    """The mug copy carried by the child moves while carried, on the first run and on a re-run
    (a re-run replaces the copies' actions)."""
    from mimic.blender import tag_objects
    from mimic.core import tags
    path = os.path.join(REPO, "assets", "adult_drink_from_mug.bvh")
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    scene = bpy.context.scene
    adult = scene.mimic.source
    tag_objects.add_tag_objects(bpy.context, tags.load_json(os.path.join(REPO, "assets", "demo_tags.json")), adult)
    make_child(adult)
    for run in range(2):
        assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
        copies = [o for o in bpy.data.collections["Mimic Result"].objects if o.name.endswith(".mimic")]
        assert copies, "no carried copy"
        for copy in copies:
            track = np.array([evaluated_location(copy, f) for f in range(scene.frame_start, scene.frame_end + 1, 10)])
            assert np.ptp(track, axis=0).max() > MOVES_M, f"run {run + 1}: '{copy.name}' does not move"


def test_demo_constraints_hold_as_blender_evaluates_the_baked_action(clean_scene):
    """The demo's drink clip onto the nine-year-old: every kept constraint within 0.01 mm at its
    frame and both ends of its hold, the effector's head and the goal read from Blender's
    evaluated pose of the baked action (not from its curves)."""
    from mimic.core import rig_geometry, tags
    from mimic.blender import tag_objects
    from mimic.blender import scene as mimic_scene
    path = os.path.join(REPO, "assets", "adult_drink_from_mug.bvh")
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    scene = bpy.context.scene
    adult = scene.mimic.source
    tag_objects.add_tag_objects(bpy.context, tags.load_json(os.path.join(REPO, "assets", "demo_tags.json")), adult)
    child = make_child(adult)
    _, _, retargeting, _, _ = mimic_scene.retarget(bpy.context, use_stored=False)
    kept = [c for c in retargeting.constraints if c["error_after"] is not None]
    assert len(kept) == 3, retargeting.constraints
    worst = 0.0
    for c in kept:
        for f in {c["frame"], *c["hold"]}:
            scene.frame_set(f + scene.frame_start)
            evaluated = child.evaluated_get(bpy.context.evaluated_depsgraph_get())
            world = np.array(evaluated.matrix_world)

            def pose(bone):
                m = world @ np.array(evaluated.pose.bones[bone].matrix)
                return m[:3, 3], rig_geometry.matrices_to_quaternions(rig_geometry.unscaled(m)[None, :3, :3])[0]
            hand, _ = pose(c["effector"])
            if c["relative_to"] is not None:
                head, rotation = pose(c["relative_to"])
                goal = head + rig_geometry.rotate(rotation, c["offset"])
            else:
                goal = np.asarray(c["goal_location"])
            worst = max(worst, float(np.linalg.norm(hand - goal)))
    print(f"\ndemo drink onto the child: worst constraint error {worst * 1000:.5f} mm (Blender's evaluation)")
    assert worst < 1e-5


def test_a_source_action_without_its_slot_is_refused_naming_it(clean_scene):
    """On Blender 4.4+ an action assigned without a slot does not animate: reading its curves
    would retarget a motion Blender does not show. Refused, naming the armature and the action."""
    from mimic.blender import anim
    assert bpy.ops.mimic.import_bvh(filepath=DRINK) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    if not anim.SLOTTED:
        import pytest
        pytest.skip("before 4.4 an action has no slots")
    action = adult.animation_data.action
    adult.animation_data.action_slot = None
    assert largest_motion(adult, 1, 200) == 0.0  # Blender shows it still
    bpy.ops.object.select_all(action="DESELECT")
    message = None
    try:
        from mimic.blender import bridge
        bridge.read_source(bpy.context, adult)
    except Exception as err:  # MimicError
        message = str(err)
    assert message is not None and message.startswith(
        f"armature '{adult.name}' has action '{action.name}' assigned without a slot"), message


def _key_data(fc):
    points = fc.keyframe_points
    out = []
    for prop, size, dtype in (("co", 2, np.float32), ("handle_left", 2, np.float32), ("handle_right", 2, np.float32),
                              ("interpolation", 1, np.int32), ("handle_left_type", 1, np.int32),
                              ("handle_right_type", 1, np.int32)):
        values = np.empty(len(points) * size, dtype=dtype)
        points.foreach_get(prop, values)
        out.append(values)
    return out


def test_written_keys_are_those_fcurve_update_makes(clean_scene):
    """bridge writes keys without FCurve.update()'s merge of duplicate keys: update() run on every
    written curve (of the import, the bake and a carried copy) must change no key and no handle."""
    from mimic.blender import anim, tag_objects
    from mimic.core import tags
    path = os.path.join(REPO, "assets", "adult_drink_from_mug.bvh")
    assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    tag_objects.add_tag_objects(bpy.context, tags.load_json(os.path.join(REPO, "assets", "demo_tags.json")), adult)
    child = make_child(adult)
    assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
    copies = [o for o in bpy.data.objects if o.name.endswith(".mimic") and o.animation_data]
    curves = [fc for obj in [adult, child] + copies for fc in anim.fcurves(obj)]
    assert copies and len(curves) > 100
    assert any(len(fc.keyframe_points) == 1 for fc in curves), "no one-key curve (update() sets its handles)"
    for fc in curves:
        written = _key_data(fc)
        fc.update()
        for before, after in zip(written, _key_data(fc)):
            assert np.array_equal(before, after), f"{fc.data_path}[{fc.array_index}]: update() changed the keys"

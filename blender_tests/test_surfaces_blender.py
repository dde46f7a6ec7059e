"""Contacts with a tagged figure's surface, measured as Blender evaluates the result: the
generated scenes of tests/fixtures/surface_scenes.py (a palm on a table 0.5 m or more from its site, on
a wall, on a ladder's rail, a foot on a step; in each a stop beyond epsilon and a fast pass
within it), test seeds only, imported as BVH with their tags as scene objects, retargeted onto a
nine-year-old and onto a rig 15 % taller. Found against the generator's truth (precision and
recall >= 0.95); each found contact within 1 mm of its location at its frame and both ends of
its hold (the effector's head from the depsgraph), the location on the figure's surface at the
source's distance from it, or, where the target cannot reach that point, reported as moved."""


import bpy
import numpy as np
import pytest


def _scenes():
    """tests/fixtures/surface_scenes.py, on the add-on's own core module (one load of the .so)."""
    from fixtures import surface_scenes
    return surface_scenes

KEPT_M = 1e-3
ON_SURFACE_M = 0.005


def _evaluated_head(obj, bone, frame):
    scene = bpy.context.scene
    scene.frame_set(frame + scene.frame_start)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    m = np.array(evaluated.matrix_world) @ np.array(evaluated.pose.bones[bone].matrix)
    return m[:3, 3]


def _run(ss, kind, seed, tmp_path, target):
    from mimic.blender import bridge, tag_objects
    from mimic.core import pipeline, tags
    from mimic.blender import scene as mimic_scene
    data = ss.make_scene(kind, seed)
    paths = ss.write_scene(data, str(tmp_path))
    assert bpy.ops.mimic.import_bvh(filepath=paths["bvh"]) == {"FINISHED"}
    scene = bpy.context.scene
    adult = scene.mimic.source
    tag_objects.add_tag_objects(bpy.context, tags.load_json(paths["tags"], {b.name for b in adult.data.bones}), adult)
    clip = pipeline.Clip(*bridge.read_source(bpy.context, adult)[:2])
    if target == "child":
        skeleton = pipeline.make_target(clip, age=9)[0]
    else:
        stature = pipeline.call(pipeline.core.estimate_stature, clip.skeleton, None)
        skeleton = pipeline.make_target(clip, stature=1.15 * stature)[0]
    rig = bridge.create_armature(bpy.context, "Target", skeleton)
    scene.mimic.target = rig
    scene.mimic.sensors = ",".join(ss.SENSORS)
    scene.mimic.find_gaze = False
    _, _, retargeting, _, _ = mimic_scene.retarget(bpy.context, use_stored=False)
    return data, rig, retargeting


@pytest.mark.parametrize("target", ["child", "taller"])
def test_surface_contacts_found_and_kept_as_blender_evaluates_them(clean_scene, tmp_path, target):
    ss = _scenes()
    tp = fp = fn = 0
    worst, moved = 0.0, []
    for kind in ss.KINDS:
        for seed in ss.TEST_SEEDS:
            for obj in list(bpy.data.objects):
                bpy.data.objects.remove(obj)
            data, rig, retargeting = _run(ss, kind, seed, tmp_path / f"{kind}_{seed}", target)
            t, f, n, matches = ss.score(retargeting.constraints, data["truth"])
            tp, fp, fn = tp + t, fp + f, fn + n
            for truth, c in matches:
                assert c["on_surface"], c
                goal = np.asarray(c["goal_location"])
                for frame in {c["frame"], *c["hold"]}:
                    err = float(np.linalg.norm(_evaluated_head(rig, c["effector"], frame) - goal))
                    worst = max(worst, err)
                    assert err < KEPT_M, f"{kind} seed {seed}: {c['sensor']} on {c['tag']} at frame {frame}: {err * 1000:.3f} mm"
                fig = next(x for x in ss._figures(kind) if x[0] == c["tag"])
                center = ss.ma.to_blender(fig[1])
                half = np.abs(ss.ma.to_blender(fig[2]))
                _, gap = ss.nearest_on_box(center, half, goal)
                # On the surface at the source's gap from it: at the source's point, or, out of
                # reach, moved along the surface by what the report says.
                assert abs(gap - truth["standoff"]) < ON_SURFACE_M, (kind, seed, gap, truth["standoff"])
                shift = c.get("surface_moved_m") or 0.0
                assert abs(np.linalg.norm(goal - np.asarray(c["location_ws"])) - shift) < 1e-6, (kind, seed, shift)
                if shift > 0.0:
                    moved.append((kind, seed, round(shift, 4)))
                    assert any("moved" in w and "nearest point of the surface" in w for w in retargeting.warnings)
    precision, recall = tp / max(tp + fp, 1), tp / max(tp + fn, 1)
    print(f"\nsurface contacts onto the {target}: precision {precision:.3f} recall {recall:.3f} ({tp} found, {fp} false, "
          f"{fn} missed); worst error {worst * 1000:.4f} mm (Blender's evaluation); moved on the surface: {moved}")
    assert precision >= ss.MIN_PRECISION and recall >= ss.MIN_RECALL

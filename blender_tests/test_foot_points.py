"""All of the foot on the floor as Blender evaluates it (issue 26, item 1): a generated walk with
its toes bending (tests/fixtures/gait_clips.py, seed 106, which only this test reads) at 30 and 120 fps
onto a Mixamo character through an FBX round trip (test_production_rigs.mixamo_by_fbx:
mixamorig: names, ToeBase + Toe_End, scale 0.01, 90 degrees about X).

Foot points from the depsgraph (frame_set, the evaluated pose bones), in world space, on both
rigs alike: the heel (the foot's head dropped in the rest pose to the sole, the lowest rest
point of the three), the ball (the toe bone's head dropped likewise) and the tip (the toe
bone's tail: Toe_End's head on the Mixamo rig, the bone Mixamo puts at the toe's end, whose own
tail FBX does not carry: Blender's importer makes it up); each carried rigidly by its bone. Each point's height is
measured above its rig's floor (the report's source and target floors: world z, the lowest
sole point over the clip) minus its own rest height above the sole. Per point: never below the floor by more than 1 mm; on the source's contact frames
(fixtures.feet_measure.point_contacts: within 2 cm and slower than 0.25 m/s, interior) within 1 cm
of the source's height."""


import bpy
import numpy as np
import pytest
from mathutils import Vector

from test_production_rigs import mixamo_by_fbx, run


# fixtures.feet_measure imports the native module by its bare name: the add-on's, loaded once
from fixtures import feet_measure
from fixtures import gait_clips

SEED = 106


def foot_point_rigs(obj, foot_name, toe_name):
    """[(point, bone name, rest point in armature space)] of one foot: heel, ball, tip; and each
    point's rest height above the sole (world)."""
    bones = obj.data.bones
    world = obj.matrix_world
    foot, toe = bones[foot_name], bones[toe_name]
    heads = [world @ foot.head_local, world @ toe.head_local, world @ toe.tail_local]
    sole = min(h.z for h in heads)
    inv = world.inverted()
    points = [("heel", foot_name, inv @ Vector((heads[0].x, heads[0].y, sole))),
              ("ball", toe_name, inv @ Vector((heads[1].x, heads[1].y, sole))),
              ("tip", toe_name, inv @ heads[2])]
    return points, {"heel": 0.0, "ball": 0.0, "tip": heads[2].z - sole}


def evaluated_points(obj, feet, frames):
    """{side_point: (F, 3) world} as Blender evaluates the pose, and each point's rest height
    above its foot's sole (metres)."""
    scene = bpy.context.scene
    out, rest = {}, {}
    world = obj.matrix_world
    for side, (points, rest_h) in feet.items():
        for name, bone, p in points:
            out[f"{side}_{name}"] = np.empty((len(frames), 3))
            rest[f"{side}_{name}"] = rest_h[name]
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        for side, (points, _) in feet.items():
            for name, bone, p in points:
                pb = obj.pose.bones[bone]
                local = obj.data.bones[bone].matrix_local.inverted() @ p
                out[f"{side}_{name}"][i] = np.array(world @ (pb.matrix @ local))
    return out, rest


@pytest.mark.parametrize("fps", [30.0, 120.0])
def test_walk_onto_mixamo_fbx_every_foot_point(clean_scene, tmp_path, fps):
    text, _ = gait_clips.make_gait("walk", SEED, fps)
    clip = str(tmp_path / f"walk_{SEED}.bvh")
    with open(clip, "w", encoding="utf-8") as f:
        f.write(text)
    target = mixamo_by_fbx(tmp_path, True)
    source, out = run(clip, target)
    data = out[4]
    bone_map = data["input"]["bone_map"]
    start = bpy.context.scene.frame_start
    frames = [start + f for f in range(out[0].motion.num_frames)]
    rigs = {}
    for which, obj in ((0, source), (1, target)):
        feet = {side: foot_point_rigs(obj, bone_map[f"{side}_foot"][which], bone_map[f"{side}_toes"][which])
                for side in ("left", "right")}
        rigs[which] = evaluated_points(obj, feet, frames)
    (src, src_rest), (res, res_rest) = rigs[0], rigs[1]
    floors = data["feet"]["source_floor"], data["feet"]["target_floor"]  # world z (the bridge's model space)
    lines = []
    for k in src:
        hs = src[k][:, 2] - floors[0] - src_rest[k]
        hr = res[k][:, 2] - floors[1] - res_rest[k]
        on = feet_measure.point_contacts(src[k], src_rest[k], floors[0], fps)
        err = hr[on] - np.maximum(hs[on], 0.0)
        lines.append(f"{k}: lowest {100 * hr.min():+.2f} cm, contact error {100 * err.min():+.2f} .. {100 * err.max():+.2f} cm "
                     f"over {int(on.sum())} frames")
        assert on.sum() > 20, f"{k}: only {int(on.sum())} contact frames"
        assert hr.min() >= -0.001, f"{k} {100 * hr.min():.2f} cm below the floor"
        assert np.abs(err).max() <= 0.01, lines[-1]
    print(f"\nwalk {SEED} at {fps:g} fps -> Mixamo (FBX): " + "; ".join(lines))

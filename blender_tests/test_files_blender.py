"""Clips and characters as animators have them, made here in code and written by Blender's own
exporters: a GLB with three animations keyed at 24, 30 and 60 fps, an FBX with two takes at 30 fps
(CMU 14_37 and 14_04, subsampled from 120 fps), a Mixamo-style character as GLB and as FBX (in
centimetres, Y up, as Mixamo's come), a Rigify-generated control rig in a .blend. cli.py reads
them (--clip, --target-file) and writes the target back (--export-fbx, --export-glb); each export
is read again by Blender's importer and measured by Blender's evaluation: every constraint within
1 mm, the feet on the source's floor. Bad files: one line, exit 2, nothing written."""

import json
import math
import os
import shutil
import subprocess

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

from conftest import BLENDER, REPO, SHARED_DATA, _load_addon
import test_production_rigs as rigs

CLI = os.path.join(REPO, "addon", "cli.py")
DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
SCREW = os.path.join(SHARED_DATA, "bvh", "cmu_14_04_drink_soda_screw_cap.bvh")
MOUTH = {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.10, 0.01],
                                 "epsilon": 0.15}]}
CONTACT_TOL_M = rigs.CONTACT_TOL_M  # 1 mm, as Blender evaluates the re-imported bones
FLOOR_TOL_M = 0.02  # the result's feet against the source's floor: -1.27 to -1.76 cm here (3 cm in test_production_rigs)
GLB_RATES = {"drink_24fps": 5, "drink_30fps": 4, "drink_60fps": 2}  # animation -> every n-th frame of 120 fps


def cli(*args):
    return subprocess.run([*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P", CLI, "--", *args],
                          capture_output=True, text=True, timeout=600)


def subsample_bvh(src, dst, every):
    """A BVH with every n-th frame of src (its frame time n times longer): the same motion at a lower rate."""
    lines = open(src).read().splitlines()
    k = next(i for i, x in enumerate(lines) if x.strip().startswith("Frame Time"))
    frames = [x for x in lines[k + 1:] if x.strip()][::every]
    dt = float(lines[k].split(":")[1]) * every
    head = lines[:k - 1] + [f"Frames: {len(frames)}", f"Frame Time: {dt:.8f}"]
    with open(dst, "w") as f:
        f.write("\n".join(head + frames) + "\n")


def _select_only(objs):
    for o in bpy.context.scene.objects:
        o.select_set(o in objs)
    bpy.context.view_layer.objects.active = objs[0]


def _thinned_action(obj, action, every, name):
    """A copy of obj's action keyed on every n-th frame (first key at frame 0), every channel on
    the same frames (glTF's exporter keeps keys as they are only then): keys every n/120 s."""
    from mimic.blender import anim
    sources = list(anim.fcurves(obj, action))
    first, last = (int(round(x)) for x in action.frame_range)
    new = bpy.data.actions.new(name)
    curves = anim.curves_for_writing(obj, new)  # played, so the exporter sees it is obj's
    frames = np.arange(first, last + 1, every)
    for fc in sources:
        co = np.empty((len(frames), 2))
        co[:, 0] = frames - first
        co[:, 1] = [fc.evaluate(float(f)) for f in frames]
        out = curves.new(fc.data_path, fc.array_index, fc.group.name if fc.group else "")
        out.keyframe_points.add(len(frames))
        out.keyframe_points.foreach_set("co", co.ravel())
        out.keyframe_points.foreach_set("interpolation", [1] * len(frames))  # LINEAR
        out.update()
    new.use_fake_user = True
    return new


def _skin(arm, bone):
    """A small mesh the armature deforms (a character is skin on bones)."""
    mesh = bpy.data.meshes.new(f"{arm.name}_body")
    mesh.from_pydata([(x, y, z) for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (0.9, 1.1)], [],
                     [(0, 1, 3, 2), (4, 6, 7, 5), (0, 2, 6, 4), (1, 5, 7, 3), (0, 4, 5, 1), (2, 3, 7, 6)])
    body = bpy.data.objects.new(mesh.name, mesh)
    bpy.context.collection.objects.link(body)
    group = body.vertex_groups.new(name=bone)
    group.add(list(range(8)), 1.0, "REPLACE")
    body.parent = arm
    body.modifiers.new("Armature", "ARMATURE").object = arm
    return body


@pytest.fixture(scope="module")
def files(tmp_path_factory, mimic):
    """Every file the tests read, written once: {name: path}."""
    from mimic.blender import bridge
    d = tmp_path_factory.mktemp("files")
    out = {}
    ctx = bpy.context
    # The GLB: 14_37 at 120 fps, three animations keyed at 24, 30 and 60 fps, sampled by nobody.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _load_addon()
    performer, _ = bridge.import_bvh(ctx, DRINK, name="Performer")
    full = performer.animation_data.action
    for name, every in GLB_RATES.items():
        _thinned_action(performer, full, every, name)
    performer.animation_data.action = None
    bpy.data.actions.remove(full)
    ctx.scene.render.fps, ctx.scene.render.fps_base = 120, 1.0
    _select_only([performer])
    out["moves.glb"] = str(d / "moves.glb")
    bpy.ops.export_scene.gltf(filepath=out["moves.glb"], use_selection=True, export_format="GLB",
                              export_animation_mode="ACTIONS", export_force_sampling=False, export_leaf_bone=True)
    # The FBX: two takes at 30 fps on one armature.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _load_addon()
    for src, name in ((DRINK, "drink"), (SCREW, "screw_cap")):
        subsample_bvh(src, str(d / f"{name}.bvh"), 4)
    performer, _ = bridge.import_bvh(ctx, str(d / "drink.bvh"), name="Performer")
    other, _ = bridge.import_bvh(ctx, str(d / "screw_cap.bvh"), name="Other")
    performer.animation_data.action.name = "drink"
    screw = other.animation_data.action
    screw.name, screw.use_fake_user = "screw_cap", True
    performer.animation_data.action.use_fake_user = True
    bpy.data.objects.remove(other)
    # With a mesh it deforms, as a library's FBX with its character: the file's bind pose is the
    # BVH's rest. Without one, Blender's exporter writes the pose of the current frame as the bones'
    # rest, and Mimic reads flat feet from the rest pose (docs/formats.md: 3.4 cm higher hips).
    _select_only([performer, _skin(performer, "hip")])
    out["takes.fbx"] = str(d / "takes.fbx")
    # Leaf bones hold the BVH's end sites (toe tips: the floor), as Mixamo's *_End bones do; every
    # frame keyed as the BVH has it (no key reduction): the same motion as moves.glb/drink_30fps.
    bpy.ops.export_scene.fbx(filepath=out["takes.fbx"], use_selection=True, object_types={"ARMATURE", "MESH"},
                             add_leaf_bones=True, bake_anim_use_all_actions=True, bake_anim_use_nla_strips=False,
                             bake_anim_simplify_factor=0.0)
    # Characters: Mixamo-style as GLB (metres) and FBX (centimetres, Y up), Rigify in a .blend.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _load_addon()
    hero = rigs.build_rig("Hero", rigs.MIXAMO, prefix="mixamorig:")
    body = _skin(hero, "mixamorig:Hips")
    _select_only([hero, body])
    out["hero.glb"] = str(d / "hero.glb")
    bpy.ops.export_scene.gltf(filepath=out["hero.glb"], use_selection=True, export_format="GLB")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _load_addon()
    hero = rigs.build_rig("Hero", rigs.MIXAMO, prefix="mixamorig:",
                          space=Matrix.Rotation(-math.pi / 2, 4, "X") @ Matrix.Scale(100.0, 4))
    hero.rotation_euler, hero.scale = (math.pi / 2, 0.0, 0.0), (0.01, 0.01, 0.01)
    _select_only([hero])
    out["hero.fbx"] = str(d / "hero.fbx")
    bpy.ops.export_scene.fbx(filepath=out["hero.fbx"], use_selection=True, object_types={"ARMATURE"},
                             add_leaf_bones=False)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _load_addon()
    rig = rigs.rigify_control_rig()
    rig.name = "rig"
    out["rigify.blend"] = str(d / "rigify.blend")
    bpy.ops.wm.save_as_mainfile(filepath=out["rigify.blend"], copy=True)
    tags = d / "mouth.json"
    tags.write_text(json.dumps(MOUTH))
    out["tags"] = str(tags)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    _load_addon()
    return out


def test_a_glb_with_three_animations_gives_three_clips_at_their_own_rates(files, clean_scene):
    from mimic.core import gltf_info
    from mimic.blender import scene_files
    listed = scene_files.animations(bpy.context, files["moves.glb"])
    assert sorted(listed) == sorted((n, 120.0 / e) for n, e in GLB_RATES.items()), listed
    assert gltf_info.animations(files["moves.glb"]) == listed
    for name, every in GLB_RATES.items():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.context.scene.render.fps = 25  # never the scene's rate by accident
        arm, clip, fps = scene_files.import_clip(bpy.context, files["moves.glb"], name)
        assert (clip, fps) == (f"moves/{name}", 120.0 / every)
        from mimic.blender import scene
        c = scene.source_clip(bpy.context, arm)
        assert c.motion.fps == 120.0 / every and c.name == f"moves/{name}" and not c.warnings, c.warnings
        assert c.motion.num_frames == (504 - 1) // every + 1, c.motion.num_frames
        # Every key on a frame: the importer ran at the clip's rate.
        from mimic.blender import anim
        frames = {k.co.x for fc in anim.fcurves(arm) for k in fc.keyframe_points}
        assert all(abs(f - round(f)) < 1e-3 for f in frames)
    listed = scene_files.animations(bpy.context, files["takes.fbx"])
    assert sorted(listed) == [("drink", 30.0), ("screw_cap", 30.0)], listed
    print(f"\nclips: moves.glb {gltf_info.animations(files['moves.glb'])}, takes.fbx {listed}")


def _target_bones(data, role):
    return data["input"]["bone_map"][role][1]


def _check_export(path, data, deform, fmt, result):
    """Re-import an export; every constraint within 1 mm by Blender's evaluation of the re-imported
    armature, and every mapped bone within 1 mm of where the result in Blender had it (`result`:
    heads by bone; its feet are on the floor). Returns (worst error, drift), metres."""
    from mimic.blender import scene_files
    from mimic.core import gltf_info
    if fmt == "glb":  # the retargeted action only, under its own name
        assert [n for n, _ in gltf_info.animations(path)] == [data["input"]["clip"] + ".mimic"], gltf_info.animations(path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    arm, _, fps = scene_files.import_clip(bpy.context, path)
    assert fps == data["input"]["fps"], (fps, data["input"]["fps"])
    start = bpy.context.scene.frame_start
    assert bpy.context.scene.frame_end - start + 1 == data["input"]["frames"]
    sensors = {v[0]: v[1] for v in data["input"]["bone_map"].values() if v[0] and v[1]}
    worst = 0.0
    for c in data["constraints"]:
        if c["error_after"] is None or c["error_after"] > CONTACT_TOL_M:
            continue  # not reached (the report says so); the reached ones are checked
        effector = deform(sensors[c["sensor"]])
        frames = sorted({c["frame"], *range(c["hold"][0], c["hold"][1] + 1)})
        names = [effector]
        relative = None
        if c["type"] == "SELF":
            relative = deform(_target_bones(data, "head"))
            names.append(relative)
        heads, _, rots = rigs._evaluated(arm, [start + f for f in frames], names)
        goal = np.asarray(c["location"])
        i0 = frames.index(c["frame"])
        if relative:  # the site rides on the head: its offset in the head's frame at the constraint's frame
            offset = rots[relative][i0].inverted() @ Vector(goal - heads[relative][i0])
        errors = []
        for i in range(len(frames)):
            g = heads[relative][i] + np.array(rots[relative][i] @ offset) if relative else goal
            errors.append(float(np.linalg.norm(heads[effector][i] - g)))
        assert max(errors) <= CONTACT_TOL_M, (fmt, c["tag"], max(errors))
        worst = max(worst, max(errors))
    assert worst > 0.0, "no reached constraint to check"
    frames = list(range(0, data["input"]["frames"], 3))
    # Every bone Mimic keyed where the result in Blender had it, frame for frame.
    bones = sorted({deform(v[1]) for v in data["input"]["bone_map"].values() if v[1]} & set(arm.pose.bones.keys()))
    got, _, _ = rigs._evaluated(arm, [start + f for f in frames], bones)
    drift = max(float(np.linalg.norm(got[n] - result[n], axis=1).max()) for n in bones)
    assert drift <= CONTACT_TOL_M, (fmt, drift)
    return worst, drift


def _result_heads(path, data, deform, floor):
    """The mapped bones' heads in the result .blend cli.py saved, every third clip frame; its feet
    (the lowest head or tail of the foot and toe bones) on the source's floor within 3 cm."""
    bpy.ops.wm.open_mainfile(filepath=path)
    from mimic.blender import anim
    arm = next(o for o in bpy.data.objects if o.type == "ARMATURE" and anim.played_action(o) is not None
               and anim.played_action(o).name.endswith(".mimic"))
    start = int(round(anim.played_action(arm).frame_range[0]))
    frames = [start + f for f in range(0, data["input"]["frames"], 3)]
    bones = sorted({deform(v[1]) for v in data["input"]["bone_map"].values() if v[1]} & set(arm.pose.bones.keys()))
    heads, _, _ = rigs._evaluated(arm, frames, bones)
    feet = [deform(_target_bones(data, r)) for r in ("left_foot", "right_foot", "left_toes", "right_toes")]
    low = rigs.lowest_sole(arm, feet, frames)
    assert abs(low - floor) <= FLOOR_TOL_M, (low, floor)
    return heads, low - floor


def _source_floor():
    """The floor of the clips' motion: the lowest head or tail (BVH end sites) of the foot and toe
    bones of CMU 14_37 as Mimic's BVH import builds it (the clip files were made from it)."""
    from mimic.blender import bridge
    bpy.ops.wm.read_factory_settings(use_empty=True)
    arm, info = bridge.import_bvh(bpy.context, DRINK)
    feet = [b.name for b in arm.data.bones if any(k in b.name.lower() for k in ("foot", "toe"))]
    start = bpy.context.scene.frame_start
    return rigs.lowest_sole(arm, feet, list(range(start, start + info.num_frames, 3)))


@pytest.mark.parametrize("clip,animation,target,deform", [
    ("takes.fbx", "drink", "hero.glb", None),
    ("moves.glb", "drink_60fps", "hero.fbx", None),
    ("moves.glb", "drink_24fps", "rigify.blend:rig", "rigify"),
], ids=["fbx_onto_mixamo_glb", "glb_onto_mixamo_fbx", "glb_onto_rigify_blend"])
def test_round_trip_through_fbx_and_glb(files, clean_scene, tmp_path, clip, animation, target, deform):
    path, name = (target.split(":") + [None])[:2]
    target_arg = files[path] + (f":{name}" if name else "")
    outs = {fmt: str(tmp_path / f"result.{fmt}") for fmt in ("fbx", "glb")}
    args = ["--clip", files[clip], "--animation", animation, "--target-file", target_arg, "--tags", files["tags"]]
    r = cli(*args, *[a for fmt, out in outs.items() for a in (f"--export-{fmt}", out)],
            "--report", str(tmp_path / "r.json"), "--out", str(tmp_path / "r.blend"))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    data = json.loads((tmp_path / "r.json").read_text())
    stem = os.path.splitext(os.path.basename(files[clip]))[0]
    assert data["input"]["clip"] == f"{stem}/{animation}", data["input"]
    floor = _source_floor()
    bone = rigs._deforming if deform else (lambda n: n)
    result, off = _result_heads(str(tmp_path / "r.blend"), data, bone, floor)
    for fmt, out in outs.items():
        worst, drift = _check_export(out, data, bone, fmt, result)
        print(f"\n{clip}/{animation} -> {target} -> {fmt}: worst constraint {worst * 1000:.4f} mm after re-import, "
              f"feet {off * 100:+.2f} cm from the source's floor, bones {drift * 1000:.4f} mm from the "
              f"result in Blender, {data['input']['frames']} frames @ {data['input']['fps']:g} fps")


SAME_MOTION_TOL_M = 0.5e-3  # one motion through FBX and through GLB: 0.18 mm apart (51 mm with a mesh-less FBX)


def test_one_motion_from_fbx_and_from_glb_gives_one_result(files, clean_scene, tmp_path):
    """takes.fbx/drink and moves.glb/drink_30fps are the same 30 fps motion on the same rest pose:
    onto the same character they give the same floors and the same bones, frame for frame, as
    Blender evaluates the results (an FBX clip once stood the character 3.4 cm higher)."""
    got = {}
    for clip, animation in (("takes.fbx", "drink"), ("moves.glb", "drink_30fps")):
        out = tmp_path / os.path.splitext(clip)[0]
        r = cli("--clip", files[clip], "--animation", animation, "--target-file", files["hero.glb"],
                "--tags", files["tags"], "--report", f"{out}.json", "--out", f"{out}.blend")
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        data = json.loads(open(f"{out}.json").read())
        bpy.ops.wm.open_mainfile(filepath=f"{out}.blend")
        from mimic.blender import anim
        arm = bpy.data.objects["Hero"]
        start = int(round(anim.played_action(arm).frame_range[0]))
        bones = sorted({v[1] for v in data["input"]["bone_map"].values() if v[1]})
        heads, _, _ = rigs._evaluated(arm, [start + f for f in range(data["input"]["frames"])], bones)
        got[clip] = data, heads
    (fbx, a), (glb, b) = got["takes.fbx"], got["moves.glb"]
    assert (fbx["input"]["fps"], fbx["input"]["frames"]) == (glb["input"]["fps"], glb["input"]["frames"]) == (30.0, 126)
    floors = [abs(fbx["feet"][k] - glb["feet"][k]) for k in ("source_floor", "target_floor")]
    apart = max(float(np.linalg.norm(a[n] - b[n], axis=1).max()) for n in a)
    assert max(floors) <= SAME_MOTION_TOL_M and apart <= SAME_MOTION_TOL_M, (floors, apart)
    print(f"\nfbx vs glb of one motion onto hero.glb: floors {max(floors) * 1000:.4f} mm apart, "
          f"bones {apart * 1000:.4f} mm apart over {len(a)} bones x 126 frames")


GODOT = shutil.which("godot3")  # Debian 12's Godot 3.2 (not in Debian 13's root, where 4.3 runs)
XVFB_RUN = shutil.which("xvfb-run")  # its editor and player need an X display
GODOT_TOL_M = 1e-5  # Godot's float32 transforms against Blender's evaluation of the same file: 3.6 µm seen


def _godot(project, *args):
    """Run Godot on the project under its own X display, with its own settings and caches (its
    editor's are per user: two runs at once shared them)."""
    home = {f"XDG_{k}_HOME": str(project.parent / "godot-home" / k.lower()) for k in ("CONFIG", "DATA", "CACHE")}
    r = subprocess.run([XVFB_RUN, "-a", GODOT, "--path", str(project), "--audio-driver", "Dummy", *args],
                       capture_output=True, text=True, timeout=300, env={**os.environ, **home})
    assert r.returncode == 0 and "ERROR res://" not in r.stdout, r.stdout[-2000:] + r.stderr[-2000:]
    return r.stdout


def _bone_key(name):
    """Godot 3.2's importer renames bones (mixamorig:LeftHand -> mixamorig_left_hand): letters and digits."""
    return "".join(ch for ch in name.lower() if ch.isalnum())


def test_godot_plays_the_exported_glb_as_blender_does(files, clean_scene, tmp_path):
    """The GLB cli.py writes, imported by Godot 3 (its editor's importer, headless under Xvfb) and
    played there: every bone at every frame where Blender's evaluation of the same file has it.
    Godot's importer resamples animations at its "Animation > FPS" (15 by default: up to 36 mm
    between keys here); the project imports at the clip's rate, as docs/formats.md says to."""
    if GODOT is None or XVFB_RUN is None:
        pytest.skip("godot3 or xvfb-run is not installed (apt-get install godot3 xvfb on Debian 12; "
                    "not in Debian 13's root, where Blender 4.3 runs)")
    project = tmp_path / "godot"
    project.mkdir()
    r = cli("--clip", files["takes.fbx"], "--animation", "drink", "--target-file", files["hero.glb"],
            "--tags", files["tags"], "--export-glb", str(project / "hero.glb"), "--report", str(tmp_path / "r.json"))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    data = json.loads((tmp_path / "r.json").read_text())
    fps = data["input"]["fps"]
    (project / "project.godot").write_text('config_version=4\n\n[application]\n\nconfig/name="mimic_glb"\n')
    (project / "hero.glb.import").write_text(
        '[remap]\n\nimporter="scene"\n\n[deps]\n\nsource_file="res://hero.glb"\n\n'
        f'[params]\n\nanimation/fps={fps:g}\nanimation/optimizer/enabled=false\n')
    shutil.copy(os.path.join(os.path.dirname(__file__), "godot_bones.gd"), project / "godot_bones.gd")
    from mimic.blender import scene_files
    arm, _, _ = scene_files.import_clip(bpy.context, str(project / "hero.glb"))
    first, last = bpy.context.scene.frame_start, bpy.context.scene.frame_end
    (project / "sample.cfg").write_text(f"[sample]\n\nfps={fps:g}\nfirst={first}\nlast={last}\n")
    # The import: Godot 3.2's "--editor --quit" can quit before its importer ends (godotengine/godot
    # #42746; it crashed so once in three runs at once); exporting a resource pack imports first.
    (project / "export_presets.cfg").write_text(
        '[preset.0]\n\nname="pack"\nplatform="Linux/X11"\nrunnable=true\nexport_filter="all_resources"\n'
        'include_filter=""\nexclude_filter=""\nexport_path=""\n\n[preset.0.options]\n')
    _godot(project, "--export-pack", "pack", str(tmp_path / "hero.pck"))
    assert len(list((project / ".import").glob("hero.glb-*.scn"))) == 1
    out = _godot(project, "-s", "godot_bones.gd").splitlines()
    version = subprocess.run([GODOT, "--version"], capture_output=True, text=True).stdout.strip()
    anim_line = next(x for x in out if x.startswith("ANIM "))
    assert abs(float(anim_line.split()[-1]) - last / fps) < 1e-4, anim_line  # the clip's last frame, in seconds
    godot = {}
    for line in out:
        if line.startswith("BONE "):
            _, frame, name, x, y, z = line.split()
            godot[int(frame), _bone_key(name)] = np.array([float(x), -float(z), float(y)])  # Y up -> Z up
    worst = 0.0
    for frame in range(first, last + 1):
        bpy.context.scene.frame_set(frame)
        for pb in arm.pose.bones:
            p = np.array(arm.matrix_world @ pb.head)
            worst = max(worst, float(np.linalg.norm(godot.pop((frame, _bone_key(pb.name))) - p)))
    assert not godot, sorted(godot)[:5]  # every bone Godot has, Blender has, and the other way
    assert worst <= GODOT_TOL_M, worst
    print(f"\nGodot {version} plays {os.path.basename(files['takes.fbx'])}/drink's GLB: "
          f"{len(arm.pose.bones)} bones x {last - first + 1} frames within {worst * 1000:.4f} mm of Blender's evaluation")


def test_sidebar_imports_clip_and_character_and_exports_fbx_and_glb(files, clean_scene, tmp_path):
    """The sidebar's buttons (operators) on the same files: Clip FBX/glTF (a take named, or the
    refusal that lists them), Character, Add Mouth Site, Abstract + Retarget, Export FBX / GLB;
    each export read back by Blender's importer: every mapped bone where the result had it, the
    one animation at the clip's rate. It runs in a Blender of its own (this test alone, by pytest
    in a child Blender): after these operators Debian's Blender 4.3 segfaulted in the next factory
    reset or glTF import of the same process (3 of 4 full runs; at exit in earlier sessions)."""
    if os.environ.get("MIMIC_SIDEBAR_ALONE") != "1":
        r = subprocess.run([*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P",
                            os.path.join(REPO, "blender_tests", "run_pytest.py"), "--", "-s", "-k",
                            "sidebar_imports", os.path.abspath(__file__)],
                           env={**os.environ, "MIMIC_SIDEBAR_ALONE": "1"}, capture_output=True, text=True, timeout=900)
        print("\n".join(x for x in r.stdout.splitlines() if x.startswith("sidebar:")))
        assert r.returncode == 0 and "1 passed" in r.stdout, r.stdout[-4000:] + r.stderr[-3000:]
        return
    from mimic.blender import anim
    ops = bpy.ops.mimic
    settings = bpy.context.scene.mimic
    with pytest.raises(RuntimeError, match=r"takes\.fbx: 2 animations \(drink, screw_cap\): pick one"):
        ops.import_clip(filepath=files["takes.fbx"])
    assert settings.source is None and not [o for o in bpy.data.objects if o.type == "ARMATURE"]
    assert ops.import_clip(filepath=files["takes.fbx"], animation="drink") == {"FINISHED"}
    assert settings.source is not None and bpy.context.scene.render.fps == 30
    with pytest.raises(RuntimeError, match=r"rigify\.blend: no armature 'Hero' in it \(armatures: rig\)"):
        ops.import_character(filepath=files["rigify.blend"], object_name="Hero")
    assert not ops.export_glb.poll()  # no target yet
    assert ops.import_character(filepath=files["hero.glb"]) == {"FINISHED"}
    target = settings.target
    assert target.name == "Hero" and not ops.export_fbx.poll()  # it plays nothing yet
    assert ops.add_mouth() == {"FINISHED"}
    assert ops.abstract_retarget() == {"FINISHED"}
    action = anim.played_action(target)
    assert action.name == "takes/drink.mimic"
    start, end = (int(round(x)) for x in action.frame_range)
    frames = list(range(start, end + 1, 3))
    bones = sorted({i.target_bone for i in settings.bone_map if i.target_bone})
    result, _, _ = rigs._evaluated(target, frames, bones)
    outs = {}
    for fmt in ("fbx", "glb"):
        outs[fmt] = str(tmp_path / f"hero_drink.{fmt}")
        assert getattr(ops, f"export_{fmt}")(filepath=outs[fmt]) == {"FINISHED"}
    for fmt, path in outs.items():  # read back in a Blender of its own (blender_tests/read_back.py says why)
        got_json = str(tmp_path / f"read_back_{fmt}.json")
        r = subprocess.run([*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P",
                            os.path.join(REPO, "blender_tests", "read_back.py"), "--", path, json.dumps(frames),
                            json.dumps(bones), got_json], capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
        back = json.loads(open(got_json, encoding="utf-8").read())
        assert back["fps"] == 30.0 and (back["frame_start"], back["frame_end"]) == (start, end), back["fps"]
        drift = max(float(np.linalg.norm(np.asarray(back["heads"][n]) - np.asarray(result[n]), axis=1).max())
                    for n in bones)
        assert drift <= CONTACT_TOL_M, (fmt, drift)
        print(f"\nsidebar: {fmt} export of {back['clip']}: {len(bones)} bones within {drift * 1000:.4f} mm of the result")


@pytest.mark.parametrize("case", ["missing", "no_armature", "two_armatures", "no_animation", "which_animation",
                                  "unknown_object", "feet_apart"])
def test_bad_files_one_line_exit_2_nothing_written(files, clean_scene, tmp_path, case):
    bad = str(tmp_path / "bad.glb")
    args = ["--clip", files["takes.fbx"], "--animation", "drink", "--target-file", files["hero.glb"]]
    if case == "missing":
        args[1] = str(tmp_path / "nowhere.fbx")
        expect = "nowhere.fbx: no such file"
    elif case == "no_armature":
        bpy.ops.mesh.primitive_cube_add()
        bpy.ops.export_scene.gltf(filepath=bad, export_format="GLB")
        args[-1] = bad
        expect = "bad.glb: no armature in it"
    elif case == "two_armatures":
        a = rigs.build_rig("A", rigs.MIXAMO)
        b = rigs.build_rig("B", rigs.MIXAMO)
        _select_only([a, b])
        bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "bad.blend"), copy=True)
        args[-1] = str(tmp_path / "bad.blend")
        expect = "bad.blend: 2 armatures (A, B): name the target as bad.blend:NAME"
    elif case == "no_animation":
        args[1] = files["hero.glb"]
        args[3] = "Idle"
        expect = "hero.glb: no animation in it"
    elif case == "which_animation":
        args = ["--clip", files["moves.glb"], "--target-file", files["hero.glb"]]
        expect = "moves.glb: 3 animations ("
    elif case == "unknown_object":
        args[-1] = files["rigify.blend"] + ":Hero"
        expect = "rigify.blend: no armature 'Hero' in it (armatures: rig)"
    else:  # a game robot: feet hang from the root, not from the legs
        arm = rigs.build_rig("Robot", {**rigs.MIXAMO, "hips": "Hips", "thigh": "UpperLeg.{s}", "shin": "LowerLeg.{s}",
                                        "foot": "Foot.{s}", "toes": None, "toes_end": None, "upper_arm": "UpperArm.{s}",
                                        "forearm": "LowerArm.{s}", "hand": "Palm2.{s}", "hand_end": None,
                                        "clavicle": "Shoulder.{s}"}, root_bone=True)
        bpy.context.view_layer.objects.active = arm
        bpy.ops.object.mode_set(mode="EDIT")
        for s in "LR":
            arm.data.edit_bones[f"Foot.{s.lower()}"].parent = arm.data.edit_bones["root"]
        bpy.ops.object.mode_set(mode="OBJECT")
        _select_only([arm])
        bpy.ops.export_scene.gltf(filepath=bad, use_selection=True, export_format="GLB")
        args[-1] = bad
        expect = ("armature 'Robot': left foot 'Foot.l' is not below the leg: its parent is 'root', not the "
                  "leg's 'LowerLeg.l' (feet driven apart from the legs, as IK game rigs have, cannot be retargeted); "
                  "right foot 'Foot.r'")
    outs = [str(tmp_path / n) for n in ("o.fbx", "o.glb", "o.json", "o.bvh")]
    r = cli(*args, "--tags", files["tags"], "--export-fbx", outs[0], "--export-glb", outs[1], "--report", outs[2],
            "--export-bvh", outs[3])
    lines = [x for x in r.stderr.splitlines() if x.startswith("mimic:")]
    assert r.returncode == 2, r.stderr[-2000:]
    assert len(lines) == 1 and expect in lines[0], r.stderr[-2000:]
    assert not any(os.path.exists(p) for p in outs)
    assert not [n for n in os.listdir(tmp_path) if ".tmp-" in n]
    print(f"\n{case}: {lines[0]}")


def test_batch_of_bvh_fbx_and_glb_clips_onto_blend_and_glb_characters(files, clean_scene, tmp_path):
    """The batch in Blender on a mixed library (2 BVH clips, an FBX with 2 takes, a GLB with 3
    animations) onto a .blend character and a GLB character, FBX and GLB outputs too; one Blender
    worker killed by PID mid-job; nothing lost, and a rerun does no work."""
    import glob
    import shutil
    import signal
    import time

    from fixtures import bvh_library, processes
    library = tmp_path / "library"
    bvh_library.make_library(str(library), 2, 120, bvh_library.SOURCES[:3])
    for name in ("takes.fbx", "moves.glb"):
        shutil.copy(files[name], library / name)
    hero = rigs.build_rig("Hero", rigs.MIXAMO, prefix="mixamorig:")
    _skin(hero, "mixamorig:Hips")
    blend = str(tmp_path / "hero.blend")
    bpy.ops.wm.save_as_mainfile(filepath=blend, copy=True)
    out = tmp_path / "out"
    cmd = [*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P", os.path.join(REPO, "addon", "batch.py"),
           "--", str(library), "--out", str(out), "--target-file", f"{blend}:Hero", files["hero.glb"],
           "--tags", files["tags"], "--export-fbx", "--export-glb", "--workers", "2", "--no-plots"]
    exports = ["result.fbx", "result.glb"]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    killed, deadline = None, time.time() + 900
    while proc.poll() is None and time.time() < deadline:
        if killed is None and out.is_dir():
            done = {k for k in stamps_deep(str(out))}
            workers = processes.children_running(proc.pid, "--blender-worker")
            busy = [pid for pid in in_flight_deep(str(out)) if pid in workers]
            if len(done) >= 2 and len(workers) == 2 and busy:
                killed = busy[0]
                os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    stdout, stderr = proc.communicate(timeout=300)
    first = time.perf_counter() - start
    assert proc.returncode == 0, stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["jobs"]
    clips = sorted({r["clip"] for r in rows})
    assert clips == sorted([os.path.splitext(os.path.basename(p))[0] for p in glob.glob(str(library / "*.bvh"))]
                           + ["moves/drink_24fps", "moves/drink_30fps", "moves/drink_60fps",
                              "takes/drink", "takes/screw_cap"]), clips
    assert sorted({r["target"] for r in rows}) == ["file-hero.blend-Hero", "file-hero.glb"]
    assert len(rows) == 14 and all(r["status"] == "ok" for r in rows), [(r["clip"], r["message"]) for r in rows]
    assert killed is not None and summary["cluster"]["blender_worker_restarts"] >= 1
    assert sum(r.get("interrupted_attempts", 0) for r in rows) >= 1
    fps = {}
    for r in rows:
        job = out / r["clip"] / r["target"]
        for name in ["result.bvh", "report.json", "result.blend"] + exports:
            assert (job / name).is_file(), (job, name)
        data = json.loads((job / "report.json").read_text())
        fps[r["clip"]] = data["input"]["fps"]
        assert data["input"]["clip"] == r["clip"]
    assert {k: v for k, v in fps.items() if "/" in k} == {
        "moves/drink_24fps": 24.0, "moves/drink_30fps": 30.0, "moves/drink_60fps": 60.0,
        "takes/drink": 30.0, "takes/screw_cap": 30.0}
    print(f"\nbatch of {len(rows)} jobs (BVH, FBX takes, GLB animations x .blend and GLB characters): {first:.1f} s, "
          f"worker {killed} killed, {sum(r.get('interrupted_attempts', 0) for r in rows)} job(s) re-run")
    # A rerun does no work.
    before = stamps_deep(str(out))
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    rerun = json.loads((out / "summary.json").read_text())
    assert r.returncode == 0, r.stderr[-2000:]
    assert rerun["totals"]["ran"] == 0 and stamps_deep(str(out)) == before
    print(f"rerun: {rerun['totals']['seconds']:.2f} s in batch.py, nothing run")


def stamps_deep(out):
    """Every job's stamp time, jobs at any depth (<clip>/<target> or <file>/<animation>/<target>)."""
    return {os.path.relpath(os.path.dirname(p), out): os.stat(p).st_mtime_ns
            for p in glob_all(out, ".mimic-job.json")}


def in_flight_deep(out):
    return {int(os.path.basename(p).split("-")[1]) for p in glob_all(out, ".partial-*")}


def glob_all(out, pattern):
    import glob
    return glob.glob(os.path.join(out, "*", "*", pattern)) + glob.glob(os.path.join(out, "*", "*", "*", pattern))

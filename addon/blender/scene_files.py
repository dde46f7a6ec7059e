"""Clips and characters from the files animators have (FBX, glTF/GLB, .blend) and the target
back out as FBX or GLB, through Blender's own importers and exporters (cli.py and batch.py
inside Blender). BVH clips keep Mimic's own reader (bridge.import_bvh).

* A clip file holds one or more animations: an FBX take becomes an action "<armature>|<take>",
  a glTF animation an action of its own name. Each is one clip, named "<file stem>/<animation>".
* The clip's frame rate is its own: FBX's from the file (Blender's importer sets the scene to
  it), glTF's from its key times (gltf_info.frame_rate: glTF keeps seconds, and the importer
  turns them into frames at the scene's rate, so the scene is set to the clip's rate first).
* A target file's armature is the only one in it, or the one named (FILE:Object); its own
  animations are dropped (the retargeted action is the one it plays and exports).
* Exports hold the target (its armature and the meshes it deforms) with the retargeted action
  only, every frame of the clip keyed (no key reduction), deform bones only.

Every refusal is a MimicError naming the file; a refused import leaves the scene as it was.
"""

import os
import re

import bpy

from . import anim, bridge
from ..core import gltf_info
from ..core.errors import MimicError

CLIP_FORMATS = (".bvh", ".fbx", ".glb", ".gltf")
TARGET_FORMATS = (".blend", ".fbx", ".glb", ".gltf")
EXPORT_FORMATS = {"fbx": ".fbx", "glb": ".glb"}


def split_object(spec):
    """'hero.blend:Rig' -> ('hero.blend', 'Rig'); 'hero.glb' -> ('hero.glb', None). The name is
    whatever follows the last ':' after a known extension (a path may hold ':' itself)."""
    low = spec.lower()
    for ext in TARGET_FORMATS:
        k = low.rfind(ext + ":")
        if k >= 0:
            return spec[:k + len(ext)], spec[k + len(ext) + 1:] or None
    return spec, None


def _extension(path, allowed, what):
    ext = os.path.splitext(path)[1].lower()
    if ext not in allowed:
        raise MimicError(f"{path}: {what} must be one of {', '.join(allowed)}, not '{ext or 'no extension'}'")
    if not os.path.isfile(path):
        raise MimicError(f"{path}: no such file")
    return ext


def _import(context, path, ext):
    """Objects and actions the file adds to the scene (lists). Blender's importers report their
    errors as exceptions; those become one line naming the file, and whatever they added goes."""
    objects, actions = set(bpy.data.objects), set(bpy.data.actions)
    try:
        if ext == ".fbx":
            # FBX time 0 is frame 0, as Blender's exporter writes it and glTF's importer reads
            # it (the importer's default offset of 1 put an exported result a frame later).
            bpy.ops.import_scene.fbx(filepath=path, use_anim=True, anim_offset=0.0)
        elif ext in (".glb", ".gltf"):
            bpy.ops.import_scene.gltf(filepath=path)
        else:
            with bpy.data.libraries.load(path, link=False) as (src, dst):
                dst.objects = list(src.objects)
            for obj in dst.objects:
                if obj is not None and obj.name not in context.scene.objects:
                    context.scene.collection.objects.link(obj)
    except (RuntimeError, OSError, ValueError, KeyError, AttributeError) as err:
        _discard(objects, actions)
        line = next((x for x in str(err).splitlines() if x.strip()), type(err).__name__)
        raise MimicError(f"{path}: Blender could not read it ({line.strip()[:200]})") from None
    return ([o for o in bpy.data.objects if o not in objects], [a for a in bpy.data.actions if a not in actions])


def _discard(objects_before, actions_before):
    """Remove what an import added (objects, actions)."""
    for obj in [o for o in bpy.data.objects if o not in objects_before]:
        bpy.data.objects.remove(obj)
    for action in [a for a in bpy.data.actions if a not in actions_before]:
        bpy.data.actions.remove(action)


def _armature(path, objects, name, role):
    arms = [o for o in objects if o.type == "ARMATURE"]
    if name is not None:
        found = [o for o in arms if o.name == name]
        if not found:
            raise MimicError(f"{path}: no armature '{name}' in it (armatures: "
                             f"{', '.join(sorted(o.name for o in arms)) or 'none'})")
        return found[0]
    if not arms:
        raise MimicError(f"{path}: no armature in it, nothing to use as the {role}")
    if len(arms) > 1:
        raise MimicError(f"{path}: {len(arms)} armatures ({', '.join(sorted(o.name for o in arms))}): "
                         f"name the {role} as {os.path.basename(path)}:NAME")
    return arms[0]


def _animation_name(action, armature_names):
    """An FBX take's action is "<armature>|<take>" (and Blender's exporter names a take
    "<object>|<action>"): the armature names are dropped; a glTF action is its animation's name."""
    parts = action.name.split("|")
    while len(parts) > 1 and parts[0] in armature_names:
        parts = parts[1:]
    return "|".join(parts)


def _fbx_animations(arm, actions):
    """{animation name: action} of the actions an FBX import made for the armature."""
    # Blender adds ".001" to a name the scene holds already; the file's action names do not have it.
    names = {n for o in (arm.name, arm.data.name) for n in (o, re.sub(r"\.\d{3}$", "", o))}
    own = [a for a in actions if a.name.split("|")[0] in names or a == (arm.animation_data and arm.animation_data.action)]
    return {_animation_name(a, names): a for a in own}


def animations(context, path):
    """[(animation name, fps or None)] of a clip file, in its order. glTF: read from the file;
    FBX: imported (and removed again) to see its takes; BVH: one, the file's stem."""
    ext = _extension(path, CLIP_FORMATS, "a clip")
    if ext == ".bvh":
        return [(os.path.splitext(os.path.basename(path))[0], None)]
    if ext in (".glb", ".gltf"):
        return gltf_info.animations(path)
    objects, actions = set(bpy.data.objects), set(bpy.data.actions)
    fps = context.scene.render.fps, context.scene.render.fps_base
    try:
        new_objects, new_actions = _import(context, path, ext)
        arm = _armature(path, new_objects, None, "source")
        rate = context.scene.render.fps / context.scene.render.fps_base
        return [(name, rate) for name in _fbx_animations(arm, new_actions)]
    finally:
        _discard(objects, actions)
        context.scene.render.fps, context.scene.render.fps_base = fps


def import_clip(context, path, animation=None, source_map=None, map_origin=None):
    """Import a clip file's armature playing one animation; returns (armature, clip name, fps).

    animation: the one to play (None: the file must hold exactly one). The scene's rate and frame
    range become the clip's. BVH files go through bridge.import_bvh."""
    ext = _extension(path, CLIP_FORMATS, "a clip")
    stem = os.path.splitext(os.path.basename(path))[0]
    if ext == ".bvh":
        obj, info = bridge.import_bvh(context, path, source_map=source_map, map_origin=map_origin)
        return obj, stem, info.fps
    scene = context.scene
    listed = gltf_info.animations(path) if ext != ".fbx" else None
    if listed is not None:
        names = [n for n, _ in listed]
        rates = dict(listed)
        chosen = _choose(path, names, animation)
        fps = rates[chosen]
        if fps is None:
            raise MimicError(f"{path}: animation '{chosen}' is a single pose (one key time), not a clip")
        whole = max(1, int(round(fps)))
        # The importer makes frames of seconds at the scene's whole rate (fps_base is not read).
        if abs(whole - fps) > 1e-3 * fps:
            raise MimicError(f"{path}: animation '{chosen}' has keys every 1/{fps:.4g} s, not a whole frame rate "
                             f"Blender's glTF importer can keep")
        scene.render.fps, scene.render.fps_base = whole, 1.0
    objects, actions = set(bpy.data.objects), set(bpy.data.actions)
    new_objects, new_actions = _import(context, path, ext)
    try:
        arm = _armature(path, new_objects, None, "source")
        if ext == ".fbx":
            by_name = _fbx_animations(arm, new_actions)
            chosen = _choose(path, list(by_name), animation)
            fps = scene.render.fps / scene.render.fps_base  # the importer set the file's rate
        else:
            wanted = {n: anim.gltf_action_name(n, re.sub(r"\.\d{3}$", "", arm.name)) for n in names}
            found = {}
            for a in new_actions:  # an action of that name in the scene already: the new one's has ".001"
                found.setdefault(a.name, a)
                found.setdefault(re.sub(r"\.\d{3}$", "", a.name), a)
            by_name = {n: found[w] for n, w in wanted.items() if w in found}
            if chosen not in by_name:
                raise MimicError(f"{path}: Blender's importer made no action for animation '{chosen}'")
        action = by_name[chosen]
        if arm.animation_data is not None:  # other animations stay out of the evaluation
            for track in list(arm.animation_data.nla_tracks):
                arm.animation_data.nla_tracks.remove(track)
        anim.play_imported(arm, action)
        for other in new_actions:
            if other != action:
                bpy.data.actions.remove(other)
        name = f"{stem}/{chosen}"
        action.name = name
        arm["mimic_bvh_fps"] = fps  # the clip's own rate (scene.source_clip keeps it)
        start, end = bridge.source_frame_range(context, arm)
        action.use_frame_range = True
        action.frame_start, action.frame_end = start, end
        scene.frame_start, scene.frame_end = start, end
        if arm.animation_data and anim.played_action(arm) is None:
            raise MimicError(f"{path}: the armature '{arm.name}' does not play animation '{chosen}'")
    except Exception:
        _discard(objects, actions)
        raise
    context.view_layer.update()
    return arm, name, fps


def _choose(path, names, animation):
    if not names:
        raise MimicError(f"{path}: no animation in it")
    if animation is not None:
        if animation not in names:
            raise MimicError(f"{path}: no animation '{animation}' (it has {', '.join(names)})")
        return animation
    if len(names) > 1:
        raise MimicError(f"{path}: {len(names)} animations ({', '.join(names)}): pick one with --animation NAME "
                         f"(batch.py takes each as its own clip)")
    return names[0]


def import_target(context, spec):
    """The target armature of 'FILE[:Object]' (.blend, .fbx, .glb, .gltf), imported into the
    scene with the meshes it deforms; its own animations are dropped."""
    path, name = split_object(spec)
    ext = _extension(path, TARGET_FORMATS, "a target file")
    objects, actions = set(bpy.data.objects), set(bpy.data.actions)
    fps = context.scene.render.fps, context.scene.render.fps_base
    new_objects, new_actions = _import(context, path, ext)
    context.scene.render.fps, context.scene.render.fps_base = fps  # the clip's rate, not the character's
    try:
        arm = _armature(path, new_objects, name, "target")
    except MimicError:
        _discard(objects, actions)
        raise
    for obj in new_objects:  # its action and NLA tracks go; drivers (a control rig's switches) stay
        if obj.animation_data is not None and obj.type == "ARMATURE":
            obj.animation_data.action = None
            for track in list(obj.animation_data.nla_tracks):
                obj.animation_data.nla_tracks.remove(track)
    for action in new_actions:
        if action.users == 0:
            bpy.data.actions.remove(action)
    context.view_layer.update()
    return arm


def _deformed_by(arm):
    return [o for o in bpy.data.objects if o.type == "MESH" and (
        o.parent == arm or any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers))]


def export_target(context, arm, path, fmt):
    """Write the target and the meshes it deforms with the action it plays, as FBX or GLB
    (written to a temporary file, then renamed)."""
    scene = context.scene
    action = anim.played_action(arm)
    if action is None:
        raise MimicError(f"armature '{arm.name}' plays no action to export")
    path = os.path.abspath(path)
    tmp = f"{path}.tmp-{os.getpid()}{EXPORT_FORMATS[fmt]}"
    start, end = (int(round(x)) for x in action.frame_range)
    keep = scene.frame_start, scene.frame_end
    scene.frame_start, scene.frame_end = start, end
    selected = list(context.selected_objects)
    active = context.view_layer.objects.active
    for obj in selected:
        obj.select_set(False)
    chosen = [arm] + _deformed_by(arm)
    for obj in chosen:
        obj.select_set(True)
    context.view_layer.objects.active = arm
    scene_name = scene.name
    try:
        if fmt == "fbx":
            scene.name = action.name  # the take's name (the exporter names a single take after the scene)
            bpy.ops.export_scene.fbx(
                filepath=tmp, use_selection=True, object_types={"ARMATURE", "MESH"}, add_leaf_bones=False,
                use_armature_deform_only=True, bake_anim=True, bake_anim_use_all_actions=False,
                bake_anim_use_nla_strips=False, bake_anim_force_startend_keying=True, bake_anim_simplify_factor=0.0,
                bake_anim_step=1.0, apply_scale_options="FBX_SCALE_ALL")
        else:
            bpy.ops.export_scene.gltf(
                filepath=tmp, use_selection=True, export_format="GLB", export_animations=True,
                export_animation_mode="ACTIVE_ACTIONS", export_force_sampling=True, export_frame_step=1,
                export_optimize_animation_size=False, export_def_bones=True, export_anim_slide_to_zero=False,
                export_frame_range=False, export_nla_strips_merged_animation_name=action.name,
                # The played action only: by default ("Export all Armature Actions") every action
                # in the file with a bone channel is sampled on the one exported armature too (the
                # source clip's among them) and merged into the one animation, the first by name
                # winning each channel: 4.3 wrote the pose sampled while "<clip>" (the source's
                # action, sorted before "<clip>.mimic") was assigned to the target, its rest pose.
                export_anim_single_armature=False, export_reset_pose_bones=False)
        os.replace(tmp, path)
    finally:
        scene.name = scene_name
        if os.path.exists(tmp):
            os.remove(tmp)
        for obj in chosen:
            obj.select_set(False)
        for obj in selected:
            if obj.name in context.view_layer.objects:
                obj.select_set(True)
        context.view_layer.objects.active = active
        scene.frame_start, scene.frame_end = keep

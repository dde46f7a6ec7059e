"""Tag sites as scene objects: tagged Empties (and figure boxes) from tags JSON, and the SELF
"mouth" site on the source's head. They hold the same custom properties (docs/spec.md §2) as
hand-made tags.
"""

import bpy
import numpy as np

from . import bridge, tag_props
from ..core import tags
from ..core.errors import MimicError
from ..core.native import call, core


def add_tag_objects(context, tag_specs, source):
    """Create tagged Empties (and figure boxes) for TagSpecs read from JSON, so the scene and
    the saved .blend hold them like hand-made tags. Returns the created objects."""
    scene = context.scene
    coll = scene.collection
    created = []
    context.view_layer.update()
    for t in tag_specs:
        if t.name in bpy.data.objects:
            raise MimicError(f"tag '{t.name}' from JSON: an object of that name already exists")
        empty = bpy.data.objects.new(t.name, None)
        empty.empty_display_type = "SPHERE"
        empty.empty_display_size = 0.03
        coll.objects.link(empty)
        created.append(empty)
        empty[tag_props.TAG] = t.type
        if t.type == "MOBILE":
            empty[tag_props.STATUS] = t.status
        if t.epsilon is not None:
            empty[tag_props.EPSILON] = t.epsilon
        if t.type == "SELF":
            if t.bone not in source.data.bones:
                raise MimicError(f"tag '{t.name}': bone '{t.bone}' is not in the source armature '{source.name}'")
            world = np.array(source.matrix_world, dtype=np.float64)
            rest = world @ np.array(source.data.bones[t.bone].matrix_local, dtype=np.float64)
            pose = world @ np.array(source.pose.bones[t.bone].matrix, dtype=np.float64)
            offset_ls = np.linalg.solve(rest[:3, :3], np.asarray(t.offset))
            site = pose @ np.append(offset_ls, 1.0)
            empty.parent = source
            empty.parent_type = "BONE"
            empty.parent_bone = t.bone
            context.view_layer.update()
            empty.matrix_world = _matrix(np.eye(3), site[:3])
        else:
            empty.location = t.location
            if t.figure_size is not None:
                box = bridge.box_mesh_object(f"{t.name}.figure", t.figure_size, coll)
                axes = np.array(t.figure_axes, dtype=np.float64).T
                box.matrix_world = _matrix(axes, t.figure_center)
                box.display_type = "WIRE"
                created.append(box)
                empty[tag_props.FIGURE] = box.name
                if t.type == "MOBILE":
                    # The mug moves as one piece: its box follows the handle site.
                    box.parent = empty
                    box.matrix_parent_inverse = _matrix(np.eye(3), t.location).inverted()
    context.view_layer.update()
    return created


def add_props(context, tag_specs, collection):
    """Box meshes for the FIXED and MOBILE tags of a tags JSON (tags.prop_boxes), untagged, each
    origin at its tag site; an object of the same name is replaced when it is a mesh (a rerun),
    refused otherwise. Returns the new objects, selected, the last one active."""
    boxes = tags.prop_boxes(tag_specs)
    if not boxes:
        raise MimicError("the tags JSON has no FIXED or MOBILE tag with a figure to build")
    for box in boxes:
        old = bpy.data.objects.get(box.name)
        if old is not None and old.type != "MESH":
            raise MimicError(f"an object named '{box.name}' exists already and is not a mesh")
    for other in context.selected_objects:
        other.select_set(False)
    created = []
    for box in boxes:
        old = bpy.data.objects.get(box.name)
        if old is not None:
            bpy.data.objects.remove(old)
        mesh = bpy.data.meshes.new(box.name)
        mesh.from_pydata(box.corners, [], tags.BOX_FACES)
        mesh.update()
        obj = bpy.data.objects.new(box.name, mesh)
        obj.location = box.origin
        collection.objects.link(obj)
        obj.select_set(True)
        created.append(obj)
    context.view_layer.objects.active = created[-1]
    context.view_layer.update()
    return created


def source_collection(context, source):
    """Where objects that belong to the source go: its (first) collection, else the scene's."""
    for coll in source.users_collection:
        if coll.library is None:
            return coll
    return context.scene.collection


def add_mouth_site(context, source, name="mouth", epsilon=0.15):
    """A SELF "mouth" Empty on the source's head bone, placed from the rig's line of sight:
    6 cm below and 2 cm in front of the eyes, or 10 cm in front of and 1 cm above the head
    joint when the rig has no eyes. Replaces an earlier site of that name on this rig or on
    another armature (a previous source's: SELF sites must sit on the source)."""
    skeleton, scale = bridge.skeleton_from_armature(source, world=False, whole=True)
    sight = call(core.find_line_of_sight, skeleton)
    if sight["head"] < 0:
        raise MimicError(f"source '{source.name}' has no head bone to put a mouth on")
    head = sight["head_name"]
    rest = np.array(source.data.bones[head].matrix_local, dtype=np.float64)[:3, :3]
    up_ls = rest.T @ np.array([0.0, 0.0, 1.0])
    forward = np.asarray(sight["forward"])
    if sight["eyes"]:
        offset_ls = np.asarray(sight["origin"]) + 0.02 * forward - 0.06 * up_ls
    else:
        offset_ls = 0.10 * forward + 0.01 * up_ls
    old = bpy.data.objects.get(name)
    if old is not None and old.get(tag_props.TAG) == "SELF" and old.parent is not None and old.parent.type == "ARMATURE":
        # This rig's earlier site, or a previous source's: a SELF site belongs to the source.
        bpy.data.objects.remove(old)
    elif old is not None:
        raise MimicError(f"an object named '{name}' exists already and is not a mouth site on an armature")
    empty = bpy.data.objects.new(name, None)
    empty.empty_display_type = "SPHERE"
    empty.empty_display_size = 0.02
    source_collection(context, source).objects.link(empty)
    empty.parent, empty.parent_type, empty.parent_bone = source, "BONE", head
    empty[tag_props.TAG] = "SELF"
    empty[tag_props.EPSILON] = epsilon
    context.view_layer.update()
    pose = np.array(source.matrix_world, dtype=np.float64) @ np.array(source.pose.bones[head].matrix)
    empty.matrix_world = _matrix(np.eye(3), (pose @ np.append(offset_ls, 1.0))[:3])
    return empty


def _matrix(rotation, translation):
    from mathutils import Matrix
    m = np.eye(4)
    m[:3, :3] = rotation
    m[:3, 3] = translation
    return Matrix(m.tolist())

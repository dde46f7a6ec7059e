"""Inside Blender's real window (not -b), for blender_tests/gui/real_clicks.py.

    tools/blender VERSION --factory-startup -p 0 0 W H -P blender_tests/gui/probe.py -- OUT_DIR ADULT.bvh CHILD.bvh OTHER.bvh
    tools/blender VERSION --factory-startup -p 0 0 W H -P blender_tests/gui/probe.py -- OUT_DIR SOURCE.fbx TARGET.glb - fbx

Sets the scene up as an animator would have it before the clicks start (the adult's clip
imported as the source, a child rig imported from a BVH, another adult clip; or, "fbx": an FBX
source and a glTF target imported by Blender's importers, nothing picked), then only watches: a bpy.app.timers probe writes OUT_DIR/state.json (window, areas,
regions, scene and Mimic state, where the table and mug are on screen) every 0.1 s, and runs
the driver's requests from OUT_DIR/request.json (a redraw before each screenshot, which the
driver takes from the X server; text widths). The driver finds buttons with F7: over a
button, the operator here writes the button's Python command or data path and the mouse
position to OUT_DIR/hits.jsonl (Blender's own "Copy Python Command" / "Copy Data Path").
Nothing here clicks or changes Mimic's state; the driver's xdotool events do.
"""

import json
import os
import sys
import traceback

import bpy

ARGS = sys.argv[sys.argv.index("--") + 1:]
OUT, ADULT, CHILD, OTHER = ARGS[:4]
MODE = ARGS[4] if len(ARGS) > 4 else "bvh"
STATE = os.path.join(OUT, "state.json")
HITS = os.path.join(OUT, "hits.jsonl")
REQUEST = os.path.join(OUT, "request.json")
TAGS = json.load(open(os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                                   "assets", "demo_tags.json")))["tags"]
_status = {"seq": 0, "ready": False, "error": None, "done_requests": 0}


def _write_json(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f)
    os.replace(tmp, path)


class MIMICTEST_OT_whats_here(bpy.types.Operator):
    """Log the button under the mouse (its Python command or data path) for the click test"""

    bl_idname = "mimictest.whats_here"
    bl_label = "What's Here"

    def invoke(self, context, event):
        hit = {"x": event.mouse_x, "y": event.mouse_y, "region": context.region.type if context.region else None}
        wm = context.window_manager
        for key, op, kwargs in (("command", bpy.ops.ui.copy_python_command_button, {}),
                                ("path", bpy.ops.ui.copy_data_path_button, {"full_path": True})):
            wm.clipboard = ""
            try:
                if op.poll():
                    op(**kwargs)
            except RuntimeError:
                pass
            hit[key] = wm.clipboard
        with open(HITS, "a") as f:
            f.write(json.dumps(hit) + "\n")
        return {"FINISHED"}


def _box_object(name, size, center, origin):
    """A box mesh of `size` around world `center`, its origin (the tag site) at `origin`."""
    import bmesh
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    for v in bm.verts:
        v.co.x = v.co.x * size[0] + center[0] - origin[0]
        v.co.y = v.co.y * size[1] + center[1] - origin[1]
        v.co.z = v.co.z * size[2] + center[2] - origin[2]
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new(name, mesh)
    obj.location = origin
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _setup():
    import addon_utils
    try:
        addon_utils.enable("mimic", default_set=False)
        bpy.utils.register_class(MIMICTEST_OT_whats_here)
        km = bpy.context.window_manager.keyconfigs.addon.keymaps.new(name="Window", space_type="EMPTY")
        km.keymap_items.new(MIMICTEST_OT_whats_here.bl_idname, "F7", "PRESS", repeat=True)
        for name in ("Cube", "Light", "Camera"):
            if name in bpy.data.objects:
                bpy.data.objects.remove(bpy.data.objects[name])
        window = bpy.context.window_manager.windows[0]
        area = _view3d(window)
        region = next(r for r in area.regions if r.type == "WINDOW")
        with bpy.context.temp_override(window=window, area=area, region=region):
            if MODE == "fbx":  # File > Import > FBX, then glTF: Blender's own importers
                bpy.ops.import_scene.fbx(filepath=ADULT)
                bpy.ops.import_scene.gltf(filepath=CHILD)
            else:
                # What an animator did before: File > Import > BVH (Mimic) of the adult's clip, of a
                # child rig (not as the source), and of another clip for later.
                bpy.ops.mimic.import_bvh(filepath=ADULT)
                bpy.ops.mimic.import_bvh(filepath=OTHER, use_as_source=False)
                bpy.ops.mimic.import_bvh(filepath=CHILD, use_as_source=False)
        last = bpy.context.view_layer.objects.active
        area.spaces.active.shading.type = "SOLID"
        with bpy.context.temp_override(window=window, area=area, region=region):
            # Looking down on where the walkthrough's table and mug go (Demo Props builds them by a click).
            bpy.ops.view3d.view_axis(type="TOP")
            tmp = [_box_object(t["name"] + ".view", t["figure_size"], t["figure_center"], t["location"])
                   for t in TAGS if "figure_size" in t]
            for obj in bpy.context.view_layer.objects:
                obj.select_set(obj in tmp)
            bpy.ops.view3d.view_selected()
            bpy.ops.object.select_all(action="DESELECT")
            for obj in tmp:
                bpy.data.objects.remove(obj)
        last.select_set(True)  # the last import stays selected, as after File > Import
        bpy.context.view_layer.objects.active = last
        bpy.ops.ed.undo_push(message="test set-up")
        _status["ready"] = True
    except Exception:
        _status["error"] = traceback.format_exc()
    return None


def _view3d(window):
    return max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)


def _rect(r):
    return {"x": r.x, "y": r.y, "width": r.width, "height": r.height}


def _pick_points(area):
    """Window pixels where a click selects the table or the mug (top view): the mug's centre;
    the table's top face at points away from the mug and the adult."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d
    from mathutils import Vector
    region = next(r for r in area.regions if r.type == "WINDOW")
    rv3d = area.spaces.active.region_3d
    points = {}
    for name in ("table_top", "mug_handle", "Cube"):
        obj = bpy.data.objects.get(name)
        if obj is None:
            continue
        corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
        lo = Vector([min(c[i] for c in corners) for i in range(3)])
        hi = Vector([max(c[i] for c in corners) for i in range(3)])
        candidates = [(0.5, 0.5)] if name != "table_top" else [(0.85, 0.2), (0.85, 0.8), (0.15, 0.8), (0.5, 0.15)]
        out = []
        for fx, fy in candidates:
            p = Vector((lo.x + fx * (hi.x - lo.x), lo.y + fy * (hi.y - lo.y), hi.z))
            xy = location_3d_to_region_2d(region, rv3d, p)
            if xy is not None:
                out.append([region.x + xy.x, region.y + xy.y])
        points[name] = out
    return points


def _in_view(area):
    """For the source, the target and the tagged objects: is its bounding box's centre (as
    evaluated now) inside the 3D viewport's view? {name: bool}."""
    from bpy_extras.view3d_utils import location_3d_to_region_2d
    from mathutils import Vector
    region = next(r for r in area.regions if r.type == "WINDOW")
    rv3d = area.spaces.active.region_3d
    s = bpy.context.scene.mimic
    objects = [o for o in (s.source, s.target) if o] + [o for o in bpy.context.scene.objects if "mimic_tag" in o.keys()]
    depsgraph = bpy.context.evaluated_depsgraph_get()
    out = {}
    for obj in objects:
        ev = obj.evaluated_get(depsgraph)
        if obj.type == "ARMATURE":
            points = [ev.matrix_world @ pb.head for pb in ev.pose.bones]
        else:
            points = [ev.matrix_world @ Vector(c) for c in ev.bound_box]
        xy = [location_3d_to_region_2d(region, rv3d, p) for p in points]
        out[obj.name] = all(p is not None and 0 <= p.x < region.width and 0 <= p.y < region.height for p in xy)
    return out


def _timeline_view(window):
    for area in window.screen.areas:
        if area.type == "DOPESHEET_EDITOR":
            region = next(r for r in area.regions if r.type == "WINDOW")
            left = region.view2d.region_to_view(0, 0)[0]
            right = region.view2d.region_to_view(region.width - 1, 0)[0]
            return [left, right]
    return None


def _state():
    scene = bpy.context.scene
    window = bpy.context.window_manager.windows[0]
    areas = []
    for a in window.screen.areas:
        areas.append({"type": a.type, **_rect(a), "regions": [{"type": r.type, **_rect(r)} for r in a.regions]})
    state = {"seq": _status["seq"], "ready": _status["ready"], "error": _status["error"],
             "done_requests": _status["done_requests"], "measured": _status.get("measured"),
             "window": {"width": window.width, "height": window.height}, "areas": areas,
             "ui_scale": bpy.context.preferences.view.ui_scale}
    if not _status["ready"]:
        return state
    area = _view3d(window)
    state["sidebar_shown"] = area.spaces.active.show_region_ui
    state["pick"] = _pick_points(area)
    state["timeline_view"] = _timeline_view(window)
    state["frame"] = {"current": scene.frame_current, "start": scene.frame_start, "end": scene.frame_end}
    state["selected"] = sorted(o.name for o in bpy.context.selected_objects)
    active = bpy.context.view_layer.objects.active
    state["active"] = active.name if active else None
    state["objects"] = {o.name: {"type": o.type, "parent": o.parent.name if o.parent else None,
                                 "parent_bone": o.parent_bone,
                                 "location": list(o.matrix_world.translation),
                                 "collections": [c.name for c in o.users_collection],
                                 "action": (o.animation_data.action.name if o.animation_data and
                                            o.animation_data.action else None),
                                 "props": {k: (v if isinstance(v, (str, int, float)) else str(v))
                                           for k, v in o.items() if k.startswith("mimic_")}}
                        for o in scene.objects}
    state["actions"] = sorted(a.name for a in bpy.data.actions)
    state["in_view"] = _in_view(area)
    ops = bpy.context.window_manager.operators
    state["last_op"] = [ops[-1].bl_idname, ops[-1].as_pointer()] if len(ops) else None
    state["markers"] = sorted([[m.name, m.frame] for m in scene.timeline_markers], key=lambda m: m[1])
    s = scene.mimic
    state["mimic"] = {
        "source": s.source.name if s.source else None, "target": s.target.name if s.target else None,
        "constraint_index": s.constraint_index, "gaze_index": s.gaze_index,
        "constraints": [{k: getattr(c, k) for k in ("cid", "enabled", "frame", "hold_start", "hold_end", "sensor",
                                                   "tag", "type", "error_after") + (("edited",) if hasattr(c, "edited")
                                                                                    else ())}
                        for c in s.constraints],
        "gaze": [{"frame": g.frame, "tag": g.tag} for g in s.gaze],
        "bone_map": [[i.role, i.source_bone, i.target_bone] for i in s.bone_map],
        "messages": getattr(bpy.context.window_manager, "mimic_messages", None),
    }
    rna = scene.mimic.bl_rna.properties
    importer = bpy.ops.mimic.import_bvh.get_rna_type().properties
    state["static"] = {"key_tolerance_unit": rna["key_tolerance"].unit,
                       "importer_props": {p.identifier: getattr(p, "default", None) for p in importer
                                          if p.identifier in ("unit_scale", "detect_units")}}
    return state


def _serve_requests():
    if not os.path.exists(REQUEST):
        return
    try:
        with open(REQUEST) as f:
            req = json.load(f)
    except (OSError, ValueError):
        return
    if req.get("n", 0) <= _status["done_requests"]:
        return
    window = bpy.context.window_manager.windows[0]
    if req.get("redraw"):  # before the driver grabs the window from the X server
        for area in window.screen.areas:
            area.tag_redraw()
    if "measure" in req:
        import blf
        ui_scale = bpy.context.preferences.view.ui_scale
        blf.size(0, 11 * ui_scale)  # the widget font: 11 points (at 72 dpi, Blender 4.0+) times the UI scale
        _status["measured"] = {text: blf.dimensions(0, text)[0] for text in req["measure"]}
    if req.get("quit"):
        bpy.ops.wm.quit_blender()
    _status["done_requests"] = req["n"]


def _probe():
    try:
        _serve_requests()
        _status["seq"] += 1
        _write_json(STATE, _state())
    except Exception:
        _status["error"] = traceback.format_exc()
        try:
            _write_json(STATE, {"seq": _status["seq"], "ready": False, "error": _status["error"]})
        except OSError:
            pass
    return 0.1


bpy.app.timers.register(_setup, first_interval=0.5)
bpy.app.timers.register(_probe, first_interval=0.2, persistent=True)

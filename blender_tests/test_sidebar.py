"""The sidebar's layout, drawn into a recording layout (issue 19; blender_tests/gui/real_clicks.py
drives the real window): what a click cannot safely check."""

import os

import bpy
import pytest

from conftest import REPO


class Recorder:
    """Stands in for bpy.types.UILayout: records prop / prop_search calls of a draw."""

    def __init__(self, calls):
        self.calls = calls

    def __getattr__(self, name):
        def call(*args, **kwargs):
            self.calls.append((name, args, kwargs))
            return Recorder(self.calls)
        return call


def test_bone_map_bones_are_picked_from_the_rigs(clean_scene):
    """The Bone Map's bones are picked from each rig's bones (prop_search), not typed."""
    from mimic.ui import panels
    adult = os.path.join(REPO, "assets", "adult_drink_from_mug.bvh")
    assert bpy.ops.mimic.import_bvh(filepath=adult) == {"FINISHED"}
    assert bpy.ops.mimic.import_bvh(filepath=adult, use_as_source=False) == {"FINISHED"}
    s = bpy.context.scene.mimic
    s.target = bpy.context.scene.objects["adult_drink_from_mug.001"]
    item = s.bone_map.add()
    item.role = "head"
    s.bone_map_index = 0
    calls = []

    class Panel:
        layout = Recorder(calls)

    panels.MIMIC_PT_bone_map.draw(Panel(), bpy.context)
    searches = {args[1]: (args[2], args[3]) for name, args, _ in calls if name == "prop_search"}
    assert searches == {"source_bone": (s.source.data, "bones"), "target_bone": (s.target.data, "bones")}, calls


ADULT = os.path.join(REPO, "assets", "adult_drink_from_mug.bvh")


def _draw(panel_class):
    calls = []

    class Panel:
        layout = Recorder(calls)

    panel_class.draw(Panel(), bpy.context)
    return calls


def test_demo_props_sit_where_the_tags_json_has_them(clean_scene):
    """Demo Props (issue 30): the walkthrough's table and mug from assets/demo_tags.json, origins at
    the contact points; tagged by the buttons and with the mug's threshold, Abstract finds the
    walkthrough's grasp, drink and put-down."""
    from mimic.blender import bridge
    from mimic.core import tags
    assert bpy.ops.mimic.import_bvh(filepath=ADULT) == {"FINISHED"}
    assert bpy.ops.mimic.demo_props() == {"FINISHED"}
    specs = {t.name: t for t in tags.load_json(os.path.join(REPO, "assets", "demo_tags.json"))}
    scene = bpy.context.scene
    for name in ("table_top", "mug_handle"):
        obj = scene.objects[name]
        assert "mimic_tag" not in obj.keys()
        assert max(abs(a - b) for a, b in zip(obj.matrix_world.translation, specs[name].location)) < 1e-6
    for name, kind in (("table_top", "FIXED"), ("mug_handle", "MOBILE")):
        for obj in bpy.context.selected_objects:
            obj.select_set(False)
        scene.objects[name].select_set(True)
        assert bpy.ops.mimic.tag_selected(tag_type=kind) == {"FINISHED"}
    scene.objects["mug_handle"]["mimic_epsilon"] = 0.06
    found = {t.name: t for t in bridge.scene_tags(bpy.context, scene.mimic.source)}
    for name in ("table_top", "mug_handle"):  # the mesh's box is the JSON's figure
        for got, want in ((found[name].figure_center, specs[name].figure_center),
                          (found[name].figure_size, specs[name].figure_size)):
            assert max(abs(a - b) for a, b in zip(got, want)) < 1e-6, (name, got, want)
    assert bpy.ops.mimic.add_mouth() == {"FINISHED"}
    assert bpy.ops.mimic.abstract() == {"FINISHED"}
    assert [(c.tag, c.frame) for c in scene.mimic.constraints] == [
        ("mug_handle", 202), ("mouth", 360), ("table_top", 597)]


def test_target_list_does_not_offer_the_source(clean_scene):
    from mimic.ui import props
    assert bpy.ops.mimic.import_bvh(filepath=ADULT) == {"FINISHED"}
    assert bpy.ops.mimic.import_bvh(filepath=ADULT, use_as_source=False) == {"FINISHED"}
    s = bpy.context.scene.mimic
    other = bpy.context.scene.objects["adult_drink_from_mug.001"]
    assert not props._is_target(s, s.source) and props._is_target(s, other)


def test_picking_a_source_sets_the_scene_range(clean_scene):
    """An FBX or glTF import leaves the scene at 1-250: picking the source sets its action's range."""
    assert bpy.ops.mimic.import_bvh(filepath=ADULT, use_as_source=False, set_scene_timing=False) == {"FINISHED"}
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 250
    scene.mimic.source = scene.objects["adult_drink_from_mug"]
    assert (scene.frame_start, scene.frame_end) == (1, 864)


def test_mouth_goes_into_the_sources_collection(clean_scene):
    assert bpy.ops.mimic.import_bvh(filepath=ADULT) == {"FINISHED"}
    source = bpy.context.scene.mimic.source
    coll = bpy.data.collections.new("Adult")
    bpy.context.scene.collection.children.link(coll)
    for old in list(source.users_collection):
        old.objects.unlink(source)
    coll.objects.link(source)
    assert bpy.ops.mimic.add_mouth() == {"FINISHED"}
    assert [c.name for c in bpy.data.objects["mouth"].users_collection] == ["Adult"]


def test_main_panel_keeps_its_rows_when_a_target_is_picked(clean_scene):
    """The panels below the main one stay put (issue 30: a click aimed at Fixed hit Add Mouth Site
    when the hint row went away); the names get rows of their own, labels above them."""
    from mimic.ui import panels
    assert bpy.ops.mimic.import_bvh(filepath=ADULT) == {"FINISHED"}
    assert bpy.ops.mimic.import_bvh(filepath=ADULT, use_as_source=False) == {"FINISHED"}
    before = _draw(panels.MIMIC_PT_main)
    bpy.context.scene.mimic.target = bpy.context.scene.objects["adult_drink_from_mug.001"]
    after = _draw(panels.MIMIC_PT_main)
    assert [name for name, *_ in before] == [name for name, *_ in after]
    fields = [(args, kwargs) for name, args, kwargs in after if name == "prop"]
    assert [(args[1], kwargs.get("text")) for args, kwargs in fields] == [("source", ""), ("target", "")]


def test_frame_result_keeps_the_selection(clean_scene):
    """Frame Result (issue 30) frames the source, the target and the tags in every 3D viewport
    (in the real window: blender_tests/gui/real_clicks.py, S6), and leaves the selection and the
    active object as they were; with all of them hidden it refuses in one line."""
    assert bpy.ops.mimic.import_bvh(filepath=ADULT) == {"FINISHED"}
    assert bpy.ops.mimic.import_bvh(filepath=ADULT, use_as_source=False) == {"FINISHED"}
    scene = bpy.context.scene
    s = scene.mimic
    s.target = scene.objects["adult_drink_from_mug.001"]
    assert bpy.ops.mimic.demo_props() == {"FINISHED"}
    for obj in bpy.context.selected_objects:
        obj.select_set(False)
    scene.objects["table_top"].select_set(True)
    assert bpy.ops.mimic.tag_selected(tag_type="FIXED") == {"FINISHED"}
    active = bpy.context.view_layer.objects.active
    assert bpy.ops.mimic.frame_result() == {"FINISHED"}
    messages = bpy.context.window_manager.mimic_messages
    assert all(f"'{n}'" in messages for n in ("adult_drink_from_mug", "adult_drink_from_mug.001", "table_top"))
    assert "mug_handle" not in messages  # not tagged
    assert [o.name for o in bpy.context.selected_objects] == ["table_top"]
    assert bpy.context.view_layer.objects.active == active
    for obj in (s.source, s.target, scene.objects["table_top"]):
        obj.hide_set(True)
    with pytest.raises(RuntimeError, match="all hidden"):
        bpy.ops.mimic.frame_result()


def test_near_misses_have_their_place_under_an_empty_list(clean_scene):
    """Near misses (issue 30, item 5): under an empty constraint list, report.near_miss_lines of
    the last run's report, each line wrapped to label rows."""
    import json
    from mimic.ui import panels
    from mimic.core import report
    data = {"near_misses": [{"sensor": "rHand", "tag": "Cube", "distance_m": 0.234, "frame": 203,
                             "threshold_m": 0.15, "to_surface": False, "stopped": True}]}
    line, = report.near_miss_lines(data)
    assert line.startswith("rHand \u2192 Cube: 23.4 cm at frame 203 (epsilon 15 cm)")
    bpy.context.scene.mimic.last_report = json.dumps(data)
    labels = [kwargs["text"] for name, _, kwargs in _draw(panels.MIMIC_PT_constraints) if name == "label"]
    assert len(labels) >= 2 and " ".join(labels) == line and max(map(len, labels)) < len(line)

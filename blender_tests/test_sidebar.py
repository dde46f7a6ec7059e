"""The sidebar's layout, drawn into a recording layout (issue 19; blender_tests/gui/real_clicks.py
drives the real window): what a click cannot safely check."""

import os

import bpy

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
    from mimic import panels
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

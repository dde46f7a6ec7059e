"""Every field of addon/core/settings_schema.py with a panel property is a property of scene.mimic with
the schema's default, and what is set there reaches pipeline.Settings (scene.settings_from_scene).
The command-line side: tests/python/test_settings_schema.py."""

import math

import bpy
import pytest

from mimic.core import pipeline, settings_schema
from mimic.blender.scene import settings_from_scene

PANEL_FIELDS = [f for f in settings_schema.FIELDS if f.prop]
OTHER = {"sensors": ("lHand, head", ["lHand", "head"]), "epsilon": (0.08, 0.08), "smoothing_s": (0.07, 0.07),
         "gaze_cone": (math.radians(20.0), 20.0), "key_tolerance": (2e-4, 2e-4), "surface_gap": (0.05, 0.05)}


def given(f):
    """(the panel's value, the value pipeline.Settings should get): never the default."""
    if f.type is bool:
        return not f.default, not f.default
    if f.choices:
        value = next(c[0] for c in f.choices if c[0] != f.default)
        return value, value
    return OTHER[f.name]


def test_only_floor_height_is_command_line_only():
    assert [f.name for f in settings_schema.FIELDS if not f.prop] == ["floor_height"]


@pytest.mark.parametrize("f", PANEL_FIELDS, ids=[f.name for f in PANEL_FIELDS])
def test_property_with_the_schema_default(clean_scene, f):
    rna = bpy.types.Scene.bl_rna.properties["mimic"].fixed_type.properties[f.prop]
    assert rna.name == f.label and rna.description == f.description
    value = getattr(clean_scene.scene.mimic, f.prop)
    if f.type is list:
        assert value == "" and f.default is None
    elif f.choices:
        assert value == f.default and [i.identifier for i in rna.enum_items] == [c[0] for c in f.choices]
    elif f.type is bool:
        assert value is f.default
    else:
        assert value == pytest.approx(settings_schema.prop_value(f, f.default), rel=1e-6)
        assert getattr(settings_from_scene(clean_scene.scene), f.name) == pytest.approx(f.default, rel=1e-6)


@pytest.mark.parametrize("f", PANEL_FIELDS, ids=[f.name for f in PANEL_FIELDS])
def test_panel_value_reaches_the_settings(clean_scene, f):
    panel_value, value = given(f)
    setattr(clean_scene.scene.mimic, f.prop, panel_value)
    settings = settings_from_scene(clean_scene.scene)
    got = getattr(settings, f.name)
    assert got == pytest.approx(value, rel=1e-6) if isinstance(value, float) else got == value
    defaults = pipeline.Settings()
    for other in settings_schema.FIELDS:  # and nothing else changed
        if other is not f:
            expected = getattr(defaults, other.name)
            got = getattr(settings, other.name)
            assert got == pytest.approx(expected, rel=1e-6) if isinstance(expected, float) else got == expected

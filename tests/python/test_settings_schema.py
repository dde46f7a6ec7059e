"""Every field of addon/core/settings_schema.py is settable from cli.py and from batch.py (passed to
every job's cli.py) and reaches pipeline.Settings and the core with the value given (issue 27:
the test that would have caught batch.py refusing --gaze-cone). The panel side: blender_tests/test_settings_panel.py."""

import contextlib
import dataclasses
import io
import os

import pytest

from conftest import REPO


from mimic import batch, cli  # noqa: E402
from mimic.core import outputs, pipeline, settings_schema
from mimic.core.native import call, core  # noqa: E402

FIELDS = settings_schema.FIELDS
DRINK = os.path.join(REPO, "assets", "adult_drink_from_mug.bvh")
OTHER = {"sensors": ["lHand", "head"], "epsilon": 0.08, "smoothing_s": 0.07, "gaze_cone": 20.0,
         "key_tolerance": 2e-4, "floor_height": 0.02, "surface_gap": 0.05}


def given(f):
    """(command-line words, the value pipeline.Settings should get): never the default."""
    if f.type is bool:
        return [f.flag], not f.default
    if f.choices:
        value = next(c[0] for c in f.choices if c[0] != f.default)
        return [f.flag, value], value
    value = OTHER[f.name]
    return [f.flag, ",".join(value) if f.type is list else repr(value)], value


def settings_of_cli(argv):
    return outputs.settings_from_args(cli.parse_args(["--bvh", DRINK] + argv))


def core_value(native, path):
    for part in path.split("."):
        native = getattr(native, part)
    return native


def test_every_field_has_a_test_value_and_a_flag():
    assert len({f.name for f in FIELDS}) == len({f.flag for f in FIELDS}) == len(FIELDS)
    for f in FIELDS:
        assert f.flag.startswith("--") and (f.type is bool or f.choices or f.name in OTHER), f.name
        assert f.type in (bool, float, str, list) and (f.type is not str or f.choices), f.name


def test_settings_are_the_schema_fields_and_the_bone_map():
    """pipeline.Settings has no setting beside the schema's (spine_assist is not a user setting)."""
    names = [fl.name for fl in dataclasses.fields(pipeline.Settings)]
    assert names == [f.name for f in FIELDS] + ["spine_assist", "source_map", "target_map", "bone_map_file"]
    defaults = pipeline.Settings()
    for f in FIELDS:
        assert getattr(defaults, f.name) == f.default, f.name
        assert getattr(settings_of_cli([]), f.name) == f.default, f.name


@pytest.mark.parametrize("f", FIELDS, ids=[f.name for f in FIELDS])
def test_settable_from_cli(f):
    argv, value = given(f)
    settings = settings_of_cli(argv)
    assert getattr(settings, f.name) == value
    for other in FIELDS:  # and nothing else changed
        if other is not f:
            assert getattr(settings, other.name) == other.default, other.name


@pytest.mark.parametrize("f", FIELDS, ids=[f.name for f in FIELDS])
def test_settable_from_batch(f, tmp_path):
    """batch.py accepts the option and every job's cli.py gets it (and the job's key changes)."""
    argv, value = given(f)
    base = [DRINK, "--out", str(tmp_path), "--target-age", "9"]
    jobs = batch.plan(batch.parse_args(base + argv), blender=False)
    plain = batch.plan(batch.parse_args(base), blender=False)
    assert len(jobs) == 1 and jobs[0]["key"] != plain[0]["key"]
    job_argv = jobs[0]["argv"]
    assert job_argv[-len(argv):] == argv
    settings = outputs.settings_from_args(cli.parse_args(job_argv))
    assert getattr(settings, f.name) == value


@pytest.mark.parametrize("f", FIELDS, ids=[f.name for f in FIELDS])
def test_reaches_the_core(f):
    argv, value = given(f)
    settings = settings_of_cli(argv)
    if f.core is None:
        return  # the add-on's own (sensors: pipeline.abstract; key_tolerance: the bake)
    where, path = f.core.split(":", 1)
    native = {"abstract": settings_schema.abstraction_settings,
              "retarget": pipeline.native_settings}[where](settings)
    got = core_value(native, path)
    assert got == pytest.approx(value) if isinstance(value, float) else got == value


def test_the_core_takes_every_option():
    """The core runs with every abstract option set, and every RetargetSettings path exists."""
    clip = call(core.read_bvh, DRINK, 0.0)
    settings = pipeline.Settings(**{f.name: given(f)[1] for f in FIELDS if f.core and f.core.startswith("abstract:")})
    call(core.abstract, clip.skeleton, clip.motion, [core.Sensor(joint=clip.skeleton.find("lHand"))], [],
         settings_schema.abstraction_settings(settings))
    native = core.RetargetSettings()
    for f in FIELDS:
        if f.core and f.core.startswith("retarget:"):
            core_value(native, f.core.split(":", 1)[1])


def test_a_core_default_that_differs_says_why():
    natives = {"abstract": core.AbstractionSettings(), "retarget": core.RetargetSettings()}
    for f in FIELDS:
        if f.core:
            where, path = f.core.split(":", 1)
            ours = core_value(natives[where], path)
            differs = ours != f.default
            assert bool(f.why) == differs, f"{f.name}: core {ours!r}, add-on {f.default!r}, why {f.why!r}"


@pytest.mark.parametrize("f", [f for f in FIELDS if f.check], ids=[f.name for f in FIELDS if f.check])
def test_cli_refuses_out_of_range(f):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), pytest.raises(SystemExit) as exit_request:
        cli.parse_args(["--bvh", DRINK, f.flag, "-1"])
    words = {"positive": "must be positive", "non_negative": "must be 0 or more"}[f.check]
    assert exit_request.value.code == 2 and err.getvalue() == f"mimic: {f.flag} {words}, got -1.0\n"


def test_choices_are_the_cores_names():
    """Every str field's choices are the core's enum names in the core's order (never re-listed),
    the core refuses any other, and tags.py's types and statuses are the core's too."""
    from mimic.core import tags
    by_field = {"mode": "interpolation_mode", "root_motion": "root_motion"}
    for f in settings_schema.FIELDS:
        if f.choices:
            assert [c[0] for c in f.choices] == core.ENUM_NAMES[by_field[f.name]], f.name
    assert list(tags.TYPES) == core.ENUM_NAMES["tag_type"] == ["SELF", "FIXED", "MOBILE"]
    assert list(tags.STATUSES) == core.ENUM_NAMES["mobile_status"] == ["FREE", "CONSTRAINED"]
    with pytest.raises(RuntimeError, match="differ from the core"):
        settings_schema.core_choices("root_motion", {"scaled": ("S", ""), "walk": ("W", "")})

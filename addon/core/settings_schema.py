"""Every tuning setting of a run, defined once (bpy-free).

From FIELDS are made: pipeline.Settings' fields and defaults, the panel's properties (props.py),
cli.py's options and their range checks, batch.py's pass-through, settings_from_args
(outputs.py), settings_from_scene (scene.py) and what reaches the core (pipeline.py).

A Field's `core` says where its value goes: "abstract:PATH" (an attribute of
core.AbstractionSettings, dotted), "retarget:PATH" (of core.RetargetSettings) or None (used by the add-on
itself). Where the add-on's default differs from the core's, `why` says why.
"""

import math
from dataclasses import dataclass, field

from .native import core


@dataclass(frozen=True)
class Field:
    name: str                  # pipeline.Settings attribute
    type: type                 # float, bool, str (one of choices) or list (of names; comma-separated)
    default: object            # in `unit`; None: not set
    unit: str                  # "m", "s", "deg" or ""
    flag: str                  # cli.py's option; a bool on by default has "--no-..." (store_true)
    help: str                  # cli.py's help
    prop: str | None = None    # scene.mimic's property; None: command line only
    label: str = ""            # the panel's name of it
    description: str = ""      # the panel's tooltip
    panel: dict = field(default_factory=dict)  # more bpy.props keywords (min, soft_max, unit, subtype, ...)
    choices: tuple = ()        # (id, panel name, panel description) of a str field: see core_choices
    check: str | None = None   # cli.py refuses a value that is not "positive" / "non_negative"
    metavar: str | None = None
    core: str | None = None
    why: str = ""              # why the add-on's default is not the core's


def core_choices(enum, labels):
    """A str field's choices: the core's names of `enum` (core.ENUM_NAMES, in the core's order),
    each with its panel name and description from `labels` ({name: (panel name, description)}).
    The names are the core's alone: a label for a name the core lacks, or a core name without a
    label, is an error at import (a test imports this module)."""
    names = core.ENUM_NAMES[enum]
    if set(names) != set(labels):
        raise RuntimeError(f"settings_schema: labels for {enum} {sorted(labels)} differ from the core's {names}")
    return tuple((n, *labels[n]) for n in names)


FIELDS = (
    Field("sensors", list, None, "", "--sensors",
          "comma-separated source bones to track (default: both hands and the head)",
          prop="sensors", label="Sensors",
          description="Comma-separated source bones to track; empty = both hands and the head from the bone map",
          core=None),  # pipeline.abstract's sensors (the core's are joints, not names)
    Field("epsilon", float, 0.15, "m", "--epsilon", "default proximity threshold, metres",
          prop="epsilon", label="Epsilon", description="Default proximity threshold (a tag's mimic_epsilon overrides it)",
          panel={"min": 0.001, "soft_max": 0.5, "unit": "LENGTH"}, check="positive",
          core="abstract:constraints.default_epsilon",
          why="the core's ConstraintSettings.default_epsilon (0.05) is only a fallback for a tag whose own "
              "epsilon is 0; the add-on never leaves one at 0 (pipeline gives every tag without its own this "
              "default), so the core's is never used; the add-on's is 0.15 m, as in the README's tags JSON example"),
    # docs/surfaces.md: on, the generated surface scenes go from recall 0 to 1 and the demo keeps its results.
    Field("surface_contacts", bool, True, "", "--no-surface-contacts",
          "only a tag's site makes a contact, not its figure's surface",
          prop="surface_contacts", label="Surfaces",
          description="A hand stopping anywhere on a tagged object's figure (a table, a wall, a rail) is a contact "
                      "there, not only at the tag's site",
          core="abstract:constraints.surface_contacts"),
    Field("surface_gap", float, 0.07, "m", "--surface-gap",
          "a sensor stopping within this of a tagged figure's surface rests on it (at most the tag's epsilon), metres",
          prop="surface_gap", label="Surface Gap",
          description="How far a resting sensor is from the surface it rests on (a wrist above its palm, an ankle "
                      "above its sole); a tag's own epsilon caps it",
          panel={"min": 0.001, "soft_max": 0.2, "unit": "LENGTH"}, check="positive",
          core="abstract:constraints.surface_epsilon"),
    Field("smoothing_s", float, 0.055, "s", "--smoothing", "trajectory smoothing width, seconds",
          prop="smoothing", label="Smoothing", description="Gaussian width of the trajectory filters, seconds",
          panel={"min": 0.001, "soft_max": 0.3, "unit": "TIME_ABSOLUTE"}, check="positive",
          core="abstract:constraints.smoothing_sigma_s"),
    Field("mode", str, "warp", "", "--mode", "interpolation between constraints",
          prop="mode", label="Interpolation",
          choices=core_choices("interpolation_mode", {
              "warp": ("Warp", "IK corrections as smooth displacement curves on the mapped motion (keeps detail)"),
              "profile": ("Profile", "The paper's joint-space slerp between constraint frames by s-hat")}),
          core="retarget:mode"),
    Field("find_gaze", bool, True, "", "--no-gaze", "do not look for gaze constraints",
          prop="find_gaze", label="Gaze", description="Find and keep gaze constraints", core="abstract:find_gaze"),
    # Visual cone: people turn the head part of the way, the eyes 10-15 degrees more.
    Field("gaze_cone", float, 12.0, "deg", "--gaze-cone",
          "visual cone: an object within this angle of the head's line of sight counts as looked at "
          "(default 12; 0: the line of sight must hit its figure)", metavar="DEGREES",
          prop="gaze_cone", label="Gaze Cone",
          description="An object within this angle of the head's line of sight counts as looked at (the eyes "
                      "turn further than the head); 0: the line of sight must hit its figure",
          panel={"min": 0.0, "max": math.radians(89.0), "subtype": "ANGLE"}, core="abstract:gaze.cone_deg"),
    # At 1e-4 on the CMU clips every joint stays within 0.46 mm of the solved pose with 21-54
    # keys per frame (1e-5: 0.04 mm, 49-79 keys); Blender's "Clean Channels" uses 0.001.
    Field("key_tolerance", float, 1e-4, "m", "--key-tolerance",
          "baked keys stay within this of every frame (quaternion units; metres), constraint frames "
          "exactly; 0 = every frame",
          prop="key_tolerance", label="Key Tolerance",
          description="Baked location keys stay within this distance of every frame's value, rotation keys within "
                      "the same number in quaternion components (0.1 mm: about 0.01 degrees); a key is kept only "
                      "where linear interpolation needs it; constraint frames are keyed exactly. 0 keys every frame",
          panel={"min": 0.0, "soft_max": 1e-3, "precision": 2, "unit": "LENGTH"}, check="non_negative",
          core=None),  # the bake's (bridge.world_motion_keys, control_rig.control_keys)
    Field("plant_feet", bool, True, "", "--no-plant-feet", "do not plant the feet on floor contacts",
          prop="plant_feet", label="Plant Feet",
          description="Heels and toes touching the floor in the source stay planted on the target",
          core="retarget:feet.enabled",
          why="the core's RetargetSettings is the plain retarget, every correction off until its caller asks "
              "(FootPlantSettings.enabled false), so a core caller or test gets only what it asks for; the "
              "add-on asks: planted feet are what its users want, --no-plant-feet turns them off"),
    Field("floor_height", float, None, "m", "--floor-height",
          "floor plane height, metres (default: the source's lowest heel/toe point)",
          core="retarget:feet.floor_height_m"),  # no panel property: the panel always uses the lowest point
    Field("clearance", bool, True, "", "--no-clearance", "let hands pass through tagged figures",
          prop="clearance", label="Clearance",
          description="Reaching hands keep out of tagged figures' boxes (except the one they touch)",
          core="retarget:clearance.enabled",
          why="as plant_feet: the core's ClearanceSettings.enabled is false (the plain retarget); the add-on "
              "keeps hands out of tagged figures unless --no-clearance"),
    Field("root_motion", str, "scaled", "", "--root-motion",
          "the hips' travel: scaled by leg length (default), removed (in-place) or the source's own; "
          "the height above the floor is scaled in every mode",
          prop="root_motion", label="Root Motion",
          description="How the hips travel (their height above the floor is scaled in every mode)",
          choices=core_choices("root_motion", {
              "scaled": ("Scaled", "The hips travel as the source's, scaled by leg length"),
              "in-place": ("In Place", "The travel is removed; the hips sway about the start"),
              "source": ("Source", "The source's own travel, unscaled")}),
          core="retarget:transfer.root_motion"),
)

BY_NAME = {f.name: f for f in FIELDS}
# As cli.py always checked them: "positive" lets nan through (the core refuses it), "0 or more" does not.
CHECKS = {"positive": (lambda v: not v <= 0, "must be positive"),
          "non_negative": (lambda v: v >= 0, "must be 0 or more")}


def negated(f):
    """A bool on by default is set off by its flag (--no-gaze)."""
    return f.type is bool and f.default is True


def dest(f):
    """argparse's attribute of the field's flag."""
    return f.flag[2:].replace("-", "_")


def names(text):
    """A comma-separated list of names (sensors); None when it names none."""
    return [n.strip() for n in text.split(",") if n.strip()] or None if text else None


# --- cli.py and batch.py

def add_arguments(parser, pass_through=False):
    """cli.py's tuning options; pass_through: batch.py's, taken as text and handed to every job's cli.py."""
    for f in FIELDS:
        if f.type is bool:
            parser.add_argument(f.flag, action="store_true", help="as in cli.py" if pass_through else f.help)
        elif pass_through:
            parser.add_argument(f.flag, help="as in cli.py")
        else:
            kwargs = {"type": float} if f.type is float else {}
            if f.choices:
                kwargs["choices"] = tuple(c[0] for c in f.choices)
            if f.metavar:
                kwargs["metavar"] = f.metavar
            parser.add_argument(f.flag, default=f.default, help=f.help, **kwargs)


def check_args(args, error):
    """cli.py's range checks: error(message) for the first value out of range."""
    for f in FIELDS:
        if f.check:
            value = getattr(args, dest(f))
            ok, words = CHECKS[f.check]
            if not ok(value):
                error(f"{f.flag} {words}, got {value}")


def pass_through(args):
    """batch.py's options for every job's cli.py, as given (flags in FIELDS' order)."""
    argv = []
    for f in FIELDS:
        value = getattr(args, dest(f))
        if f.type is bool and value:
            argv.append(f.flag)
        elif f.type is not bool and value is not None:
            argv += [f.flag, str(value)]
    return argv


def from_args(args):
    """pipeline.Settings keywords from cli.py's parsed options."""
    values = {}
    for f in FIELDS:
        value = getattr(args, dest(f))
        values[f.name] = (not value if negated(f) else value) if f.type is bool else \
            names(value) if f.type is list else value
    return values


# --- the panel (props.py, scene.py)

def prop_value(f, value):
    """A value in the field's unit as the panel stores it (angles in radians)."""
    return math.radians(value) if f.unit == "deg" else value


def from_panel(settings):
    """pipeline.Settings keywords from scene.mimic (fields without a panel property keep their default)."""
    values = {}
    for f in FIELDS:
        if f.prop is None:
            continue
        value = getattr(settings, f.prop)
        values[f.name] = names(value) if f.type is list else math.degrees(value) if f.unit == "deg" else value
    return values


# --- the core (pipeline.py)

def set_core_settings(native, settings, where):
    """The fields of a core settings object (core.AbstractionSettings for where="abstract",
    core.RetargetSettings for "retarget") from a pipeline.Settings (InputError for a name the core
    does not know, e.g. a mode)."""
    for f in FIELDS:
        if f.core and f.core.startswith(where + ":"):
            *path, last = f.core.split(":", 1)[1].split(".")
            target = native
            for part in path:
                target = getattr(target, part)
            setattr(target, last, getattr(settings, f.name))


def abstraction_settings(settings):
    """core.abstract's settings (an AbstractionSettings, the core's defaults) from a pipeline.Settings."""
    native = core.AbstractionSettings()
    set_core_settings(native, settings, "abstract")
    return native


def set_retarget_settings(native, settings):
    """core.RetargetSettings' fields from a pipeline.Settings (InputError for a mode it does not know)."""
    set_core_settings(native, settings, "retarget")

"""Mimic's settings and results, kept per scene under scene.mimic (saved in the .blend).

The run settings' defaults are pipeline.Settings' (one definition, shared with cli.py)."""

import bpy

from .pipeline import Settings

_DEFAULTS = Settings()


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


class MimicConstraintItem(bpy.types.PropertyGroup):
    """One spatial constraint found by Abstract; edits here are used by Retarget."""

    cid: bpy.props.IntProperty(name="ID")
    enabled: bpy.props.BoolProperty(name="Enabled", default=True, description="Keep this constraint on the target")
    frame: bpy.props.IntProperty(name="Frame", min=0, description="Clip frame (0-based) of the constraint")
    hold_start: bpy.props.IntProperty(name="Hold Start", min=0)
    hold_end: bpy.props.IntProperty(name="Hold End", min=0)
    sensor: bpy.props.StringProperty(name="Sensor")
    tag: bpy.props.StringProperty(name="Tag")
    type: bpy.props.StringProperty(name="Type")
    action: bpy.props.StringProperty(name="Action")
    distance: bpy.props.FloatProperty(name="Distance", unit="LENGTH")
    location: bpy.props.FloatVectorProperty(name="Location", size=3, unit="LENGTH",
                                            description="World location (FIXED/MOBILE constraints)")
    error_before: bpy.props.FloatProperty(name="Error Before", unit="LENGTH", default=-1.0)
    error_after: bpy.props.FloatProperty(name="Error After", unit="LENGTH", default=-1.0)


class MimicGazeItem(bpy.types.PropertyGroup):
    gid: bpy.props.IntProperty(name="ID")
    enabled: bpy.props.BoolProperty(name="Enabled", default=True)
    frame: bpy.props.IntProperty(name="Frame", min=0)
    tag: bpy.props.StringProperty(name="Tag")
    point: bpy.props.FloatVectorProperty(name="Point", size=3, unit="LENGTH")
    error_after_deg: bpy.props.FloatProperty(name="Error After (deg)", default=-1.0)


class MimicBoneMapItem(bpy.types.PropertyGroup):
    role: bpy.props.StringProperty(name="Role")
    source_bone: bpy.props.StringProperty(name="Source Bone")
    target_bone: bpy.props.StringProperty(name="Target Bone")


class MimicSceneSettings(bpy.types.PropertyGroup):
    source: bpy.props.PointerProperty(
        name="Source", type=bpy.types.Object, poll=_is_armature,
        description="Armature with the captured motion (the primary agent)")
    target: bpy.props.PointerProperty(
        name="Target", type=bpy.types.Object, poll=_is_armature,
        description="Armature to retarget onto (the secondary agent)")
    bvh_scale: bpy.props.FloatProperty(
        name="BVH Scale", default=0.0, min=0.0, soft_max=1.0, precision=5,
        description="Metres per BVH unit when importing; 0 detects the unit from body size")
    sensors: bpy.props.StringProperty(
        name="Sensors", default="",
        description="Comma-separated source bones to track; empty = both hands and the head from the bone map")
    epsilon: bpy.props.FloatProperty(
        name="Epsilon", default=_DEFAULTS.epsilon, min=0.001, soft_max=0.5, unit="LENGTH",
        description="Default proximity threshold (a tag's mimic_epsilon overrides it)")
    smoothing: bpy.props.FloatProperty(
        name="Smoothing", default=_DEFAULTS.smoothing_s, min=0.001, soft_max=0.3, unit="TIME_ABSOLUTE",
        description="Gaussian width of the trajectory filters, seconds")
    mode: bpy.props.EnumProperty(
        name="Interpolation",
        items=[("warp", "Warp", "IK corrections as smooth displacement curves on the mapped motion (keeps detail)"),
               ("profile", "Profile", "The paper's joint-space slerp between constraint frames by s-hat")],
        default=_DEFAULTS.mode)
    find_gaze: bpy.props.BoolProperty(name="Gaze", default=_DEFAULTS.find_gaze,
                                      description="Find and keep gaze constraints")
    key_tolerance: bpy.props.FloatProperty(
        name="Key Tolerance", default=_DEFAULTS.key_tolerance, min=0.0, soft_max=1e-3, precision=6,
        description="Baked keys stay within this of every frame's value (quaternion components; metres): a key "
                    "is kept only where linear interpolation needs it; constraint frames are keyed exactly. "
                    "0 keys every frame")
    plant_feet: bpy.props.BoolProperty(
        name="Plant Feet", default=_DEFAULTS.plant_feet,
        description="Heels and toes touching the floor in the source stay planted on the target")
    clearance: bpy.props.BoolProperty(
        name="Clearance", default=_DEFAULTS.clearance,
        description="Reaching hands keep out of tagged figures' boxes (except the one they touch)")
    root_motion: bpy.props.EnumProperty(
        name="Root Motion",
        items=[("scaled", "Scaled", "The hips travel as the source's, scaled by leg length"),
               ("in-place", "In Place", "The travel is removed; the hips sway about the start"),
               ("source", "Source", "The source's own travel, unscaled")],
        default=_DEFAULTS.root_motion,
        description="How the hips travel (their height above the floor is scaled in every mode)")
    constraints: bpy.props.CollectionProperty(type=MimicConstraintItem)
    constraint_index: bpy.props.IntProperty()
    gaze: bpy.props.CollectionProperty(type=MimicGazeItem)
    gaze_index: bpy.props.IntProperty()
    bone_map: bpy.props.CollectionProperty(type=MimicBoneMapItem)
    bone_map_index: bpy.props.IntProperty()
    abstracted_source: bpy.props.StringProperty(
        description="Name of the source armature the constraint list was found on")
    last_report: bpy.props.StringProperty(description="The last run's report, JSON")


classes = (MimicConstraintItem, MimicGazeItem, MimicBoneMapItem, MimicSceneSettings)


def attach():
    bpy.types.Scene.mimic = bpy.props.PointerProperty(type=MimicSceneSettings)


def detach():
    del bpy.types.Scene.mimic

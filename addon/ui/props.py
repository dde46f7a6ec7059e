"""Mimic's settings and results, kept per scene under scene.mimic (saved in the .blend).

The run settings' properties are made from settings_schema (one definition, shared with cli.py)."""

import bpy

from ..blender import tag_props
from ..blender.scene import remove_markers
from ..core import settings_schema

_EPSILON = settings_schema.BY_NAME["epsilon"].default


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


def _is_target(settings, obj):
    """The Target list: armatures other than the source."""
    return obj.type == "ARMATURE" and obj != settings.source


def _edited(item, _context):
    item.edited = True


class MimicConstraintItem(bpy.types.PropertyGroup):
    """One spatial constraint found by Abstract; edits here are used by Retarget (not by
    Abstract & Retarget, which finds the constraints again). Frames are scene frames."""

    cid: bpy.props.IntProperty(name="ID")
    enabled: bpy.props.BoolProperty(name="Enabled", default=True, update=_edited,
                                    description="Keep this constraint on the target")
    frame: bpy.props.IntProperty(name="Frame", update=_edited, description="Scene frame of the constraint")
    hold_start: bpy.props.IntProperty(name="Hold Start", update=_edited,
                                      description="First scene frame the contact holds")
    hold_end: bpy.props.IntProperty(name="Hold End", update=_edited, description="Last scene frame the contact holds")
    sensor: bpy.props.StringProperty(name="Sensor")
    tag: bpy.props.StringProperty(name="Tag")
    type: bpy.props.StringProperty(name="Type")
    action: bpy.props.StringProperty(name="Action")
    distance: bpy.props.FloatProperty(name="Distance", unit="LENGTH")
    epsilon: bpy.props.FloatProperty(name="Threshold", unit="LENGTH", default=-1.0)
    location: bpy.props.FloatVectorProperty(name="Location", size=3, unit="LENGTH", update=_edited,
                                            description="World location (FIXED/MOBILE constraints)")
    error_before: bpy.props.FloatProperty(name="Error Before", unit="LENGTH", default=-1.0)
    error_after: bpy.props.FloatProperty(name="Error After", unit="LENGTH", default=-1.0)
    edited: bpy.props.BoolProperty(name="Edited", description="Changed in the list since Abstract found it")


class MimicGazeItem(bpy.types.PropertyGroup):
    gid: bpy.props.IntProperty(name="ID")
    enabled: bpy.props.BoolProperty(name="Enabled", default=True, update=_edited)
    frame: bpy.props.IntProperty(name="Frame", update=_edited, description="Scene frame of the gaze constraint")
    tag: bpy.props.StringProperty(name="Tag")
    point: bpy.props.FloatVectorProperty(name="Point", size=3, unit="LENGTH", update=_edited)
    error_after_deg: bpy.props.FloatProperty(name="Error After (deg)", default=-1.0)
    edited: bpy.props.BoolProperty(name="Edited")


class MimicBoneMapItem(bpy.types.PropertyGroup):
    role: bpy.props.StringProperty(name="Role")
    source_bone: bpy.props.StringProperty(name="Source Bone", description="The source's bone for this role")
    target_bone: bpy.props.StringProperty(name="Target Bone", description="The target's bone for this role")


# --- A tag's properties as fields: the custom properties of docs/spec.md §2, read and written in place

_TAG_TYPES = [("NONE", "None", "Not a Mimic tag"), *settings_schema.core_choices("tag_type", {
    "SELF": ("Self", "A site on the source's own body (parented to one of its bones)"),
    "FIXED": ("Fixed", "An object that does not move (table, floor)"),
    "MOBILE": ("Mobile", "An object the character picks up and moves (mug)")})]


def _get_type(self):
    kind = str(self.id_data.get(tag_props.TAG, "NONE")).upper()
    names = [t[0] for t in _TAG_TYPES]
    return names.index(kind) if kind in names else 0


def _set_type(self, value):
    obj = self.id_data
    kind = _TAG_TYPES[value][0]
    if kind == "NONE":
        tag_props.clear(obj)
        return
    obj[tag_props.TAG] = kind
    if kind == "MOBILE" and tag_props.STATUS not in obj.keys():
        obj[tag_props.STATUS] = "FREE"


def _get_status(self):
    return 1 if str(self.id_data.get(tag_props.STATUS, "FREE")).upper() == "CONSTRAINED" else 0


def _set_status(self, value):
    self.id_data[tag_props.STATUS] = ("FREE", "CONSTRAINED")[value]


def _get_use_epsilon(self):
    return tag_props.EPSILON in self.id_data.keys()


def _set_use_epsilon(self, value):
    obj = self.id_data
    if value and tag_props.EPSILON not in obj.keys():
        scene = bpy.context.scene
        obj[tag_props.EPSILON] = float(scene.mimic.epsilon) if hasattr(scene, "mimic") else _EPSILON
    elif not value and tag_props.EPSILON in obj.keys():
        del obj[tag_props.EPSILON]


def _get_epsilon(self):
    value = self.id_data.get(tag_props.EPSILON)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    scene = bpy.context.scene
    return float(scene.mimic.epsilon) if hasattr(scene, "mimic") else _EPSILON


def _set_epsilon(self, value):
    self.id_data[tag_props.EPSILON] = float(value)


def _get_figure(self):
    return str(self.id_data.get(tag_props.FIGURE, ""))


def _set_figure(self, value):
    obj = self.id_data
    if value:
        obj[tag_props.FIGURE] = value
    elif tag_props.FIGURE in obj.keys():
        del obj[tag_props.FIGURE]


class MimicObjectTag(bpy.types.PropertyGroup):
    """Object.mimic_tag_props: the object's tag custom properties (mimic_tag, mimic_status,
    mimic_epsilon, mimic_figure) as fields; nothing is stored besides those properties."""

    type: bpy.props.EnumProperty(name="Type", items=_TAG_TYPES, get=_get_type, set=_set_type,
                                 description="The tag type (custom property mimic_tag)")
    status: bpy.props.EnumProperty(
        name="Status", get=_get_status, set=_set_status,
        items=list(settings_schema.core_choices("mobile_status", {
            "FREE": ("Free", "Lies free at the first frame"),
            "CONSTRAINED": ("In Hand", "Already in the nearest hand at the first frame")})),
        description="A mobile object's status at the first frame (mimic_status)")
    use_epsilon: bpy.props.BoolProperty(name="Own Threshold", get=_get_use_epsilon, set=_set_use_epsilon,
                                        description="This tag has its own proximity threshold (mimic_epsilon); "
                                                    "otherwise the scene's Epsilon is used")
    epsilon: bpy.props.FloatProperty(name="Threshold", get=_get_epsilon, set=_set_epsilon, min=0.001, soft_max=0.5,
                                     unit="LENGTH", description="This tag's proximity threshold (mimic_epsilon)")
    figure: bpy.props.StringProperty(name="Figure", get=_get_figure, set=_set_figure,
                                     description="Object whose bounds are the tag figure (mimic_figure); empty: "
                                                 "the site itself if it has geometry, else its parent")


def _source_changed(settings, context):
    """Another source: the list, its markers and the source bones of the map belong to the old one."""
    name = settings.source.name if settings.source else ""
    if name == settings.picked_source:
        return
    settings.picked_source = name
    if settings.source is not None:
        _frame_range_from(context, settings.source)
    if settings.abstracted_source and settings.abstracted_source != name:
        forget_constraints(context.scene)
    for item in settings.bone_map:
        item.source_bone = ""


def _frame_range_from(context, source):
    """The scene's range becomes the picked source's action's (an FBX or glTF import leaves
    1-250); an armature without an action or with one key leaves it as it is."""
    from ..blender.bridge import source_frame_range
    if source.animation_data is None or source.animation_data.action is None:
        return
    scene = context.scene
    start, end = source_frame_range(context, source)
    if end > start and (scene.frame_start, scene.frame_end) != (start, end):
        scene.frame_start, scene.frame_end = start, end
        if getattr(context, "window", None) is not None:
            from .operators import frame_timelines
            frame_timelines(context)


def _target_changed(settings, _context):
    name = settings.target.name if settings.target else ""
    if name == settings.picked_target:
        return
    settings.picked_target = name
    for item in settings.bone_map:
        item.target_bone = ""


def forget_constraints(scene):
    """Clear the constraint and gaze lists and Mimic's timeline markers."""
    s = scene.mimic
    s.constraints.clear()
    s.gaze.clear()
    s.abstracted_source = ""
    remove_markers(scene)


class MimicSceneSettings(bpy.types.PropertyGroup):
    source: bpy.props.PointerProperty(
        name="Source", type=bpy.types.Object, poll=_is_armature, update=_source_changed,
        description="Armature with the captured motion (the primary agent); its action's frame range is read")
    target: bpy.props.PointerProperty(
        name="Target", type=bpy.types.Object, poll=_is_target, update=_target_changed,
        description="Armature to retarget onto (the secondary agent)")
    constraints: bpy.props.CollectionProperty(type=MimicConstraintItem)
    constraint_index: bpy.props.IntProperty()
    gaze: bpy.props.CollectionProperty(type=MimicGazeItem)
    gaze_index: bpy.props.IntProperty()
    bone_map: bpy.props.CollectionProperty(type=MimicBoneMapItem)
    bone_map_index: bpy.props.IntProperty()
    abstracted_source: bpy.props.StringProperty(
        description="Name of the source armature the constraint list was found on")
    last_report: bpy.props.StringProperty(description="The last run's report, JSON")
    list_frame_start: bpy.props.IntProperty(
        description="Scene frame of the listed constraints' clip frame 0 (the source action's first frame)")
    tag_index: bpy.props.IntProperty()
    picked_source: bpy.props.StringProperty(description="The source's name when it was picked")
    picked_target: bpy.props.StringProperty(description="The target's name when it was picked")


def _setting_property(f):
    """The panel's property of a settings_schema field."""
    kwargs = dict(name=f.label, description=f.description, **f.panel)
    if f.choices:
        return bpy.props.EnumProperty(items=list(f.choices), default=f.default, **kwargs)
    if f.type is bool:
        return bpy.props.BoolProperty(default=f.default, **kwargs)
    if f.type is list:
        return bpy.props.StringProperty(default=", ".join(f.default or ()), **kwargs)
    return bpy.props.FloatProperty(default=settings_schema.prop_value(f, f.default), **kwargs)


def _add_settings(cls, after):
    """The run settings (sensors, epsilon, smoothing, ...) as properties of cls, after its property `after`:
    one per settings_schema field with a panel property."""
    own = cls.__annotations__
    items = list(own.items())
    at = [k for k, _ in items].index(after) + 1
    own.clear()
    own.update(items[:at])
    own.update((f.prop, _setting_property(f)) for f in settings_schema.FIELDS if f.prop)
    own.update(items[at:])


_add_settings(MimicSceneSettings, after="target")


classes = (MimicConstraintItem, MimicGazeItem, MimicBoneMapItem, MimicObjectTag, MimicSceneSettings)


def attach():
    bpy.types.Scene.mimic = bpy.props.PointerProperty(type=MimicSceneSettings)
    bpy.types.Object.mimic_tag_props = bpy.props.PointerProperty(type=MimicObjectTag)
    bpy.types.WindowManager.mimic_messages = bpy.props.StringProperty(
        description="The last Mimic operation's reports, one a line (as in the Info editor)")


def detach():
    del bpy.types.WindowManager.mimic_messages
    del bpy.types.Object.mimic_tag_props
    del bpy.types.Scene.mimic

"""Mimic's settings, kept per scene under scene.mimic."""

import bpy


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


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


classes = (MimicSceneSettings,)


def attach():
    bpy.types.Scene.mimic = bpy.props.PointerProperty(type=MimicSceneSettings)


def detach():
    del bpy.types.Scene.mimic

"""The custom properties that tag an object (docs/spec.md §2) and the rule that finds its figure.

The one place that spells these keys: the scene reader (bridge), the tag writers (tag_objects),
the carried-object copies (bake) and the sidebar (props, panels, operators) all use it.
"""

from ..core.errors import MimicError

TAG = "mimic_tag"  # SELF, FIXED or MOBILE
STATUS = "mimic_status"  # FREE or CONSTRAINED (MOBILE tags; FREE when absent)
EPSILON = "mimic_epsilon"  # metres; the run's epsilon when absent
FIGURE = "mimic_figure"  # the name of the object whose box is the tag's figure
KEYS = (TAG, STATUS, FIGURE, EPSILON)

_GEOMETRY = {"MESH", "CURVE", "SURFACE", "META", "FONT"}


def is_tagged(obj):
    return obj is not None and TAG in obj.keys()


def tagged_objects(scene):
    return [o for o in scene.objects if TAG in o.keys()]


def has_geometry(obj):
    return obj is not None and obj.type in _GEOMETRY


def clear(obj):
    """Remove every tag property of obj (it is no tag afterwards)."""
    for key in KEYS:
        if key in obj.keys():
            del obj[key]


def figure(obj, scene):
    """The object whose shape is obj's figure, or None: the object named by mimic_figure (an error
    naming obj if the scene has no such object), else obj itself if it has geometry, else its
    parent if that has geometry (a site Empty parented to its mesh)."""
    name = obj.get(FIGURE)
    if name is not None:
        found = scene.objects.get(str(name))
        if found is None:
            raise MimicError(f"object '{obj.name}': {FIGURE} '{name}' is not an object in the scene")
        return found
    for candidate in (obj, obj.parent):
        if has_geometry(candidate):
            return candidate
    return None

"""Mimic: retarget motion capture onto characters of another size, keeping its spatial meaning.

This file only registers. Under plain python3 (cli.py without Blender) there is no bpy and
nothing is registered.
"""

bl_info = {
    "name": "Mimic",
    "author": "Mimic developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Mimic; File > Import > BVH (Mimic)",
    "description": "Motion abstraction and mapping with spatial constraints (Bindiganavale & Badler 1998)",
    "category": "Animation",
}

try:
    import bpy
except ImportError:  # plain python3: the bpy-free modules (pipeline, cli) are used directly
    bpy = None

if bpy is not None:
    from .ui import operators, panels, props

    classes = props.classes + operators.classes + panels.classes

    def register():
        for cls in classes:
            bpy.utils.register_class(cls)
        props.attach()
        operators.add_menu_entries()

    def unregister():
        operators.remove_menu_entries()
        props.detach()
        for cls in reversed(classes):
            bpy.utils.unregister_class(cls)

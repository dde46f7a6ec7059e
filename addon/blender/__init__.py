"""Mimic's Blender side: reading scenes and armatures, writing and baking actions, control rigs,
tag properties, scene files; `anim` is the one module that knows Blender's versions."""

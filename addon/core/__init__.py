"""Mimic's bpy-free core: the pipeline, tags, bone-map files, reports, JSON, plots, rig geometry,
settings, errors and the loading of the compiled module. Nothing here imports bpy
(tests/python/test_layers.py imports every module of it with no bpy)."""

"""The second real-click scene's files, made by the test itself (blender_tests/gui/real_clicks.py):

    tools/blender VERSION -b --factory-startup -P blender_tests/gui/make_fbx_scene.py -- OUT SOURCE.bvh TARGET.bvh

OUT/source.fbx: SOURCE.bvh's armature and action through Blender's FBX exporter; OUT/target.glb:
TARGET.bvh's armature (with its action) through the glTF exporter. Both armatures are named
"Armature", as Mixamo's and many exporters' are (the second import becomes "Armature.001").
"""

import os
import sys

import addon_utils
import bpy

OUT, SOURCE, TARGET = sys.argv[sys.argv.index("--") + 1:][:3]
addon_utils.enable("mimic", default_set=False)
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj)
for path, export in ((SOURCE, "source.fbx"), (TARGET, "target.glb")):
    assert bpy.ops.mimic.import_bvh(filepath=path, use_as_source=False) == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    obj.name = "Armature"
    for other in bpy.context.selected_objects:
        other.select_set(False)
    obj.select_set(True)
    out = os.path.join(OUT, export)
    if export.endswith(".fbx"):
        bpy.ops.export_scene.fbx(filepath=out, use_selection=True, bake_anim=True, add_leaf_bones=False)
    else:
        bpy.ops.export_scene.gltf(filepath=out, use_selection=True)
    bpy.data.objects.remove(obj)
    print(f"make_fbx_scene: wrote {out}")

"""Renders a contact sheet of the source and the retargeted target at the key frames.

    tools/blender VERSION -b RESULT.blend -P tools/contact_sheet.py -- --report report.json --out sheet.png

(The bpy module renders Workbench headless; Debian's 4.3 binary needs an X server: xvfb-run -a.)

Both armatures get a simple body (a box per bone, skinned to the bone), the scene is lit and
rendered with Workbench from the side, one row per character (like the paper's Figs. 5 and 6),
one column per key frame: the first frame, each constraint frame, the last frame.
"""

import argparse
import json
import os
import sys
import tempfile

import bpy
import numpy as np


def body_mesh(arm, colour):
    """A box around every bone, weighted 1.0 to that bone, deformed by an Armature modifier."""
    verts, faces, groups = [], [], []
    for bone in arm.data.bones:
        head, tail = np.array(bone.head_local), np.array(bone.tail_local)
        length = np.linalg.norm(tail - head)
        if length < 1e-4:
            continue
        radius = min(0.045, max(0.012, 0.16 * length))
        m = np.array(bone.matrix_local)
        base = len(verts)
        for y in (0.0, length):
            for x, z in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                verts.append(tuple((m @ np.array([x * radius, y, z * radius, 1.0]))[:3]))
        faces += [tuple(base + i for i in f) for f in
                  ((0, 1, 2, 3), (7, 6, 5, 4), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0))]
        groups.append((bone.name, range(base, base + 8)))
    mesh = bpy.data.meshes.new(f"{arm.name}.body")
    mesh.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new(f"{arm.name}.body", mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.matrix_world = arm.matrix_world
    for name, idx in groups:
        vg = obj.vertex_groups.new(name=name)
        vg.add(list(idx), 1.0, "REPLACE")
    mod = obj.modifiers.new("Armature", "ARMATURE")
    mod.object = arm
    obj.color = colour
    return obj


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--report", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--source", required=True, help="source armature object")
    p.add_argument("--target", required=True, help="target armature object")
    p.add_argument("--size", type=int, default=360)
    args = p.parse_args(argv)
    data = json.load(open(args.report))
    scene = bpy.context.scene
    source, target = bpy.data.objects[args.source], bpy.data.objects[args.target]
    last = data["input"]["frames"] - 1
    keys = sorted({0, last} | {c["frame"] for c in data["constraints"] if c.get("enabled", True)})[:7]
    bodies = {source.name: body_mesh(source, (0.55, 0.6, 0.75, 1.0)), target.name: body_mesh(target, (0.95, 0.6, 0.3, 1.0))}

    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "OBJECT"
    scene.display.shading.show_shadows = True
    scene.render.resolution_x = args.size
    scene.render.resolution_y = int(args.size * 1.25)
    scene.render.film_transparent = False
    if scene.world is None:
        scene.world = bpy.data.worlds.new("Sheet World")
    scene.world.color = (0.82, 0.84, 0.87)
    cam_data = bpy.data.cameras.new("Sheet Camera")
    cam_data.type = "ORTHO"
    cam = bpy.data.objects.new("Sheet Camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    # Side view: look along -X at the character's profile and what it reaches for.
    scene.frame_set(scene.frame_start)
    heads = np.array([b.head for b in source.pose.bones])
    centre = np.array([0.0, heads[:, 1].mean() - 0.25, 0.9])
    cam.location = (centre[0] + 4.0, centre[1], centre[2])
    cam.rotation_euler = (np.pi / 2, 0.0, np.pi / 2)
    cam_data.ortho_scale = 2.3

    # Carried objects: the source row shows "<obj>.source", the target row "<obj>.mimic"
    # (both in "Mimic Result"); the tag objects they copy stay hidden.
    copies = {"source": [], "mimic": []}
    for obj in bpy.data.objects:
        for suffix in copies:
            if obj.name.endswith("." + suffix) and obj.name[:-len(suffix) - 1] in bpy.data.objects:
                copies[suffix].append(obj)
                bpy.data.objects[obj.name[:-len(suffix) - 1]].hide_render = True
    tmp = tempfile.mkdtemp()
    tiles = {}
    for row, arm in enumerate((source, target)):
        for suffix, objs in copies.items():
            for obj in objs:
                obj.hide_render = suffix != ("source", "mimic")[row]
        for other in bodies.values():
            other.hide_render = other is not bodies[arm.name]
        for arm_obj in (source, target):
            arm_obj.hide_render = True
        for col, frame in enumerate(keys):
            scene.frame_set(frame + scene.frame_start)
            path = os.path.join(tmp, f"{row}_{col}.png")
            scene.render.filepath = path
            bpy.ops.render.render(write_still=True)
            tiles[row, col] = path

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, len(keys), figsize=(2.2 * len(keys), 5.8))
    labels = {c["frame"]: f"{c['sensor']} > {c['tag']}" for c in data["constraints"]}
    fps = data["input"]["fps"]
    for (row, col), path in tiles.items():
        ax = axes[row, col]
        ax.imshow(plt.imread(path))
        ax.set_xticks([])
        ax.set_yticks([])
        frame = keys[col]
        if row == 0:
            ax.set_title(f"{frame / fps:.2f} s\n{labels.get(frame, 'start' if frame == 0 else 'end')}", fontsize=8)
        if col == 0:
            ax.set_ylabel(["source (adult)", "target (Mimic)"][row])
    fig.tight_layout()
    tmp_out = args.out + ".tmp.png"
    fig.savefig(tmp_out, dpi=110)
    os.replace(tmp_out, args.out)
    print(f"contact sheet: wrote {args.out} ({len(keys)} stages)")


main()

"""cli.py inside Blender: the .blend it writes holds the baked child whose evaluated pose equals
the exported BVH; bad input exits 2 and writes nothing."""

import json
import os
import subprocess

import bpy
import numpy as np

from conftest import BLENDER, REPO, SHARED_DATA

CLI = os.path.join(REPO, "addon", "cli.py")
DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
MOUTH = {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.10, 0.01],
                                 "epsilon": 0.15}]}


def blender(*args):
    return subprocess.run([*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P", CLI, "--", *args],
                          capture_output=True, text=True, timeout=300)


def test_blend_and_bvh_outputs_agree(tmp_path, mimic):
    from mimic.blender import bridge
    from mimic.core.native import core
    tags = tmp_path / "tags.json"
    tags.write_text(json.dumps(MOUTH))
    r = blender("--bvh", DRINK, "--target-age", "9", "--tags", str(tags), "--out", str(tmp_path / "r.blend"),
                "--export-bvh", str(tmp_path / "child.bvh"), "--report", str(tmp_path / "r.json"))
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["constraints"][0]["error_after"] < 1e-3
    bpy.ops.wm.open_mainfile(filepath=str(tmp_path / "r.blend"))
    if not hasattr(bpy.types.Scene, "mimic"):
        mimic.register()
    child = bpy.data.objects["Child"]
    assert child.animation_data.action.name == "cmu_14_37_drink_soda.mimic"
    assert bpy.data.objects["mouth"]["mimic_tag"] == "SELF"
    exported = core.read_bvh(str(tmp_path / "child.bvh"))
    expected, _ = core.forward_kinematics(exported.skeleton, exported.motion)
    # The BVH holds every frame as solved; the .blend's keys stay within the key tolerance (1e-4:
    # every joint within 0.5 mm, tests/python/test_core_bindings.py) and are exact on the
    # constrained chain (the derived child keeps the source's bone names) at the constraint.
    c = data["constraints"][0]
    frames = sorted(set(range(0, 504, 7)) | {c["frame"], *c["hold"]})
    got = bridge.evaluated_heads(bpy.context, child, frames)
    order = [exported.skeleton.find(b.name) for b in child.pose.bones]
    error = np.linalg.norm(got - expected[frames][:, order], axis=2)
    chain, j = [], exported.skeleton.find(c["sensor"])
    while j >= 0:
        chain.append(order.index(j))
        j = exported.skeleton.parents[j]
    at_constraint = error[[frames.index(f) for f in (c["frame"], *c["hold"])]][:, chain].max()
    print(f"\n.blend child vs exported BVH: max {error.max() * 1000:.4f} mm over {len(frames)} frames, "
          f"{at_constraint * 1000:.4f} mm on the constrained chain at the constraint")
    assert error.max() < 5e-4
    assert at_constraint < 1e-5


def test_bad_input_in_blender_exits_2(tmp_path):
    doc = json.loads(json.dumps(MOUTH))
    doc["tags"][0]["bone"] = "skull"
    tags = tmp_path / "tags.json"
    tags.write_text(json.dumps(doc))
    r = blender("--bvh", DRINK, "--target-age", "9", "--tags", str(tags), "--out", str(tmp_path / "r.blend"))
    assert r.returncode == 2
    assert "tag 'mouth': bone 'skull' is not in the source armature" in r.stderr
    assert not (tmp_path / "r.blend").exists()
    r = blender("--source", "Nobody", "--target-age", "9")
    assert r.returncode == 2 and "--source 'Nobody' is not an armature" in r.stderr


def _report_without_timings(path):
    data = json.loads(path.read_text())
    data.pop("timing_s")
    return data


def test_both_forms_of_the_cli_give_the_same_outputs(tmp_path):
    """`tools/blender V -b -P addon/cli.py -- ...` and, in a bpy-module Blender, plain
    `python addon/cli.py ...` in its environment: the same BVH and report (timings aside)."""
    import sys
    if bpy.app.binary_path:
        import pytest
        pytest.skip("a Blender binary: its Python has no bpy module to run cli.py with")
    tags = tmp_path / "tags.json"
    tags.write_text(json.dumps(MOUTH))
    outputs = {}
    for form, command in (("blender -P", [*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P", CLI, "--"]),
                          ("python", [sys.executable, CLI])):
        out = tmp_path / form.replace(" ", "_")
        out.mkdir()
        r = subprocess.run([*command, "--bvh", DRINK, "--target-age", "9", "--tags", str(tags),
                            "--export-bvh", str(out / "child.bvh"), "--report", str(out / "r.json"),
                            "--out", str(out / "r.blend")], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, form + r.stdout[-2000:] + r.stderr[-2000:]
        outputs[form] = ((out / "child.bvh").read_bytes(), _report_without_timings(out / "r.json"))
    (bvh_a, report_a), (bvh_b, report_b) = outputs.values()
    assert bvh_a == bvh_b
    assert report_a == report_b

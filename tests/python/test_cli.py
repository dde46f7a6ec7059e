"""cli.py without Blender (plain python3 + numpy): outputs, exit codes, nothing written on bad input."""

import json
import os
import subprocess

import jsonschema
import numpy as np
import pytest

from mimic.core.native import core
from conftest import REPO, SHARED_DATA

from mimic.core import report  # noqa: E402

CLI = os.path.join(REPO, "addon", "cli.py")
DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")
MOUTH = {"units": "m", "tags": [{"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.10, 0.01],
                                 "epsilon": 0.15}]}


def run(*args):
    return subprocess.run(["/usr/bin/python3", CLI, *args], capture_output=True, text=True, timeout=120)


@pytest.fixture
def tags_file(tmp_path):
    path = tmp_path / "tags.json"
    path.write_text(json.dumps(MOUTH))
    return path


def test_good_run_writes_every_output(tmp_path, tags_file):
    out = tmp_path / "out"
    out.mkdir()
    r = run("--bvh", DRINK, "--target-age", "9", "--tags", str(tags_file), "--export-bvh", str(out / "child.bvh"),
            "--report", str(out / "report.json"), "--plots", str(out / "plots"))
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "report.json").read_text())
    jsonschema.validate(data, report.load_schema())
    assert [(c["sensor"], c["tag"], c["type"]) for c in data["constraints"]] == [("lHand", "mouth", "SELF")]
    c = data["constraints"][0]
    print(f"\nCLI: drink constraint at frame {c['frame']} hold {c['hold']}: before {c['error_before'] * 1000:.1f} mm, "
          f"after {c['error_after'] * 1000:.3f} mm")
    assert c["error_after"] < 1e-3 and c["error_before"] > 0.01
    pngs = sorted(os.listdir(out / "plots"))
    assert "proximity_lHand.png" in pngs and "trajectory_lHand.png" in pngs
    for name in pngs:
        assert (out / "plots" / name).read_bytes().startswith(b"\x89PNG")
    # The exported BVH is the child (in the clip's centimetres), hand on its mouth goal.
    child = core.read_bvh(str(out / "child.bvh"))
    assert child.units == "cm" and child.motion.num_frames == 504
    pos, _ = core.forward_kinematics(child.skeleton, child.motion)
    hand = pos[c["frame"], child.skeleton.find("lHand")]
    assert np.linalg.norm(hand - np.array(c["location"])) < 1e-3
    assert "id" in r.stdout and "mouth" in r.stdout  # the summary table


@pytest.mark.parametrize("edit, message", [
    (lambda t: t["tags"][0].update(type="MOUTH"), "tag 'mouth': unknown type 'MOUTH'"),
    (lambda t: t["tags"][0].update(bone="skull"), "tag 'mouth': bone 'skull' is not in the source armature"),
    (lambda t: t["tags"][0].update(epsilon=-1), "tag 'mouth': epsilon must be a positive number"),
    (lambda t: t.update(units="feet"), "unknown units 'feet'"),
])
def test_bad_tags_exit_2_and_write_nothing(tmp_path, edit, message):
    doc = json.loads(json.dumps(MOUTH))
    edit(doc)
    tags = tmp_path / "tags.json"
    tags.write_text(json.dumps(doc))
    out = tmp_path / "out"
    out.mkdir()
    r = run("--bvh", DRINK, "--target-age", "9", "--tags", str(tags), "--export-bvh", str(out / "c.bvh"),
            "--report", str(out / "r.json"), "--plots", str(out / "plots"))
    assert r.returncode == 2
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert os.listdir(out) == []


@pytest.mark.parametrize("args, message", [
    (["--bvh", "/nonexistent.bvh"], "/nonexistent.bvh: cannot open"),
    (["--bvh", DRINK, "--target-age", "40"], "--target-age must be between 2 and 18"),
    (["--bvh", DRINK, "--report", "/nonexistent/dir/r.json"], "output directory does not exist"),
    (["--bvh", DRINK, "--out", "x.blend"], "--out needs Blender"),
    (["--bvh", DRINK, "--epsilon", "-1"], "--epsilon must be positive"),
    (["--bvh", DRINK, "--key-tolerance", "-0.1"], "--key-tolerance must be 0 or more"),
    (["--bvh", DRINK, "--sensors", "lHand,tail"], "sensor bone 'tail' is not in the source armature"),
    (["--bvh", DRINK, "--target-age", "9", "--target-stature", "1.2"], "not allowed with argument"),
])
def test_bad_arguments_exit_2(args, message):
    r = run(*args)
    assert r.returncode == 2, r.stdout + r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_degenerate_clips(tmp_path):
    text = open(DRINK).read()
    data = text[text.index("\n", text.index("Frame Time:")) + 1:].splitlines()
    head = text[:text.index("Frames:")]
    one = tmp_path / "one.bvh"
    one.write_text(f"{head}Frames: 1\nFrame Time: 0.0083333\n{data[0]}\n")
    r = run("--bvh", str(one), "--target-age", "9")
    assert r.returncode == 2 and "one: the clip has 1 frame; Mimic needs at least 2" in r.stderr
    still = tmp_path / "still.bvh"  # a sensor that never moves: no events, no constraints, no crash
    still.write_text(f"{head}Frames: 300\nFrame Time: 0.0083333\n" + "\n".join([data[0]] * 300) + "\n")
    report_path = tmp_path / "r.json"
    r = run("--bvh", str(still), "--target-age", "9", "--report", str(report_path))
    assert r.returncode == 0, r.stderr
    assert json.loads(report_path.read_text())["constraints"] == []
    binary = tmp_path / "bin.bvh"
    binary.write_bytes(b"\x00\x01garbage")
    r = run("--bvh", str(binary))
    assert r.returncode == 2 and "bin.bvh: not a text file (NUL byte)" in r.stderr


def test_existing_outputs_survive_a_failed_run(tmp_path):
    report_path = tmp_path / "r.json"
    report_path.write_text("previous result")
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\n")
    r = run("--bvh", str(bad), "--report", str(report_path))
    assert r.returncode == 2 and "bad.bvh:line" in r.stderr
    assert report_path.read_text() == "previous result"

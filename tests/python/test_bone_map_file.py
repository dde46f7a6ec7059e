"""Bone-map files: round trip, each refusal with its message, and cli.py --bone-map (no Blender)."""

import json
import os
import subprocess

import pytest

from conftest import REPO, SHARED_DATA


from mimic.core import bone_map_file  # noqa: E402
from mimic.core.errors import MimicError  # noqa: E402

CLI = os.path.join(REPO, "addon", "cli.py")
DRINK = os.path.join(SHARED_DATA, "bvh", "cmu_14_37_drink_soda.bvh")


def run(*args):
    return subprocess.run(["/usr/bin/python3", CLI, *args], capture_output=True, text=True, timeout=120)


def write(tmp_path, doc, name="map.json"):
    path = tmp_path / name
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return str(path)


def test_round_trip(tmp_path):
    path = str(tmp_path / "map.json")
    source, target = {"left_hand": "lHand", "neck": ""}, {"hips": "pelvis", "right_index_2": "index_02_r"}
    bone_map_file.save(path, source, target)
    loaded = bone_map_file.load(path)
    assert (loaded.source, loaded.target, loaded.path) == (source, target, path)
    first = open(path).read()
    bone_map_file.save(path, loaded.source, loaded.target)
    assert open(path).read() == first
    assert json.loads(first)["mimic_bone_map"] == 1
    assert os.listdir(tmp_path) == ["map.json"]  # no temporary file left
    bone_map_file.save(path, target=target)  # one side only
    assert "source" not in json.loads(open(path).read())
    assert bone_map_file.load(path).source == {}


@pytest.mark.parametrize("doc, message", [
    ({"mimic_bone_map": 1, "source": {"elbow": "lHand"}}, "source: unknown role 'elbow'"),
    ({"mimic_bone_map": 1, "target": {"hips": 3}}, "target.hips: the bone must be a string, got int"),
    ({"mimic_bone_map": 1, "source": {"hips": None}}, "source.hips: the bone must be a string, got NoneType"),
    ({"mimic_bone_map": 2, "source": {}}, "'mimic_bone_map' is 2; this Mimic reads version 1"),
    ({"mimic_bone_map": True}, "'mimic_bone_map' is True"),
    ({"source": {"hips": "hip"}}, "'mimic_bone_map' is missing"),
    ({"mimic_bone_map": 1, "sources": {}}, "unknown key 'sources'"),
    ({"mimic_bone_map": 1, "source": ["hips", "hip"]}, "'source' must be an object"),
    ({"mimic_bone_map": 1, "source": {"hips": "hip", "spine": "hip"}}, "source: bone 'hip' is given two roles"),
    ([1, 2], "expected an object"),
    ("{not json", "not valid JSON"),
])
def test_refusals_name_the_file_and_key(tmp_path, doc, message):
    path = write(tmp_path, doc)
    with pytest.raises(MimicError) as err:
        bone_map_file.load(path)
    assert str(err.value).startswith(f"{path}: ") and message in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_file_and_refused_save(tmp_path):
    with pytest.raises(MimicError, match="cannot read"):
        bone_map_file.load(str(tmp_path / "nope.json"))
    path = str(tmp_path / "bad.json")
    with pytest.raises(MimicError, match="unknown role 'elbow'"):
        bone_map_file.save(path, {"elbow": "x"})
    assert not os.path.exists(path)


def test_cli_refuses_a_bone_the_armature_lacks(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    path = write(tmp_path, {"mimic_bone_map": 1, "source": {"left_hand": "lWrist"}})
    r = run("--bvh", DRINK, "--target-age", "9", "--bone-map", path, "--report", str(out / "r.json"),
            "--export-bvh", str(out / "c.bvh"))
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip()
    assert "\n" not in line and path in line and "left_hand" in line and "lWrist" in line, line
    assert os.listdir(out) == []
    r = run("--bvh", DRINK, "--target-age", "9", "--bone-map", write(tmp_path, {"mimic_bone_map": 1, "x": 1}, "x.json"),
            "--report", str(out / "r.json"))
    assert r.returncode == 2 and "unknown key 'x'" in r.stderr and os.listdir(out) == []


def test_cli_applies_a_map_file(tmp_path):
    # The source's neck forced unmapped and the target's left clavicle moved to the chest's bone:
    # the report shows both, and the presets of both rigs.
    path = write(tmp_path, {"mimic_bone_map": 1, "source": {"neck": ""}, "target": {"left_clavicle": ""}})
    report_path = tmp_path / "r.json"
    r = run("--bvh", DRINK, "--target-age", "9", "--bone-map", path, "--report", str(report_path))
    assert r.returncode == 0, r.stderr
    data = json.loads(report_path.read_text())["input"]
    assert data["bone_map"]["neck"] == [None, "neck"]
    assert data["bone_map"]["left_clavicle"] == ["lCollar", None]
    assert data["source_preset"] == "cmu_daz" and data["target_preset"] == "cmu_daz"
    assert "neck" in data["missing_roles"]["source"] and "neck" not in data["missing_roles"]["target"]
    assert "left_clavicle" in data["missing_roles"]["target"]
    r = run("--bvh", DRINK, "--target-age", "9", "--report", str(report_path))
    assert json.loads(report_path.read_text())["input"]["bone_map"]["neck"] == ["neck", "neck"]

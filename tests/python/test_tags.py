"""Tags JSON (docs/spec.md §6): good files parse in metres; every bad value is named."""

import json
import os
import random

import pytest

from conftest import REPO

from mimic.core import tags  # noqa: E402  (bpy-free: the package's __init__ registers nothing without bpy)
from mimic.core.errors import MimicError  # noqa: E402

GOOD = {"units": "m", "tags": [
    {"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, 0.02, 0.10], "epsilon": 0.14},
    {"name": "mug_handle", "type": "MOBILE", "location": [0.4, -0.3, 0.9], "figure_size": [0.09, 0.09, 0.11],
     "status": "FREE"},
    {"name": "table_top", "type": "FIXED", "location": [0.5, -0.4, 0.75], "figure_size": [1.2, 0.8, 0.04],
     "figure_center": [0.5, -0.4, 0.73]},
]}


def test_good_file_parses(tmp_path):
    path = tmp_path / "tags.json"
    path.write_text(json.dumps(GOOD))
    result = tags.load_json(str(path), bone_names={"head", "hip"})
    assert [t.name for t in result] == ["mouth", "mug_handle", "table_top"]
    assert result[0].offset == (0, 0.02, 0.10) and result[0].epsilon == 0.14
    assert result[1].figure_center == (0.4, -0.3, 0.9)
    assert result[2].figure_center == (0.5, -0.4, 0.73)


def test_units_scale_every_length():
    doc = json.loads(json.dumps(GOOD))
    doc["units"] = "cm"
    result = tags.parse(doc)
    assert result[0].epsilon == pytest.approx(0.0014)
    assert result[1].location == pytest.approx((0.004, -0.003, 0.009))


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["tags"][0].update(type="BODY"), "tag 'mouth': unknown type 'BODY'"),
    (lambda d: d["tags"][0].update(bone="skull"), "tag 'mouth': bone 'skull' is not in the source armature"),
    (lambda d: d["tags"][0].pop("bone"), "tag 'mouth': a SELF tag needs the source bone"),
    (lambda d: d["tags"][1].pop("location"), "tag 'mug_handle': a MOBILE tag needs a location"),
    (lambda d: d["tags"][1].update(location=[1, 2]), "tag 'mug_handle': location must be a list of three"),
    (lambda d: d["tags"][1].update(status="HELD"), "tag 'mug_handle': unknown status 'HELD'"),
    (lambda d: d["tags"][2].update(status="CONSTRAINED"), "tag 'table_top': only MOBILE tags can start CONSTRAINED"),
    (lambda d: d["tags"][0].update(epsilon=-0.1), "tag 'mouth': epsilon must be a positive number"),
    (lambda d: d["tags"][0].update(epsilon="big"), "tag 'mouth': epsilon must be a number"),
    (lambda d: d["tags"][2].update(colour="red"), "tag 'table_top': unknown field 'colour'"),
    (lambda d: d["tags"][2].pop("type"), "tag 'table_top': missing type"),
    (lambda d: d["tags"][1].update(name="mouth"), "tag 'mouth': duplicate tag name"),
    (lambda d: d.update(units="furlong"), "unknown units 'furlong'"),
    (lambda d: d.update(tags={}), "'tags' must be a list"),
    (lambda d: d["tags"][1].update(figure_size=[0.1, 0, 0.1]), "figure_size must be positive"),
])
def test_bad_values_are_named(edit, message):
    doc = json.loads(json.dumps(GOOD))
    edit(doc)
    with pytest.raises(MimicError, match=message):
        tags.parse(doc, "tags.json", bone_names={"head"})


def test_unreadable_files(tmp_path):
    with pytest.raises(MimicError, match="missing.json: cannot read"):
        tags.load_json(str(tmp_path / "missing.json"))
    bad = tmp_path / "bad.json"
    bad.write_text("{\"units\": \"m\", \"tags\": [")
    with pytest.raises(MimicError, match="bad.json: not valid JSON"):
        tags.load_json(str(bad))
    binary = tmp_path / "bin.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(MimicError, match="bin.json: not valid JSON"):
        tags.load_json(str(binary))


def _mutate(value, rng):
    """One random edit of a JSON value: the mutation fuzzer's move set."""
    choices = [None, True, -1, 0, 1e308, float("nan"), "", "SELF", [], {}, [1, 2, 3], "x" * 1000]
    if isinstance(value, dict) and value and rng.random() < 0.7:
        key = rng.choice(sorted(value))
        if rng.random() < 0.2:
            del value[key]
        else:
            value[key] = _mutate(value[key], rng)
        return value
    if isinstance(value, list) and value and rng.random() < 0.7:
        i = rng.randrange(len(value))
        value[i] = _mutate(value[i], rng)
        return value
    return rng.choice(choices)


def test_mutation_fuzz_only_ever_raises_mimic_error():
    rng = random.Random(1998)
    outcomes = {"ok": 0, "refused": 0}
    for _ in range(3000):
        doc = json.loads(json.dumps(GOOD))
        for _ in range(rng.randint(1, 4)):
            doc = _mutate(doc, rng)
        try:
            tags.parse(doc, "fuzz.json", bone_names={"head"})
            outcomes["ok"] += 1
        except MimicError as err:
            assert "\n" not in str(err)
            outcomes["refused"] += 1
    print(f"\ntags JSON mutation fuzz: {outcomes}")
    assert outcomes["refused"] > 1000


def test_prop_boxes_put_the_origin_on_the_site():
    """Demo Props' boxes (issue 30): the figure around the tag site, the origin at the site; a
    rotated figure keeps its axes; SELF tags have no prop."""
    specs = tags.load_json(os.path.join(REPO, "assets", "demo_tags.json"))
    boxes = {b.name: b for b in tags.prop_boxes(specs)}
    assert sorted(boxes) == ["mug_handle", "table_top"]
    for t in specs:
        if t.name not in boxes:
            assert t.type == "SELF"
            continue
        box = boxes[t.name]
        assert box.origin == t.location and box.type == t.type and len(box.corners) == 8
        for i in range(3):
            lo, hi = min(c[i] for c in box.corners), max(c[i] for c in box.corners)
            assert hi - lo == pytest.approx(t.figure_size[i])
            assert (lo + hi) / 2 + t.location[i] == pytest.approx(t.figure_center[i])
    turned = tags.TagSpec("shelf", "FIXED", location=(1.0, 0.0, 0.0), figure_center=(1.0, 0.0, 0.0),
                          figure_size=(2.0, 1.0, 1.0), figure_axes=((0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)))
    (box,) = tags.prop_boxes([turned])
    assert max(abs(c[1]) for c in box.corners) == pytest.approx(1.0)  # the 2 m side along world Y
    assert max(abs(c[0]) for c in box.corners) == pytest.approx(0.5)
    # each face of BOX_FACES is a planar quad: its four corners share one coordinate
    for face in tags.BOX_FACES:
        assert any(len({round(box.corners[v][i], 9) for v in face}) == 1 for i in range(3))

"""Report writing (atomic, JSON-safe, schema-valid) and the two figures (real PNGs with data)."""

import json
import os

import jsonschema
import numpy as np
import pytest


from mimic.core import plots, report  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _example():
    return {"input": {"frames": 10, "fps": 120.0, "units": "cm", "bone_map": {"hand_l": ["lHand", "hand_l"]},
                      "source_preset": "cmu_daz", "target_preset": "unreal_ue4",
                      "missing_roles": {"source": ["upper_chest"], "target": []}},
            "constraints": [{"id": 0, "frame": 4, "hold": [3, 6], "sensor": "lHand", "tag": "mouth", "type": "SELF",
                             "location": np.array([0.1, 0.2, 1.4]), "distance": np.float64(0.05),
                             "error_before": 0.04, "error_after": float("nan")}],
            "gaze": [], "warnings": [], "timing_s": {"abstract": 0.01}}


def test_report_is_json_safe_and_valid(tmp_path):
    path = tmp_path / "r.json"
    report.write_json(str(path), _example())
    data = json.loads(path.read_text())
    assert data["constraints"][0]["location"] == [0.1, 0.2, 1.4]
    assert data["constraints"][0]["error_after"] is None  # NaN is not JSON
    jsonschema.validate(data, report.load_schema())
    data["constraints"][0]["type"] = "BODY"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(data, report.load_schema())


def _native_nodes(node, path=()):
    """Every schema node with an x-native annotation, with its path."""
    if isinstance(node, dict):
        if "x-native" in node or "x-native-keys" in node:
            yield path, node
        for k, v in node.items():
            yield from _native_nodes(v, path + (k,))


def test_native_sections_come_from_the_bound_structs_by_the_schema_alone():
    """Each section the schema marks x-native is made from a bound core struct (here the core's
    defaults), has every property the schema lists and is valid; a struct field renamed in C++
    fails here, not in a user's report."""
    from mimic.core.native import core
    schema = report.load_schema()
    assert {p for p, _ in _native_nodes(schema) if len(p) == 2} == {("properties", k) for k in ("feet", "body",
                                                                                                 "clearance")}
    result = core.RetargetResult()  # every report at the core's defaults
    for key in ("feet", "body", "clearance"):
        node = schema["properties"][key]
        section = report._convert(report._native(result, key, node), node, ("properties", key))
        assert list(section) == list(node["properties"]), key  # every property, in the schema's order
        if key != "feet":  # an unmeasured FootReport has no skate rate (0); it is never written
            jsonschema.validate(section, node)
    body = report._convert(result.body, schema["properties"]["body"], ("properties", "body"))
    assert list(body["limbs"]) == core.BODY_POINT_NAMES
    assert report.native_sections(result) == {"body": body}
    goal = report.native_fields(core.GoalReport(), "constraints")
    assert goal == {"error_before": 0.0, "error_after": 0.0, "reached": False, "surface_moved_m": 0.0}
    assert report.native_fields(core.GazeReport(), "gaze") == {"error_before_deg": 0.0, "error_after_deg": 0.0}


def test_failed_write_keeps_the_old_report(tmp_path):
    path = tmp_path / "r.json"
    path.write_text("old")
    with pytest.raises(TypeError):
        report.write_json(str(path), {"bad": object()})
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == ["r.json"]


def test_plots_are_pngs(tmp_path):
    t = np.arange(240) / 120.0
    d = np.abs(np.sin(t * 2)) * 0.5
    p1 = tmp_path / "proximity.png"
    plots.proximity(str(p1), 120.0, "lHand", {"mouth": d}, [10, 100, 200],
                    [{"frame": 100, "hold": [95, 130], "tag": "mouth"}], {"mouth": 0.1})
    path = np.stack([t, np.sin(t), np.cos(t)], axis=1)
    p2 = tmp_path / "trajectory.png"
    plots.trajectory(str(p2), "lHand", path, path * 0.9, [((0.5, 0.5, 0.5), "c0 mouth")], source=path * 1.1)
    for p in (p1, p2):
        data = p.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 20000

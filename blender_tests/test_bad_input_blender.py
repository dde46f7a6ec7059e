"""The bad-input corpus (tests/bad_input/cases.json) inside Blender: (a) cli.py in headless
Blender exits as the manifest says with one 'mimic: ' line and writes nothing; (b) the operators
(Import BVH, Abstract & Retarget) report the very same message, and the source action, the other
actions and the tag objects are unchanged afterwards, also after failures."""

import json
import os
import re
import subprocess

import bpy
import numpy as np
import pytest

from conftest import BLENDER, REPO

CLI = os.path.join(REPO, "addon", "cli.py")
CORPUS = os.path.join(REPO, "tests", "bad_input")
CASES = json.load(open(os.path.join(CORPUS, "cases.json")))["cases"]
PREVIOUS = b"previous result\n"
_cli_messages = {}  # case id -> the CLI's one-line message (without "mimic: "), for the operator tests


def record(kind, case_id, **outcome):
    """With MIMIC_OUTCOMES_DIR set, append what was observed (for tests/bad_input/make_table.py)."""
    directory = os.environ.get("MIMIC_OUTCOMES_DIR")
    if directory:
        os.makedirs(directory, exist_ok=True)
        with open(os.path.join(directory, f"{kind}.jsonl"), "a", encoding="utf-8") as f:
            f.write(json.dumps(dict(id=case_id, **outcome)) + "\n")


def cli_args(case, out_dir):
    args = ["--bvh", os.path.join(CORPUS, case["bvh"])]
    if case.get("tags"):
        args += ["--tags", os.path.join(CORPUS, case["tags"])]
    if case.get("target_bvh"):
        args += ["--target-bvh", os.path.join(CORPUS, case["target_bvh"])]
    else:
        args += ["--target-age", "9"]
    return args + ["--report", os.path.join(out_dir, "report.json"), "--export-bvh", os.path.join(out_dir, "child.bvh"),
                   "--out", os.path.join(out_dir, "result.blend")]


def blender_cli(args):
    return subprocess.run([*BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "-P", CLI, "--", *args],
                          capture_output=True, text=True, timeout=300)


def cli_message(case, tmp_path):
    """Runs the case through cli.py in Blender (once per session) and checks it; returns the message."""
    if case["id"] in _cli_messages:
        return _cli_messages[case["id"]]
    out = tmp_path / "cli_out"
    out.mkdir()
    (out / "report.json").write_bytes(PREVIOUS)
    r = blender_cli(cli_args(case, str(out)))
    ours = [line for line in r.stderr.splitlines() if line.startswith("mimic: ")]
    record("cli_blender", case["id"], exit=r.returncode, mimic_lines=len(ours), message=ours[0] if ours else "",
           previous_intact=(out / "report.json").read_bytes() == PREVIOUS, files=sorted(os.listdir(out)))
    assert r.returncode == case["exit"], r.stdout[-2000:] + r.stderr[-2000:]
    message = None
    if case["exit"] == 2:
        assert len(ours) == 1, r.stderr
        assert "Traceback" not in r.stderr, r.stderr
        assert re.search(case["message"], ours[0]), ours[0]
        assert (out / "report.json").read_bytes() == PREVIOUS
        assert sorted(os.listdir(out)) == ["report.json"]
        message = ours[0][len("mimic: "):]
    else:
        assert re.search(case["message"], r.stdout + r.stderr)
        assert sorted(os.listdir(out)) == ["child.bvh", "report.json", "result.blend"]
    _cli_messages[case["id"]] = message
    return message


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_cli_in_blender(tmp_path, case):
    cli_message(case, tmp_path)


# --- The operators --------------------------------------------------------------------------

def snapshot():
    """Everything a failed (or any) run must not change: every action's keys, every object's
    world matrix, parent and custom properties."""
    actions = {}
    from mimic.blender import anim
    for a in bpy.data.actions:
        for fc in anim.all_fcurves(a):
            co = np.empty(2 * len(fc.keyframe_points))
            fc.keyframe_points.foreach_get("co", co)
            actions[(a.name, fc.data_path, fc.array_index)] = co
    objects = {}
    for o in bpy.data.objects:
        props = {k: (o[k] if isinstance(o[k], (str, int, float)) else repr(o[k])) for k in o.keys()}
        objects[o.name] = (np.array(o.matrix_world), o.parent.name if o.parent else None, o.parent_bone,
                           props, o.animation_data.action.name if o.animation_data and o.animation_data.action else None)
    return actions, objects


def assert_unchanged(before, after, allow_new_objects=(), retargeted=None):
    actions_b, objects_b = before
    actions_a, objects_a = after
    for key, co in actions_b.items():
        assert key in actions_a, f"action curve {key} disappeared"
        assert np.array_equal(co, actions_a[key]), f"action curve {key} changed"
    for name, (matrix, parent, parent_bone, props, action) in objects_b.items():
        assert name in objects_a, f"object '{name}' disappeared"
        m, p, pb, pr, act = objects_a[name]
        assert np.allclose(matrix, m, atol=1e-9), f"object '{name}' moved"
        if name == retargeted:  # its new action "<clip>.mimic"; the old actions' keys are compared above
            action = act
        assert (parent, parent_bone, props, action) == (p, pb, pr, act), f"object '{name}' changed"
    new = set(objects_a) - set(objects_b) - set(allow_new_objects)
    assert not new, f"objects added: {sorted(new)}"


@pytest.fixture
def base_scene(clean_scene):
    """A source from good.bvh with its tags, a child target holding another action."""
    from mimic.blender import anim, bridge, tag_objects
    from mimic.core import pipeline, tags
    assert bpy.ops.mimic.import_bvh(filepath=os.path.join(CORPUS, "good.bvh")) == {"FINISHED"}
    adult = bpy.context.scene.mimic.source
    tag_objects.add_tag_objects(bpy.context, tags.load_json(os.path.join(CORPUS, "tags_good.json")), adult)
    clip = pipeline.Clip(*bridge.read_source(bpy.context, adult)[:2])
    child = bridge.create_armature(bpy.context, "Child", pipeline.make_target(clip, age=9)[0])
    other = bpy.data.actions.new("Child wave")
    fc = anim.curves_for_writing(child, other, assign=False).new('pose.bones["head"].rotation_quaternion', 1, "head")
    fc.keyframe_points.add(3)
    fc.keyframe_points.foreach_set("co", [1, 0.0, 10, 0.2, 20, 0.0])
    other.use_fake_user = True
    bpy.context.scene.mimic.source = adult
    bpy.context.scene.mimic.target = child
    return adult, child


def _operator_error(op, case_id=None, **kwargs):
    with pytest.raises(RuntimeError) as info:
        op(**kwargs)
    text = str(info.value).strip()
    if case_id:
        record("operator", case_id, result="CANCELLED", message=text)
    assert text.startswith("Error: "), text
    assert "\n" not in text, text
    return text[len("Error: "):]


OPERATOR_CASES = [c for c in CASES if c["operator"]]


@pytest.mark.parametrize("case", OPERATOR_CASES, ids=[c["id"] for c in OPERATOR_CASES])
def test_operators_report_the_cli_message_and_change_nothing(tmp_path, base_scene, case):
    adult, child = base_scene
    expected = cli_message(case, tmp_path)
    as_target = bool(case.get("target_bvh"))
    if case["operator"] == "abstract_retarget" and not as_target:
        # The imported clip becomes the source: the adult's SELF site would be refused first.
        bpy.data.objects.remove(bpy.data.objects["mouth"])
    before = snapshot()
    counts = (len(bpy.data.armatures), len(bpy.data.actions))
    s = bpy.context.scene.mimic
    path = os.path.join(CORPUS, case["target_bvh"] if as_target else case["bvh"])
    new_objects = []
    if case["operator"] == "import_bvh":
        if case["exit"] == 2:
            assert _operator_error(bpy.ops.mimic.import_bvh, case["id"], filepath=path) == expected
            assert (len(bpy.data.armatures), len(bpy.data.actions)) == counts
        else:
            assert bpy.ops.mimic.import_bvh(filepath=path) == {"FINISHED"}
            record("operator", case["id"], result="FINISHED", message=f"imported {s.source.name}")
            new_objects.append(s.source.name)
    else:
        assert bpy.ops.mimic.import_bvh(filepath=path, use_as_source=not as_target,
                                        set_scene_timing=not as_target) == {"FINISHED"}
        imported = bpy.context.view_layer.objects.active
        new_objects.append(imported.name)
        if as_target:
            s.target = imported
        before_run = snapshot()
        if case["exit"] == 2:
            assert _operator_error(bpy.ops.mimic.abstract_retarget, case["id"]) == expected
            assert_unchanged(before_run, snapshot())
            assert not any(a.name.endswith(".mimic") for a in bpy.data.actions)
        else:
            assert bpy.ops.mimic.abstract_retarget() == {"FINISHED"}
            record("operator", case["id"], result="FINISHED",
                   message=f"{len(json.loads(s.last_report)['constraints'])} constraints")
            new_objects += [o.name for o in bpy.data.objects if o.name.endswith((".mimic", ".source"))]
    assert_unchanged(before, snapshot(), allow_new_objects=new_objects, retargeted=s.target.name)
    record("unchanged", case["id"], ok=True)


def _chain_bvh(path, joints):
    """A BVH whose hierarchy is one chain of `joints` joints (no character), two frames."""
    lines = ["HIERARCHY", "ROOT j0", "{", "OFFSET 0 0 0", "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"]
    for i in range(1, joints):
        lines += [f"JOINT j{i}", "{", "OFFSET 0 1 0", "CHANNELS 3 Zrotation Xrotation Yrotation"]
    lines += ["End Site", "{", "OFFSET 0 1 0", "}"] + ["}"] * joints
    values = " ".join(["0"] * (6 + 3 * (joints - 1)))
    lines += ["MOTION", "Frames: 2", "Frame Time: 0.0333333", values, values]
    path.write_text("\n".join(lines) + "\n")


def test_a_20000_joint_chain_is_refused_before_anything_is_built(tmp_path, clean_scene):
    """cli.py in Blender refuses a clip that cannot be a character before building its armature
    (building 20,000 bones took 153 s on Blender 3.4 before the refusal): the refusal names the
    missing roles, as without Blender, and comes in seconds, not minutes."""
    import time
    path = tmp_path / "chain.bvh"
    _chain_bvh(path, 20000)
    start = time.perf_counter()
    r = blender_cli(["--bvh", str(path), "--target-age", "9", "--report", str(tmp_path / "r.json")])
    elapsed = time.perf_counter() - start
    print(f"\n20,000-joint chain refused by cli.py in Blender in {elapsed:.1f} s (Blender's start-up included)")
    assert r.returncode == 2, r.stderr[-2000:]
    assert "source 'chain' armature: cannot find bones for spine, head" in r.stderr
    assert not (tmp_path / "r.json").exists()
    assert elapsed < 30.0  # minutes when the armature is built first

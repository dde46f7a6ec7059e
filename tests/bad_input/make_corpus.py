#!/usr/bin/env python3
"""Writes the bad-input corpus beside this script (deterministic; the files are checked in).

    /usr/bin/python3 tests/bad_input/make_corpus.py

Every BVH case is a small edit of `good.bvh`, a synthetic 19-joint humanoid in centimetres
(CMU joint names, 48 frames at 120 fps, the right hand reaching forward and back). The cases
that *claim* something big stay small: `frames_absurd*.bvh` claim two billion frames and hold a
few; `deep_nesting.bvh` nests 5,000 joints in about 120 kB. `cases.json` (written by hand)
says what each case must do.
"""

import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
FRAMES = 48

# name, parent, offset (cm, Y up), has rotation channels, end site
JOINTS = [
    ("hip", None, (0, 95, 0)),
    ("abdomen", "hip", (0, 8, 0)),
    ("chest", "abdomen", (0, 18, 0)),
    ("neck", "chest", (0, 22, 0)),
    ("head", "neck", (0, 8, 0)),
    ("rCollar", "chest", (-3, 18, 0)),
    ("rShldr", "rCollar", (-15, 0, 0)),
    ("rForeArm", "rShldr", (-28, 0, 0)),
    ("rHand", "rForeArm", (-25, 0, 0)),
    ("lCollar", "chest", (3, 18, 0)),
    ("lShldr", "lCollar", (15, 0, 0)),
    ("lForeArm", "lShldr", (28, 0, 0)),
    ("lHand", "lForeArm", (25, 0, 0)),
    ("rThigh", "hip", (-9, -3, 0)),
    ("rShin", "rThigh", (0, -43, 0)),
    ("rFoot", "rShin", (0, -42, 0)),
    ("lThigh", "hip", (9, -3, 0)),
    ("lShin", "lThigh", (0, -43, 0)),
    ("lFoot", "lShin", (0, -42, 0)),
]
END_SITES = {"head": (0, 15, 0), "rHand": (-8, 0, 0), "lHand": (8, 0, 0), "rFoot": (0, -5, 12),
             "lFoot": (0, -5, 12)}


def hierarchy(channels=None):
    """HIERARCHY text; channels maps joint name -> channel line (default: Z X Y rotations)."""
    channels = channels or {}
    children = {name: [] for name, _, _ in JOINTS}
    for name, parent, _ in JOINTS:
        if parent:
            children[parent].append(name)
    offsets = {name: off for name, _, off in JOINTS}
    lines = ["HIERARCHY"]

    def emit(name, depth):
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {name}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}  OFFSET {' '.join(f'{v:g}' for v in offsets[name])}")
        default = ("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation" if depth == 0
                   else "CHANNELS 3 Zrotation Xrotation Yrotation")
        lines.append(f"{pad}  {channels.get(name, default)}")
        for child in children[name]:
            emit(child, depth + 1)
        if name in END_SITES:
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {' '.join(f'{v:g}' for v in END_SITES[name])}",
                          f"{pad}  }}"])
        lines.append(f"{pad}}}")

    emit("hip", 0)
    return "\n".join(lines) + "\n"


def frame_values(f):
    """One frame: root position (cm) then Z X Y degrees per joint, in hierarchy order."""
    s = 0.5 - 0.5 * math.cos(2 * math.pi * f / (FRAMES - 1))  # 0 -> 1 -> 0
    values = [0.0, 95.0, 2.0 * s]
    for name, _, _ in JOINTS:
        z = x = y = 0.0
        if name == "rShldr":
            z, y = -80 * s + 70, 60 * s   # arm from the side to forward
        elif name == "lShldr":
            z = -70.0
        elif name == "rForeArm":
            y = 40 * s
        elif name == "head":
            x = 10 * s
        values += [z, x, y]
    return values


def motion(frames=FRAMES, header=None, frame_time="0.00833333"):
    rows = [" ".join(f"{v:.4f}" for v in frame_values(f)) for f in range(frames)]
    return f"MOTION\nFrames: {header if header is not None else frames}\nFrame Time: {frame_time}\n" + "\n".join(rows) + "\n"


def write(name, data):
    path = os.path.join(HERE, name)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(path, mode, **({} if isinstance(data, bytes) else {"encoding": "utf-8", "newline": "\n"})) as f:
        f.write(data)


def deep_nesting(depth=5000):
    parts = ["HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"]
    parts += [f"JOINT j{i}{{OFFSET 0 0.02 0\n" for i in range(depth)]
    parts.append("}" * (depth + 1) + "\n")
    parts.append("MOTION\nFrames: 2\nFrame Time: 0.00833333\n0 0 0 0 0 0\n0 0 0 0 0 1\n")
    return "".join(parts)


def main():
    good = hierarchy() + motion()
    write("good.bvh", good)
    write("empty.bvh", "")
    write("binary_nul.bvh", bytes(range(256)) * 4)
    write("binary_no_nul.bvh", b"\xff\xfe\xfd\x80 \x89PNG\r\n\x1a garbage \xc3\x28\n" * 8)
    write("truncated_hierarchy.bvh", good[:good.index("JOINT lCollar")])
    write("truncated_data.bvh", good[:len(hierarchy()) + len(motion()) // 2])
    write("missing_motion.bvh", hierarchy())
    # The hierarchy declares 60 channels; every data line holds 57.
    short = hierarchy() + motion()
    head, data = short[:short.index("MOTION")], short[short.index("MOTION"):]
    rows = data.splitlines()
    write("channels_fewer_values.bvh", head + "\n".join(rows[:3] + [" ".join(r.split()[:-3]) for r in rows[3:]]) + "\n")
    write("channels_count_short.bvh", hierarchy({"rForeArm": "CHANNELS 3 Zrotation Xrotation"}) + motion())
    write("channels_unknown.bvh", hierarchy({"lForeArm": "CHANNELS 3 Zrotation Wrotation Yrotation"}) + motion())
    write("values_nan.bvh", head + "\n".join(rows[:3] + [rows[3].replace("95.0000", "nan", 1)] + rows[4:]) + "\n")
    write("values_inf.bvh", head + "\n".join(rows[:10] + [rows[10].replace("0.0000", "-inf", 1)] + rows[11:]) + "\n")
    write("values_overflow.bvh", head + "\n".join(rows[:5] + [rows[5].replace("0.0000", "1e999", 1)] + rows[6:]) + "\n")
    write("frames_absurd.bvh", hierarchy() + motion(header=2000000000))
    write("frames_absurd_truncated.bvh", (hierarchy() + motion(frames=3, header=2000000000))[:-20])
    write("frames_beyond_int.bvh", hierarchy() + motion(frames=3, header="99999999999999"))
    write("frame_time_zero.bvh", hierarchy() + motion(frame_time="0"))
    write("deep_nesting.bvh", deep_nesting())
    write("one_frame.bvh", hierarchy() + motion(frames=1))
    write("still.bvh", hierarchy() + "MOTION\nFrames: 48\nFrame Time: 0.00833333\n"
          + (" ".join(f"{v:.4f}" for v in frame_values(0)) + "\n") * FRAMES)
    no_hands = good.replace("rHand", "rPaw").replace("lHand", "lPaw")
    write("no_hands.bvh", no_hands)
    write("joint_name_not_utf8.bvh", good.replace("head", "h\udce9ad").encode("utf-8", "surrogateescape"))
    write_tags()


GOOD_TAGS = {"units": "m", "tags": [
    {"name": "mouth", "type": "SELF", "bone": "head", "offset": [0, -0.08, 0.0], "epsilon": 0.12},
    {"name": "table_top", "type": "FIXED", "location": [-0.55, -0.3, 1.15], "figure_size": [0.8, 0.5, 0.04]},
]}


def write_tags():
    def doc(edit):
        d = json.loads(json.dumps(GOOD_TAGS))
        edit(d)
        return json.dumps(d, indent=1) + "\n"

    write("tags_good.json", doc(lambda d: None))
    write("tags_unknown_type.json", doc(lambda d: d["tags"][1].update(type="FURNITURE")))
    write("tags_missing_type.json", doc(lambda d: d["tags"][1].pop("type")))
    write("tags_missing_location.json", doc(lambda d: d["tags"][1].pop("location")))
    write("tags_missing_bone.json", doc(lambda d: d["tags"][0].pop("bone")))
    write("tags_missing_name.json", doc(lambda d: d["tags"][1].pop("name")))
    write("tags_missing_tags.json", doc(lambda d: d.pop("tags")))
    write("tags_unknown_units.json", doc(lambda d: d.update(units="feet")))
    write("tags_units_not_string.json", doc(lambda d: d.update(units=0.01)))
    write("tags_bone_not_in_clip.json", doc(lambda d: d["tags"][0].update(bone="skull")))
    write("tags_unknown_field.json", doc(lambda d: d["tags"][1].update(colour="red")))
    write("tags_duplicate_name.json", doc(lambda d: d["tags"][1].update(name="mouth")))
    write("tags_negative_epsilon.json", doc(lambda d: d["tags"][0].update(epsilon=-0.1)))
    write("tags_location_two_numbers.json", doc(lambda d: d["tags"][1].update(location=[1, 2])))
    write("tags_location_string.json", doc(lambda d: d["tags"][1].update(location=["1", "2", "3"])))
    write("tags_figure_zero.json", doc(lambda d: d["tags"][1].update(figure_size=[0.8, 0, 0.04])))
    write("tags_status_on_fixed.json", doc(lambda d: d["tags"][1].update(status="CONSTRAINED")))
    # Python's json reads NaN, Infinity and 1e999 (inf) and arbitrarily long integers.
    write("tags_nan.json", doc(lambda d: None).replace("-0.3", "NaN"))
    write("tags_huge_float.json", doc(lambda d: None).replace("-0.3", "1e999"))
    write("tags_huge_int.json", doc(lambda d: None).replace("-0.3", "1" + "0" * 400))
    write("tags_epsilon_huge_int.json", doc(lambda d: None).replace("0.12", "1" + "0" * 400))
    write("tags_name_newline.json", doc(lambda d: d["tags"][1].update(name="table\ntop")))
    write("tags_not_json.json", "units: m\ntags: [mouth]\n")
    write("tags_truncated.json", doc(lambda d: None)[:60])
    write("tags_empty.json", "")
    write("tags_binary.json", b"\xff\xfe\x00\x01\x89PNG\r\n")
    write("tags_top_level_list.json", json.dumps(GOOD_TAGS["tags"]))
    write("tags_deep_nesting.json", "[" * 5000 + "]" * 5000)


if __name__ == "__main__":
    main()

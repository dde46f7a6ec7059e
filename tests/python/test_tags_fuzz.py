"""Mutation fuzzing of tags JSON as files (Python's json parses; tags.py validates): byte flips,
truncation, inserted junk, type swaps, deleted keys, huge numbers, NaN and nested junk. Every
input either becomes valid TagSpecs, which the core then accepts for a real clip, or raises
MimicError with one line naming the file. Fixed seed, bounded time."""

import copy
import json
import math
import os
import random
import time

import numpy as np

from conftest import REPO


from mimic.core import pipeline, tags  # noqa: E402
from mimic.core.errors import MimicError  # noqa: E402
from mimic.core.native import call, core  # noqa: E402

CORPUS = os.path.join(REPO, "tests", "bad_input")
SEED_TEXT = open(os.path.join(CORPUS, "tags_good.json"), encoding="utf-8").read()
SEED = json.loads(SEED_TEXT)
CASES = 4000
BUDGET_S = 20.0
JUNK = [None, True, False, 0, -1, 1e308, -1e308, 1e-320, 10 ** 400, float("nan"), float("inf"), "", "SELF", "FIXED",
        "MOBILE", "CONSTRAINED", "head", "mouth", "\u0000", "x" * 300, [], {}, [1, 2, 3], [[[]]], {"a": {"b": []}},
        [0.1, "0.2", 0.3], [1e999, 0, 0]]
TEXT_JUNK = ["NaN", "Infinity", "-Infinity", "1e999", "1" + "0" * 500, "[" * 50, "{", "}", "\"", "\\u0000", "\xff",
             ",", ":", "null", "\n", "\"tags\": []", "[[[[[[]]]]]]", "9" * 5000]


def mutate_value(value, rng):
    """One structural edit: recurse into containers, replace a leaf, delete or add a key."""
    if isinstance(value, dict) and value and rng.random() < 0.75:
        key = rng.choice(sorted(value))
        roll = rng.random()
        if roll < 0.15:
            del value[key]
        elif roll < 0.25:
            value[rng.choice(["colour", "figure_center", "status", "epsilon", "bone", "offset", ""])] = junk(rng)
        else:
            value[key] = mutate_value(value[key], rng)
        return value
    if isinstance(value, list) and value and rng.random() < 0.75:
        i = rng.randrange(len(value))
        roll = rng.random()
        if roll < 0.1:
            del value[i]
        elif roll < 0.2:
            value.append(json.loads(json.dumps(value[i], allow_nan=True)))  # e.g. a duplicate tag
        else:
            value[i] = mutate_value(value[i], rng)
        return value
    return junk(rng)


def junk(rng):
    return copy.deepcopy(rng.choice(JUNK))


def mutate_text(text, rng):
    """One textual edit of the JSON: flip a byte, truncate, insert or delete a run."""
    data = bytearray(text.encode("utf-8"))
    roll = rng.random()
    if roll < 0.3 and data:
        i = rng.randrange(len(data))
        data[i] ^= 1 << rng.randrange(8)
    elif roll < 0.5:
        data = data[:rng.randrange(len(data) + 1)]
    elif roll < 0.8:
        i = rng.randrange(len(data) + 1)
        data[i:i] = rng.choice(TEXT_JUNK).encode("utf-8", "surrogatepass")
    elif data:
        i = rng.randrange(len(data))
        del data[i:i + rng.randint(1, 20)]
    return bytes(data)


def check_valid(result):
    names = [t.name for t in result]
    assert len(set(names)) == len(names) and all(n and n.isprintable() for n in names)
    for t in result:
        assert t.type in tags.TYPES and t.status in tags.STATUSES
        assert t.epsilon is None or (math.isfinite(t.epsilon) and t.epsilon > 0)
        for vec in (t.offset, t.location, t.figure_center, t.figure_size):
            assert vec is None or (len(vec) == 3 and all(isinstance(v, float) or v == 0 for v in vec)
                                   and all(math.isfinite(v) for v in vec))
        assert t.figure_size is None or min(t.figure_size) > 0
        assert t.type != "SELF" or t.bone
        assert t.type == "SELF" or t.location is not None


def test_mutated_tags_files_are_valid_or_refused_in_one_line(tmp_path):
    clip_in = call(core.read_bvh, os.path.join(CORPUS, "good.bvh"), 0.0)
    clip = pipeline.Clip(clip_in.skeleton, clip_in.motion, "good")
    bones = set(clip.skeleton.names)
    rng = random.Random(20261213)
    path = tmp_path / "fuzz.json"
    outcomes = {"valid": 0, "refused": 0}
    start = time.perf_counter()
    for case in range(CASES):
        if case % 2:
            doc = json.loads(SEED_TEXT)
            for _ in range(rng.randint(1, 5)):
                doc = mutate_value(doc, rng)
            try:
                text = json.dumps(doc, allow_nan=True).encode("utf-8", "surrogatepass")
            except ValueError:  # an integer too long for json to write: the file can't exist
                continue
            if rng.random() < 0.3:
                text = mutate_text(text.decode("utf-8", "replace"), rng)
        else:
            text = SEED_TEXT
            for _ in range(rng.randint(1, 3)):
                text = mutate_text(text, rng).decode("utf-8", "replace")
            text = text.encode("utf-8", "surrogatepass")
        path.write_bytes(text)
        try:
            result = tags.load_json(str(path), bone_names=bones)
        except MimicError as err:
            message = str(err)
            assert "\n" not in message and "\r" not in message, repr(message)
            assert message.startswith(str(path)) or "tag" in message, message
            outcomes["refused"] += 1
            continue
        check_valid(result)
        # What validation lets through, the core must take: abstraction runs or refuses cleanly.
        try:
            pipeline.abstract(clip, result, pipeline.Settings())
        except MimicError as err:
            assert "\n" not in str(err)
        outcomes["valid"] += 1
        assert time.perf_counter() - start < BUDGET_S, f"fuzzing exceeded {BUDGET_S}s after {case} cases"
    print(f"\ntags JSON file fuzz: {outcomes} in {time.perf_counter() - start:.1f} s")
    assert outcomes["refused"] > CASES // 4 and outcomes["valid"] > 50
    assert np.isfinite(clip.motion.fps)

#!/usr/bin/env python3
"""Writes README.md's table of cases and outcomes from what the tests observed.

    MIMIC_OUTCOMES_DIR=/tmp/outcomes ./tools/test.sh      # the tests log each run
    /usr/bin/python3 tests/bad_input/make_table.py /tmp/outcomes

Logs: cli_python.jsonl (tests/python/test_bad_input.py), cli_blender.jsonl, operator.jsonl,
unchanged.jsonl (blender_tests/test_bad_input_blender.py), scene.jsonl (blender_tests/test_bad_scenes.py).
"""

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
BEGIN, END = "<!-- table begin -->", "<!-- table end -->"


def load(directory, kind):
    out = {}
    path = os.path.join(directory, f"{kind}.jsonl")
    if os.path.exists(path):
        for line in open(path, encoding="utf-8"):
            entry = json.loads(line)
            out[entry["id"]] = entry  # the last run of a case wins
    return out


def short(text):
    return text.replace(HERE + os.sep, "").replace("|", "\\|").replace("mimic: ", "")


def cli_cell(entry):
    if not entry:
        return "not run"
    extra = "" if entry["exit"] != 2 or entry.get("previous_intact", True) else "; EARLIER RESULT CHANGED"
    return f"exit {entry['exit']}: `{short(entry['message'])}`{extra}" if entry["message"] else f"exit {entry['exit']}"


def main(directory):
    cases = json.load(open(os.path.join(HERE, "cases.json")))["cases"]
    py, bl, op, same, scene = (load(directory, k) for k in ("cli_python", "cli_blender", "operator", "unchanged",
                                                          "scene"))
    rows = ["| case | input | expected | CLI (python3) | CLI (Blender) | operator | scene unchanged |",
            "|---|---|---|---|---|---|---|"]
    for c in cases:
        b = bl.get(c["id"])
        same_as_py = b and py.get(c["id"]) and b["exit"] == py[c["id"]]["exit"] and b["message"] == py[c["id"]]["message"]
        if c["operator"] is None:
            operator = "n/a (tags JSON is read by the CLI only)"
        elif c["id"] in op:
            o = op[c["id"]]
            operator = f"{o['result']}: `{short(o['message'])}`" if o["result"] == "CANCELLED" else o["result"] + \
                f" ({short(o['message'])})"
        else:
            operator = "not run"
        expected = (f"exit {c['exit']}" + (f", `{c['message']}`" if c["message"] else "")).replace("|", "\\|")
        rows.append(f"| {c['id']} | {c['what']} | {expected} | {cli_cell(py.get(c['id']))} | "
                    f"{'same' if same_as_py else cli_cell(b)} | {operator} | "
                    f"{'yes' if same.get(c['id']) else ('n/a' if c['operator'] is None else 'not run')} |")
    rows += ["", "Scenes (blender_tests/test_bad_scenes.py, operator Abstract & Retarget):", "",
             "| test | outcome |", "|---|---|"]
    for name, entry in scene.items():
        rows.append(f"| {name} | {entry['result']}: {short(entry['message'])} |")
    table = "\n".join(rows)
    readme = os.path.join(HERE, "README.md")
    text = open(readme, encoding="utf-8").read()
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    open(readme, "w", encoding="utf-8").write(text[:start] + "\n" + table + "\n" + text[end:])
    print(f"{len(cases)} cases, {len(scene)} scene tests -> {readme}")


if __name__ == "__main__":
    main(sys.argv[1])

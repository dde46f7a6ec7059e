"""The bad-input corpus (tests/bad_input/cases.json) through cli.py as plain python3: every bad
case exits 2 with one line naming the culprit, writes nothing and leaves an earlier result
byte-identical; no case may need more than 2 GB of address space (absurd "Frames:" claims)."""

import json
import os
import re
import resource
import subprocess

import pytest

from conftest import REPO

CLI = os.path.join(REPO, "addon", "cli.py")
CORPUS = os.path.join(REPO, "tests", "bad_input")
CASES = json.load(open(os.path.join(CORPUS, "cases.json")))["cases"]
ADDRESS_SPACE_LIMIT = 2 << 30  # bytes; numpy and the module need about 0.5 GB
PREVIOUS = b"previous result\n"


def cli_args(case, out_dir):
    """The manifest's command line for one case (docs/spec.md §6), outputs in out_dir."""
    args = ["--bvh", os.path.join(CORPUS, case["bvh"])]
    if case.get("tags"):
        args += ["--tags", os.path.join(CORPUS, case["tags"])]
    if case.get("target_bvh"):
        args += ["--target-bvh", os.path.join(CORPUS, case["target_bvh"])]
    else:
        args += ["--target-age", "9"]
    return args + ["--report", os.path.join(out_dir, "report.json"), "--export-bvh", os.path.join(out_dir, "child.bvh")]


def record(kind, case_id, **outcome):
    """With MIMIC_OUTCOMES_DIR set, append what was observed (tests/bad_input/make_table.py
    turns these logs into the README's table)."""
    directory = os.environ.get("MIMIC_OUTCOMES_DIR")
    if directory:
        os.makedirs(directory, exist_ok=True)
        with open(os.path.join(directory, f"{kind}.jsonl"), "a", encoding="utf-8") as f:
            f.write(json.dumps(dict(id=case_id, **outcome)) + "\n")


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE_LIMIT, ADDRESS_SPACE_LIMIT))


def run_cli(args):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    return subprocess.run(["/usr/bin/python3", CLI, *args], capture_output=True, text=True, timeout=120,
                          preexec_fn=_limit_memory, env=env)


def test_manifest_lists_every_corpus_file():
    named = {c["bvh"] for c in CASES} | {c.get("tags") for c in CASES} | {c.get("target_bvh") for c in CASES}
    files = {f for f in os.listdir(CORPUS) if f.endswith((".bvh", ".json")) and f != "cases.json"}
    assert files <= named, f"corpus files without a case: {sorted(files - named)}"
    assert len({c["id"] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_case(tmp_path, case):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_bytes(PREVIOUS)  # an earlier run's result
    r = run_cli(cli_args(case, str(out)))
    lines = r.stderr.splitlines()
    ours = [line for line in lines if line.startswith("mimic: ")]
    record("cli_python", case["id"], exit=r.returncode, stderr_lines=len(lines), message=ours[0] if ours else "",
           previous_intact=(out / "report.json").read_bytes() == PREVIOUS, files=sorted(os.listdir(out)))
    assert r.returncode == case["exit"], r.stderr[-3000:]
    if case["exit"] == 2:
        assert len(lines) == 1, r.stderr
        assert lines[0].startswith("mimic: ")
        assert re.search(case["message"], lines[0]), lines[0]
        assert "Traceback" not in r.stderr
        assert (out / "report.json").read_bytes() == PREVIOUS  # nothing lost
        assert sorted(os.listdir(out)) == ["report.json"]      # nothing partial, no temp files
    else:
        assert re.search(case["message"], r.stderr), r.stderr
        report = json.loads((out / "report.json").read_text())
        assert report["input"]["frames"] >= 2
        assert (out / "child.bvh").stat().st_size > 0
        assert sorted(os.listdir(out)) == ["child.bvh", "report.json"]


def test_still_clip_has_no_constraints_and_says_why(tmp_path):
    r = run_cli(cli_args(next(c for c in CASES if c["id"] == "still"), str(tmp_path)))
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["constraints"] == [] and report["gaze"] == []


def test_failed_export_keeps_the_previous_bvh(tmp_path):
    """A run that fails after reading (bad tags) leaves an existing export byte-identical."""
    good = next(c for c in CASES if c["id"] == "good")
    assert run_cli(cli_args(good, str(tmp_path))).returncode == 0
    before = {name: (tmp_path / name).read_bytes() for name in ("report.json", "child.bvh")}
    bad = dict(good, tags="tags_unknown_type.json")
    r = run_cli(cli_args(bad, str(tmp_path)))
    assert r.returncode == 2
    assert {name: (tmp_path / name).read_bytes() for name in before} == before


def test_output_paths_that_cannot_be_written(tmp_path):
    good = next(c for c in CASES if c["id"] == "good")
    args = cli_args(good, str(tmp_path))
    (tmp_path / "taken").mkdir()
    r = run_cli(args[:args.index("--report") + 1] + [str(tmp_path / "taken")])
    assert r.returncode == 2 and r.stderr.strip().endswith("taken: is a directory, expected a file name"), r.stderr
    assert len(r.stderr.splitlines()) == 1
    r = run_cli(args[:args.index("--report") + 1] + [str(tmp_path / "missing" / "r.json")])
    assert r.returncode == 2 and "r.json: output directory does not exist" in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["taken"]

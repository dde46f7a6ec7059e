"""Compares two tools/results_snapshot.sh folders: each BVH byte for byte, each report.json
with its timing_s section removed. Prints one line per file; exit 1 when any differs."""

import json
import pathlib
import sys


def report(path):
    data = json.loads(path.read_text())
    data.pop("timing_s", None)
    return json.dumps(data, sort_keys=True)


def main(before, after):
    a, b = pathlib.Path(before), pathlib.Path(after)
    differ = False
    for left in sorted(a.glob("*.bvh")) + sorted(a.glob("*.json")):
        right = b / left.name
        if not right.exists():
            same = False
        elif left.suffix == ".bvh":
            same = left.read_bytes() == right.read_bytes()
        else:
            same = report(left) == report(right)
        print(("same " if same else "DIFF ") + left.name)
        differ |= not same
    return 1 if differ else 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: results_compare.py BEFORE AFTER")
    sys.exit(main(sys.argv[1], sys.argv[2]))

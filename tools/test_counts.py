"""Prints what each CTest entry ran, from CTest's LastTest.log: the GoogleTest cases passed, and
per other entry (the bindings' pytest, each Blender version's in-Blender pytest, the package
tests, the real clicks) pytest's counts or CTest's verdict.

    python3 tools/test_counts.py build/Testing/Temporary/LastTest.log
"""

import re
import sys

PYTEST_COUNTS = re.compile(r"^=*\s*((?:\d+ (?:passed|failed|skipped|errors?|deselected|xfailed)(?:, )?)+)", re.M)


def main(path):
    text = open(path, encoding="utf-8", errors="replace").read()
    gtest, rows = 0, []
    for block in re.split(r"^\d+/\d+ Test: ", text, flags=re.M)[1:]:
        name = block.split("\n", 1)[0].strip()
        output = block.split("<end of output>", 1)[0]
        verdict = re.search(r"^Test (Passed|Failed|Not Run)", block, re.M)
        verdict = verdict.group(1).lower() if verdict else "unknown"
        if "[  PASSED  ] 1 test." in output:
            gtest += 1
            continue
        counts = PYTEST_COUNTS.findall(output)
        rows.append(f"{name}: {counts[-1].strip() if counts else verdict}")
    print(f"GoogleTest cases passed: {gtest}")
    for row in rows:
        print(row)


if __name__ == "__main__":
    main(sys.argv[1])

"""Prints what each CTest entry ran, from CTest's LastTest.log: the GoogleTest cases passed, and
per pytest entry (the bindings, the in-Blender suite of each Blender version) pytest's counts.

    python3 tools/test_counts.py build/Testing/Temporary/LastTest.log
"""

import re
import sys


def main(path):
    text = open(path, encoding="utf-8", errors="replace").read()
    gtest = 0
    rows = []
    for name, output, verdict in re.findall(r'^\d+/\d+ Test: (\S+)\n.*?^Output:\n-+\n(.*?)<end of output>.*?^Test (\w+)',
                                           text, re.M | re.S):
        if "[  PASSED  ] 1 test." in output:
            gtest += 1
            continue
        counts = re.findall(r"^=*\s*((?:\d+ (?:passed|failed|skipped|error|errors|deselected|xfailed)(?:, )?)+)", output, re.M)
        rows.append(f"{name}: {counts[-1].strip() if counts else verdict.lower()}")
    print(f"GoogleTest cases passed: {gtest}")
    for row in rows:
        print(row)


if __name__ == "__main__":
    main(sys.argv[1])

#!/usr/bin/python3
"""The README's panel images, cut from the real-click test's screenshots (Blender's real
window, default sidebar width, UI scale 1): the sidebar of the steps named below.

    blender_tests/gui/real_clicks.py && tools/readme_screens.py [REAL_CLICKS_DIR]

Needs Pillow (Debian python3-pil). Writes assets/readme/panel_<step>.png.
"""

import glob
import json
import os
import sys

from PIL import Image

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STEPS = {"tag-fields": "panel_tags", "abstracted-lists": "panel_abstracted", "retargeted-lists": "panel"}


def main():
    source = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.environ.get("MIMIC_BUILD_DIR", os.path.join(REPO, "build")), "real_clicks")
    for step, name in STEPS.items():
        shots = sorted(glob.glob(os.path.join(source, "screens", f"*-{step}.png")))
        if not shots:
            raise SystemExit(f"readme_screens: no '{step}' screenshot in {source}/screens")
        with open(shots[-1][:-4] + ".json") as f:
            where = json.load(f)
        side, height = where["sidebar"], where["window"]["height"]
        image = Image.open(shots[-1])
        top = height - (side["y"] + side["height"])
        crop = image.crop((side["x"], top, side["x"] + side["width"], top + side["height"]))
        out = os.path.join(REPO, "assets", "readme", f"{name}.png")
        crop.save(out)
        print(f"readme_screens: wrote {out} ({crop.width}x{crop.height})")


if __name__ == "__main__":
    main()

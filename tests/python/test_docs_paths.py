"""Every path of the repository that the docs, the README and the code name exists: a moved or
renamed file leaves no "see …" behind that points nowhere (issue 27). Markdown links are checked too."""

import os
import re
import subprocess

from conftest import REPO

_PATH = re.compile(r"(?<![\w./-])((?:addon|native|tests|tools|docs|blender_tests|assets|\.ci)/[\w./-]*[\w/])")
_LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
_BUILT = ("addon/_mimic_native",)  # written by the build, not tracked
_TEXT = (".md", ".py", ".cc", ".h", ".sh", ".toml", ".txt", ".json", ".tsv")


def _tracked():
    files = subprocess.check_output(["git", "-C", REPO, "ls-files"], text=True).split()
    folders = set()
    for f in files:
        d = os.path.dirname(f)
        while d:
            folders.add(d)
            d = os.path.dirname(d)
    return files, set(files) | folders


def test_named_paths_exist():
    files, known = _tracked()
    missing = []
    for f in files:
        if not f.endswith(_TEXT) and os.path.basename(f) not in ("CMakeLists.txt", "run"):
            continue
        with open(os.path.join(REPO, f), errors="replace") as fh:
            text = fh.read()
        for m in _PATH.finditer(text):
            path = m.group(1).rstrip("/.")
            if path in known or path.startswith(_BUILT) or path.endswith("_"):  # `prefix_` names a family
                continue
            missing.append(f"{f}: {path}")
        if f.endswith(".md"):
            for m in _LINK.finditer(text):
                if m.group(1).startswith(("http:", "https:", "mailto:")):
                    continue
                target = os.path.normpath(os.path.join(os.path.dirname(f), m.group(1)))
                if target not in known:
                    missing.append(f"{f}: link {m.group(1)}")
    assert not missing, "\n".join(missing)

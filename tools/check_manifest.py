#!/usr/bin/python3
"""Checks a blender_manifest.toml against the extension manifest schema 1.0.0, with the
strict rules Blender 4.2's `blender_ext.py validate` applies (required fields and their types,
id, semantic version, tagline and permission texts, license, Blender version, platforms).

    tools/check_manifest.py MANIFEST.toml [--version X.Y.Z]     exit 0 valid, 1 with the errors
"""

import argparse
import re
import sys
import tomllib

SEMVER = re.compile(r"^(0|[1-9]\d*)\.(0|[1-9]\d*)\.(0|[1-9]\d*)(?:-[0-9A-Za-z.-]+)?(?:\+[0-9A-Za-z.-]+)?$")
REQUIRED = {"schema_version": str, "id": str, "name": str, "tagline": str, "version": str, "type": str,
            "maintainer": str, "license": list, "blender_version_min": str}
OPTIONAL = {"blender_version_max": str, "website": str, "copyright": list, "permissions": dict, "tags": list,
            "platforms": list, "wheels": list, "build": dict}
PERMISSIONS = {"files", "network", "clipboard", "camera", "microphone"}
PLATFORMS = {"windows-x64", "windows-arm64", "macos-x64", "macos-arm64", "linux-x64"}
TAGS = {"3D View", "Add Curve", "Add Mesh", "Animation", "Bake", "Camera", "Compositing", "Development",
        "Game Engine", "Geometry Nodes", "Grease Pencil", "Import-Export", "Lighting", "Material", "Modeling",
        "Mesh", "Node", "Object", "Paint", "Pipeline", "Physics", "Render", "Rigging", "Scene", "Sculpt",
        "Sequencer", "System", "Text Editor", "Tracking", "User Interface", "UV"}


def terse(text):
    """A short UI text: non-empty, stripped, no control characters, <= 64, no end punctuation."""
    if not text or text != text.strip() or re.search(r"[\x00-\x1f\x7f-\x9f]", text):
        return "must be a non-empty stripped string without control characters"
    if len(text) > 64:
        return f"longer than 64 characters ({len(text)})"
    if not (text[-1].isalnum() or text[-1] in ")]}"):
        return "must not end with punctuation"
    return None


def check(doc):
    errors = []
    for key, kind in REQUIRED.items():
        if key not in doc:
            errors.append(f"missing required field '{key}'")
        elif not isinstance(doc[key], kind):
            errors.append(f"'{key}' must be a {kind.__name__}")
    for key in doc:
        if key not in REQUIRED and key not in OPTIONAL:
            errors.append(f"unknown field '{key}'")
        elif key in OPTIONAL and not isinstance(doc[key], OPTIONAL[key]):
            errors.append(f"'{key}' must be a {OPTIONAL[key].__name__}")
    if errors:
        return errors
    if doc["schema_version"] != "1.0.0":
        errors.append(f"schema_version {doc['schema_version']!r} is not 1.0.0")
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", doc["id"]) or doc["id"].endswith("_"):
        errors.append(f"id {doc['id']!r} is not an identifier")
    if not SEMVER.match(doc["version"]):
        errors.append(f"version {doc['version']!r} is not a semantic version")
    if doc["type"] not in ("add-on", "theme"):
        errors.append(f"type {doc['type']!r} is not add-on or theme")
    if (why := terse(doc["tagline"])) is not None:
        errors.append(f"tagline {why}")
    if not doc["license"] or not all(isinstance(x, str) and x.startswith("SPDX:") for x in doc["license"]):
        errors.append("license must be a non-empty list of 'SPDX:' identifiers")
    for key in ("blender_version_min", "blender_version_max"):
        if key in doc:
            parts = doc[key].split(".")
            if len(parts) != 3 or not all(p.isdigit() for p in parts):
                errors.append(f"{key} {doc[key]!r} must be three numbers X.Y.Z")
    if "blender_version_min" in doc and not errors and tuple(map(int, doc["blender_version_min"].split("."))) < (4, 2):
        errors.append("blender_version_min below 4.2.0: extensions start at 4.2")
    for key, why in doc.get("permissions", {}).items():
        if key not in PERMISSIONS:
            errors.append(f"permission '{key}' is not one of {sorted(PERMISSIONS)}")
        elif not isinstance(why, str) or (reason := terse(why)) is not None:
            errors.append(f"permission '{key}': its reason {reason if isinstance(why, str) else 'must be a string'}")
    for tag in doc.get("tags", []):
        if tag not in TAGS:
            errors.append(f"tag {tag!r} is not one of Blender's add-on tags")
    for platform in doc.get("platforms", []):
        if platform not in PLATFORMS:
            errors.append(f"platform {platform!r} is not one of {sorted(PLATFORMS)}")
    return errors


def main():
    p = argparse.ArgumentParser()
    p.add_argument("manifest")
    p.add_argument("--version", help="the version the manifest must have (bl_info's)")
    args = p.parse_args()
    with open(args.manifest, "rb") as f:
        doc = tomllib.load(f)
    errors = check(doc)
    if args.version and doc.get("version") != args.version:
        errors.append(f"version {doc.get('version')!r} differs from bl_info's {args.version!r}")
    for e in errors:
        print(f"{args.manifest}: {e}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())

"""Surface contacts and near misses on generated scenes (tests/fixtures/surface_scenes.py) through the
bpy-free pipeline and cli.py: precision and recall against the generator's truth on the test
seeds (never the development ones), and the near-miss lines of a tag nothing touches."""

import json
import os
import subprocess

import jsonschema
import numpy as np

from conftest import REPO

from fixtures import surface_scenes as ss
from mimic.core import report  # noqa: E402
from mimic.core.native import core

CLI = os.path.join(REPO, "addon", "cli.py")
MIN_PRECISION = MIN_RECALL = 0.95
SURFACE_POINT_TOL_M = 0.005  # the sensor's 1 mm noise, smoothed, plus the hold's drift


def test_test_seeds_are_not_development_seeds():
    assert not set(ss.TEST_SEEDS) & set(ss.DEV_SEEDS)


def test_surface_contacts_found_with_precision_and_recall():
    tp = fp = fn = 0
    site_only_found = 0
    for kind in ss.KINDS:
        for seed in ss.TEST_SEEDS:
            scene = ss.make_scene(kind, seed)
            a = ss.detect(scene)
            t, f, n, matches = ss.score(a.constraints, scene["truth"])
            print(f"{kind} seed {seed}: {t} found, {f} false, {n} missed "
                  f"{[(c['tag'], c['frame'], c['on_surface']) for c in a.constraints]}")
            tp, fp, fn = tp + t, fp + f, fn + n
            for truth, c in matches:
                assert c["on_surface"]
                assert np.linalg.norm(np.asarray(c["surface_point"]) - truth["surface_point"]) < SURFACE_POINT_TOL_M
                # The location keeps the sensor's distance from the surface (the palm's, the sole's).
                gap = np.linalg.norm(np.asarray(c["location"]) - np.asarray(c["surface_point"]))
                assert abs(gap - truth["standoff"]) < SURFACE_POINT_TOL_M
                assert c["hold"][0] <= truth["hold"][0] + ss.MATCH_FRAMES
                assert c["hold"][1] >= truth["hold"][1] - ss.MATCH_FRAMES
            site_only_found += ss.score(ss.detect(scene, surface_contacts=False).constraints, scene["truth"])[0]
    precision, recall = tp / max(tp + fp, 1), tp / max(tp + fn, 1)
    print(f"surface contacts on the test seeds: precision {precision:.3f} recall {recall:.3f} "
          f"({tp} found, {fp} false, {fn} missed); the site rule alone finds {site_only_found}")
    assert precision >= MIN_PRECISION and recall >= MIN_RECALL
    assert site_only_found == 0  # every contact is 0.4 m or more from its tag's site


def test_near_miss_lines_say_who_how_close_when_and_what_to_change():
    data = {"near_misses": [
        {"sensor": "rHand", "tag": "table", "distance_m": 0.062, "frame": 140, "threshold_m": 0.05, "stopped": True},
        {"sensor": "lHand", "tag": "shelf", "distance_m": 0.31, "frame": 7, "threshold_m": 0.05, "stopped": False},
    ]}
    lines = report.near_miss_lines(data)
    assert lines[0] == ("rHand \u2192 table: 6.2 cm at frame 140 (epsilon 5 cm): raise the table's epsilon above "
                        "6.2 cm or move it")
    assert lines[1].startswith("lHand \u2192 shelf: 31.0 cm at frame 7 (epsilon 5 cm): lHand never stops")
    surface = dict(data["near_misses"][0], to_surface=True)
    assert report.near_miss_lines({"near_misses": [surface]}) == [
        "rHand \u2192 table: 6.2 cm from its surface at frame 140 (surface threshold 5 cm): raise the surface gap and the "
        "table's epsilon above 6.2 cm or move it"]
    assert report.near_miss_lines({}) == []


def _smoothed_speed(points, fps, sigma_s=0.055):
    """Gaussian-smoothed speed (m/s) of (F, 3) points: the tests' own, not the core's filter."""
    radius = int(4 * sigma_s * fps)
    x = np.arange(-radius, radius + 1) / fps
    kernel = np.exp(-0.5 * (x / sigma_s) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(points, ((radius, radius), (0, 0)), mode="edge")
    smooth = np.stack([np.convolve(padded[:, k], kernel, mode="valid") for k in range(3)], -1)
    return np.linalg.norm(np.gradient(smooth, 1.0 / fps, axis=0), axis=-1)


def test_a_tag_nothing_touches_gets_a_near_miss_at_the_closest_stop(tmp_path):
    scene = ss.make_scene("wall", ss.TEST_SEEDS[0])
    hover = next(n for n in scene["negatives"] if n["kind"] == "hover")
    # A small shelf 20 cm above where the hand hovers (a stop 15 cm off the wall).
    shelf = np.asarray(hover["stop_point"]) + [0.0, 0.0, 0.2]
    half = 0.01
    scene["tags"]["tags"].append({"name": "shelf", "type": "FIXED", "location": shelf.tolist(),
                                  "figure_size": [2 * half] * 3, "figure_center": shelf.tolist(), "epsilon": 0.05})
    paths = ss.write_scene(scene, str(tmp_path))
    out = tmp_path / "report.json"
    r = subprocess.run(["/usr/bin/python3", CLI, "--bvh", paths["bvh"], "--tags", paths["tags"], "--target-age", "9",
                        "--sensors", ",".join(ss.SENSORS), "--no-gaze", "--report", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    jsonschema.validate(data, report.load_schema())
    assert [m["distance_m"] for m in data["near_misses"]] == sorted(m["distance_m"] for m in data["near_misses"])
    hand = next(m for m in data["near_misses"] if m["tag"] == "shelf" and m["sensor"] == "rHand")
    # The truth, from the clip itself: the hand's distance to the shelf's box on every frame it
    # is still (slower than the core's max contact speed, 0.15 m/s); the closest of those.
    clip = core.read_bvh(paths["bvh"], 0.0)
    pos, _ = core.forward_kinematics(clip.skeleton, clip.motion)
    points = pos[:, clip.skeleton.find("rHand")]
    gaps = np.array([ss.nearest_on_box(shelf, [half] * 3, p)[1] for p in points])
    still = _smoothed_speed(points, clip.motion.fps) < 0.15
    want = int(np.flatnonzero(still)[np.argmin(gaps[still])])
    print(f"\nshelf near miss: {hand}; the clip's closest still frame {want} at {gaps[want] * 100:.1f} cm")
    assert hand["stopped"] and hand["threshold_m"] == 0.05
    assert abs(hand["distance_m"] - gaps[want]) < 0.005
    assert abs(gaps[hand["frame"]] - gaps[want]) < 0.005  # that frame is as close (ties: a still hand)
    line = next(line for line in report.near_miss_lines(data) if line.startswith("rHand \u2192 shelf"))
    assert line in r.stdout
    assert hand["to_surface"]  # the shelf has a figure: its gap, against min(surface gap 7 cm, epsilon 5 cm)
    assert f"{hand['distance_m'] * 100:.1f} cm from its surface at frame {hand['frame']} (surface threshold 5 cm)" in line
    assert "raise the surface gap and the shelf's epsilon above" in line
    # The wall got its contact: no near miss for it.
    assert not [m for m in data["near_misses"] if m["tag"] == "wall"]

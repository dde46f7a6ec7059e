#!/usr/bin/python3
"""The sidebar as an animator meets it (issue 19): Blender's real window under Xvfb, driven by
real mouse clicks and key presses (xdotool), checked step by step from the state that
probe.py logs inside Blender.

    blender_tests/gui/real_clicks.py --blender VERSION [--out DIR]     (CTest entry "blender_real_clicks")

VERSION is one of tools/blender_versions.tsv with a GUI (the "debian" kind: Debian 13's
binary, run by tools/blender in its Debian 13 root; the bpy modules have no window).

Buttons are found by looking for them: the pointer sweeps the sidebar and F7 asks Blender
what is under it (probe.py: the button's Python command or data path), so no pixel position
is typed here. Screenshots of every step are kept in DIR/screens (default
$MIMIC_BUILD_DIR/real_clicks; the second scene's in DIR/fbx/screens). Each defect of issue 19
has its check, named D1..D11 in the summary, and each of issue 30 S1..S9 (S1 Demo Props and a
prop placed by keys, S2 names that fit, S3 Tags buttons that stay, S4 no source in the Target
list, S5 near misses when nothing is found, S6 Frame Result and the scene range of a picked source, S8 the mouth's collection, S9 a
glTF target). Two scenes, one Blender each: the walkthrough (BVH clips), then an FBX source and
a glTF target that make_fbx_scene.py writes first. Exit 1 if any check fails. Needs Xvfb, xdotool, Pillow (the screenshots: Debian's
python3-pil), the Blender and the add-on linked into $BLENDER_USER_SCRIPTS
(tools/install_addon.sh).
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
WIDTH, HEIGHT = 1600, 1000
RESULT = "adult_drink_from_mug.mimic"  # the new action Retarget writes on the child
SCAN_STEP = 10  # px between sweep points, half a widget row at UI scale 1


def clean_env(**extra):
    """The environment without a pyenv/conda Python in front: Blender's Python is Debian's."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYENV", "CONDA", "PYTHONHOME", "PYTHONPATH"))}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if ".pyenv" not in p and "conda" not in p)
    env.update(extra)
    return env


class Failed(Exception):
    pass


class Session:
    def __init__(self, out, version):
        self.out = out
        self.version = version
        self.screens = os.path.join(out, "screens")
        self.results = []  # (id, ok, text)
        self.shots = 0
        self.requests = 0
        self.hits_read = 0
        self.procs = []
        self.cache = None  # the last sweep of the sidebar

    # --- processes --------------------------------------------------------------------

    def start(self, adult, child, other, mode="bvh"):
        read, write = os.pipe()
        xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(write), "-screen", "0", f"{WIDTH}x{HEIGHT}x24",
                                 "-nolisten", "tcp"], pass_fds=(write,), stderr=subprocess.DEVNULL)
        os.close(write)
        self.procs.append(xvfb)
        display = os.read(read, 64).decode().strip()  # (read stays open: Xvfb exits if it is closed)
        self.env = clean_env(DISPLAY=f":{display}")
        for _ in range(100):  # the server answers
            if subprocess.run(["xdpyinfo"], env=self.env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL).returncode == 0:
                break
            time.sleep(0.1)
        print(f"real clicks: Xvfb on :{display}", flush=True)
        log = open(os.path.join(self.out, "blender.log"), "w")
        blender = subprocess.Popen([os.path.join(REPO, "tools", "blender"), self.version, "--factory-startup", "-p", "0", "0", str(WIDTH), str(HEIGHT),
                                    "-P", os.path.join(HERE, "probe.py"), "--", self.out, adult, child, other, mode],
                                   env=self.env, stdout=log, stderr=subprocess.STDOUT)
        self.procs.append(blender)
        self.blender = blender
        state = self.wait(lambda s: s.get("ready") or s.get("error"), 90, "Blender's window and the set-up")
        if state.get("error"):
            raise Failed(f"probe set-up failed:\n{state['error']}")
        self.window = subprocess.check_output(["xdotool", "search", "--sync", "--onlyvisible", "--class", "blender"],
                                              env=self.env, text=True).split()[0]

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()

    # --- the probe's state --------------------------------------------------------------

    def state(self):
        try:
            with open(os.path.join(self.out, "state.json")) as f:
                return json.load(f)
        except (OSError, ValueError):
            return {}

    def wait(self, predicate, timeout, what):
        end = time.time() + timeout
        state = {}
        while time.time() < end:
            if self.blender.poll() is not None:
                raise Failed(f"Blender exited (code {self.blender.returncode}) waiting for {what}")
            state = self.state()
            if state.get("error"):
                raise Failed(f"probe error waiting for {what}:\n{state['error']}")
            try:
                if state and predicate(state):
                    return state
            except (KeyError, IndexError, TypeError):
                pass
            time.sleep(0.05)
        raise Failed(f"timed out after {timeout} s waiting for {what}")

    def settle(self):
        """A fresh state: two probe ticks after now (the events before it are handled)."""
        seq = self.state().get("seq", 0)
        return self.wait(lambda s: s["seq"] >= seq + 2, 20, "the probe")

    def request(self, **req):
        self.requests += 1
        with open(os.path.join(self.out, "request.json.tmp"), "w") as f:
            json.dump(dict(req, n=self.requests), f)
        os.replace(os.path.join(self.out, "request.json.tmp"), os.path.join(self.out, "request.json"))
        n = self.requests
        return self.wait(lambda s: s.get("done_requests", 0) >= n, 30, f"request {req}")

    def screenshot(self, name):
        """A screenshot of the window, with the sidebar's place beside it (NN-name.json). Taken
        from the X server (what Xvfb shows), not by Blender's screen.screenshot: since 4.x that
        reads the GL front buffer, which Mesa's software GL under Xvfb leaves black."""
        from PIL import ImageGrab  # Debian's python3-pil (a dependency of python3-matplotlib)
        time.sleep(0.1)
        self.shots += 1
        path = os.path.join(self.screens, f"{self.shots:02d}-{name}.png")
        self.request(redraw=True)
        state = self.settle()
        geometry = dict(line.split("=", 1) for line in subprocess.check_output(
            ["xdotool", "getwindowgeometry", "--shell", self.window], env=self.env, text=True).split())
        x, y, w, h = (int(geometry[k]) for k in ("X", "Y", "WIDTH", "HEIGHT"))
        image = ImageGrab.grab(bbox=(x, y, x + w, y + h), xdisplay=self.env["DISPLAY"])
        image.save(path)
        if image.convert("L").getextrema()[0] == image.convert("L").getextrema()[1]:
            print(f"  screenshot {os.path.basename(path)} is one flat colour", flush=True)
        try:
            sidebar = self.sidebar() if state.get("sidebar_shown") else None
        except (StopIteration, KeyError, ValueError):
            sidebar = None
        with open(path[:-4] + ".json", "w") as f:
            json.dump({"window": state.get("window"), "sidebar": sidebar}, f)
        return path

    def screenshot_scrolled(self, name, clicks=12):
        """A screenshot with the sidebar scrolled down (the lists), then scrolled back to the top."""
        rect = self.sidebar()
        self.move(rect["x"] + rect["width"] / 2, rect["y"] + rect["height"] / 2)
        self.xdo("click", "--repeat", clicks, "--delay", 30, 5)
        view = self.region("VIEW_3D", "WINDOW")  # no tooltip in the picture
        self.move(view["x"] + 20, view["y"] + 20)
        time.sleep(0.3)
        self.settle()
        self.screenshot(name)
        self.move(rect["x"] + rect["width"] / 2, rect["y"] + rect["height"] / 2)
        self.xdo("click", "--repeat", clicks + 10, "--delay", 20, 4)
        self.settle()

    # --- input --------------------------------------------------------------------------

    def xdo(self, *args):
        subprocess.run(["xdotool", *map(str, args)], env=self.env, check=True)

    def to_screen(self, x, y):
        """Blender window pixels (origin bottom left) to X window pixels (origin top left)."""
        return int(round(x)), int(round(self.state()["window"]["height"] - 1 - y))

    def move(self, x, y):
        sx, sy = self.to_screen(x, y)
        self.xdo("mousemove", "--window", self.window, sx, sy)

    def click(self, x, y, button=1, double=False):
        sx, sy = self.to_screen(x, y)
        self.xdo("mousemove", "--window", self.window, sx, sy, "sleep", 0.15, "click",
                 *(("--repeat", 2, "--delay", 80) if double else ()), button)
        time.sleep(0.1)

    def key(self, *keys):
        self.xdo("key", "--delay", 60, *keys)

    def type(self, text):
        self.xdo("type", "--delay", 40, text)

    # --- finding buttons ----------------------------------------------------------------

    def region(self, area_type, region_type):
        state = self.state()
        areas = [a for a in state["areas"] if a["type"] == area_type]
        area = max(areas, key=lambda a: a["width"] * a["height"])
        return next(r for r in area["regions"] if r["type"] == region_type and r["width"] > 1)

    def sweep(self, rect, columns=(0.1, 0.25, 0.45, 0.6, 0.75, 0.9)):
        """Ask Blender what is under the pointer at points over rect; the hits, one per point."""
        points = [(rect["x"] + f * rect["width"], y) for f in columns
                  for y in range(rect["y"] + rect["height"] - 6, rect["y"] + 4, -SCAN_STEP)]
        hits_path = os.path.join(self.out, "hits.jsonl")
        before = self._hit_lines(hits_path)
        chain = []
        for x, y in points:
            sx, sy = self.to_screen(x, y)
            chain += ["mousemove", "--window", self.window, sx, sy, "sleep", 0.005, "key", "F7"]
        start = time.time()
        self.xdo(*chain)
        end = time.time() + 10
        while self._hit_lines(hits_path) < before + len(points) and time.time() < end:
            time.sleep(0.05)
        with open(hits_path) as f:
            hits = [json.loads(line) for line in f.readlines()[before:]]
        print(f"  sweep: {len(hits)} of {len(points)} points in {time.time() - start:.1f} s", flush=True)
        return hits

    @staticmethod
    def _hit_lines(path):
        if not os.path.exists(path):
            return 0
        with open(path) as f:
            return sum(1 for _ in f)

    def sidebar(self):
        return self.region("VIEW_3D", "UI")

    def find(self, match, what, hits=None, scroll=True):
        """Centre of the button whose command or data path satisfies match, sweeping the sidebar
        (and scrolling it down, then back up, when the button is not in view)."""
        if self.cache and hits is None:  # the last sweep, if the layout has not moved the button
            found = widgets(self.cache, match)
            point = self.verify(found[0]) if found else None
            if point:
                return point
        # Three columns find most buttons; all six the small ones (a checkbox beside its label).
        tries = [(0, (0.25, 0.5, 0.8)), (0, None)]
        if scroll:
            tries += [(6, None), (6, None), (6, None), (-30, None)]
        for wheel, columns in tries:
            if wheel:
                rect = self.sidebar()
                self.move(rect["x"] + rect["width"] / 2, rect["y"] + rect["height"] / 2)
                self.xdo("click", "--repeat", abs(wheel), "--delay", 30, 5 if wheel > 0 else 4)
                self.settle()
            hits = self.cache = self.sweep(self.sidebar(), **({"columns": columns} if columns else {}))
            found = widgets(hits, match)
            if found:
                point = self.verify(found[0])
                if point:
                    return point
        raise Failed(f"no button for {what} in the sidebar")

    def ask(self, x, y):
        """What is under the pointer at (x, y), asked once the pointer has rested there."""
        hits_path = os.path.join(self.out, "hits.jsonl")
        before = self._hit_lines(hits_path)
        sx, sy = self.to_screen(x, y)
        # Twice, the second answer counts: the first may still name where the pointer was.
        self.xdo("mousemove", "--window", self.window, sx, sy, "sleep", 0.15, "key", "F7", "sleep", 0.15, "key", "F7")
        end = time.time() + 5
        while self._hit_lines(hits_path) < before + 2 and time.time() < end:
            time.sleep(0.02)
        with open(hits_path) as f:
            lines = f.readlines()[before:]
        hits = [json.loads(line) for line in lines]
        answers = [h.get("command") or h.get("path") for h in hits]
        if len(set(answers)) > 1:
            print(f"  asked at {x:.0f},{y:.0f}: first {answers[0]!r}, then {answers[-1]!r}", flush=True)
        return answers[-1] if answers else None

    def verify(self, widget):
        """A point where the button answers when asked at rest. The sweep's answers lag behind
        the pointer (a few points when it moves fast), so its estimate is checked, and nudged up
        (against the lag) when needed."""
        for dy in (5, 15, -5, 25, -15, 35):
            if self.ask(widget["x"], widget["y"] + dy) == widget["key"]:
                return dict(widget, y=widget["y"] + dy)
        return None

    # --- results ------------------------------------------------------------------------

    def check(self, ident, ok, text):
        self.results.append((ident, bool(ok), text))
        print(f"{'PASS' if ok else 'FAIL'} {ident}: {text}", flush=True)
        return ok


def widgets(hits, match):
    """Buttons (their hits grouped by command/path) that match, top first: {key, x, y, x0, x1}."""
    groups = {}
    for h in hits:
        key = h.get("command") or h.get("path")
        if key and match(key):
            groups.setdefault(key, []).append(h)
    out = []
    for key, hs in groups.items():
        # The sweep runs down each column: a button answers from the first point inside it, and
        # goes on answering for a few points after the pointer has left it (Blender lets go of
        # the hovered button late), so its top is exact and its bottom is not. Its first hit is
        # within one step below its top edge: the middle of a row is half a row below the edge.
        top = max(h["y"] for h in hs)
        row = sorted(h["x"] for h in hs if h["y"] == top)
        out.append({"key": key, "x": (row[0] + row[-1]) / 2, "y": top - 5, "x0": row[0], "x1": row[-1]})
    return sorted(out, key=lambda w: -w["y"])


def constraint_markers(state):
    return [m for m in state["markers"] if m[0].startswith("mimic ") and not m[0].startswith("mimic gaze")]


def open_mimic_tab(t, view):
    """N over the viewport, then the sidebar's Mimic tab (Ctrl+Wheel cycles the tabs)."""
    t.move(view["x"] + view["width"] / 2, view["y"] + view["height"] / 2)
    t.key("n")
    t.wait(lambda s: s["sidebar_shown"], 10, "the sidebar")
    for _ in range(8):
        hits = t.sweep(t.sidebar(), columns=(0.6,))
        if widgets(hits, lambda k: ".mimic." in k or "bpy.ops.mimic." in k):
            break
        rect = t.sidebar()  # over the tab strip at the region's edge, where no field takes the wheel
        t.move(rect["x"] + rect["width"] - 6, rect["y"] + rect["height"] / 2)
        t.xdo("keydown", "ctrl", "click", 5, "keyup", "ctrl")
        t.settle()
    else:
        raise Failed("the Mimic tab did not come up")


def fresh_find(t, match, what):
    """A button's place from a new sweep of the sidebar as it is (no scrolling, no cache)."""
    t.cache = None
    found = widgets(t.sweep(t.sidebar(), columns=(0.25, 0.5, 0.8)), match)
    if not found:
        raise Failed(f"no button for {what} in the sidebar")
    return found[0]


def pick(t, prop, text, expect, tries=3):
    """Click the Source or Target field, type into its search, Enter; the state's pick. Under
    load the search popup can open after the typing has started (the keys then go to the
    viewport): tried again, each from a settled UI."""
    field = t.find(lambda k: k.endswith(f".mimic.{prop}"), prop.title())
    state = t.settle()
    for attempt in range(tries):
        t.click(field["x"], field["y"])
        time.sleep(0.4 * (attempt + 1))
        t.type(text)
        time.sleep(0.3 * (attempt + 1))
        t.key("Return")
        try:
            return t.wait(lambda s: s["mimic"][prop] == expect, 10, f"the {prop} picked")
        except Failed:
            if attempt == tries - 1:
                raise
            print(f"  {prop} pick attempt {attempt + 1} did not take; again")
            t.key("Escape")
            t.settle()
    return state


def row_extent(t, w):
    """(x0, x1) of a button's row of answers, swept across the sidebar at 3 px."""
    rect = t.sidebar()
    xs = [rect["x"] + 2 + 3 * i for i in range(int((rect["width"] - 4) / 3))]
    hits_path = os.path.join(t.out, "hits.jsonl")
    # Rest at the panel's left margin first, so the answers do not start with the button
    # asked about last; the answers then lag the pointer by a constant few points, which
    # moves the button's run of answers right but keeps its width.
    sx, sy = t.to_screen(xs[0], w["y"])
    t.xdo("mousemove", "--window", t.window, sx, sy, "sleep", 0.3)
    before = t._hit_lines(hits_path)
    chain = []
    for x in xs:
        sx, sy = t.to_screen(x, w["y"])
        chain += ["mousemove", "--window", t.window, sx, sy, "sleep", 0.02, "key", "F7"]
    t.xdo(*chain)
    end = time.time() + 10
    while t._hit_lines(hits_path) < before + len(xs) and time.time() < end:
        time.sleep(0.05)
    with open(hits_path) as f:
        row = [json.loads(line) for line in f.readlines()[before:]]
    runs, run = [], []
    for h in row:  # the longest run of answers naming this button
        if (h.get("command") or h.get("path")) == w["key"]:
            run.append(h["x"])
        elif run:
            runs.append(run)
            run = []
    runs.append(run)
    own = max(runs, key=len)
    return (min(own), max(own) + 3) if own else None


def check_name_fits(t, prop, name):
    """S2: an object field holds the whole name: its width is the name's (blf, the widget font)
    plus the ID icon, the clear button and the margins (about 50 px)."""
    try:
        w = t.find(lambda k: k.endswith(f".mimic.{prop}"), prop.title())
        extent = row_extent(t, w)
        text = t.request(measure=[name])["measured"][name]
        width = extent[1] - extent[0] if extent else 0
        t.check("S2", width >= text + 50, f"the {prop.title()} field is {width:.0f} px wide for '{name}' "
                                          f"({text:.0f} px of text, + 50 px of icons and margins)")
    except Failed as err:
        t.check("S2", False, str(err))


def check_in_view_after_frame_result(t, view, target):
    """S6: zoomed in on the viewport, Frame Result brings both characters and the tags into view."""
    t.move(view["x"] + view["width"] * 0.4, view["y"] + view["height"] / 2)
    t.xdo("click", "--repeat", 10, "--delay", 40, 4)  # wheel up: zoom in
    state = t.settle()
    before = state["in_view"]
    try:
        button = t.find(lambda k: k.startswith("bpy.ops.mimic.frame_result("), "Frame Result")
        t.click(button["x"], button["y"])
        state = t.wait(lambda s: "Framed" in (s["mimic"]["messages"] or ""), 10, "Frame Result")
        time.sleep(0.5)  # the view's smooth transition
        state = t.settle()
        t.check("S6", all(state["in_view"].values()) and target in state["in_view"] and not all(before.values()),
                f"zoomed in, in view: {before}; after Frame Result: {state['in_view']}")
    except Failed as err:
        t.check("S6", False, str(err))


def fbx_workflow(t, source_frames):
    """The second scene: an FBX source and a glTF target (both "Armature", made by the test),
    imported by Blender's importers; pick both, place a prop by clicks (add a cube, scale it,
    move it, set its origin, move it onto the contact point), tag it, Abstract & Retarget."""
    view = t.region("VIEW_3D", "WINDOW")
    t.move(view["x"] + view["width"] / 2, view["y"] + view["height"] / 2)
    t.key("Escape")
    state = t.settle()
    t.check("S6", (state["frame"]["start"], state["frame"]["end"]) == (1, 250),
            f"after the FBX import the scene range is {state['frame']['start']}-{state['frame']['end']}")
    open_mimic_tab(t, view)
    state = pick(t, "source", "Armature", "Armature")
    tl = state["timeline_view"]
    t.check("S6", state["frame"]["end"] - state["frame"]["start"] + 1 == source_frames
            and tl[0] <= state["frame"]["start"] and tl[1] >= state["frame"]["end"],
            f"picking the FBX source sets the scene range: {state['frame']['start']}-{state['frame']['end']} "
            f"(its action has {source_frames} frames); the timeline shows {tl[0]:.0f}-{tl[1]:.0f}")
    state = pick(t, "target", "Armature.001", "Armature.001")
    check_name_fits(t, "target", "Armature.001")
    t.screenshot("fbx-picked")

    # A prop of one's own, by the keyboard over the viewport (docs/sidebar.md): Shift+A > Cube at
    # the 3D cursor (the world origin), scale it to 30 cm, move it down so that its top face's
    # centre is at the cursor, Set Origin > Origin to 3D Cursor, then move it onto the contact point.
    t.move(view["x"] + view["width"] * 0.4, view["y"] + view["height"] / 2)
    time.sleep(0.2)
    t.key("shift+a")
    time.sleep(0.6)
    t.type("cube")
    time.sleep(0.6)
    t.key("Return")
    state = t.wait(lambda s: "Cube" in s["objects"], 10, "the cube added")
    for keys in (("s", "0.15"), ("g", "z", "minus", "0.15")):
        t.key(keys[0])
        time.sleep(0.3)
        for k in keys[1:]:
            if k in ("z", "minus"):
                t.key(k)
            else:
                t.type(k)
            time.sleep(0.2)
        t.key("Return")
        time.sleep(0.4)
    t.key("F3")
    time.sleep(0.6)
    t.type("origin to 3d cursor")
    time.sleep(0.8)
    t.key("Return")
    time.sleep(0.5)
    t.key("g")
    time.sleep(0.3)
    for value in ("-0.04", "-0.34", "0.75"):
        if value.startswith("-"):
            t.key("minus")
            value = value[1:]
        t.type(value)
        time.sleep(0.2)
        if value != "0.75":
            t.key("Tab")
            time.sleep(0.2)
    t.key("Return")
    state = t.settle()
    cube = state["objects"]["Cube"]
    t.check("S1", max(abs(a - b) for a, b in zip(cube["location"], (-0.04, -0.34, 0.75))) < 1e-4,
            f"the cube's origin, moved by typed values onto the table's contact point: {cube['location']}")
    t.screenshot("fbx-prop")
    fixed = t.find(lambda k: "tag_selected(tag_type='FIXED')" in k, "Fixed")
    t.click(fixed["x"], fixed["y"])
    state = t.wait(lambda s: s["objects"]["Cube"]["props"].get("mimic_tag") == "FIXED", 10, "the cube tagged")
    both = t.find(lambda k: k.startswith("bpy.ops.mimic.abstract_retarget("), "Abstract & Retarget")
    clicks = []  # seconds from the click to the probe seeing the run's end, the first click and the second
    for _ in range(2):
        before = t.settle().get("last_op")
        start = time.time()
        t.click(both["x"], both["y"])
        state = t.wait(lambda s, before=before: s["last_op"] != before and s["last_op"][0] ==
                       "MIMIC_OT_abstract_retarget", 120, "Abstract & Retarget")
        clicks.append(time.time() - start)
    first = clicks[0]
    print(f"  Abstract & Retarget: click to result {clicks[0]:.2f} s the first time, {clicks[1]:.2f} s the second",
          flush=True)
    action = state["objects"]["Armature.001"]["action"]
    t.check("S9", "Retargeted" in state["mimic"]["messages"] and action and action.endswith(".mimic")
            and "Cube" in [c["tag"] for c in state["mimic"]["constraints"]],
            f"glTF target: action {action!r}, constraints {[(c['tag'], c['frame']) for c in state['mimic']['constraints']]}; "
            f"{state['mimic']['messages']!r}; click to result {first:.1f} s the first time, {clicks[1]:.1f} s the second")
    t.screenshot("fbx-retargeted")
    check_in_view_after_frame_result(t, view, "Armature.001")
    t.screenshot("fbx-framed")
    # Near misses (issue 30, item 5): the cube moved 2 m aside, nothing touches it; Abstract &
    # Retarget then says why nothing was kept (the closest approach, its frame and threshold).
    state = t.settle()
    before_x = state["objects"]["Cube"]["location"][0]
    t.move(view["x"] + view["width"] * 0.4, view["y"] + view["height"] / 2)
    time.sleep(0.2)
    t.key("g")
    time.sleep(0.3)
    t.key("x")
    time.sleep(0.2)
    t.type("2")
    time.sleep(0.2)
    t.key("Return")
    state = t.wait(lambda s: abs(s["objects"]["Cube"]["location"][0] - before_x - 2.0) < 1e-4, 10, "the cube moved aside")
    before = state.get("last_op")
    t.click(both["x"], both["y"])
    state = t.wait(lambda s, before=before: s["last_op"] != before and s["last_op"][0] ==
                   "MIMIC_OT_abstract_retarget", 120, "Abstract & Retarget")
    messages = state["mimic"]["messages"] or ""
    t.check("S5", "closest:" in messages and "Cube" in messages and not state["mimic"]["constraints"],
            f"nothing near the moved cube: {messages!r}, constraints {state['mimic']['constraints']}")
    t.screenshot("fbx-near-miss")
    # The importer's options (its file browser), for the eye: nothing cut at its default width.
    button = t.find(lambda k: k.startswith("bpy.ops.mimic.import_bvh("), "Import BVH")
    t.click(button["x"], button["y"])
    time.sleep(1.5)
    t.screenshot("import-dialog")
    t.key("Escape")
    t.settle()


def workflow(t):
    """The animator's session, step by step; each defect's check says what it measures."""
    view = t.region("VIEW_3D", "WINDOW")
    # The splash of a factory start-up: Escape over it.
    t.move(view["x"] + view["width"] / 2, view["y"] + view["height"] / 2)
    t.key("Escape")
    t.settle()
    t.screenshot("start")

    # D10: after the 864-frame import the timeline shows the clip and its markers.
    state = t.settle()
    tl = state["timeline_view"]
    t.check("D10", tl and tl[0] <= state["frame"]["start"] and tl[1] >= 864,
            f"timeline shows frames {tl[0]:.0f}-{tl[1]:.0f} after importing the 864-frame clip "
            f"(scene range {state['frame']['start']}-{state['frame']['end']})" if tl else "no timeline")

    open_mimic_tab(t, view)
    t.screenshot("mimic-tab")

    # S2: the names are readable at the default width: the Source field holds "adult_drink_from_mug".
    check_name_fits(t, "source", "adult_drink_from_mug")
    # S3: where Fixed is before a target is picked (a fresh sweep; compared after the pick).
    fixed_before = fresh_find(t, lambda k: "tag_selected(tag_type='FIXED')" in k, "Fixed")

    # Pick the target: click the Target field, type the rig's name into its search, Enter.
    pick(t, "target", "Child", "Child")
    # S3: the Tags buttons stay where they were (the hint row used to go and move them up).
    fixed_after = fresh_find(t, lambda k: "tag_selected(tag_type='FIXED')" in k, "Fixed")
    t.check("S3", abs(fixed_after["y"] - fixed_before["y"]) <= 3,
            f"Fixed at y {fixed_before['y']:.0f} before the target was picked, {fixed_after['y']:.0f} after")
    # S4: the Target list does not offer the source: its name typed into the search picks nothing.
    field = t.find(lambda k: k.endswith(".mimic.target"), "Target")
    t.click(field["x"], field["y"])
    time.sleep(0.5)
    t.type("adult_drink")
    time.sleep(0.4)
    t.key("Return")
    time.sleep(0.3)
    state = t.settle()
    if state["mimic"]["target"] == "Child":
        t.key("Escape")  # the search, if it is still open with nothing in it
    state = t.settle()
    t.check("S4", state["mimic"]["target"] == "Child",
            f"the source's name typed into the Target search: target {state['mimic']['target']!r}")
    t.screenshot("target-picked")

    # D4: with the child armature selected (the last import), press Fixed.
    fixed = t.find(lambda k: "tag_selected(tag_type='FIXED')" in k, "Fixed")
    t.click(fixed["x"], fixed["y"])
    state = t.settle()
    messages = state["mimic"]["messages"] or ""
    t.check("D4", "Armatures are not tagged ('Child')" in messages
            and "mimic_tag" not in state["objects"]["Child"]["props"],
            f"Fixed with the armature selected says: {messages!r}")
    t.screenshot("tag-armature")

    # S1: Demo Props: the walkthrough's table and mug where the tags JSON has them, their origins
    # at the contact points.
    demo = t.find(lambda k: k.startswith("bpy.ops.mimic.demo_props("), "Demo Props")
    t.click(demo["x"], demo["y"])
    state = t.wait(lambda s: "table_top" in s["objects"] and "mug_handle" in s["objects"], 10, "the demo props")
    with open(os.path.join(REPO, "assets", "demo_tags.json")) as f:
        sites = {tag["name"]: tag["location"] for tag in json.load(f)["tags"] if "location" in tag}
    off = {n: max(abs(a - b) for a, b in zip(state["objects"][n]["location"], sites[n]))
           for n in ("table_top", "mug_handle")}
    t.check("S1", max(off.values()) < 1e-6 and all(state["objects"][n]["type"] == "MESH" for n in off),
            f"Demo Props: origins {off} m from the tags JSON's sites; {state['mimic']['messages']!r}")
    t.screenshot("demo-props")

    # Tag the table and the mug: click them in the viewport, then Fixed / Mobile.
    for name, kind in (("table_top", "FIXED"), ("mug_handle", "MOBILE")):
        for x, y in t.state()["pick"][name]:
            t.click(x, y)
            if t.settle()["selected"] == [name]:
                break
        else:
            raise Failed(f"clicking the {name} did not select it")
        button = t.find(lambda k, kind=kind: f"tag_selected(tag_type='{kind}')" in k, kind.title())
        t.click(button["x"], button["y"])
        state = t.wait(lambda s, name=name, kind=kind: s["objects"][name]["props"].get("mimic_tag") == kind, 10,
                       f"{name} tagged {kind}")
        t.check("D4", f"Tagged {kind}: '{name}'" in (state["mimic"]["messages"] or ""),
                f"{kind.title()} on the {name} says: {state['mimic']['messages']!r}")
    t.screenshot("tagged")

    # D9: the mug's own threshold and figure are fields of the Tags panel (the mug is active).
    try:
        own = t.find(lambda k: k.endswith('objects["mug_handle"].mimic_tag_props.use_epsilon'), "the mug's Own Threshold")
        t.click(own["x"], own["y"])
        field = t.find(lambda k: k.endswith('objects["mug_handle"].mimic_tag_props.epsilon'), "the mug's Threshold")
        t.click(field["x"], field["y"], double=True)
        time.sleep(0.3)
        t.key("ctrl+a", "BackSpace")
        t.type("0.06")
        t.key("Return")
        state = t.wait(lambda s: abs(s["objects"]["mug_handle"]["props"].get("mimic_epsilon", 0) - 0.06) < 1e-6, 10,
                       "the mug's threshold")
        figure = t.find(lambda k: k.endswith('objects["mug_handle"].mimic_tag_props.figure'), "the mug's Figure")
        t.check("D9", figure is not None and state["objects"]["mug_handle"]["props"].get("mimic_status") == "FREE",
                "the mug's threshold typed into its field (6 cm), its status and figure fields are there")
    except Failed as err:
        t.check("D9", False, str(err))
    t.move(view["x"] + 20, view["y"] + 20)  # no tooltip in the picture (the README's)
    time.sleep(0.3)
    t.screenshot("tag-fields")

    # Add Mouth Site, Abstract.
    mouth = t.find(lambda k: "bpy.ops.mimic.add_mouth(" in k, "Add Mouth Site")
    t.click(mouth["x"], mouth["y"])
    state = t.wait(lambda s: "mouth" in s["objects"], 10, "the mouth site")
    # S8: the mouth goes into the source's collection.
    t.check("S8", state["objects"]["mouth"]["collections"] == state["objects"]["adult_drink_from_mug"]["collections"],
            f"the mouth in {state['objects']['mouth']['collections']}, the source in "
            f"{state['objects']['adult_drink_from_mug']['collections']}")
    abstract = t.find(lambda k: k.startswith("bpy.ops.mimic.abstract("), "Abstract")
    t.click(abstract["x"], abstract["y"])
    state = t.wait(lambda s: len(s["mimic"]["constraints"]) > 0 or "ERROR" in (s["mimic"]["messages"] or ""), 60,
                   "Abstract")
    constraints = state["mimic"]["constraints"]
    tags = [c["tag"] for c in constraints]
    # D1: the child's import (552 frames) made the scene range shorter than the source's clip.
    t.check("D1", {"mug_handle", "mouth", "table_top"} <= set(tags) and max(c["frame"] for c in constraints) > 552,
            f"Abstract found {tags} at frames {[c['frame'] for c in constraints]} (the clip has 864 frames; "
            f"scene range {state['frame']['start']}-{state['frame']['end']})")
    # D6: the list's frames are the markers' frames.
    markers = constraint_markers(state)
    t.check("D6", [c["frame"] for c in constraints] == [m[1] for m in markers],
            f"list frames {[c['frame'] for c in constraints]}, marker frames {[m[1] for m in markers]}")
    t.screenshot("abstracted")
    t.screenshot_scrolled("abstracted-lists")

    # D5: click the last row's frame number: it jumps there and the row becomes the selected one.
    n = len(constraints)
    try:
        last = t.find(lambda k: k.startswith("bpy.ops.mimic.jump_to_constraint(") and f"index={n - 1}, " in k
                      and "GAZE" not in k, "the last row's frame")
        t.click(last["x"], last["y"])
        state = t.settle()
        row_frame = state["mimic"]["constraints"][-1]["frame"]
        t.check("D5", state["mimic"]["constraint_index"] == n - 1 and state["frame"]["current"] == row_frame,
                f"clicked the last row's frame ({row_frame}): current frame {state['frame']['current']}, "
                f"selected row {state['mimic']['constraint_index'] + 1} of {n}")
        t.check("D6", state["frame"]["current"] == constraint_markers(state)[-1][1],
                f"the jump lands on the marker: frame {state['frame']['current']}, "
                f"marker {constraint_markers(state)[-1]}")
    except Failed as err:
        t.check("D5", False, str(err))
    t.screenshot("jumped")

    # Edit a constraint: untick the first row's checkbox; Retarget keeps the edit.
    first = t.find(lambda k: k.endswith(".mimic.constraints[0].enabled"), "the first row's checkbox")
    t.click(first["x"], first["y"])
    t.wait(lambda s: not s["mimic"]["constraints"][0]["enabled"], 10, "the first constraint disabled")
    retarget = t.find(lambda k: k.startswith("bpy.ops.mimic.retarget("), "Retarget")
    t.click(retarget["x"], retarget["y"])
    state = t.wait(lambda s: s["objects"]["Child"]["action"] == RESULT or "ERROR" in (s["mimic"]["messages"] or ""),
                   90, "Retarget")
    t.check("retarget", state["objects"]["Child"]["action"] == RESULT
            and not state["mimic"]["constraints"][0]["enabled"],
            f"Retarget wrote {state['objects']['Child']['action']}, kept the disabled row; "
            f"{state['mimic']['messages']!r}")
    # D2: the Bone Map's Target column is filled after Retarget.
    filled = [r for r in state["mimic"]["bone_map"] if r[1] and r[2]]
    t.check("D2", len(filled) >= 15 and all(r[1] for r in state["mimic"]["bone_map"]),
            f"{len(filled)} of {len(state['mimic']['bone_map'])} bone-map rows name both bones after Retarget")
    t.screenshot("retargeted")
    t.screenshot_scrolled("retargeted-lists", clicks=20)
    check_in_view_after_frame_result(t, view, "Child")
    t.screenshot("framed")

    # D2: that the Bone Map's cells are bone pickers (prop_search) is checked headless, in
    # blender_tests/test_sidebar.py: typing into a cell here would send letters to the viewport
    # as shortcuts whenever the cell did not open.

    # Undo (Ctrl+Z over the viewport) takes the retarget back.
    t.move(view["x"] + view["width"] / 2, view["y"] + view["height"] / 2)
    undone = False
    for _ in range(4):
        t.key("ctrl+z")
        state = t.settle()
        if state["objects"]["Child"]["action"] != RESULT:
            undone = True
            break
    t.check("undo", undone and RESULT not in state["actions"] and state["objects"]["Child"]["action"] == "Child",
            f"after Ctrl+Z the child's action is {state['objects']['Child']['action']}")
    t.screenshot("undone")

    # D3: with the edit listed, Abstract & Retarget says it replaces it.
    state = t.settle()
    if state["mimic"]["constraints"] and state["mimic"]["constraints"][0]["enabled"]:
        first = t.find(lambda k: k.endswith(".mimic.constraints[0].enabled"), "the first row's checkbox")
        t.click(first["x"], first["y"])
        t.wait(lambda s: not s["mimic"]["constraints"][0]["enabled"], 10, "the first constraint disabled")
    both = t.find(lambda k: k.startswith("bpy.ops.mimic.abstract_retarget("), "Abstract & Retarget")
    t.click(both["x"], both["y"])
    state = t.wait(lambda s: s["objects"]["Child"]["action"] == RESULT or "ERROR" in (s["mimic"]["messages"] or ""),
                   90, "Abstract & Retarget")
    t.check("D3", "replaced" in (state["mimic"]["messages"] or "") and "Retarget keeps" in state["mimic"]["messages"],
            f"Abstract & Retarget over an edited list says: {state['mimic']['messages']!r}")
    t.screenshot("abstract-retarget")

    # D8: labels fit the default sidebar width.
    check_labels(t)

    # D7: another source clip: the old list and markers go; Add Mouth Site moves the mouth.
    source = t.find(lambda k: k.endswith(".mimic.source"), "Source")
    t.click(source["x"], source["y"])
    time.sleep(0.4)
    t.type("adult_touch")
    time.sleep(0.3)
    t.key("Return")
    state = t.wait(lambda s: s["mimic"]["source"] == "adult_touch_table", 10, "the new source")
    t.check("D7", not state["mimic"]["constraints"] and not [m for m in state["markers"] if m[0].startswith("mimic ")],
            f"after switching the source: {len(state['mimic']['constraints'])} listed constraints, markers "
            f"{[m for m in state['markers'] if m[0].startswith('mimic ')]}")
    mouth = t.find(lambda k: "bpy.ops.mimic.add_mouth(" in k, "Add Mouth Site")
    t.click(mouth["x"], mouth["y"])
    state = t.settle()
    t.check("D7", state["objects"].get("mouth", {}).get("parent") == "adult_touch_table",
            f"Add Mouth Site on the new source: mouth's parent {state['objects'].get('mouth', {}).get('parent')}; "
            f"{state['mimic']['messages']!r}")
    t.screenshot("new-source")


def check_labels(t):
    """D8: what the issue saw cut, at the default sidebar width."""
    state = t.settle()
    static = state["static"]
    t.check("D8", static["key_tolerance_unit"] != "NONE",
            f"Key Tolerance's unit: {static['key_tolerance_unit']}")
    props = static["importer_props"]
    t.check("D8", "detect_units" in props and props.get("unit_scale") != 0.0,
            f"the importer's scale options: {props} (0.00000 meant automatic)")
    # Each field or button the issue saw cut, found, then swept across its row at 3 px: a field
    # that starts at the panel's left holds its label inside ("Epsilon 0.15 m") and must be
    # wide enough for label and value, or Blender cuts it ("E 0.15 m"); with the label beside
    # the field (property split) the label has the space left of the field. Text widths are
    # Blender's (blf, the widget font).
    items = [(".mimic.sensors", "Sensors", "rHand, lHand"), (".mimic.epsilon", "Epsilon", "0.15 m"),
             (".mimic.smoothing", "Smoothing", "55 ms"), (".mimic.key_tolerance", "Key Tolerance", "0.10 mm"),
             (".mimic.mode", "Interpolation", "Warp"), ("tag_selected(tag_type='FIXED')", "Fixed", ""),
             ("tag_selected(tag_type='MOBILE')", "Mobile", "")]
    widths = t.request(measure=[text for _, a, b in items for text in (a, b)])["measured"]
    rect = t.sidebar()
    for key, label, value in items:
        try:
            w = t.find(lambda k, key=key: k.endswith(key) or key in k, label)
        except Failed as err:
            t.check("D8", False, str(err))
            continue
        extent = row_extent(t, w)
        if not extent:
            t.check("D8", False, f"{label}: not found across its row")
            continue
        x0, x1 = extent
        width = x1 - x0
        text = widths[label] + (widths[value] + 8 if value else 0) + 14
        if value and x0 - rect["x"] > 0.3 * rect["width"]:
            ok = widths[label] + 12 <= x0 - rect["x"]
            t.check("D8", ok, f"{label}: beside its field, {widths[label]:.0f} px of text in {x0 - rect['x']:.0f} px")
        elif key == ".mimic.mode":
            t.check("D8", False, f"{label}: the menu has no label ({width:.0f} px wide from the panel's left)")
        elif key == ".mimic.sensors":  # a text field gives its inline label a fixed part, cut here
            t.check("D8", False, f"{label}: the label is inside the {width:.0f} px text field, not beside it")
        else:
            t.check("D8", width >= text, f"{label}: inside a {width:.0f} px {'field' if value else 'button'}, "
                                         f"needs {text:.0f} px")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--out", default=os.path.join(os.environ.get("MIMIC_BUILD_DIR", os.path.join(REPO, "build")),
                                                  "real_clicks"))
    p.add_argument("--blender", required=True, metavar="VERSION",
                   help="the Blender of tools/blender_versions.tsv to run (one with a GUI, e.g. 4.3)")
    p.add_argument("--only", choices=("bvh", "fbx"), help="run one of the two scenes")
    p.add_argument("--no-install", action="store_true",
                   help="use the add-on already linked into $BLENDER_USER_SCRIPTS (e.g. another checkout's)")
    args = p.parse_args()
    with open(os.path.join(REPO, "tools", "blender_versions.tsv")) as f:
        kinds = dict(line.split("\t")[:2] for line in f if line.strip() and not line.startswith("#"))
    if kinds.get(args.blender) != "debian":
        p.error(f"--blender {args.blender}: the real-click test needs a Blender with a window, one of "
                f"{[v for v, k in kinds.items() if k == 'debian']} (tools/blender_versions.tsv; the bpy "
                f"module has no GUI)")
    out = os.path.abspath(args.out)
    if os.path.isdir(out):
        shutil.rmtree(out)
    os.makedirs(os.path.join(out, "screens"))
    if not args.no_install:
        subprocess.run([os.path.join(REPO, "tools", "install_addon.sh")], check=True, stdout=subprocess.DEVNULL)
    child = os.path.join(out, "Child.bvh")
    # The child rig: the touch-table clip retargeted onto a nine-year-old (552 frames), from the
    # CLI without Blender.
    subprocess.run(["/usr/bin/python3", os.path.join(REPO, "addon", "cli.py"), "--bvh",
                    os.path.join(REPO, "assets", "adult_touch_table.bvh"), "--target-age", "9", "--no-gaze",
                    "--export-bvh", child], check=True, stdout=subprocess.DEVNULL)
    # The second scene's files: the touch-table clip as an FBX source, the child as a glTF target.
    subprocess.run([os.path.join(REPO, "tools", "blender"), args.blender, "-b", "--factory-startup", "-P",
                    os.path.join(HERE, "make_fbx_scene.py"), "--", out,
                    os.path.join(REPO, "assets", "adult_touch_table.bvh"), child],
                   check=True, stdout=subprocess.DEVNULL, env=clean_env())
    start = time.time()
    results = []
    scenes = [("bvh", (os.path.join(REPO, "assets", "adult_drink_from_mug.bvh"), child,
                       os.path.join(REPO, "assets", "adult_touch_table.bvh")), workflow),
              ("fbx", (os.path.join(out, "source.fbx"), os.path.join(out, "target.glb"), "-"),
               lambda t: fbx_workflow(t, touch_frames))]
    with open(os.path.join(REPO, "assets", "adult_touch_table.bvh")) as f:
        touch_frames = int(next(line for line in f if line.startswith("Frames:")).split()[1])
    for mode, files, steps in scenes:
        if args.only and mode != args.only:
            continue
        scene_out = out if mode == "bvh" else os.path.join(out, mode)
        os.makedirs(os.path.join(scene_out, "screens"), exist_ok=True)
        t = Session(scene_out, args.blender)
        try:
            t.start(*files, mode=mode)
            steps(t)
        except Failed as err:
            t.check("workflow", False, f"{mode} scene: {err}")
            try:
                t.screenshot("failure")
            except Failed:
                pass
        finally:
            try:
                if t.blender.poll() is None:
                    t.request(quit=True)
            except (Failed, AttributeError):
                pass
            t.stop()
        results += t.results
    t.results = results
    failed = [r for r in t.results if not r[1]]
    print(f"\nreal clicks: {len(t.results) - len(failed)} checks passed, {len(failed)} failed, "
          f"{time.time() - start:.0f} s; screenshots in {out}/screens and {out}/fbx/screens")
    for ident, _, text in failed:
        print(f"  FAIL {ident}: {text}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

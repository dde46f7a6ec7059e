"""Screenshot of Blender's real UI with the Mimic tab open (for the README).

    xvfb-run -a -s "-screen 0 1600x1000x24" tools/blender 4.3 --factory-startup -p 0 0 1600 1000 \
        --enable-event-simulate [scene.blend] -P tools/screenshot_panel.py -- OUT.png

Closes the splash (a simulated Escape: without a user preferences file Blender 4.x shows its
Quick Setup even when a file is opened), opens the sidebar of the 3D viewport, picks its "Mimic"
tab (Region.active_panel_category, Blender 4.1+; before, a click simulated at the tab's place),
runs Abstract & Retarget if the scene has a source and a target, then saves a screenshot of the
whole window and quits. The screenshot is taken from the X server with Pillow when it is there:
Blender 4.x's screen.screenshot reads the GL front buffer, which Mesa's software GL under Xvfb
leaves black.
"""

import os
import sys

import bpy

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else os.path.join(REPO, "out", "panel.png")


def _setup():
    import addon_utils
    addon_utils.enable("mimic", default_set=False)
    if bpy.app.use_event_simulate:  # the splash
        window = bpy.context.window_manager.windows[0]
        window.event_simulate(type="ESC", value="PRESS")
        window.event_simulate(type="ESC", value="RELEASE")
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type != "VIEW_3D":
                continue
            space = area.spaces.active
            space.show_region_ui = True
            space.shading.type = "SOLID"
            space.overlay.show_bones = True
            region = next(r for r in area.regions if r.type == "WINDOW")
            with bpy.context.temp_override(window=window, area=area, region=region):
                bpy.ops.view3d.view_axis(type="FRONT")
                bpy.ops.view3d.view_orbit(angle=0.6, type="ORBITRIGHT")
                bpy.ops.view3d.view_orbit(angle=0.25, type="ORBITUP")
                bpy.ops.view3d.view_all()
    scene = bpy.context.scene
    if scene.mimic.source and scene.mimic.target and len(scene.mimic.constraints) == 0:
        bpy.ops.mimic.abstract_retarget()
    if len(scene.mimic.constraints) > 1:  # show a constraint being kept: the second one (e.g. the drink)
        scene.mimic.constraint_index = 1
        scene.frame_set(scene.mimic.constraints[1].frame + scene.frame_start)
    return None


def _redraw():
    for area in bpy.context.window_manager.windows[0].screen.areas:
        area.tag_redraw()
    return None


def _shoot():
    window = bpy.context.window_manager.windows[0]
    try:
        from PIL import ImageGrab
    except ImportError:
        ImageGrab = None
    if ImageGrab is not None and os.environ.get("DISPLAY"):
        # The window at the screen's top left (-p 0 0 W H, no window manager under Xvfb).
        ImageGrab.grab(bbox=(0, 0, window.width, window.height), xdisplay=os.environ["DISPLAY"]).save(OUT)
    else:
        bpy.ops.screen.screenshot(filepath=OUT)
    print(f"screenshot: wrote {OUT}")
    bpy.ops.wm.quit_blender()
    return None


def _click_mimic_tab():
    """Pick the sidebar's Mimic tab; before 4.1, click the sidebar's last tab (Mimic is
    registered after Item, Tool and View)."""
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"), key=lambda a: a.width * a.height)
    region = next(r for r in area.regions if r.type == "UI")
    if hasattr(region, "active_panel_category"):
        region.active_panel_category = "Mimic"
        region.tag_redraw()
        return None
    tabs = [c for c in ("Item", "Tool", "View", "Mimic")]
    # Tabs run down the region's right edge, each about 8 px per letter plus padding (UI scale 1).
    top = region.y + region.height
    offset = 8 + sum(len(t) * 7 + 16 for t in tabs[:-1]) + len(tabs[-1]) * 7 // 2 + 8
    x, y = region.x + region.width - 10, top - offset
    window.event_simulate(type="MOUSEMOVE", value="NOTHING", x=x, y=y)
    window.event_simulate(type="LEFTMOUSE", value="PRESS", x=x, y=y)
    window.event_simulate(type="LEFTMOUSE", value="RELEASE", x=x, y=y)
    return None


bpy.app.timers.register(_setup, first_interval=1.0)
bpy.app.timers.register(_click_mimic_tab, first_interval=3.0)
bpy.app.timers.register(_redraw, first_interval=4.0)
bpy.app.timers.register(_shoot, first_interval=4.5)

"""Abstract & Retarget of one clip, bpy-free: shared by the operators and cli.py.

    clip (source skeleton + motion) + tags -> abstract() -> editable constraints
    -> retarget() onto a target skeleton -> target motion, carried objects, errors -> report()

World space is Blender's (Z up, metres); frames are 0-based indices into the clip.
"""

import time
from dataclasses import dataclass, field, make_dataclass

import numpy as np

from . import rig_geometry, settings_schema
from .errors import MimicError
from .native import call, core

DEFAULT_SENSOR_ROLES = ("left_hand", "right_hand", "head")
HAND_ROLES = ("left_hand", "right_hand")


# What a run may change: every field of settings_schema.FIELDS (lengths in metres, times in
# seconds, angles in degrees), plus what the command line and the panel give otherwise.
Settings = make_dataclass("Settings", [(f.name, object, field(default=f.default)) for f in settings_schema.FIELDS] + [
    ("spine_assist", bool, field(default=True)),  # let the spine bend when an arm cannot reach (not a user setting)
    ("source_map", dict, field(default_factory=dict)),  # role -> bone name overrides
    ("target_map", dict, field(default_factory=dict)),
    ("bone_map_file", object, field(default=None)),  # the file source_map / target_map came from (named in errors)
])
Settings.__module__, Settings.__doc__ = __name__, "What a run may change (settings_schema.FIELDS and the bone map)."


@dataclass
class Clip:
    """A source motion: skeleton and motion in world space, plus how it came in."""

    skeleton: object
    motion: object
    name: str = "clip"
    units: str = "m"
    metres_per_unit: float = 1.0
    channels: list = field(default_factory=list)


@dataclass
class Abstraction:
    constraints: list          # dicts from the core, each with "enabled"
    gaze: list                 # dicts from the core, each with "enabled"
    carries: list
    sensors: list              # source bone names tracked
    tags: list                 # TagSpec, in the order the core saw them
    source_map: dict           # role -> source bone
    raw: dict                  # the core's whole answer (signals for plots)
    epsilons: dict = field(default_factory=dict)  # tag name -> proximity threshold used, metres
    seconds: float = 0.0
    source_preset: str = "generic"                # the rig preset the source's names match (rig_presets.h)
    source_missing: list = field(default_factory=list)  # optional roles the source has no bone for


@dataclass
class Retargeting:
    motion: object             # target Motion
    mapped: object             # naive copy (rest-aware rotation transfer, scaled root); None if not kept
    target_map: dict
    constraints: list          # enabled constraints, each with error_before/after, goal location
    gaze: list
    carried: list              # {"tag", "effector", "positions" (F,3), "rotations" (F,4), "grasp", "release"}
    warnings: list
    seconds: float = 0.0
    feet: dict = field(default_factory=dict)       # the core's foot report (skate ratios, knee jumps)
    body: dict = field(default_factory=dict)       # the core's hands-and-knees report and whole-body shift
    clearance: dict = field(default_factory=dict)  # frames inside obstacles before / after
    target_preset: str = "generic"
    target_missing: list = field(default_factory=list)


@dataclass
class RigMap:
    map: dict                  # role -> bone
    preset: str                # rig preset id ("mixamo", ...; "generic")
    missing: list              # optional roles with no bone (every required one has a bone)


def bone_map(skeleton, overrides, who, origin=None):
    """The rig's roles detected from names (overrides win). Raises MimicError naming `who` (e.g.
    "source 'walk'"), the file the overrides came from (`origin`, if any) and the missing roles."""
    where = f"{origin}: " if origin else ""
    try:
        det = call(core.detect_bone_map, skeleton, dict(overrides or {}))
    except MimicError as err:  # an override naming a bone the armature lacks
        raise MimicError(f"{where}{who} armature: {err}") from None
    if det["missing_required"] and det.get("notes"):  # the rig says why: e.g. feet not below the legs
        raise MimicError(f"{where}{who} armature: {'; '.join(det['notes'])}")
    if det["missing_required"]:
        raise MimicError(f"{where}{who} armature: cannot find bones for {', '.join(det['missing_required'])} "
                         f"(set them in the bone map)")
    return RigMap(map=det["map"], preset=det["preset"], missing=list(det["unmapped"]))


def _tag_dict(t, default_epsilon):
    d = {"name": t.name, "type": t.type, "epsilon": t.epsilon if t.epsilon else default_epsilon}
    if t.type == "SELF":
        d["bone"] = t.bone
        d["offset_rest"] = list(t.offset)
    else:
        d["location"] = list(t.location)
    if t.type == "MOBILE":
        d["status"] = t.status
    if t.figure_size is not None:
        axes = np.array(t.figure_axes, dtype=np.float64).T  # columns = box axes
        centre = np.asarray(t.figure_center if t.figure_center is not None else
                            (t.location if t.location is not None else (0.0, 0.0, 0.0)), dtype=np.float64)
        d["figure_size"] = list(t.figure_size)
        d["figure_rotation"] = rig_geometry.matrices_to_quaternions(axes[None])[0].tolist()
        if t.type == "SELF":
            d.pop("figure_size")  # boxes of body parts move with the bone; not used for gaze
            d.pop("figure_rotation")
        else:
            d["figure_center"] = (centre - np.asarray(t.location)).tolist()  # site space = world axes here
    return d


def abstract(clip, tags, settings):
    """Find spatial and gaze constraints of the clip (paper §3, §4, §6)."""
    start = time.perf_counter()
    if clip.motion.num_frames < 2:
        raise MimicError(f"{clip.name}: the clip has {clip.motion.num_frames} frame; Mimic needs at least 2")
    source_rig = bone_map(clip.skeleton, settings.source_map, f"source '{clip.name}'", settings.bone_map_file)
    source_map = source_rig.map
    names = clip.skeleton.names
    if settings.sensors is None:
        sensors = [source_map[r] for r in DEFAULT_SENSOR_ROLES if r in source_map]
    else:
        sensors = list(settings.sensors)
        for s in sensors:
            if s not in names:
                raise MimicError(f"sensor bone '{s}' is not in the source armature")
    if not sensors:
        raise MimicError("no tracking sensors: the source has no hands or head in its bone map")
    native_tags = [_tag_dict(t, settings.epsilon) for t in tags]
    options = settings_schema.abstract_options(settings)
    raw = call(core.abstract, clip.skeleton, clip.motion, [{"joint": s} for s in sensors], native_tags, options)
    for c in raw["constraints"] + raw["gaze"]:
        c["enabled"] = True
    return Abstraction(constraints=raw["constraints"], gaze=raw["gaze"], carries=raw["carries"], sensors=sensors,
                       tags=list(tags), source_map=source_map, raw=raw,
                       epsilons={d["name"]: d["epsilon"] for d in native_tags}, seconds=time.perf_counter() - start,
                       source_preset=source_rig.preset, source_missing=source_rig.missing)


def make_target(clip, age=None, stature=None):
    """A child- or adult-sized target derived from the source skeleton (anthropometric ratios)."""
    if age is not None and not 2 <= age <= 18:
        raise MimicError(f"--target-age must be between 2 and 18 years, got {age:g}")
    if stature is not None and not 0.5 <= stature <= 2.5:
        raise MimicError(f"--target-stature must be between 0.5 and 2.5 m, got {stature:g}")
    bone_map(clip.skeleton, {}, f"source '{clip.name}'")  # names the missing roles, not just the first
    skeleton, info = call(core.derive_scaled_skeleton, clip.skeleton,
                          -1.0 if age is None else float(age), -1.0 if stature is None else float(stature))
    return skeleton, info


def obstacles_for(abstraction, num_frames):
    """Tagged FIXED / MOBILE figures as boxes the hands keep out of: {tag name: index}, [box].

    A MOBILE figure is an obstacle where it waits, until it is grasped (then it moves with the
    hand); a FIXED one for the whole clip."""
    grasped = {}
    for k in abstraction.carries:
        grasped[k["tag"]] = min(grasped.get(k["tag"], num_frames), int(k["start"]))
    index, boxes = {}, []
    for t in abstraction.tags:
        if t.type == "SELF" or t.figure_size is None:
            continue
        axes = np.array(t.figure_axes, dtype=np.float64).T
        centre = t.figure_center if t.figure_center is not None else t.location
        box = {"center": np.asarray(centre, dtype=np.float64), "size": np.asarray(t.figure_size, dtype=np.float64),
               "rotation": rig_geometry.matrices_to_quaternions(axes[None])[0]}
        if t.type == "MOBILE":
            if t.status == "CONSTRAINED":
                continue
            if t.name in grasped:
                if grasped[t.name] <= 0:
                    continue
                box["last_frame"] = grasped[t.name] - 1
        index[t.name] = len(boxes)
        boxes.append(box)
    return index, boxes


def native_settings(settings, keep_mapped=True):
    """The core's RetargetSettings (named fields, the core's defaults) for a run's Settings."""
    native = core.RetargetSettings()
    try:  # a mode or root motion the core does not know: its InputError names it
        settings_schema.set_retarget_settings(native, settings)
    except core.InputError as exc:
        raise MimicError(str(exc)) from None
    native.spine_assist = settings.spine_assist
    native.keep_mapped = keep_mapped
    return native


def retarget(clip, abstraction, target, settings, target_name=None, keep_mapped=True):
    """Map the clip onto `target` keeping the enabled constraints (paper §5-6, docs/spec.md §4).

    keep_mapped=False leaves Retargeting.mapped None (the naive copy is only for plots and
    comparisons; it is as large as the result)."""
    start = time.perf_counter()
    target_rig = bone_map(target, settings.target_map, f"target '{target_name}'" if target_name else "target",
                          settings.bone_map_file)
    target_map = target_rig.map
    source_map = abstraction.source_map
    warnings = list(abstraction.raw.get("warnings", []))
    obstacle_of, obstacles = obstacles_for(abstraction, clip.motion.num_frames) if settings.clearance else ({}, [])
    # Constraints -> goals and carried objects in the core (constraint_goals.h): roles, SELF
    # offsets by bone size, grasp orientations, grasp offsets in the target hand's frame.
    enabled = [c for c in abstraction.constraints if c.get("enabled", True)]
    mapped = call(core.constraint_goals, clip.skeleton, clip.motion, target, source_map=source_map,
                  target_map=target_map, constraints=enabled, carries=abstraction.carries, obstacles=obstacle_of)
    goals = mapped["goals"]
    used = [enabled[i] for i in mapped["constraint_of_goal"]]
    warnings += mapped["warnings"]
    gaze = [{"frame": int(g["frame"]), "point": np.asarray(g["point"], dtype=np.float64)}
            for g in abstraction.gaze if g.get("enabled", True)]
    used_gaze = [g for g in abstraction.gaze if g.get("enabled", True)]
    carried = mapped["carried"]
    carried_meta = [{"tag": abstraction.carries[i]["tag"], "effector": c["effector"],
                     "grasp": int(abstraction.carries[i]["start"]), "release": int(abstraction.carries[i]["end"])}
                    for i, c in zip(mapped["carry_of"], carried)]

    out = call(core.retarget, clip.skeleton, clip.motion, target, source_map=source_map, target_map=target_map,
               goals=goals, gaze=gaze, carried=carried, obstacles=obstacles,
               settings=native_settings(settings, keep_mapped=keep_mapped))
    warnings += out["warnings"]
    # Where relative (SELF) goals landed: FK of their frames only, not of the whole clip.
    relative_frames = sorted({g["frame"] for g in goals if "relative_to" in g})
    row = {f: i for i, f in enumerate(relative_frames)}
    if relative_frames:
        target_pos, target_rot = call(core.forward_kinematics, target, out["motion"], relative_frames)
    results = []
    for c, goal, rep in zip(used, goals, out["goals"]):
        if "relative_to" in goal:
            j = target.find(goal["relative_to"])
            i = row[goal["frame"]]
            location = target_pos[i, j] + rig_geometry.rotate(target_rot[i, j], goal["offset"])
        elif rep.get("surface_moved_m", 0.0) > 0.0:  # out of reach: moved on the figure's surface
            location = rep["surface_location"]
        else:
            location = goal["location"]
        entry = dict(c, goal_location=np.asarray(location), effector=goal["effector"],
                     relative_to=goal.get("relative_to"), offset=goal.get("offset"), **rep)
        results.append(entry)
    gaze_results = [dict(g, **rep) for g, rep in zip(used_gaze, out["gaze"])]
    for meta, track in zip(carried_meta, out["carried"]):
        meta.update(positions=track["positions"], rotations=track["rotations"])
    return Retargeting(motion=out["motion"], mapped=out["mapped"], target_map=target_map, constraints=results,
                       gaze=gaze_results, carried=carried_meta, warnings=warnings,
                       seconds=time.perf_counter() - start, feet=out["feet"], body=out.get("body", {}),
                       clearance=out["clearance"],
                       target_preset=target_rig.preset, target_missing=target_rig.missing)


def report(clip, abstraction, retargeting, timing=None):
    """docs/spec.md §6's report as plain data."""
    roles = sorted(set(abstraction.source_map) | set(retargeting.target_map if retargeting else {}))
    bone_map_pairs = {r: [abstraction.source_map.get(r), (retargeting.target_map if retargeting else {}).get(r)]
                      for r in roles}
    by_id = {c["id"]: c for c in (retargeting.constraints if retargeting else [])}
    constraints = []
    for c in abstraction.constraints:
        r = by_id.get(c["id"])
        constraints.append({
            "id": int(c["id"]), "frame": int(c["frame"]), "hold": [int(c["hold"][0]), int(c["hold"][1])],
            "sensor": c["sensor"], "tag": c["tag"], "type": c["type"], "action": c.get("action"),
            "enabled": bool(c.get("enabled", True)),
            "location": list(map(float, r["goal_location"] if r else c["location_ws"])),
            "source_location": list(map(float, c["location_ws"])),
            "distance": float(c["distance"]),
            "error_before": float(r["error_before"]) if r else None,
            "error_after": float(r["error_after"]) if r else None,
            # Inside Blender error_after is measured on the baked action; this is the core's FK.
            "error_after_native": float(r.get("error_after_native", r["error_after"])) if r else None,
            "reached": bool(r["reached"]) if r else None,
            "on_surface": bool(c.get("on_surface", False)),
            "surface_point": list(map(float, c["surface_point"])) if c.get("surface_point") is not None else None,
            "surface_moved_m": float(r.get("surface_moved_m", 0.0)) if r else None,
        })
    gaze_by_id = {g["id"]: g for g in (retargeting.gaze if retargeting else [])}
    gaze = []
    for g in abstraction.gaze:
        r = gaze_by_id.get(g["id"])
        gaze.append({"id": int(g["id"]), "frame": int(g["frame"]), "tag": g["tag"],
                     "point": list(map(float, g["point"])), "enabled": bool(g.get("enabled", True)),
                     "angular_offset_deg": float(g.get("angular_offset_deg", 0.0)),
                     "error_before_deg": float(r["error_before_deg"]) if r else None,
                     "error_after_deg": float(r["error_after_deg"]) if r else None})
    timing_s = {"abstract": abstraction.seconds}
    if retargeting:
        timing_s["map"] = retargeting.seconds
    timing_s.update(timing or {})
    warnings = list(retargeting.warnings if retargeting else abstraction.raw.get("warnings", []))
    data = {"input": {"clip": clip.name, "frames": int(clip.motion.num_frames), "fps": float(clip.motion.fps), "units": clip.units,
                      "bone_map": bone_map_pairs, "sensors": abstraction.sensors,
                      "source_preset": abstraction.source_preset,
                      "target_preset": retargeting.target_preset if retargeting else None,
                      "missing_roles": {"source": list(abstraction.source_missing),
                                        "target": list(retargeting.target_missing) if retargeting else []}},
            "constraints": constraints, "gaze": gaze, "warnings": warnings, "timing_s": timing_s,
            "near_misses": [{"sensor": m["sensor"], "tag": m["tag"], "distance_m": float(m["distance"]),
                             "frame": int(m["frame"]), "threshold_m": float(m["threshold"]),
                             "stopped": bool(m["stopped"]), "to_surface": bool(m["to_surface"])}
                            for m in abstraction.raw.get("near_misses", [])]}
    if retargeting and retargeting.feet.get("measured"):
        data["feet"] = feet_report(retargeting.feet)
    if retargeting and retargeting.body:
        data["body"] = body_report(retargeting.body)
    if retargeting and retargeting.clearance.get("checked"):
        c = retargeting.clearance
        data["clearance"] = {k: c[k] for k in ("frames_inside_before", "frames_inside_after", "depth_before",
                                               "depth_after", "waypoints")}
    return data


def body_report(body):
    """The report's `body` section (native/src/retarget/stages/body_holds.h): per hand and knee the
    source's floor contacts and, on the result, the largest miss of their goals, the height error
    against the source's (scaled) and the travel within a contact; the whole-body root shift."""
    limbs = {}
    for name, l in body["limbs"].items():
        limbs[name] = {"contacts": [[int(a), int(b)] for a, b in l["contacts"]], "error": float(l["error"]),
                       "height_error": float(l["height_error"]), "travel": float(l["travel"]),
                       "source_travel": float(l["source_travel"])}
    return {"floor_contacts": bool(body["measured"]), "goals": int(body["goals"]), "limbs": limbs,
            "root_shift": float(body["root_shift"]), "shifted_frames": int(body["shifted_frames"]),
            "unreachable_frames": int(body["unreachable_frames"])}


def feet_report(feet):
    """The report's `feet` section: foot-skate ratios (see foot_contacts.h for the definition)."""
    def skate(s):
        return {"ratio": float(s["ratio"]), "contact_steps": int(s["contact_steps"]),
                "skating_steps": int(s["skating_steps"])}
    return {
        "planted": bool(feet["planted"]),
        "source_floor": float(feet["source_floor"]), "target_floor": float(feet["target_floor"]),
        "contacts": {k: [[int(a), int(b)] for a, b in v] for k, v in feet["contacts"].items()},
        "skate_fps": float(feet["skate_source"]["fps"]),
        "skate": {"source": skate(feet["skate_source"]), "naive": skate(feet["skate_naive"]),
                  "result": skate(feet["skate_result"])},
        "skate_clip_fps": {"source": skate(feet["skate_source_clip_fps"]), "naive": skate(feet["skate_naive_clip_fps"]),
                           "result": skate(feet["skate_result_clip_fps"])},
        "knee_jump_deg": {"source": float(np.degrees(feet["knee_jump_source_rad"])),
                          "naive": float(np.degrees(feet["knee_jump_naive_rad"])),
                          "result": float(np.degrees(feet["knee_jump_result_rad"]))},
        "plant_error": float(feet["plant_error"]), "root_drop": float(feet["root_drop"]),
    }

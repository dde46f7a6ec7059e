"""Abstract & Retarget of one clip, bpy-free: shared by the operators and cli.py.

    clip (source skeleton + motion) + tags -> abstract() -> editable constraints
    -> retarget() onto a target skeleton -> target motion, carried objects, errors -> report()

World space is Blender's (Z up, metres); frames are 0-based indices into the clip.
"""

import time
from dataclasses import dataclass, field, make_dataclass

import numpy as np

from . import rig_geometry, settings_schema
from .report import native_fields, native_sections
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
    feet: object = None        # the core's FootReport (skate ratios, knee jumps)
    body: object = None        # the core's BodyContactReport (hands and knees, whole-body shift)
    clearance: object = None   # the core's ClearanceReport (frames inside obstacles before / after)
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


def _box(center, size, rotation):
    """A core.OrientedBox from a centre, full sizes (metres) and a (w, x, y, z) rotation."""
    return core.OrientedBox(center=center, half_extents=0.5 * np.asarray(size, dtype=np.float64), rotation=rotation)


def _joint(skeleton, name, who):
    j = skeleton.find(name) if isinstance(name, str) else int(name)
    if j < 0:
        raise MimicError(f"{who}: no joint named '{name}'")
    return j


def tag_site(skeleton, t, default_epsilon):
    """A TagSpec as the core's TagSite: a SELF offset (world axes at rest) in its bone's frame, a
    figure in site space (here world axes moved to the site); a tag without its own epsilon gets
    `default_epsilon` (0: the core's default)."""
    site = core.TagSite(name=t.name, type=t.type, epsilon=t.epsilon if t.epsilon else default_epsilon)
    if t.type == "SELF":
        site.bone = _joint(skeleton, t.bone, f"tag '{t.name}'")
        site.offset_ls = call(core.self_offset_from_rest_axes, skeleton, site.bone, np.asarray(t.offset, dtype=float))
    else:
        site.location_ws = t.location
    if t.type == "MOBILE":
        site.initial_status = t.status
    if t.figure_size is not None and t.type != "SELF":  # boxes of body parts move with the bone; not used for gaze
        axes = np.array(t.figure_axes, dtype=np.float64).T  # columns = box axes
        centre = np.asarray(t.figure_center if t.figure_center is not None else t.location, dtype=np.float64)
        site.figure_ss = _box(centre - np.asarray(t.location), t.figure_size,
                              rig_geometry.matrices_to_quaternions(axes[None])[0])
    return site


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
    native_tags = []
    for t in tags:
        try:
            native_tags.append(tag_site(clip.skeleton, t, settings.epsilon))
        except core.InputError as exc:  # a type or status the core does not know
            raise MimicError(f"tag '{t.name}': {exc}") from None
    native_sensors = [core.Sensor(joint=clip.skeleton.find(s), name=s) for s in sensors]
    raw = call(core.abstract, clip.skeleton, clip.motion, native_sensors, native_tags,
               settings_schema.abstraction_settings(settings))
    for c in raw["constraints"] + raw["gaze"]:
        c["enabled"] = True
    return Abstraction(constraints=raw["constraints"], gaze=raw["gaze"], carries=raw["carries"], sensors=sensors,
                       tags=list(tags), source_map=source_map, raw=raw,
                       epsilons={t.name: t.epsilon for t in native_tags}, seconds=time.perf_counter() - start,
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
    """Tagged FIXED / MOBILE figures as boxes the hands keep out of: {tag name: index}, [core.Obstacle].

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
        box = core.Obstacle(box_ms=_box(np.asarray(centre, dtype=np.float64), t.figure_size,
                                        rig_geometry.matrices_to_quaternions(axes[None])[0]))
        if t.type == "MOBILE":
            if t.status == "CONSTRAINED":
                continue
            if t.name in grasped:
                if grasped[t.name] <= 0:
                    continue
                box.last_frame = grasped[t.name] - 1
        index[t.name] = len(boxes)
        boxes.append(box)
    return index, boxes


def reviewed_constraint(source, c, obstacle_of, index):
    """A constraint of abstract() (as the add-on keeps it, possibly edited) as the core's
    ReviewedConstraint: source joints by index, its tag's obstacle, its surface box."""
    rc = core.ReviewedConstraint(id=int(c.get("id", index)), frame=int(c["frame"]), type=c["type"],
                                 action=c.get("action") or "CONTACT", tag=c.get("tag") or "")
    who = f"constraint {rc.id}"
    if c.get("hold") is not None:
        rc.hold_start, rc.hold_end = (int(h) for h in c["hold"])
    rc.sensor = _joint(source, c["sensor"], who)
    if rc.type == "SELF":
        rc.bone, rc.location = _joint(source, c["bone"], who), c["location"]
    else:
        rc.location = c["location_ws"]
        if c.get("surface") is not None:
            rc.surface_ms = _box(**c["surface"])
    rc.obstacle = obstacle_of.get(rc.tag, -1)
    return rc


def source_carry(source, k, index):
    """A carry of abstract() as the core's SourceCarry (the sensor by index)."""
    return core.SourceCarry(sensor=_joint(source, k["sensor"], f"carry {index}"), start=int(k["start"]),
                            end=int(k["end"]), grasp_offset_ls=k["grasp_offset"], grasp_rotation_ls=k["grasp_rotation"])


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
    try:  # a bad value in an edited constraint: its InputError names it
        reviewed = [reviewed_constraint(clip.skeleton, c, obstacle_of, i) for i, c in enumerate(enabled)]
    except core.InputError as exc:
        raise MimicError(str(exc)) from None
    carries = [source_carry(clip.skeleton, k, i) for i, k in enumerate(abstraction.carries)]
    mapped = call(core.constraint_goals, clip.skeleton, clip.motion, target, source_map=source_map,
                  target_map=target_map, constraints=reviewed, carries=carries)
    goals = mapped.goals
    used = [enabled[i] for i in mapped.constraint_of_goal]
    warnings += mapped.warnings
    used_gaze = [g for g in abstraction.gaze if g.get("enabled", True)]
    gaze = [core.GazeGoal(frame=int(g["frame"]), point_ms=g["point"]) for g in used_gaze]
    carried = mapped.carried
    carried_meta = [{"tag": abstraction.carries[i]["tag"], "effector": target.names[c.effector],
                     "grasp": int(abstraction.carries[i]["start"]), "release": int(abstraction.carries[i]["end"])}
                    for i, c in zip(mapped.carry_of, carried)]

    out = call(core.retarget, clip.skeleton, clip.motion, target, source_map=source_map, target_map=target_map,
               goals=goals, gaze=gaze, carried=carried, obstacles=obstacles,
               settings=native_settings(settings, keep_mapped=keep_mapped))
    warnings += out.warnings
    # Where relative (SELF) goals landed: FK of their frames only, not of the whole clip.
    relative = core.GoalLocationKind.relative
    relative_frames = sorted({g.frame for g in goals if g.kind == relative})
    row = {f: i for i, f in enumerate(relative_frames)}
    if relative_frames:
        target_pos, target_rot = call(core.forward_kinematics, target, out.motion, relative_frames)
    results = []
    for c, goal, rep in zip(used, goals, out.goals):
        relative_to = offset = None
        if goal.kind == relative:
            j, i = goal.relative_joint, row[goal.frame]
            relative_to, offset = target.names[j], goal.relative_offset_ls
            location = target_pos[i, j] + rig_geometry.rotate(target_rot[i, j], offset)
        elif rep.surface_moved_m > 0.0:  # out of reach: moved on the figure's surface
            location = rep.surface_location_ms
        else:
            location = goal.location_ms
        entry = dict(c, goal_location=np.asarray(location), effector=target.names[goal.effector],
                     relative_to=relative_to, offset=offset, **native_fields(rep, "constraints"))
        results.append(entry)
    gaze_results = [dict(g, **native_fields(rep, "gaze")) for g, rep in zip(used_gaze, out.gaze)]
    for meta, track in zip(carried_meta, out.carried):
        meta.update(positions=track.positions_ms, rotations=track.rotations_ms)
    return Retargeting(motion=out.motion, mapped=out.mapped if keep_mapped else None, target_map=target_map,
                       constraints=results, gaze=gaze_results, carried=carried_meta, warnings=warnings,
                       seconds=time.perf_counter() - start, feet=out.feet, body=out.body, clearance=out.clearance,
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
    if retargeting:
        data.update(native_sections(retargeting))
    return data

// The retarget: constraints -> goals, the settings classes, retarget() (retarget.h).
// Goals, gaze, carried objects and obstacles cross the boundary as dicts checked for unknown
// keys; settings as RetargetSettings objects with named fields.
#include <pybind11/stl.h>

#include <cmath>
#include <limits>

#include "conversions.h"
#include "mimic/retarget/constraint_goals.h"
#include "mimic/retarget/retarget.h"

namespace mimic::py {
namespace {

// A box dict {"center": (3,), "size": (3,) full sizes, "rotation": (4,) w, x, y, z}, model space.
OrientedBox ToBox(const pyb::dict& d, const std::string& who) {
  CheckKeys(d, {"center", "size", "rotation"}, who);
  if (!d.contains("center") || !d.contains("size")) throw pyb::value_error(who + ": needs 'center' and 'size'");
  OrientedBox b;
  b.center = Vec3(d["center"], (who + " center of shape (3,)").c_str());
  b.half_extents = 0.5 * Vec3(d["size"], (who + " size of shape (3,)").c_str());
  if (!(b.half_extents.array() >= 0.0).all()) throw pyb::value_error(who + ": size must be >= 0");
  if (d.contains("rotation") && !d["rotation"].is_none())
    b.rotation = Quat(d["rotation"], (who + " rotation of shape (4,) as (w, x, y, z)").c_str());
  return b;
}

pyb::dict FromBox(const OrientedBox& b) {
  pyb::dict d;
  Array c = NewArray({3}), s = NewArray({3}), q = NewArray({4});
  FromVec3({b.center}, c.mutable_data());
  FromVec3({Eigen::Vector3d(2.0 * b.half_extents)}, s.mutable_data());
  FromQuat({b.rotation}, q.mutable_data());
  d["center"] = c;
  d["size"] = s;
  d["rotation"] = q;
  return d;
}

EffectorGoal ToGoal(const Skeleton& target, const pyb::dict& d, size_t index) {
  const std::string who = "goal " + std::to_string(index);
  EffectorGoal g;
  CheckKeys(d,
            {"effector", "frame", "hold", "effector_offset", "relative_to", "offset", "location", "orientation",
             "obstacle", "surface"},
            who);
  if (!d.contains("effector") || !d.contains("frame")) throw pyb::value_error(who + ": needs 'effector' and 'frame'");
  g.effector = JointIndex(target, d["effector"], who);
  g.frame = d["frame"].cast<int>();
  if (d.contains("hold") && !d["hold"].is_none()) {
    const auto hold = d["hold"].cast<std::pair<int, int>>();
    g.hold_start = hold.first;
    g.hold_end = hold.second;
  }
  if (d.contains("effector_offset")) g.effector_offset_ls = Vec3(d["effector_offset"], "effector_offset of shape (3,)");
  if (d.contains("relative_to") && !d["relative_to"].is_none()) {
    g.kind = GoalLocationKind::kRelative;
    g.relative_joint = JointIndex(target, d["relative_to"], who);
    if (d.contains("offset")) g.relative_offset_ls = Vec3(d["offset"], "offset of shape (3,)");
  } else {
    if (!d.contains("location"))
      throw pyb::value_error(who + ": needs 'location' (absolute) or 'relative_to' + 'offset'");
    g.location_ms = Vec3(d["location"], "location of shape (3,)");
  }
  if (d.contains("orientation") && !d["orientation"].is_none()) {
    g.keep_orientation = true;
    g.orientation_ms = Quat(d["orientation"], "orientation of shape (4,) as (w, x, y, z)");
  }
  if (d.contains("obstacle") && !d["obstacle"].is_none()) g.obstacle = d["obstacle"].cast<int>();
  if (d.contains("surface") && !d["surface"].is_none())
    g.surface_ms = ToBox(d["surface"].cast<pyb::dict>(), who + " surface");
  return g;
}

Obstacle ToObstacle(const pyb::dict& d, size_t index) {
  const std::string who = "obstacle " + std::to_string(index);
  CheckKeys(d, {"center", "size", "rotation", "first_frame", "last_frame"}, who);
  if (!d.contains("center") || !d.contains("size")) throw pyb::value_error(who + ": needs 'center' and 'size'");
  Obstacle o;
  o.box_ms.center = Vec3(d["center"], "obstacle center of shape (3,)");
  o.box_ms.half_extents = 0.5 * Vec3(d["size"], "obstacle size of shape (3,)");
  if (d.contains("rotation") && !d["rotation"].is_none())
    o.box_ms.rotation = Quat(d["rotation"], "obstacle rotation of shape (4,) as (w, x, y, z)");
  if (d.contains("first_frame") && !d["first_frame"].is_none()) o.first_frame = d["first_frame"].cast<int>();
  if (d.contains("last_frame") && !d["last_frame"].is_none()) o.last_frame = d["last_frame"].cast<int>();
  return o;
}

pyb::dict FromSkate(const FootSkate& s) {
  pyb::dict d;
  d["ratio"] = s.ratio;
  d["contact_steps"] = s.contact_steps;
  d["skating_steps"] = s.skating_steps;
  d["fps"] = s.eval_fps;
  return d;
}

pyb::dict FromFeet(const FootReport& f) {
  pyb::dict d;
  d["measured"] = f.measured;
  d["planted"] = f.planted;
  d["source_floor"] = f.source_floor_m;
  d["target_floor"] = f.target_floor_m;
  pyb::list contacts;
  const char* names[4] = {"left_heel", "left_toe", "right_heel", "right_toe"};
  pyb::dict by_point;
  for (int k = 0; k < 4; ++k) {
    pyb::list l;
    for (const ContactInterval& c : f.contacts[k]) l.append(pyb::make_tuple(c.start, c.end));
    by_point[names[k]] = l;
  }
  d["contacts"] = by_point;
  d["plant_goals"] = f.plant_goals;
  d["plant_error"] = f.plant_error_m;
  // Per motion measured: its skate ratio at the skate rate and at the clip's, its knee jump.
  const struct {
    const char* motion;
    const FootSkate* skate;
    const FootSkate* at_clip_rate;
    double knee_jump_rad;
  } measured[] = {{"source", &f.skate_source, &f.skate_source_clip, f.knee_jump_source_rad},
                  {"naive", &f.skate_naive, &f.skate_naive_clip, f.knee_jump_naive_rad},
                  {"result", &f.skate_result, &f.skate_result_clip, f.knee_jump_result_rad}};
  for (const auto& m : measured) {
    const std::string name = m.motion;
    d[("skate_" + name).c_str()] = FromSkate(*m.skate);
    d[("skate_" + name + "_clip_fps").c_str()] = FromSkate(*m.at_clip_rate);
    d[("knee_jump_" + name + "_rad").c_str()] = m.knee_jump_rad;
  }
  d["root_drop"] = f.root_drop_m;
  return d;
}

pyb::dict FromBody(const BodyContactReport& b) {
  pyb::dict d;
  d["measured"] = b.measured;
  d["goals"] = b.goals;
  d["foot_goals_dropped"] = b.foot_goals_dropped;
  pyb::dict limbs;
  for (int k = 0; k < kBodyPointCount; ++k) {
    pyb::dict l;
    pyb::list contacts;
    for (const ContactInterval& c : b.contacts[k]) contacts.append(pyb::make_tuple(c.start, c.end));
    l["contacts"] = contacts;
    l["error"] = b.error_m[k];
    l["height_error"] = b.height_error_m[k];
    l["travel"] = b.travel_m[k];
    l["source_travel"] = b.source_travel_m[k];
    limbs[BodyPointName(k)] = l;
  }
  d["limbs"] = limbs;
  d["root_shift"] = b.root_shift_m;
  d["shifted_frames"] = b.shifted_frames;
  d["unreachable_frames"] = b.unreachable_frames;
  return d;
}

// Settings structs as classes with named fields (defaults from the core); enums as the
// core's names.
void BindRetargetSettings(pyb::module_& m) {
  pyb::class_<FootPlantSettings>(m, "FootPlantSettings", "Planted feet (foot_plant.h); lengths m, times s, speeds m/s.")
      .def(pyb::init<>())
      .def_readwrite("enabled", &FootPlantSettings::enabled)
      .def_property(
          "floor_height",
          [](const FootPlantSettings& f) -> pyb::object {
            return std::isnan(f.floor_height_m) ? pyb::none() : pyb::cast(f.floor_height_m);
          },
          [](FootPlantSettings& f, const pyb::object& v) {
            f.floor_height_m = v.is_none() ? std::numeric_limits<double>::quiet_NaN() : v.cast<double>();
          },
          "The source's floor z in metres (also the target's); None = the source's lowest sole point.")
      .def_readwrite("max_extension", &FootPlantSettings::max_extension)
      .def_readwrite("root_ease_s", &FootPlantSettings::root_ease_s)
      .def_readwrite("max_root_drop_m", &FootPlantSettings::max_root_drop_m)
      .def_readwrite("min_segment_s", &FootPlantSettings::min_segment_s)
      .def_readwrite("release_s", &FootPlantSettings::release_s)
      .def_readwrite("touch_window_s", &FootPlantSettings::touch_window_s)
      .def_readwrite("swing_blend_s", &FootPlantSettings::swing_blend_s);
  pyb::class_<BodyHoldSettings>(m, "BodyHoldSettings",
                                "Hands and knees on the floor, holds kept by the whole body (body_holds.h); m, s.")
      .def(pyb::init<>())
      .def_readwrite("floor_contacts", &BodyHoldSettings::floor_contacts,
                     "with feet.enabled: hands and knees kept on the floor")
      .def_readwrite("whole_body", &BodyHoldSettings::whole_body,
                     "the root shifts where a limb alone cannot keep a hold")
      .def_readwrite("max_extension", &BodyHoldSettings::max_extension)
      .def_readwrite("ease_s", &BodyHoldSettings::ease_s)
      .def_readwrite("max_shift_m", &BodyHoldSettings::max_shift_m)
      .def_readwrite("knee_tolerance_m", &BodyHoldSettings::knee_tolerance_m);
  pyb::class_<ClearanceSettings>(m, "ClearanceSettings", "Hands out of the obstacle boxes (clearance.h).")
      .def(pyb::init<>())
      .def_readwrite("enabled", &ClearanceSettings::enabled)
      .def_readwrite("margin_m", &ClearanceSettings::margin_m)
      .def_readwrite("max_iterations", &ClearanceSettings::max_iterations);
  pyb::class_<RetargetSettings>(m, "RetargetSettings", "What a retarget may change (retarget.h); every field by name.")
      .def(pyb::init<>())
      .def_property(
          "mode", [](const RetargetSettings& r) { return std::string(InterpolationModeName(r.mode)); },
          [](RetargetSettings& r, const std::string& v) { Check(ParseInterpolationMode(v, &r.mode)); },
          "'warp' (default) or 'profile'")
      .def_readwrite("spine_assist", &RetargetSettings::spine_assist)
      .def_readwrite("spine_limit_rad", &RetargetSettings::spine_limit_rad)
      .def_readwrite("clavicle_limit_rad", &RetargetSettings::clavicle_limit_rad)
      .def_readwrite("reach_tolerance_m", &RetargetSettings::reach_tolerance_m)
      .def_readwrite("neck_share", &RetargetSettings::neck_share)
      .def_readwrite("keep_mapped", &RetargetSettings::keep_mapped, "False: the result's 'mapped' is None")
      .def_property(
          "root_scale", [](const RetargetSettings& r) { return r.transfer.root_scale; },
          [](RetargetSettings& r, double v) { r.transfer.root_scale = v; }, "<= 0: the leg-length ratio")
      .def_property(
          "root_motion", [](const RetargetSettings& r) { return std::string(RootMotionName(r.transfer.root_motion)); },
          [](RetargetSettings& r, const std::string& v) { Check(ParseRootMotion(v, &r.transfer.root_motion)); },
          "'scaled' (default), 'in-place' or 'source' (see transfer_motion)")
      .def_property(
          "align_rest", [](const RetargetSettings& r) { return r.transfer.align_rest_directions; },
          [](RetargetSettings& r, bool v) { r.transfer.align_rest_directions = v; })
      .def_readwrite("feet", &RetargetSettings::feet)
      .def_readwrite("body", &RetargetSettings::body)
      .def_readwrite("clearance", &RetargetSettings::clearance);
}

// A reviewed constraint dict as abstract() returns it (other keys ignored: the add-on keeps its
// own, e.g. "enabled").
ReviewedConstraint ToReviewed(const Skeleton& source, const pyb::dict& d, const pyb::dict& obstacles, size_t index) {
  ReviewedConstraint c;
  c.id = d.contains("id") ? d["id"].cast<int>() : static_cast<int>(index);
  const std::string who = "constraint " + std::to_string(c.id);
  for (const char* key : {"frame", "sensor", "type"}) {
    if (!d.contains(key)) throw pyb::value_error(who + ": needs '" + key + "'");
  }
  c.frame = d["frame"].cast<int>();
  if (d.contains("hold") && !d["hold"].is_none()) {
    const auto hold = d["hold"].cast<std::pair<int, int>>();
    c.hold_start = hold.first;
    c.hold_end = hold.second;
  }
  c.sensor = JointIndex(source, d["sensor"], who);
  if (Status st = ParseTagType(d["type"].cast<std::string>(), &c.type); !st.ok())
    Raise(Status::Invalid(who + ": " + st.message));
  if (d.contains("tag") && !d["tag"].is_none()) c.tag = d["tag"].cast<std::string>();
  if (c.type == TagType::kSelf) {
    if (!d.contains("bone") || !d.contains("location"))
      throw pyb::value_error(who + ": a SELF constraint needs 'bone' and 'location'");
    c.bone = JointIndex(source, d["bone"], who);
    c.location = Vec3(d["location"], "constraint location (site bone frame) of shape (3,)");
  } else {
    if (!d.contains("location_ws")) throw pyb::value_error(who + ": needs 'location_ws'");
    c.location = Vec3(d["location_ws"], "constraint location_ws of shape (3,)");
  }
  const std::string action =
      d.contains("action") && !d["action"].is_none() ? d["action"].cast<std::string>() : "CONTACT";
  if (Status st = ParseConstraintAction(action, &c.action); !st.ok()) Raise(Status::Invalid(who + ": " + st.message));
  if (!c.tag.empty() && obstacles.contains(c.tag)) c.obstacle = obstacles[pyb::str(c.tag)].cast<int>();
  if (c.type != TagType::kSelf && d.contains("surface") && !d["surface"].is_none()) {
    c.surface_ms = ToBox(d["surface"].cast<pyb::dict>(), who + " surface");
  }
  return c;
}

SourceCarry ToSourceCarry(const Skeleton& source, const pyb::dict& d, size_t index) {
  const std::string who = "carry " + std::to_string(index);
  for (const char* key : {"sensor", "start", "end", "grasp_offset", "grasp_rotation"}) {
    if (!d.contains(key)) throw pyb::value_error(who + ": needs '" + key + "'");
  }
  SourceCarry k;
  k.sensor = JointIndex(source, d["sensor"], who);
  k.start = d["start"].cast<int>();
  k.end = d["end"].cast<int>();
  k.grasp_offset_ls = Vec3(d["grasp_offset"], "carry grasp_offset of shape (3,)");
  k.grasp_rotation_ls = Quat(d["grasp_rotation"], "carry grasp_rotation of shape (4,) as (w, x, y, z)");
  return k;
}

// A goal as retarget() takes it.
pyb::dict FromGoal(const Skeleton& target, const EffectorGoal& g) {
  pyb::dict d;
  d["effector"] = target.names[g.effector];
  d["frame"] = g.frame;
  d["hold"] = pyb::make_tuple(g.first(), g.last());
  if (g.obstacle >= 0) d["obstacle"] = g.obstacle;
  if (!g.surface_ms.empty()) d["surface"] = FromBox(g.surface_ms);
  Array v = NewArray({3});
  if (g.kind == GoalLocationKind::kRelative) {
    d["relative_to"] = target.names[g.relative_joint];
    FromVec3({g.relative_offset_ls}, v.mutable_data());
    d["offset"] = v;
  } else {
    FromVec3({g.location_ms}, v.mutable_data());
    d["location"] = v;
  }
  if (g.keep_orientation) {
    Array q = NewArray({4});
    FromQuat({g.orientation_ms}, q.mutable_data());
    d["orientation"] = q;
  }
  return d;
}

}  // namespace

void BindRetarget(pyb::module_& m) {
  m.def(
      "constraint_goals",
      [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
         const pyb::object& tgt_map, const pyb::list& constraints, const pyb::list& carries,
         const pyb::dict& obstacles) {
        const BoneMap sm = MapOrDetect(src, src_map, "source"), tm = MapOrDetect(tgt, tgt_map, "target");
        std::vector<ReviewedConstraint> reviewed;
        for (size_t i = 0; i < constraints.size(); ++i)
          reviewed.push_back(ToReviewed(src, constraints[i].cast<pyb::dict>(), obstacles, i));
        std::vector<SourceCarry> source_carries;
        for (size_t i = 0; i < carries.size(); ++i)
          source_carries.push_back(ToSourceCarry(src, carries[i].cast<pyb::dict>(), i));
        MappedGoals mapped;
        Check(MapConstraintsToGoals(src, motion, sm, tgt, tm, reviewed, source_carries, &mapped));
        pyb::list goals, carried;
        for (const EffectorGoal& g : mapped.goals) goals.append(FromGoal(tgt, g));
        for (const CarriedObject& o : mapped.carried) {
          pyb::dict d;
          d["effector"] = tgt.names[o.effector];
          d["grasp_frame"] = o.grasp_frame;
          d["release_frame"] = o.release_frame < 0 ? pyb::none() : pyb::cast(o.release_frame);
          Array p = NewArray({3}), q = NewArray({4});
          FromVec3({o.offset_position_ls}, p.mutable_data());
          FromQuat({o.offset_rotation_ls}, q.mutable_data());
          d["offset_position"] = p;
          d["offset_rotation"] = q;
          carried.append(d);
        }
        pyb::dict out;
        out["goals"] = goals;
        out["constraint_of_goal"] = mapped.constraint_of_goal;
        out["carried"] = carried;
        out["carry_of"] = mapped.carry_of;
        out["warnings"] = mapped.warnings;
        return out;
      },
      pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::kw_only(),
      pyb::arg("source_map") = pyb::none(), pyb::arg("target_map") = pyb::none(), pyb::arg("constraints") = pyb::list(),
      pyb::arg("carries") = pyb::list(), pyb::arg("obstacles") = pyb::dict(),
      "The reviewed constraints and carries of abstract() as retarget()'s goals and carried objects "
      "(constraint_goals.h): "
      "constraints [{'id', 'frame', 'hold', 'sensor', 'tag', 'type', 'action', 'location_ws' | SELF 'bone' + "
      "'location'}], "
      "carries [{'sensor', 'start', 'end', 'grasp_offset', 'grasp_rotation'}], obstacles {tag name: index into "
      "retarget's "
      "obstacles}. Returns {'goals': [goal dicts], 'constraint_of_goal': [index into constraints], 'carried': [carried "
      "dicts], 'carry_of': [index into carries], 'warnings': [str]} (constraints without a target bone skipped, "
      "warned).");

  BindRetargetSettings(m);

  m.def(
      "retarget",
      [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
         const pyb::object& tgt_map, const pyb::list& goals, const pyb::list& gaze, const pyb::list& carried,
         const pyb::list& obstacles, const pyb::object& line_of_sight, const pyb::object& settings_arg) {
        RetargetRequest req;
        req.source = &src;
        req.source_motion = &motion;
        req.target = &tgt;
        req.source_map = MapOrDetect(src, src_map, "source");
        req.target_map = MapOrDetect(tgt, tgt_map, "target");
        for (size_t i = 0; i < goals.size(); ++i) req.goals.push_back(ToGoal(tgt, goals[i].cast<pyb::dict>(), i));
        for (size_t i = 0; i < gaze.size(); ++i) {
          const pyb::dict d = gaze[i].cast<pyb::dict>();
          CheckKeys(d, {"frame", "point"}, "gaze " + std::to_string(i));
          if (!d.contains("frame") || !d.contains("point"))
            throw pyb::value_error("gaze " + std::to_string(i) + ": needs 'frame' and 'point'");
          req.gaze.push_back({d["frame"].cast<int>(), Vec3(d["point"], "gaze point of shape (3,)")});
        }
        for (size_t i = 0; i < carried.size(); ++i) {
          const pyb::dict d = carried[i].cast<pyb::dict>();
          const std::string who = "carried object " + std::to_string(i);
          CheckKeys(d, {"effector", "grasp_frame", "release_frame", "offset_position", "offset_rotation"}, who);
          if (!d.contains("effector") || !d.contains("grasp_frame"))
            throw pyb::value_error(who + ": needs 'effector' and 'grasp_frame'");
          CarriedObject c;
          c.effector = JointIndex(tgt, d["effector"], who);
          c.grasp_frame = d["grasp_frame"].cast<int>();
          if (d.contains("release_frame") && !d["release_frame"].is_none())
            c.release_frame = d["release_frame"].cast<int>();
          if (d.contains("offset_position"))
            c.offset_position_ls = Vec3(d["offset_position"], "offset_position of shape (3,)");
          if (d.contains("offset_rotation"))
            c.offset_rotation_ls = Quat(d["offset_rotation"], "offset_rotation of shape (4,) as (w, x, y, z)");
          req.carried.push_back(c);
        }
        for (size_t i = 0; i < obstacles.size(); ++i)
          req.obstacles.push_back(ToObstacle(obstacles[i].cast<pyb::dict>(), i));
        if (!line_of_sight.is_none()) {
          const pyb::dict d = line_of_sight.cast<pyb::dict>();
          CheckKeys(d, {"head", "origin", "forward"}, "line_of_sight");
          if (!d.contains("head"))
            throw pyb::value_error("line_of_sight: needs 'head' (and optional 'origin', 'forward')");
          req.line_of_sight.head = JointIndex(tgt, d["head"], "line_of_sight");
          if (d.contains("origin"))
            req.line_of_sight.origin_ls = Vec3(d["origin"], "line_of_sight origin of shape (3,)");
          if (d.contains("forward"))
            req.line_of_sight.forward_ls = Vec3(d["forward"], "line_of_sight forward of shape (3,)");
        }
        const RetargetSettings settings =
            settings_arg.is_none() ? RetargetSettings() : settings_arg.cast<RetargetSettings>();
        const bool keep_mapped = settings.keep_mapped;
        RetargetResult res;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = Retarget(req, settings, &res);
        }
        Check(st);
        pyb::dict out;
        out["motion"] = pyb::cast(std::move(res.motion));  // moved, not copied: a Motion is tens of MB
        out["mapped"] = keep_mapped ? pyb::cast(std::move(res.mapped)) : pyb::none();
        pyb::list gl;
        for (const GoalReport& g : res.goals) {
          pyb::dict d;
          d["error_before"] = g.error_before_m;
          d["error_after"] = g.error_after_m;
          d["remaining"] = g.remaining_m;
          d["reached"] = g.reached;
          d["spine_used"] = g.spine_used;
          d["surface_moved_m"] = g.surface_moved_m;
          if (g.surface_moved_m > 0.0) {
            Array v = NewArray({3});
            FromVec3({g.surface_location_ms}, v.mutable_data());
            d["surface_location"] = v;
          }
          gl.append(d);
        }
        out["goals"] = gl;
        pyb::list zl;
        for (const GazeReport& g : res.gaze) {
          pyb::dict d;
          d["error_before_deg"] = g.error_before_deg;
          d["error_after_deg"] = g.error_after_deg;
          zl.append(d);
        }
        out["gaze"] = zl;
        pyb::list cl;
        for (const CarriedTrack& c : res.carried) {
          Array p = NewArray({static_cast<pyb::ssize_t>(c.positions_ms.size()), 3});
          Array q = NewArray({static_cast<pyb::ssize_t>(c.rotations_ms.size()), 4});
          FromVec3(c.positions_ms, p.mutable_data());
          FromQuat(c.rotations_ms, q.mutable_data());
          pyb::dict d;
          d["positions"] = p;
          d["rotations"] = q;
          cl.append(d);
        }
        out["carried"] = cl;
        out["warnings"] = res.warnings;
        out["feet"] = FromFeet(res.feet);
        out["body"] = FromBody(res.body);
        pyb::dict cd;
        cd["checked"] = res.clearance.checked;
        cd["frames_inside_before"] = res.clearance.frames_inside_before;
        cd["frames_inside_after"] = res.clearance.frames_inside_after;
        cd["depth_before"] = res.clearance.depth_before_m;
        cd["depth_after"] = res.clearance.depth_after_m;
        cd["waypoints"] = res.clearance.waypoints;
        cd["iterations"] = res.clearance.iterations;
        out["clearance"] = cd;
        return out;
      },
      pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::kw_only(),
      pyb::arg("source_map") = pyb::none(), pyb::arg("target_map") = pyb::none(), pyb::arg("goals") = pyb::list(),
      pyb::arg("gaze") = pyb::list(), pyb::arg("carried") = pyb::list(), pyb::arg("obstacles") = pyb::list(),
      pyb::arg("line_of_sight") = pyb::none(), pyb::arg("settings") = pyb::none(),
      "Map a clip onto the target keeping constraints; everything after target by keyword. settings: a "
      "RetargetSettings "
      "(None = its defaults: warp, spine assist, no planting, no clearance). Maps: {role: joint} or None (detect). "
      "goals: [{'effector': name|index, 'frame': int, 'hold': (start, end) optional, 'location': (3,) model space m "
      "| 'relative_to': joint, 'offset': (3,) in that joint's frame, 'effector_offset': (3,) optional, "
      "'orientation': (4,) w,x,y,z optional, 'obstacle': index into obstacles of the figure it touches, optional}]; "
      "gaze: [{'frame', 'point': (3,)}]; carried: [{'effector', 'grasp_frame', "
      "'release_frame' (None = end), 'offset_position': (3,), 'offset_rotation': (4,) w,x,y,z}]. "
      "line_of_sight: None (derived as in abstraction) or {'head': joint, 'origin': (3,) m and 'forward': (3,) in the "
      "head's frame}. With settings.feet.enabled the floor contacts of the source's heels and toes become planted "
      "feet on the target; with settings.clearance.enabled the hands keep out of "
      "obstacles [{'center': (3,), 'size': (3,) full extents m, 'rotation': (4,) w,x,y,z, 'first_frame', 'last_frame' "
      "(None = to the end)}]. "
      "Returns {'motion': Motion, 'mapped': Motion (None unless keep_mapped), 'goals': [{'error_before', "
      "'error_after', 'remaining' (m), 'reached', "
      "'spine_used'}], 'gaze': [{'error_before_deg', 'error_after_deg'}], 'carried': [{'positions': (F, 3), "
      "'rotations': (F, 4) w,x,y,z}], 'warnings': [str], 'feet': {'measured', 'planted', 'source_floor', "
      "'target_floor' (m), 'contacts': {'left_heel'|'left_toe'|'right_heel'|'right_toe': [(start, end)]} (source), "
      "'plant_goals', 'plant_error' (m), 'skate_source'|'skate_naive'|'skate_result' (at 20 fps) and the same with "
      "'_clip_fps': {'ratio', 'contact_steps', 'skating_steps', 'fps'}, 'knee_jump_source_rad'|'_naive_rad'|"
      "'_result_rad', 'root_drop' (m)}, 'body': {'measured', 'goals', 'foot_goals_dropped', 'limbs': {'left_hand'|"
      "'right_hand'|'left_knee'|'right_knee': {'contacts': [(start, end)] (source), 'error', 'height_error', 'travel', "
      "'source_travel' (m)}}, 'root_shift' (m), 'shifted_frames', 'unreachable_frames'}, 'clearance': {'checked', "
      "'frames_inside_before', 'frames_inside_after', "
      "'depth_before', 'depth_after' (m), 'waypoints', 'iterations'}}.");
}

}  // namespace mimic::py

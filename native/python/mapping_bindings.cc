// Mapping: bone maps, chains, rest-aware transfer, body scaling, IK, s_hat, retarget.
// Bone maps cross the boundary as {role name: joint name} dicts; goals as dicts (see retarget).
#include <pybind11/stl.h>

#include "conversions.h"
#include "mimic/anthropometry.h"
#include "mimic/bone_map.h"
#include "mimic/foot_contacts.h"
#include "mimic/ik.h"
#include "mimic/interpolate.h"
#include "mimic/retarget.h"
#include "mimic/rig_presets.h"
#include "mimic/transfer.h"

namespace mimic::py {
namespace {

using RoleDict = std::map<std::string, std::string>;

BoneMap ToBoneMap(const Skeleton& s, const RoleDict& d, const char* which) {
  BoneMap m;
  for (const auto& [role_name, joint] : d) {
    Role r;
    if (!ParseRole(role_name, &r)) Raise(Status::NotFound(std::string(which) + " bone map: unknown role '" + role_name + "'"));
    const int j = s.Find(joint);
    if (j < 0) Raise(Status::NotFound(std::string(which) + " bone map: role '" + role_name + "' names joint '" + joint + "', not in the skeleton"));
    m[r] = j;
  }
  Check(m.Validate(s));
  return m;
}

RoleDict FromBoneMap(const Skeleton& s, const BoneMap& m) {
  RoleDict d;
  for (int r = 0; r < kRoleCount; ++r) {
    if (m.joints[r] >= 0) d[RoleName(static_cast<Role>(r))] = s.names[m.joints[r]];
  }
  return d;
}

BoneMap MapOrDetect(const Skeleton& s, const pyb::object& map, const char* which) {
  if (map.is_none()) {
    Result<BoneMapDetection> d = DetectBoneMap(s);
    Check(d.status);
    return d.value.map;
  }
  return ToBoneMap(s, map.cast<RoleDict>(), which);
}

int Joint(const Skeleton& s, const pyb::handle& h, const std::string& who) {
  if (pyb::isinstance<pyb::int_>(h)) return h.cast<int>();
  const std::string name = h.cast<std::string>();
  const int j = s.Find(name);
  if (j < 0) Raise(Status::NotFound(who + ": target has no joint '" + name + "'"));
  return j;
}

EffectorGoal ToGoal(const Skeleton& target, const pyb::dict& d, size_t index) {
  const std::string who = "goal " + std::to_string(index);
  EffectorGoal g;
  if (!d.contains("effector") || !d.contains("frame")) throw pyb::value_error(who + ": needs 'effector' and 'frame'");
  g.effector = Joint(target, d["effector"], who);
  g.frame = d["frame"].cast<int>();
  if (d.contains("hold") && !d["hold"].is_none()) {
    const auto hold = d["hold"].cast<std::pair<int, int>>();
    g.hold_start = hold.first;
    g.hold_end = hold.second;
  }
  if (d.contains("effector_offset")) g.effector_offset_ls = Vec3(d["effector_offset"], "effector_offset of shape (3,)");
  if (d.contains("relative_to") && !d["relative_to"].is_none()) {
    g.kind = GoalLocationKind::kRelative;
    g.relative_joint = Joint(target, d["relative_to"], who);
    if (d.contains("offset")) g.relative_offset_ls = Vec3(d["offset"], "offset of shape (3,)");
  } else {
    if (!d.contains("location")) throw pyb::value_error(who + ": needs 'location' (absolute) or 'relative_to' + 'offset'");
    g.location_ms = Vec3(d["location"], "location of shape (3,)");
  }
  if (d.contains("orientation") && !d["orientation"].is_none()) {
    g.keep_orientation = true;
    g.orientation_ms = Quat(d["orientation"], "orientation of shape (4,) as (w, x, y, z)");
  }
  if (d.contains("obstacle") && !d["obstacle"].is_none()) g.obstacle = d["obstacle"].cast<int>();
  return g;
}

Obstacle ToObstacle(const pyb::dict& d, size_t index) {
  const std::string who = "obstacle " + std::to_string(index);
  if (!d.contains("center") || !d.contains("size")) throw pyb::value_error(who + ": needs 'center' and 'size'");
  Obstacle o;
  o.box_ms.center = Vec3(d["center"], "obstacle center of shape (3,)");
  o.box_ms.half_extents = 0.5 * Vec3(d["size"], "obstacle size of shape (3,)");
  if (d.contains("rotation") && !d["rotation"].is_none()) o.box_ms.rotation = Quat(d["rotation"], "obstacle rotation of shape (4,) as (w, x, y, z)");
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
  d["skate_source"] = FromSkate(f.skate_source);
  d["skate_naive"] = FromSkate(f.skate_naive);
  d["skate_result"] = FromSkate(f.skate_result);
  d["skate_source_clip_fps"] = FromSkate(f.skate_source_clip);
  d["skate_naive_clip_fps"] = FromSkate(f.skate_naive_clip);
  d["skate_result_clip_fps"] = FromSkate(f.skate_result_clip);
  d["knee_jump_source_rad"] = f.knee_jump_source_rad;
  d["knee_jump_naive_rad"] = f.knee_jump_naive_rad;
  d["knee_jump_result_rad"] = f.knee_jump_result_rad;
  d["root_drop"] = f.root_drop_m;
  return d;
}

pyb::list Roles(const std::vector<Role>& roles) {
  pyb::list l;
  for (Role r : roles) l.append(RoleName(r));
  return l;
}

}  // namespace

void BindMapping(pyb::module_& m) {
  m.def("bone_roles", [] {
        std::vector<std::string> v;
        for (int r = 0; r < kRoleCount; ++r) v.push_back(RoleName(static_cast<Role>(r)));
        return v;
      }, "Every humanoid role name, e.g. 'hips', 'left_upper_arm', 'right_index_2'.");

  m.def("detect_bone_map", [](const Skeleton& s, const RoleDict& overrides) {
        Result<BoneMapDetection> d = DetectBoneMap(s, overrides);
        Check(d.status);
        pyb::dict out;
        out["map"] = FromBoneMap(s, d.value.map);
        out["unmapped"] = Roles(d.value.unmapped);
        out["missing_required"] = Roles(d.value.missing_required);
        out["preset"] = d.value.preset;
        out["preset_label"] = d.value.preset_label;
        return out;
      }, pyb::arg("skeleton"), pyb::arg("overrides") = RoleDict(),
      "Roles from bone names (CMU, Mixamo, Rigify/DEF-, Unreal, MakeHuman/Rokoko, DAZ, Character Creator). "
      "overrides: {role: joint name}, '' forces a role unmapped. Returns {'map': {role: joint}, 'unmapped': [role], "
      "'missing_required': [role], 'preset': id ('generic' when no known rig matches), 'preset_label': str}.");

  m.def("match_rig_preset", [](const std::vector<std::string>& names) {
        const RigPreset* p = MatchRigPreset(names);
        return std::make_pair(std::string(p ? p->id : kGenericPresetId), std::string(p ? p->label : kGenericPresetLabel));
      }, pyb::arg("bone_names"),
      "The known rig the bone names match (names only, no hierarchy): (id, label), ('generic', 'Generic') when none.");

  m.def("decompose_chains", [](const Skeleton& s, const pyb::object& map) {
        Result<ChainDecomposition> c = DecomposeChains(s, MapOrDetect(s, map, "the"));
        Check(c.status);
        pyb::dict out;
        for (int k = 0; k < kChainCount; ++k) {
          std::vector<std::string> names;
          for (int j : c.value.joints[k]) names.push_back(s.names[j]);
          out[ChainName(static_cast<ChainKind>(k))] = names;
        }
        return out;
      }, pyb::arg("skeleton"), pyb::arg("bone_map") = pyb::none(),
      "Joint chains of the paper's Fig. 3: {chain name: [joint names]}; every joint in exactly one chain. "
      "bone_map None = detect.");

  m.def("transfer_motion", [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
                              const pyb::object& tgt_map, double root_scale, bool align_rest,
                              const std::string& root_motion) {
        const BoneMap sm = MapOrDetect(src, src_map, "source"), tm = MapOrDetect(tgt, tgt_map, "target");
        TransferOptions o;
        o.root_scale = root_scale;
        o.align_rest_directions = align_rest;
        Check(ParseRootMotion(root_motion, &o.root_motion));
        TransferSetup setup;
        Check(PrepareTransfer(src, sm, tgt, tm, o, &setup));
        Motion out;
        TransferScratch scratch;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = TransferMotion(setup, src, motion, tgt, &out, &scratch);
        }
        Check(st);
        return out;
      }, pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::arg("source_map") = pyb::none(),
      pyb::arg("target_map") = pyb::none(), pyb::arg("root_scale") = 0.0, pyb::arg("align_rest") = true,
      pyb::arg("root_motion") = "scaled",
      "Rest-pose-aware rotation transfer (world-space deltas from each rig's rest). root_scale <= 0: leg-length ratio. "
      "root_motion 'scaled' | 'in-place' | 'source': the hips' horizontal travel (their height above the source's "
      "floor is always scaled). "
      "Returns the target Motion (same frames, fps).");

  m.def("map_offset", [](const Skeleton& src, const Skeleton& tgt, const pyb::handle& target_joint, const Array& offset,
                         const pyb::object& src_map, const pyb::object& tgt_map) {
        const BoneMap sm = MapOrDetect(src, src_map, "source"), tm = MapOrDetect(tgt, tgt_map, "target");
        TransferSetup setup;
        Check(PrepareTransfer(src, sm, tgt, tm, {}, &setup));
        Result<Eigen::Vector3d> r = MapOffsetToTarget(setup, Joint(tgt, target_joint, "map_offset"), Vec3(offset, "offset of shape (3,)"));
        Check(r.status);
        Array out = NewArray({3});
        for (int k = 0; k < 3; ++k) out.mutable_data()[k] = r.value[k];
        return out;
      }, pyb::arg("source"), pyb::arg("target"), pyb::arg("target_joint"), pyb::arg("source_offset"),
      pyb::arg("source_map") = pyb::none(), pyb::arg("target_map") = pyb::none(),
      "A point on the source partner of target_joint (offset (3,) m in that source joint's frame) carried to the target "
      "joint: same place relative to the mapped bone, scaled by the bone's size ratio (SELF sites). Returns (3,) m in the "
      "target joint's frame.");

  m.def("stature_for_age", &StatureForAge, pyb::arg("age_years"), "Median stature in metres for an age (2..18 years).");
  m.def("estimate_stature", [](const Skeleton& s, const pyb::object& map) { return EstimateStature(s, MapOrDetect(s, map, "the")); },
        pyb::arg("skeleton"), pyb::arg("bone_map") = pyb::none(), "Rest-pose stature estimate in metres.");

  m.def("derive_scaled_skeleton", [](const Skeleton& s, double age, double stature, const pyb::object& map) {
        Result<BodyScaleResult> r = DeriveScaledSkeleton(s, MapOrDetect(s, map, "the"), {age, stature});
        Check(r.status);
        pyb::dict info;
        info["stature"] = r.value.stature_m;
        info["age"] = r.value.age_years;
        info["uniform_ratio"] = r.value.uniform_ratio;
        return pyb::make_tuple(r.value.skeleton, info);
      }, pyb::arg("skeleton"), pyb::arg("age") = -1.0, pyb::arg("stature") = -1.0, pyb::arg("bone_map") = pyb::none(),
      "Child- (or other-) sized skeleton for an age (years) or stature (metres): relatively larger head, shorter limbs. "
      "Returns (Skeleton, {'stature', 'age', 'uniform_ratio'}).");

  m.def("solve_two_bone", [](const Skeleton& s, const Array& rotations, const Array& translations, int upper, int lower,
                             int effector, const Array& target, const Array& offset, const pyb::object& orientation) {
        const pyb::ssize_t n = s.num_joints();
        CheckShape(rotations, {n, 4}, "rotations of shape (J, 4) as (w, x, y, z)");
        CheckShape(translations, {n, 3}, "translations of shape (J, 3)");
        FramePose pose;
        pose.Resize(static_cast<int>(n));
        pose.rotations = ToQuat(rotations);
        pose.translations = ToVec3(translations);
        pose.Update(s);
        IkTarget t;
        t.effector = effector;
        t.position_ms = Vec3(target, "target of shape (3,)");
        if (offset.size() > 0) t.offset_ls = Vec3(offset, "offset of shape (3,)");
        if (!orientation.is_none()) {
          t.has_orientation = true;
          t.orientation_ms = Quat(orientation, "orientation of shape (4,) as (w, x, y, z)");
        }
        IkReport rep;
        Check(SolveTwoBone(s, {upper, lower, effector}, t, {}, &pose, &rep));
        Array out = NewArray({n, 4});
        FromQuat(pose.rotations, out.mutable_data());
        return pyb::make_tuple(out, rep.remaining_m);
      }, pyb::arg("skeleton"), pyb::arg("rotations"), pyb::arg("translations"), pyb::arg("upper"), pyb::arg("lower"),
      pyb::arg("effector"), pyb::arg("target"), pyb::arg("offset") = Array(), pyb::arg("orientation") = pyb::none(),
      "Analytic two-bone IK on one pose (local rotations (J, 4) w,x,y,z; translations (J, 3) m). Swivel from the given pose. "
      "Returns (rotations (J, 4), remaining distance in metres).");

  m.def("sole_tracks", [](const Skeleton& s, const Motion& motion, const pyb::object& map) {
        const BoneMap bm = MapOrDetect(s, map, "the");
        FootPoints feet[2];
        for (int side = 0; side < 2; ++side) {
          Result<FootPoints> r = MakeFootPoints(s, bm, side == 0);
          Check(r.status);
          feet[side] = r.value;
        }
        SoleTracks tracks;
        Check(ComputeSoleTracks(s, motion, feet, &tracks));
        const pyb::ssize_t nf = motion.num_frames;
        Array out = NewArray({4, nf, 3});
        double* o = out.mutable_data();
        for (int k = 0; k < 4; ++k) {
          for (pyb::ssize_t f = 0; f < nf; ++f) {
            const Eigen::Vector3d p = tracks.tracks[k].empty() ? Eigen::Vector3d::Constant(std::nan("")) : tracks.tracks[k][f];
            for (int c = 0; c < 3; ++c) o[(k * nf + f) * 3 + c] = p[c];
          }
        }
        return out;
      }, pyb::arg("skeleton"), pyb::arg("motion"), pyb::arg("bone_map") = pyb::none(),
      "Sole points of both feet per frame (foot_contacts.h): (4, F, 3) metres, model space, rows left heel, left toe, "
      "right heel, right toe (NaN rows when the rig has no toe bone).");

  m.def("detect_floor_contacts", [](const Array& points, double fps, double floor_height, double height_tolerance,
                                    double speed_tolerance, double smoothing_s, double min_duration_s, double max_gap_s) {
        if (points.ndim() != 2 || points.shape(1) != 3) throw pyb::value_error("points of shape (F, 3) expected");
        const std::vector<Eigen::Vector3d> p = ToVec3(points);
        FloorContactOptions o;
        o.height_tolerance_m = height_tolerance;
        o.speed_tolerance_mps = speed_tolerance;
        o.smoothing_sigma_s = smoothing_s;
        o.min_duration_s = min_duration_s;
        o.max_gap_s = max_gap_s;
        std::vector<ContactInterval> out;
        Check(DetectFloorContacts(p.data(), static_cast<int>(p.size()), fps, floor_height, o, &out));
        std::vector<std::pair<int, int>> r;
        for (const ContactInterval& c : out) r.emplace_back(c.start, c.end);
        return r;
      }, pyb::arg("points"), pyb::arg("fps"), pyb::arg("floor_height"), pyb::arg("height_tolerance") = FloorContactOptions().height_tolerance_m,
      pyb::arg("speed_tolerance") = FloorContactOptions().speed_tolerance_mps, pyb::arg("smoothing_s") = FloorContactOptions().smoothing_sigma_s,
      pyb::arg("min_duration_s") = FloorContactOptions().min_duration_s, pyb::arg("max_gap_s") = FloorContactOptions().max_gap_s,
      "Floor contacts of one point track (F, 3) m at fps against the plane z = floor_height: [(start, end)] inclusive frames "
      "where the smoothed point is within height_tolerance m of the floor and its horizontal speed below speed_tolerance m/s.");

  m.def("progress", [](const Motion& motion, const std::vector<int>& joints, int k0, int k1) {
        if (k1 <= k0) throw pyb::value_error("expected k1 > k0");
        Array out = NewArray({k1 - k0 + 1});
        Check(ComputeProgress(motion, joints, k0, k1, out.mutable_data()));
        return out;
      }, pyb::arg("motion"), pyb::arg("joints"), pyb::arg("k0"), pyb::arg("k1"),
      "s_hat of the paper's eqs. (1)-(2) over frames k0..k1 for the given joints: (k1 - k0 + 1,), 0 -> 1.");

  m.def("retarget", [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
                       const pyb::object& tgt_map, const pyb::list& goals, const pyb::list& gaze, const pyb::list& carried,
                       const std::string& mode, bool spine_assist, double root_scale, const pyb::object& line_of_sight,
                       bool plant_feet, const pyb::object& floor_height, bool clearance, const pyb::list& obstacles,
                       bool keep_mapped, const std::string& root_motion) {
        RetargetRequest req;
        req.source = &src;
        req.source_motion = &motion;
        req.target = &tgt;
        req.source_map = MapOrDetect(src, src_map, "source");
        req.target_map = MapOrDetect(tgt, tgt_map, "target");
        for (size_t i = 0; i < goals.size(); ++i) req.goals.push_back(ToGoal(tgt, goals[i].cast<pyb::dict>(), i));
        for (size_t i = 0; i < gaze.size(); ++i) {
          const pyb::dict d = gaze[i].cast<pyb::dict>();
          if (!d.contains("frame") || !d.contains("point")) throw pyb::value_error("gaze " + std::to_string(i) + ": needs 'frame' and 'point'");
          req.gaze.push_back({d["frame"].cast<int>(), Vec3(d["point"], "gaze point of shape (3,)")});
        }
        for (size_t i = 0; i < carried.size(); ++i) {
          const pyb::dict d = carried[i].cast<pyb::dict>();
          const std::string who = "carried object " + std::to_string(i);
          if (!d.contains("effector") || !d.contains("grasp_frame")) throw pyb::value_error(who + ": needs 'effector' and 'grasp_frame'");
          CarriedObject c;
          c.effector = Joint(tgt, d["effector"], who);
          c.grasp_frame = d["grasp_frame"].cast<int>();
          if (d.contains("release_frame") && !d["release_frame"].is_none()) c.release_frame = d["release_frame"].cast<int>();
          if (d.contains("offset_position")) c.offset_position_ls = Vec3(d["offset_position"], "offset_position of shape (3,)");
          if (d.contains("offset_rotation")) c.offset_rotation_ls = Quat(d["offset_rotation"], "offset_rotation of shape (4,) as (w, x, y, z)");
          req.carried.push_back(c);
        }
        for (size_t i = 0; i < obstacles.size(); ++i) req.obstacles.push_back(ToObstacle(obstacles[i].cast<pyb::dict>(), i));
        if (!line_of_sight.is_none()) {
          const pyb::dict d = line_of_sight.cast<pyb::dict>();
          if (!d.contains("head")) throw pyb::value_error("line_of_sight: needs 'head' (and optional 'origin', 'forward')");
          req.line_of_sight.head = Joint(tgt, d["head"], "line_of_sight");
          if (d.contains("origin")) req.line_of_sight.origin_ls = Vec3(d["origin"], "line_of_sight origin of shape (3,)");
          if (d.contains("forward")) req.line_of_sight.forward_ls = Vec3(d["forward"], "line_of_sight forward of shape (3,)");
        }
        RetargetSettings settings;
        if (mode == "warp") settings.mode = InterpolationMode::kWarp;
        else if (mode == "profile") settings.mode = InterpolationMode::kProfile;
        else throw pyb::value_error("mode must be 'warp' or 'profile', got '" + mode + "'");
        settings.spine_assist = spine_assist;
        settings.keep_mapped = keep_mapped;
        settings.transfer.root_scale = root_scale;
        Check(ParseRootMotion(root_motion, &settings.transfer.root_motion));
        settings.feet.enabled = plant_feet;
        if (!floor_height.is_none()) settings.feet.floor_height_m = floor_height.cast<double>();
        settings.clearance.enabled = clearance;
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
      }, pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::arg("source_map") = pyb::none(),
      pyb::arg("target_map") = pyb::none(), pyb::arg("goals") = pyb::list(), pyb::arg("gaze") = pyb::list(),
      pyb::arg("carried") = pyb::list(), pyb::arg("mode") = "warp", pyb::arg("spine_assist") = true, pyb::arg("root_scale") = 0.0,
      pyb::arg("line_of_sight") = pyb::none(), pyb::arg("plant_feet") = false, pyb::arg("floor_height") = pyb::none(),
      pyb::arg("clearance") = false, pyb::arg("obstacles") = pyb::list(), pyb::arg("keep_mapped") = true,
      pyb::arg("root_motion") = "scaled",
      "Map a clip onto the target keeping constraints. root_motion 'scaled' | 'in-place' | 'source' (see transfer_motion). Maps: {role: joint} or None (detect). "
      "goals: [{'effector': name|index, 'frame': int, 'hold': (start, end) optional, 'location': (3,) model space m "
      "| 'relative_to': joint, 'offset': (3,) in that joint's frame, 'effector_offset': (3,) optional, "
      "'orientation': (4,) w,x,y,z optional, 'obstacle': index into obstacles of the figure it touches, optional}]; gaze: [{'frame', 'point': (3,)}]; carried: [{'effector', 'grasp_frame', "
      "'release_frame' (None = end), 'offset_position': (3,), 'offset_rotation': (4,) w,x,y,z}]. mode 'warp' | 'profile'. "
      "line_of_sight: None (derived as in abstraction) or {'head': joint, 'origin': (3,) m and 'forward': (3,) in the "
      "head's frame}. plant_feet: floor contacts of the source's heels and toes become planted feet on the target "
      "(floor_height: the floor's z in metres, None = the source's lowest sole point). clearance: hands keep out of "
      "obstacles [{'center': (3,), 'size': (3,) full extents m, 'rotation': (4,) w,x,y,z, 'first_frame', 'last_frame' "
      "(None = to the end)}]. "
      "Returns {'motion': Motion, 'mapped': Motion (None unless keep_mapped), 'goals': [{'error_before', 'error_after', 'remaining' (m), 'reached', "
      "'spine_used'}], 'gaze': [{'error_before_deg', 'error_after_deg'}], 'carried': [{'positions': (F, 3), "
      "'rotations': (F, 4) w,x,y,z}], 'warnings': [str], 'feet': {'measured', 'planted', 'source_floor', "
      "'target_floor' (m), 'contacts': {'left_heel'|'left_toe'|'right_heel'|'right_toe': [(start, end)]} (source), "
      "'plant_goals', 'plant_error' (m), 'skate_source'|'skate_naive'|'skate_result' (at 20 fps) and the same with "
      "'_clip_fps': {'ratio', 'contact_steps', 'skating_steps', 'fps'}, 'knee_jump_source_rad'|'_naive_rad'|"
      "'_result_rad', 'root_drop' (m)}, 'clearance': {'checked', 'frames_inside_before', 'frames_inside_after', "
      "'depth_before', 'depth_after' (m), 'waypoints', 'iterations'}}.");
}

}  // namespace mimic::py

// Mapping: bone maps, chains, rest-aware transfer, body scaling, IK, feet, s_hat (the retarget
// itself: retarget_bindings.cc). Bone maps cross the boundary as {role name: joint name} dicts.
#include <pybind11/stl.h>

#include <cmath>
#include <limits>

#include "conversions.h"
#include "mimic/abstraction/foot_contacts.h"
#include "mimic/retarget/constraint_goals.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/retarget/retarget.h"
#include "mimic/retarget/transfer.h"
#include "mimic/rig/anthropometry.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/rig_presets.h"

namespace mimic::py {
namespace {

using RoleDict = std::map<std::string, std::string>;

BoneMap ToBoneMap(const Skeleton& s, const RoleDict& d, const char* which) {
  BoneMap m;
  for (const auto& [role_name, joint] : d) {
    Role r;
    if (!ParseRole(role_name, &r))
      Raise(Status::NotFound(std::string(which) + " bone map: unknown role '" + role_name + "'"));
    const int j = s.Find(joint);
    if (j < 0)
      Raise(Status::NotFound(std::string(which) + " bone map: role '" + role_name + "' names joint '" + joint +
                             "', not in the skeleton"));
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

}  // namespace

BoneMap MapOrDetect(const Skeleton& s, const pyb::object& map, const char* which) {
  if (map.is_none()) {
    Result<BoneMapDetection> d = DetectBoneMap(s);
    Check(d.status);
    return d.value.map;
  }
  return ToBoneMap(s, map.cast<RoleDict>(), which);
}

namespace {

pyb::list Roles(const std::vector<Role>& roles) {
  pyb::list l;
  for (Role r : roles) l.append(RoleName(r));
  return l;
}

}  // namespace

void BindMapping(pyb::module_& m) {
  m.def(
      "bone_roles",
      [] {
        std::vector<std::string> v;
        for (int r = 0; r < kRoleCount; ++r) v.push_back(RoleName(static_cast<Role>(r)));
        return v;
      },
      "Every humanoid role name, e.g. 'hips', 'left_upper_arm', 'right_index_2'.");

  m.def(
      "detect_bone_map",
      [](const Skeleton& s, const RoleDict& overrides) {
        Result<BoneMapDetection> d = DetectBoneMap(s, overrides);
        Check(d.status);
        pyb::dict out;
        out["map"] = FromBoneMap(s, d.value.map);
        out["unmapped"] = Roles(d.value.unmapped);
        out["missing_required"] = Roles(d.value.missing_required);
        out["preset"] = d.value.preset;
        out["preset_label"] = d.value.preset_label;
        out["notes"] = d.value.notes;
        return out;
      },
      pyb::arg("skeleton"), pyb::arg("overrides") = RoleDict(),
      "Roles from bone names (CMU, Mixamo, Rigify/DEF-, Unreal, MakeHuman/Rokoko, DAZ, Character Creator). "
      "overrides: {role: joint name}, '' forces a role unmapped. Returns {'map': {role: joint}, 'unmapped': [role], "
      "'missing_required': [role], 'preset': id ('generic' when no known rig matches), 'preset_label': str, "
      "'notes': [why required roles are missing, e.g. a foot not below its leg]}.");

  m.def(
      "match_rig_preset",
      [](const std::vector<std::string>& names) {
        const RigPreset* p = MatchRigPreset(names);
        return std::make_pair(std::string(p ? p->id : kGenericPresetId),
                              std::string(p ? p->label : kGenericPresetLabel));
      },
      pyb::arg("bone_names"),
      "The known rig the bone names match (names only, no hierarchy): (id, label), ('generic', 'Generic') when none.");

  m.def(
      "decompose_chains",
      [](const Skeleton& s, const pyb::object& map) {
        Result<ChainDecomposition> c = DecomposeChains(s, MapOrDetect(s, map, "the"));
        Check(c.status);
        pyb::dict out;
        for (int k = 0; k < kChainCount; ++k) {
          std::vector<std::string> names;
          for (int j : c.value.joints[k]) names.push_back(s.names[j]);
          out[ChainName(static_cast<ChainKind>(k))] = names;
        }
        return out;
      },
      pyb::arg("skeleton"), pyb::arg("bone_map") = pyb::none(),
      "Joint chains of the paper's Fig. 3: {chain name: [joint names]}; every joint in exactly one chain. "
      "bone_map None = detect.");

  m.def(
      "transfer_motion",
      [](const Skeleton& src, const Motion& motion, const Skeleton& tgt, const pyb::object& src_map,
         const pyb::object& tgt_map, double root_scale, bool align_rest, const std::string& root_motion) {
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
      },
      pyb::arg("source"), pyb::arg("source_motion"), pyb::arg("target"), pyb::arg("source_map") = pyb::none(),
      pyb::arg("target_map") = pyb::none(), pyb::arg("root_scale") = 0.0, pyb::arg("align_rest") = true,
      pyb::arg("root_motion") = "scaled",
      "Rest-pose-aware rotation transfer (world-space deltas from each rig's rest). root_scale <= 0: leg-length ratio. "
      "root_motion 'scaled' | 'in-place' | 'source': the hips' horizontal travel (their height above the source's "
      "floor is always scaled). "
      "Returns the target Motion (same frames, fps).");

  m.def(
      "map_offset",
      [](const Skeleton& src, const Skeleton& tgt, const pyb::handle& target_joint, const Array& offset,
         const pyb::object& src_map, const pyb::object& tgt_map) {
        const BoneMap sm = MapOrDetect(src, src_map, "source"), tm = MapOrDetect(tgt, tgt_map, "target");
        TransferSetup setup;
        Check(PrepareTransfer(src, sm, tgt, tm, {}, &setup));
        Result<Eigen::Vector3d> r =
            MapOffsetToTarget(setup, JointIndex(tgt, target_joint, "map_offset"), Vec3(offset, "offset of shape (3,)"));
        Check(r.status);
        Array out = NewArray({3});
        for (int k = 0; k < 3; ++k) out.mutable_data()[k] = r.value[k];
        return out;
      },
      pyb::arg("source"), pyb::arg("target"), pyb::arg("target_joint"), pyb::arg("source_offset"),
      pyb::arg("source_map") = pyb::none(), pyb::arg("target_map") = pyb::none(),
      "A point on the source partner of target_joint (offset (3,) m in that source joint's frame) carried to the "
      "target "
      "joint: same place relative to the mapped bone, scaled by the bone's size ratio (SELF sites). Returns (3,) m in "
      "the "
      "target joint's frame.");

  m.def("stature_for_age", &StatureForAge, pyb::arg("age_years"), "Median stature in metres for an age (2..18 years).");
  m.def(
      "estimate_stature",
      [](const Skeleton& s, const pyb::object& map) { return EstimateStature(s, MapOrDetect(s, map, "the")); },
      pyb::arg("skeleton"), pyb::arg("bone_map") = pyb::none(), "Rest-pose stature estimate in metres.");

  m.def(
      "derive_scaled_skeleton",
      [](const Skeleton& s, double age, double stature, const pyb::object& map) {
        Result<BodyScaleResult> r = DeriveScaledSkeleton(s, MapOrDetect(s, map, "the"), {age, stature});
        Check(r.status);
        pyb::dict info;
        info["stature"] = r.value.stature_m;
        info["age"] = r.value.age_years;
        info["uniform_ratio"] = r.value.uniform_ratio;
        return pyb::make_tuple(r.value.skeleton, info);
      },
      pyb::arg("skeleton"), pyb::arg("age") = -1.0, pyb::arg("stature") = -1.0, pyb::arg("bone_map") = pyb::none(),
      "Child- (or other-) sized skeleton for an age (years) or stature (metres): relatively larger head, shorter "
      "limbs. "
      "Returns (Skeleton, {'stature', 'age', 'uniform_ratio'}).");

  m.def(
      "solve_two_bone",
      [](const Skeleton& s, const Array& rotations, const Array& translations, int upper, int lower, int effector,
         const Array& target, const Array& offset, const pyb::object& orientation) {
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
      },
      pyb::arg("skeleton"), pyb::arg("rotations"), pyb::arg("translations"), pyb::arg("upper"), pyb::arg("lower"),
      pyb::arg("effector"), pyb::arg("target"), pyb::arg("offset") = Array(), pyb::arg("orientation") = pyb::none(),
      "Analytic two-bone IK on one pose (local rotations (J, 4) w,x,y,z; translations (J, 3) m). Swivel from the given "
      "pose. "
      "Returns (rotations (J, 4), remaining distance in metres).");

  m.def(
      "sole_tracks",
      [](const Skeleton& s, const Motion& motion, const pyb::object& map) {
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
            const Eigen::Vector3d p =
                tracks.tracks[k].empty() ? Eigen::Vector3d::Constant(std::nan("")) : tracks.tracks[k][f];
            for (int c = 0; c < 3; ++c) o[(k * nf + f) * 3 + c] = p[c];
          }
        }
        return out;
      },
      pyb::arg("skeleton"), pyb::arg("motion"), pyb::arg("bone_map") = pyb::none(),
      "Sole points of both feet per frame (foot_contacts.h): (4, F, 3) metres, model space, rows left heel, left toe, "
      "right heel, right toe (NaN rows when the rig has no toe bone).");

  m.def(
      "detect_floor_contacts",
      [](const Array& points, double fps, double floor_height, double height_tolerance, double speed_tolerance,
         double smoothing_s, double min_duration_s, double max_gap_s, double level_tolerance, bool raised_supports,
         const pyb::object& roots) {
        if (points.ndim() != 2 || points.shape(1) != 3) throw pyb::value_error("points of shape (F, 3) expected");
        const std::vector<Eigen::Vector3d> p = ToVec3(points);
        std::vector<Eigen::Vector3d> r;
        if (!roots.is_none()) {
          const Array a = roots.cast<Array>();
          if (a.ndim() != 2 || a.shape(1) != 3 || a.shape(0) != points.shape(0))
            throw pyb::value_error("roots of shape (F, 3) expected, F as points'");
          r = ToVec3(a);
        }
        FloorContactOptions o;
        o.height_tolerance_m = height_tolerance;
        o.speed_tolerance_mps = speed_tolerance;
        o.smoothing_sigma_s = smoothing_s;
        o.min_duration_s = min_duration_s;
        o.max_gap_s = max_gap_s;
        o.level_tolerance_m = level_tolerance;
        o.raised_supports = raised_supports;
        std::vector<ContactInterval> out;
        Check(DetectFloorContacts(p.data(), static_cast<int>(p.size()), fps, floor_height, o, &out,
                                  r.empty() ? nullptr : r.data()));
        std::vector<std::pair<int, int>> found;
        for (const ContactInterval& c : out) found.emplace_back(c.start, c.end);
        return found;
      },
      pyb::arg("points"), pyb::arg("fps"), pyb::arg("floor_height"), pyb::kw_only(),
      pyb::arg("height_tolerance") = FloorContactOptions().height_tolerance_m,
      pyb::arg("speed_tolerance") = FloorContactOptions().speed_tolerance_mps,
      pyb::arg("smoothing_s") = FloorContactOptions().smoothing_sigma_s,
      pyb::arg("min_duration_s") = FloorContactOptions().min_duration_s,
      pyb::arg("max_gap_s") = FloorContactOptions().max_gap_s,
      pyb::arg("level_tolerance") = FloorContactOptions().level_tolerance_m,
      pyb::arg("raised_supports") = FloorContactOptions().raised_supports, pyb::arg("roots") = pyb::none(),
      "Floor contacts of one point track (F, 3) m at fps against the plane z = floor_height: [(start, end)] inclusive "
      "frames "
      "where the smoothed point is within height_tolerance m of the floor (or, raised_supports, still in height too "
      "and, given roots (F, 3): the limb's root per frame, e.g. the hip, below it) and its "
      "horizontal speed below speed_tolerance m/s, trimmed to the frames within level_tolerance m of the contact's "
      "lowest. "
      "Options keyword-only.");

  m.def(
      "progress",
      [](const Motion& motion, const std::vector<int>& joints, int k0, int k1) {
        if (k1 <= k0) throw pyb::value_error("expected k1 > k0");
        Array out = NewArray({k1 - k0 + 1});
        Check(ComputeProgress(motion, joints, k0, k1, out.mutable_data()));
        return out;
      },
      pyb::arg("motion"), pyb::arg("joints"), pyb::arg("k0"), pyb::arg("k1"),
      "s_hat of the paper's eqs. (1)-(2) over frames k0..k1 for the given joints: (k1 - k0 + 1,), 0 -> 1.");
}

}  // namespace mimic::py

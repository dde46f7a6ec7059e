// Skeleton, Motion, forward kinematics, rotations.
#include <pybind11/stl.h>

#include <cmath>
#include <optional>

#include "conversions.h"
#include "mimic/base/rotation.h"
#include "mimic/rig/curves.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic::py {
namespace {

Skeleton MakeSkeleton(const std::vector<std::string>& names, const std::vector<int>& parents, const Array& offsets,
                      const Array& rest_rotations, const Array& end_sites, const std::vector<bool>& has_end_site) {
  const pyb::ssize_t n = static_cast<pyb::ssize_t>(names.size());
  CheckShape(offsets, {n, 3}, "rest_offsets of shape (J, 3)");
  CheckShape(rest_rotations, {n, 4}, "rest_rotations of shape (J, 4) as (w, x, y, z)");
  if (static_cast<pyb::ssize_t>(parents.size()) != n)
    throw pyb::value_error("expected parents of length J = len(names)");
  Skeleton s;
  s.names = names;
  s.parents = parents;
  s.rest_offsets_ls = ToVec3(offsets);
  s.rest_rotations_ls = ToQuat(rest_rotations);
  if (end_sites.size() > 0) {
    CheckShape(end_sites, {n, 3}, "end_sites of shape (J, 3)");
    s.end_sites_ls = ToVec3(end_sites);
  } else {
    s.end_sites_ls.assign(n, Eigen::Vector3d::Zero());
  }
  s.has_end_site.assign(n, 0);
  if (!has_end_site.empty()) {
    if (static_cast<pyb::ssize_t>(has_end_site.size()) != n)
      throw pyb::value_error("expected has_end_site of length J");
    for (pyb::ssize_t j = 0; j < n; ++j) s.has_end_site[j] = has_end_site[j];
  }
  Check(s.Validate());
  return s;
}

Motion MakeMotion(const Array& rotations, const Array& translations, double fps) {
  CheckShape(rotations, {-1, -1, 4}, "rotations of shape (F, J, 4) as (w, x, y, z)");
  CheckShape(translations, {rotations.shape(0), rotations.shape(1), 3},
             "translations of shape (F, J, 3) matching rotations");
  Motion m;
  m.fps = fps;
  m.num_frames = static_cast<int>(rotations.shape(0));
  m.num_joints = static_cast<int>(rotations.shape(1));
  m.rotations = ToQuat(rotations);
  m.translations = ToVec3(translations);
  return m;
}

EulerOrder ParseOrder(const std::string& order) {
  EulerOrder o;
  if (!EulerOrder::Parse(order, &o) || !o.IsTaitBryan()) {
    throw pyb::value_error("euler order must be three distinct axes like 'ZXY', got '" + order + "'");
  }
  return o;
}

}  // namespace

void BindSkeleton(pyb::module_& m) {
  pyb::class_<Skeleton>(m, "Skeleton",
                        "Joints in depth-first order (parents[j] < j, root 0). Offsets in metres in the parent's "
                        "rest frame; rest rotations (w, x, y, z) relative to the parent's rest frame.")
      .def(pyb::init(&MakeSkeleton), pyb::arg("names"), pyb::arg("parents"), pyb::arg("rest_offsets"),
           pyb::arg("rest_rotations"), pyb::arg("end_sites") = Array(), pyb::arg("has_end_site") = std::vector<bool>(),
           "Build and validate; raises InputError naming the bad joint.")
      .def_property_readonly("num_joints", &Skeleton::num_joints)
      .def_property_readonly("names", [](const Skeleton& s) { return s.names; })
      .def_property_readonly("parents", [](const Skeleton& s) { return s.parents; })
      .def_property_readonly(
          "rest_offsets",
          [](const Skeleton& s) {
            Array a = NewArray({s.num_joints(), 3});
            FromVec3(s.rest_offsets_ls, a.mutable_data());
            return a;
          },
          "(J, 3) metres, parent's rest frame")
      .def_property_readonly(
          "rest_rotations",
          [](const Skeleton& s) {
            Array a = NewArray({s.num_joints(), 4});
            FromQuat(s.rest_rotations_ls, a.mutable_data());
            return a;
          },
          "(J, 4) (w, x, y, z), relative to the parent's rest frame")
      .def_property_readonly(
          "end_sites",
          [](const Skeleton& s) {
            Array a = NewArray({s.num_joints(), 3});
            FromVec3(s.end_sites_ls, a.mutable_data());
            return a;
          },
          "(J, 3) metres, joint's rest frame; meaningful where has_end_site")
      .def_property_readonly("has_end_site",
                             [](const Skeleton& s) {
                               std::vector<bool> v(s.has_end_site.begin(), s.has_end_site.end());
                               return v;
                             })
      .def("find", &Skeleton::Find, pyb::arg("name"), "Index of the joint called name, or -1.");

  pyb::class_<Motion>(m, "Motion", "Per-frame pose values relative to each joint's rest frame.")
      .def(pyb::init(&MakeMotion), pyb::arg("rotations"), pyb::arg("translations"), pyb::arg("fps"),
           "rotations (F, J, 4) as (w, x, y, z); translations (F, J, 3) metres; fps > 0.")
      .def_static(
          "rest",
          [](int frames, int joints, double fps) {
            if (frames < 0 || joints < 0 || !(fps > 0.0) || !std::isfinite(fps)) {
              throw pyb::value_error("Motion.rest needs frames >= 0, joints >= 0 and fps > 0");
            }
            return Motion::Rest(frames, joints, fps);
          },
          pyb::arg("frames"), pyb::arg("joints"), pyb::arg("fps"),
          "The rest pose (identity rotations, zero translations) for frames x joints; fill it with set_joint.")
      .def(
          "reset_to_rest",
          [](Motion& mo, int frames, int joints, double fps) {
            if (frames < 0 || joints < 0 || !(fps > 0.0) || !std::isfinite(fps)) {
              throw pyb::value_error("Motion.reset_to_rest needs frames >= 0, joints >= 0 and fps > 0");
            }
            mo.ResetToRest(frames, joints, fps);
          },
          pyb::arg("frames"), pyb::arg("joints"), pyb::arg("fps"),
          "Motion.rest in place, in this motion's storage (no fresh memory when it held at least frames x joints "
          "poses): a motion no longer needed, filled again with set_joint.")
      .def(
          "set_joint",
          [](Motion& mo, int joint, const Array& rotations, const std::optional<Array>& translations) {
            if (joint < 0 || joint >= mo.num_joints)
              throw pyb::value_error("joint " + std::to_string(joint) + " is out of range");
            CheckShape(rotations, {mo.num_frames, 4}, "rotations of shape (F, 4) as (w, x, y, z)");
            const std::vector<Eigen::Quaterniond> q = ToQuat(rotations);
            for (int f = 0; f < mo.num_frames; ++f) mo.rotations[static_cast<size_t>(f) * mo.num_joints + joint] = q[f];
            if (translations) {
              CheckShape(*translations, {mo.num_frames, 3}, "translations of shape (F, 3) metres");
              const std::vector<Eigen::Vector3d> t = ToVec3(*translations);
              for (int f = 0; f < mo.num_frames; ++f)
                mo.translations[static_cast<size_t>(f) * mo.num_joints + joint] = t[f];
            }
          },
          pyb::arg("joint"), pyb::arg("rotations"), pyb::arg("translations") = pyb::none(),
          "Write one joint's rotations (F, 4) (normalised) and, if given, translations (F, 3) in place: builds "
          "a long motion a joint at a time, without a whole-clip array on the Python side.")
      .def_readonly("fps", &Motion::fps)
      .def_readonly("num_frames", &Motion::num_frames)
      .def_readonly("num_joints", &Motion::num_joints)
      .def_property_readonly(
          "rotations",
          [](const Motion& mo) {
            Array a = NewArray({mo.num_frames, mo.num_joints, 4});
            FromQuat(mo.rotations, a.mutable_data());
            return a;
          },
          "(F, J, 4) (w, x, y, z)")
      .def_property_readonly(
          "translations",
          [](const Motion& mo) {
            Array a = NewArray({mo.num_frames, mo.num_joints, 3});
            FromVec3(mo.translations, a.mutable_data());
            return a;
          },
          "(F, J, 3) metres, in the joint's rest frame")
      .def(
          "validate", [](const Motion& mo, const Skeleton& s) { Check(mo.Validate(s)); }, pyb::arg("skeleton"),
          "Raise InputError if the motion does not fit the skeleton or holds bad values.");

  m.def(
      "forward_kinematics",
      [](const Skeleton& s, const Motion& mo, std::optional<std::vector<int>> frames) {
        PoseTrack track;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = frames ? ForwardKinematicsFrames(s, mo, *frames, &track) : ForwardKinematics(s, mo, &track);
        }
        Check(st);
        Array pos = NewArray({track.num_frames, track.num_joints, 3});
        Array rot = NewArray({track.num_frames, track.num_joints, 4});
        FromVec3(track.positions_ms, pos.mutable_data());
        FromQuat(track.rotations_ms, rot.mutable_data());
        return pyb::make_tuple(pos, rot);
      },
      pyb::arg("skeleton"), pyb::arg("motion"), pyb::arg("frames") = pyb::none(),
      "Model-space joint heads (F, J, 3) metres and joint frames (F, J, 4) (w, x, y, z); with `frames` "
      "(0-based indices) only those frames, in that order.");

  m.def(
      "curve_keys",
      [](const Motion& mo, double frame_start, double translation_scale, double rotation_tolerance,
         double translation_tolerance, const Skeleton* skeleton, const pyb::object& new_rest,
         const std::vector<std::vector<int>>& exact_frames) {
        CurveKeySettings settings;
        settings.exact_frames = exact_frames;
        if (!new_rest.is_none()) {
          if (skeleton == nullptr) throw pyb::value_error("new_rest_rotations needs the skeleton");
          const Array rest = pyb::cast<Array>(new_rest);
          CheckShape(rest, {skeleton->num_joints(), 4},
                     "new_rest_rotations of shape (J, 4) as (w, x, y, z), model space");
          Check(mo.Validate(*skeleton));
          Check(RestFrameChange(*skeleton, ToQuat(rest), &settings.frame_change));
        }
        settings.frame_start = frame_start;
        settings.translation_scale = translation_scale;
        settings.rotation_tolerance = rotation_tolerance;
        settings.translation_tolerance_m = translation_tolerance;
        CurveKeys keys;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = MakeCurveKeys(mo, settings, &keys);
        }
        Check(st);
        auto arrays = [](const std::vector<std::vector<float>>& curves) {
          pyb::list out;
          for (const std::vector<float>& co : curves) {
            out.append(pyb::array_t<float>(static_cast<pyb::ssize_t>(co.size()), co.data()));
          }
          return out;
        };
        pyb::dict out;
        out["rotation_co"] = arrays(keys.rotation_co);
        out["translated_joints"] = keys.translated_joints;
        out["translation_co"] = arrays(keys.translation_co);
        out["keys"] = keys.total_keys();
        return out;
      },
      pyb::arg("motion"), pyb::kw_only(), pyb::arg("frame_start") = 0.0, pyb::arg("translation_scale") = 1.0,
      pyb::arg("rotation_tolerance") = CurveKeySettings().rotation_tolerance,
      pyb::arg("translation_tolerance") = CurveKeySettings().translation_tolerance_m, pyb::arg("skeleton") = nullptr,
      pyb::arg("new_rest_rotations") = pyb::none(), pyb::arg("exact_frames") = std::vector<std::vector<int>>{},
      "The motion as linear animation keys, one float32 array of (time, value) pairs per curve: "
      "rotation_co [j * 4 + c] (w, x, y, z, sign-continuous); translated_joints (joints whose translation is "
      "non-zero somewhere) and their translation_co [k * 3 + c] (times translation_scale). Keys are kept only "
      "where linear interpolation would leave the tolerance (quaternion units; metres); 0 = every frame. "
      "With skeleton and new_rest_rotations (J, 4), keys are of the motion re-expressed over those model-space "
      "rest frames, as reorient_rest would make it (without the copy). exact_frames: per joint, increasing frames "
      "its curves key exactly whatever the tolerance (constrained chains at their constraints).");

  m.def(
      "rest_pose",
      [](const Skeleton& s) {
        std::vector<Eigen::Vector3d> p;
        std::vector<Eigen::Quaterniond> q;
        RestPose(s, &p, &q);
        Array pos = NewArray({s.num_joints(), 3});
        Array rot = NewArray({s.num_joints(), 4});
        FromVec3(p, pos.mutable_data());
        FromQuat(q, rot.mutable_data());
        return pyb::make_tuple(pos, rot);
      },
      pyb::arg("skeleton"), "Rest-pose heads (J, 3) metres and rest frames (J, 4) (w, x, y, z), model space.");

  m.def(
      "reorient_rest",
      [](const Skeleton& s, const Motion& mo, const Array& new_rest) {
        CheckShape(new_rest, {s.num_joints(), 4}, "new_rest_rotations of shape (J, 4) as (w, x, y, z), model space");
        Skeleton out_s;
        Motion out_m;
        Check(ReorientRest(s, mo, ToQuat(new_rest), &out_s, &out_m));
        return pyb::make_tuple(pyb::cast(std::move(out_s)), pyb::cast(std::move(out_m)));
      },
      pyb::arg("skeleton"), pyb::arg("motion"), pyb::arg("new_rest_rotations"),
      "Same model-space motion over new model-space rest frames (e.g. Blender bone matrices). "
      "Returns (skeleton, motion).");

  m.def(
      "local_pose_from_model",
      [](const Skeleton& s, const Array& positions, const Array& rotations, double fps) {
        const PoseTrack track = ToPoseTrack(s, positions, rotations);
        Motion out;
        Check(LocalPoseFromModel(s, track, fps, &out));
        return out;
      },
      pyb::arg("skeleton"), pyb::arg("positions"), pyb::arg("rotations"), pyb::arg("fps"),
      "Inverse of forward_kinematics: model-space heads (F, J, 3) and frames (F, J, 4) (w, x, y, z) -> Motion.");

  m.def(
      "euler_to_quat",
      [](const Array& angles, const std::string& order) {
        const EulerOrder o = ParseOrder(order);
        const size_t n = Rows(angles, 2, 3, "angles of shape (N, 3) radians");
        Array out = NewArray({static_cast<pyb::ssize_t>(n), 4});
        std::vector<Eigen::Quaterniond> q(n);
        for (size_t i = 0; i < n; ++i) {
          q[i] = EulerToQuat(Eigen::Vector3d(angles.at(i, 0), angles.at(i, 1), angles.at(i, 2)), o);
        }
        FromQuat(q, out.mutable_data());
        return out;
      },
      pyb::arg("angles"), pyb::arg("order"),
      "(N, 3) radians, angles[:, i] about order[i]; R = R_order[0] R_order[1] R_order[2]. Returns (N, 4) (w, x, y, "
      "z).");

  m.def(
      "quat_to_euler",
      [](const Array& quats, const std::string& order) {
        const EulerOrder o = ParseOrder(order);
        const size_t n = Rows(quats, 2, 4, "quaternions of shape (N, 4) as (w, x, y, z)");
        const auto q = ToQuat(quats);
        Array out = NewArray({static_cast<pyb::ssize_t>(n), 3});
        double* p = out.mutable_data();
        for (size_t i = 0; i < n; ++i) {
          const Eigen::Vector3d e = QuatToEuler(q[i], o);
          p[3 * i] = e[0];
          p[3 * i + 1] = e[1];
          p[3 * i + 2] = e[2];
        }
        return out;
      },
      pyb::arg("quaternions"), pyb::arg("order"), "Inverse of euler_to_quat; (N, 3) radians.");
}

}  // namespace mimic::py

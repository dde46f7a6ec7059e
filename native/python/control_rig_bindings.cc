// Control rigs (control_rig.h): the controls' pose from the mapped motion. Control targets are
// classes with named fields (casters.h).
#include "casters.h"
#include "conversions.h"
#include "mimic/retarget/control_rig.h"

namespace mimic::py {

void BindControlRig(pyb::module_& m) {
  auto frame = pyb::class_<RigidFrame>(m, "RigidFrame", "A rotation and a translation (control_rig.h).");
  MIMIC_FIELD(frame, RigidFrame, rotation);
  MIMIC_FIELD(frame, RigidFrame, translation);
  Fields(frame);
  auto control = pyb::class_<ControlTarget>(m, "ControlTarget", "What poses one control (control_rig.h).");
  MIMIC_ENUM_FIELD(control, ControlTarget, kind, ControlKindName, ParseControlKind);
  MIMIC_FIELD(control, ControlTarget, joint);
  MIMIC_FIELD(control, ControlTarget, aim_joint);
  MIMIC_FIELD(control, ControlTarget, upper);
  MIMIC_FIELD(control, ControlTarget, lower);
  MIMIC_FIELD(control, ControlTarget, end);
  MIMIC_FIELD(control, ControlTarget, distance);
  MIMIC_FIELD(control, ControlTarget, rest_rotation);
  MIMIC_FIELD(control, ControlTarget, offset);
  MIMIC_FIELD(control, ControlTarget, above);
  MIMIC_FIELD(control, ControlTarget, parent_offset);
  MIMIC_FIELD(control, ControlTarget, location_axes);
  MIMIC_ENUM_FIELD(control, ControlTarget, key_location, KeyLocationName, ParseKeyLocation);
  Fields(control);

  m.def(
      "solve_controls",
      [](const Skeleton& skeleton, const Motion& mapped, double world_scale, const Eigen::Quaterniond& world_rotation,
         const Eigen::Vector3d& world_translation, const std::vector<ControlTarget>& controls) {
        const Similarity world{world_scale, world_rotation, world_translation};
        Motion bases;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = SolveControls(skeleton, mapped, world, controls, &bases);
        }
        Check(st);
        return bases;
      },
      pyb::arg("skeleton"), pyb::arg("mapped"), pyb::arg("world_scale"), pyb::arg("world_rotation"),
      pyb::arg("world_translation"), pyb::arg("controls"),
      "Pose-basis values of the controls for every frame of `mapped` (a Motion of `skeleton`): a Motion with one "
      "joint per control (rotations (w, x, y, z); translations in armature units, in each control's location "
      "axes). world_*: the armature object's similarity (world = scale * rotation * armature + translation).");
}

}  // namespace mimic::py

// Control rigs (control_rig.h): the controls' pose from the mapped motion.
#include "conversions.h"
#include "mimic/retarget/control_rig.h"

namespace mimic::py {
namespace {

RigidFrame Frame(const pyb::dict& d, const char* rotation, const char* translation, const std::string& what) {
  RigidFrame f;
  if (d.contains(rotation)) f.rotation = Quat(d[rotation], (what + " " + rotation).c_str());
  if (d.contains(translation)) f.translation = Vec3(d[translation], (what + " " + translation).c_str());
  return f;
}

int Index(const pyb::dict& d, const char* key) { return d.contains(key) ? pyb::cast<int>(d[key]) : -1; }

ControlTarget ToControl(const pyb::handle& h, size_t k) {
  const std::string what = "control " + std::to_string(k);
  const pyb::dict d = pyb::cast<pyb::dict>(h);
  CheckKeys(d,
            {"kind", "joint", "aim_joint", "upper", "lower", "end", "distance", "rest_rotation", "offset_rotation",
             "offset_translation", "above", "parent_rotation", "parent_translation", "location_axes", "key_location"},
            what);
  ControlTarget c;
  if (d.contains("kind")) Check(ParseControlKind(pyb::cast<std::string>(d["kind"]), &c.kind));
  if (d.contains("key_location")) Check(ParseKeyLocation(pyb::cast<std::string>(d["key_location"]), &c.key_location));
  c.joint = Index(d, "joint");
  c.aim_joint = Index(d, "aim_joint");
  c.upper = Index(d, "upper");
  c.lower = Index(d, "lower");
  c.end = Index(d, "end");
  c.above = Index(d, "above");
  if (d.contains("distance")) c.distance = pyb::cast<double>(d["distance"]);
  if (d.contains("rest_rotation")) c.rest_rotation = Quat(d["rest_rotation"], (what + " rest_rotation").c_str());
  if (d.contains("location_axes")) c.location_axes = Quat(d["location_axes"], (what + " location_axes").c_str());
  c.offset = Frame(d, "offset_rotation", "offset_translation", what);
  c.parent_offset = Frame(d, "parent_rotation", "parent_translation", what);
  return c;
}

}  // namespace

void BindControlRig(pyb::module_& m) {
  m.def(
      "solve_controls",
      [](const Skeleton& skeleton, const Motion& mapped, double world_scale, const pyb::object& world_rotation,
         const pyb::object& world_translation, const pyb::list& controls) {
        Similarity world{world_scale, Quat(world_rotation, "world_rotation (4,)"),
                         Vec3(world_translation, "world_translation (3,)")};
        std::vector<ControlTarget> targets;
        for (size_t k = 0; k < controls.size(); ++k) targets.push_back(ToControl(controls[k], k));
        Motion bases;
        Status st;
        {
          pyb::gil_scoped_release release;
          st = SolveControls(skeleton, mapped, world, targets, &bases);
        }
        Check(st);
        return bases;
      },
      pyb::arg("skeleton"), pyb::arg("mapped"), pyb::arg("world_scale"), pyb::arg("world_rotation"),
      pyb::arg("world_translation"), pyb::arg("controls"),
      "Pose-basis values of a control rig's controls for every frame of `mapped` (a Motion of `skeleton`): a "
      "Motion with one joint per control (rotations (w, x, y, z); translations in armature units, in each "
      "control's location axes). world_*: the armature object's similarity (world = scale * rotation * "
      "armature + translation). controls: dicts with 'kind' ('follow', 'pole', 'rest'), joint indices 'joint', "
      "'aim_joint', 'upper', 'lower', 'end', 'above' (an earlier control, or -1), 'distance', 'rest_rotation', "
      "'offset_rotation'/'offset_translation', 'parent_rotation'/'parent_translation', 'location_axes' and "
      "'key_location' ('never', 'always', 'if-moved'), as in control_rig.h; unknown keys refused.");
}

}  // namespace mimic::py

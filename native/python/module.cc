// The _mimic_native extension module: one Bind* per area, each in its own file.
#include <pybind11/stl.h>

#include "conversions.h"
#include "mimic/abstraction/tags.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/retarget/transfer.h"

namespace mimic::py {
void BindSkeleton(pyb::module_& m);
void BindBvh(pyb::module_& m);
void BindAbstraction(pyb::module_& m);
void BindMapping(pyb::module_& m);
void BindRetarget(pyb::module_& m);
void BindControlRig(pyb::module_& m);
}  // namespace mimic::py

PYBIND11_MODULE(_mimic_native, m) {
  m.doc() =
      "Mimic native core: BVH I/O, kinematics, abstraction and mapping. "
      "Quaternions are (w, x, y, z) as in Blender; lengths in metres; world is Z up.";
  mimic::py::RegisterErrors(m);
  mimic::py::BindSkeleton(m);
  mimic::py::BindBvh(m);
  mimic::py::BindAbstraction(m);
  mimic::py::BindMapping(m);
  mimic::py::BindRetarget(m);
  mimic::py::BindControlRig(m);
  // The core's enum names, so Python never re-lists them (settings_schema.py and tags.py read these).
  pybind11::dict names;
  names["tag_type"] = mimic::TagTypeNames();
  names["mobile_status"] = mimic::MobileStatusNames();
  names["interpolation_mode"] = mimic::InterpolationModeNames();
  names["root_motion"] = mimic::RootMotionNames();
  m.attr("ENUM_NAMES") = names;
}

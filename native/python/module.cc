// The _mimic_native extension module: one Bind* per area, each in its own file.
#include "conversions.h"

namespace mimic::py {
void BindSkeleton(pyb::module_& m);
void BindBvh(pyb::module_& m);
void BindAbstraction(pyb::module_& m);
void BindMapping(pyb::module_& m);
void BindRetarget(pyb::module_& m);
void BindControlRig(pyb::module_& m);
}  // namespace mimic::py

PYBIND11_MODULE(_mimic_native, m) {
  m.doc() = "Mimic native core: BVH I/O, kinematics, abstraction and mapping. "
            "Quaternions are (w, x, y, z) as in Blender; lengths in metres; world is Z up.";
  mimic::py::RegisterErrors(m);
  mimic::py::BindSkeleton(m);
  mimic::py::BindBvh(m);
  mimic::py::BindAbstraction(m);
  mimic::py::BindMapping(m);
  mimic::py::BindRetarget(m);
  mimic::py::BindControlRig(m);
}

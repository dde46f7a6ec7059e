// BVH reading and writing.
#include <pybind11/stl.h>

#include "conversions.h"
#include "mimic/io/bvh.h"

namespace mimic::py {
namespace {

const char* kChannelNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

std::vector<std::vector<std::string>> ChannelsToStrings(const std::vector<std::vector<BvhChannel>>& c) {
  std::vector<std::vector<std::string>> out(c.size());
  for (size_t j = 0; j < c.size(); ++j) {
    for (BvhChannel ch : c[j]) out[j].push_back(kChannelNames[static_cast<int>(ch)]);
  }
  return out;
}

std::vector<std::vector<BvhChannel>> ChannelsFromStrings(const std::vector<std::vector<std::string>>& c) {
  std::vector<std::vector<BvhChannel>> out(c.size());
  for (size_t j = 0; j < c.size(); ++j) {
    for (const std::string& name : c[j]) {
      int found = -1;
      for (int k = 0; k < 6; ++k) {
        if (name == kChannelNames[k]) found = k;
      }
      if (found < 0) throw pyb::value_error("unknown BVH channel '" + name + "'");
      out[j].push_back(static_cast<BvhChannel>(found));
    }
  }
  return out;
}

BvhReadOptions ReadOptions(double unit_scale, bool z_up) {
  BvhReadOptions o;
  o.unit_scale = unit_scale;
  o.to_z_up = z_up;
  return o;
}

}  // namespace

void BindBvh(pyb::module_& m) {
  pyb::class_<BvhClip>(m, "BvhClip", "A BVH file read into Blender's world (Z up, metres).")
      .def_readonly("skeleton", &BvhClip::skeleton)
      .def_readonly("motion", &BvhClip::motion)
      .def_property_readonly(
          "channels", [](const BvhClip& c) { return ChannelsToStrings(c.channels); },
          "Per joint, the file's channel names in file order.")
      .def_property_readonly(
          "units", [](const BvhClip& c) { return c.units.name; }, "'m', 'cm', 'mm', 'inch', 'cmu' or 'override'")
      .def_property_readonly("metres_per_unit", [](const BvhClip& c) { return c.units.metres_per_unit; })
      .def_readonly("body_extent", &BvhClip::body_extent, "Rest pose's largest bounding-box side, file units.")
      .def_readonly("header_frames", &BvhClip::header_frames, "What the file's 'Frames:' line claimed.")
      .def_readonly("warnings", &BvhClip::warnings);

  m.def(
      "read_bvh",
      [](const std::string& path, double unit_scale, bool z_up) {
        Result<BvhClip> r;
        {
          pyb::gil_scoped_release release;
          r = ReadBvhFile(path, ReadOptions(unit_scale, z_up));
        }
        Check(r.status);
        return std::move(r.value);
      },
      pyb::arg("path"), pyb::arg("unit_scale") = 0.0, pyb::arg("z_up") = true,
      "Read a BVH file. unit_scale: metres per file unit, 0 = detect from body size. "
      "Raises InputError '<path>:line N: problem'.");

  m.def(
      "read_bvh_text",
      [](const std::string& text, double unit_scale, bool z_up) {
        Result<BvhClip> r;
        {
          pyb::gil_scoped_release release;
          r = ReadBvhText(text, ReadOptions(unit_scale, z_up));
        }
        Check(r.status);
        return std::move(r.value);
      },
      pyb::arg("text"), pyb::arg("unit_scale") = 0.0, pyb::arg("z_up") = true, "read_bvh from a string.");

  m.def(
      "write_bvh",
      [](const std::string& path, const Skeleton& s, const Motion& mo,
         const std::vector<std::vector<std::string>>& channels, double metres_per_unit, bool z_up, int decimals) {
        BvhWriteOptions o;
        o.metres_per_unit = metres_per_unit;
        o.from_z_up = z_up;
        o.decimals = decimals;
        const auto layout = ChannelsFromStrings(channels);
        Status st;
        {
          pyb::gil_scoped_release release;
          st = WriteBvhFile(path, s, mo, layout, o);
        }
        Check(st);
      },
      pyb::arg("path"), pyb::arg("skeleton"), pyb::arg("motion"),
      pyb::arg("channels") = std::vector<std::vector<std::string>>(), pyb::arg("metres_per_unit") = 1.0,
      pyb::arg("z_up") = true, pyb::arg("decimals") = 6,
      "Write a BVH file atomically (temp file + rename). channels: per joint, or [] for defaults.");

  m.def(
      "detect_bvh_units",
      [](double extent) {
        const BvhUnits u = DetectBvhUnits(extent);
        return pyb::make_tuple(u.name, u.metres_per_unit);
      },
      pyb::arg("body_extent"), "(name, metres_per_unit) for a rest-pose body size in file units.");
}

}  // namespace mimic::py

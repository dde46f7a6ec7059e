// libFuzzer target for the BVH reader (and, on what it accepts, the writer and FK).
// Built with clang: cmake -DMIMIC_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ (see tools/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"

namespace {

// What Python (the add-on) needs of every string the reader hands out: one line of text it can
// decode strictly (joint names become Blender bone names; messages become MimicError).
bool OneLineUtf8(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const unsigned char c = s[i];
    if (c == '\n' || c == '\r' || c == 0) return false;
    size_t extra = c < 0x80                   ? 0
                   : (c >= 0xc2 && c <= 0xdf) ? 1
                   : (c >= 0xe0 && c <= 0xef) ? 2
                   : (c >= 0xf0 && c <= 0xf4) ? 3
                                              : 9;
    if (extra == 9 || s.size() - i <= extra) return false;
    const unsigned char b1 = extra ? static_cast<unsigned char>(s[i + 1]) : 0x80;
    if ((c == 0xe0 && b1 < 0xa0) || (c == 0xed && b1 > 0x9f) || (c == 0xf0 && b1 < 0x90) || (c == 0xf4 && b1 > 0x8f)) {
      return false;
    }
    for (size_t k = 1; k <= extra; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xc0) != 0x80) return false;
    }
    i += extra + 1;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mimic::Result<mimic::BvhClip> r = mimic::ReadBvhText(text);
  if (!r.ok()) {
    // Every refusal must say why, in one line of text.
    if (r.status.message.empty() || !OneLineUtf8(r.status.message)) __builtin_trap();
    return 0;
  }
  for (const std::string& name : r.value.skeleton.names) {
    if (name.empty() || !OneLineUtf8(name)) __builtin_trap();
  }
  for (const std::string& warning : r.value.warnings) {
    if (!OneLineUtf8(warning)) __builtin_trap();
  }
  // Accepted input must be usable downstream without crashing.
  mimic::PoseTrack track;
  if (!mimic::ForwardKinematics(r.value.skeleton, r.value.motion, &track).ok()) __builtin_trap();
  std::string out;
  mimic::WriteBvhText(r.value.skeleton, r.value.motion, r.value.channels, mimic::BvhWriteOptions{}, &out);
  return 0;
}

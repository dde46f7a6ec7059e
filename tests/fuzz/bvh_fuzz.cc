// libFuzzer target for the BVH reader (and, on what it accepts, the writer and FK).
// Built with clang: cmake -DMIMIC_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ (see tools/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <string>

#include "mimic/bvh.h"
#include "mimic/kinematics.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mimic::Result<mimic::BvhClip> r = mimic::ReadBvhText(text);
  if (!r.ok()) {
    // Every refusal must say why.
    if (r.status.message.empty()) __builtin_trap();
    return 0;
  }
  // Accepted input must be usable downstream without crashing.
  mimic::PoseTrack track;
  if (!mimic::ForwardKinematics(r.value.skeleton, r.value.motion, &track).ok()) __builtin_trap();
  std::string out;
  mimic::WriteBvhText(r.value.skeleton, r.value.motion, r.value.channels, mimic::BvhWriteOptions{}, &out);
  return 0;
}

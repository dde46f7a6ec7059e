// Shared fixtures of the mapping tests: real clips, rigs derived from them, goals placed from
// the source motion (no dataset records where the bottle was; see shared/data/README.md).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mimic/io/bvh.h"
#include "mimic/retarget/retarget.h"
#include "mimic/retarget/transfer.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/kinematics.h"
#include "mimic/rig/skeleton.h"

namespace mimic::mapping_fixtures {

constexpr double kMetreTol = 1e-3;  // 1 mm
constexpr double kDegTol = 1.0;

// MIMIC_SHARED_DATA is defined for test executables only, hence inline here.
#ifdef MIMIC_SHARED_DATA
inline std::string SharedData(const std::string& relative) { return std::string(MIMIC_SHARED_DATA) + "/" + relative; }
#endif
bool FileExists(const std::string& path);

// Skips the calling test (in its body or SetUp) when a file from outside the repository is
// missing: the shared CMU clips (../shared/data, or -DMIMIC_SHARED_DATA_DIR) or Debian's
// assimp-testmodels. The message names the path.
#define MIMIC_SKIP_IF_MISSING(path)                 \
  if (!::mimic::mapping_fixtures::FileExists(path)) \
  GTEST_SKIP() << "missing " << (path)              \
               << " (the shared clips: ../shared/data or -DMIMIC_SHARED_DATA_DIR; or assimp-testmodels)"

// A skeleton from names and parents only (offsets of 0.1 m along x), for name detection.
Skeleton NamesOnly(const std::vector<std::pair<std::string, std::string>>& name_parent);

// The same skeleton with an A-pose rest (upper arms turned 45 degrees down about the forward
// axis) and every bone's rest frame rolled about its bone by a different angle: the same
// proportions, another rest pose and other bone axes.
Skeleton APoseRolled(const Skeleton& skeleton, const BoneMap& map);

// Bone world directions: for each joint with a parent, unit (head - parent head), per frame.
double MaxBoneDirectionErrorDeg(const Skeleton& a, const PoseTrack& ta, const Skeleton& b, const PoseTrack& tb,
                                const std::vector<int>& b_of_a);

// Frames where `joint` moves slowest within [lo, hi] (a local minimum of speed).
int SlowestFrame(const PoseTrack& track, int joint, int lo, int hi);

// Angular acceleration (rad/s^2) of every joint's local rotation, max over [lo, hi] frames.
double MaxAngularAcceleration(const Motion& m, int lo, int hi, const std::vector<int>& joints);

bool AllFinite(const Motion& m);

// A real clip and a child derived from it (anthropometry.h), both rigs' maps detected: the
// set-up the retarget and stage tests share.
struct ClipOnChild {
  BvhClip clip;
  BoneMap map;  // the clip's
  Skeleton child;
  BoneMap child_map;  // detected on the child
};
// `path`: a BVH file. Returns an empty message or why it could not be made.
std::string LoadClipOnChild(const std::string& path, double age_years, ClipOnChild* out);
// A request of the clip onto the child with no goals.
RetargetRequest BareRequest(const ClipOnChild& c);

// The same rigs with the clip transferred onto the child (TransferMotion with `options`) and
// the child's chains: the set-up of the retarget stages' tests.
struct MappedClip : ClipOnChild {
  TransferSetup setup;
  TransferScratch scratch;
  Motion mapped;
  ChainDecomposition chains;
};
std::string LoadMappedClip(const std::string& path, double age_years, MappedClip* out,
                           const TransferOptions& options = {});

#ifdef MIMIC_SHARED_DATA
// The fixture the retarget stages' tests share: CMU 14_37 (drink soda) mapped onto a
// nine-year-old, and a pose sized for the child. Derived fixtures call SetUp() first.
class DrinkOnChildTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string error = LoadMappedClip(SharedData("bvh/cmu_14_37_drink_soda.bvh"), 9.0, &c);
    ASSERT_TRUE(error.empty()) << error;
    pose.Resize(c.child.num_joints());
  }
  MappedClip c;
  const TransferSetup& setup = c.setup;
  const Motion& mapped = c.mapped;
  const ChainDecomposition& chains = c.chains;
  FramePose pose;
};
#endif
// True when consecutive quaternions of every joint stay in one hemisphere (dot >= 0).
bool NoHemisphereFlips(const Motion& m);

}  // namespace mimic::mapping_fixtures

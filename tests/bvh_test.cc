#include "mimic/io/bvh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "mimic/base/math.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

constexpr double kRoundTripTol = 1e-4;  // metres (0.1 mm), model space

const std::string kData = MIMIC_SHARED_DATA;
const std::string kAssimp = "/usr/share/assimp/models/BVH/";

bool Exists(const std::string& path) { return std::ifstream(path).good(); }

// A small file in centimetres with a mix of channel orders and a 6-channel non-root joint.
const char* kSmall =
    "HIERARCHY\r\n"
    "ROOT Hips\r\n"
    "{\r\n"
    "\tOFFSET 0 90 0\r\n"
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n"
    "\tJOINT Left Leg\r\n"
    "\t{\r\n"
    "\t\tOFFSET 10 -45 0\r\n"
    "\t\tCHANNELS 3 Xrotation Yrotation Zrotation\r\n"
    "\t\tEnd Site\r\n"
    "\t\t{\r\n"
    "\t\t\tOFFSET 0 -45 0\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "\tJOINT Spine\r\n"
    "\t{\r\n"
    "\t\tOFFSET 0 20 0\r\n"
    "\t\tCHANNELS 6 Yrotation Xposition Yposition Zposition Xrotation Zrotation\r\n"
    "\t\tJOINT Head\r\n"
    "\t\t{\r\n"
    "\t\t\tOFFSET 0 60 0\r\n"
    "\t\t\tCHANNELS 3 Yrotation Zrotation Xrotation\r\n"
    "\t\t\tEnd Site\r\n"
    "\t\t\t{\r\n"
    "\t\t\t\tOFFSET 0 20 0\r\n"
    "\t\t\t}\r\n"
    "\t\t}\r\n"
    "\t}\r\n"
    "}\r\n"
    "MOTION\r\n"
    "Frames: 2\r\n"
    "Frame Time: 0.0333333\r\n"
    "0 90 0 0 0 0  90 0 0  0 0 20 0 0 0  0 0 0\r\n"
    "5 90 -3 90 0 0  0 0 0  0 0 20 0 0 0  0 0 45\r\n";

TEST(Bvh, ReadsHierarchyChannelsAndNamesWithSpaces) {
  Result<BvhClip> r = ReadBvhText(kSmall);
  ASSERT_TRUE(r.ok()) << r.status.message;
  const BvhClip& c = r.value;
  ASSERT_EQ(c.skeleton.num_joints(), 4);
  EXPECT_EQ(c.skeleton.names[1], "Left Leg");
  EXPECT_EQ(c.skeleton.parents[3], 2);
  EXPECT_EQ(c.units.name, "cm");
  EXPECT_DOUBLE_EQ(c.motion.fps, 30.0);
  EXPECT_EQ(c.motion.num_frames, 2);
  EXPECT_TRUE(c.skeleton.has_end_site[1]);
  // Hips offset (0, 90, 0) cm, Y up -> (0, 0, 0.9) m, Z up.
  EXPECT_LT((c.skeleton.rest_offsets_ls[0] - Eigen::Vector3d(0, 0, 0.9)).norm(), 1e-12);
  EXPECT_LT((c.skeleton.rest_offsets_ls[1] - Eigen::Vector3d(0.1, 0, -0.45)).norm(), 1e-12);
}

TEST(Bvh, ForwardKinematicsOfHandComputedFrames) {
  Result<BvhClip> r = ReadBvhText(kSmall);
  ASSERT_TRUE(r.ok()) << r.status.message;
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(r.value.skeleton, r.value.motion, &t).ok());
  // Frame 0: leg rotated 90 deg about X (Y-up file): its tip (End Site) is not a joint; the
  // leg's head stays at hips + (10, -45, 0) cm. Head at hips + spine(0,20,0) + (0,60,0).
  EXPECT_LT((t.position(0, 1) - Eigen::Vector3d(0.1, 0, 0.45)).norm(), 1e-12);
  EXPECT_LT((t.position(0, 3) - Eigen::Vector3d(0, 0, 1.7)).norm(), 1e-12);
  // Frame 1: hips at (5, 90, -3) cm, rotated 90 deg about file Z (Blender -Y): the leg offset
  // (10, -45, 0) becomes (45, 10, 0) in file axes -> hips + (0.45, 0, 0.10) in Blender.
  const Eigen::Vector3d hips(0.05, 0.03, 0.9);
  EXPECT_LT((t.position(1, 0) - hips).norm(), 1e-12);
  EXPECT_LT((t.position(1, 1) - (hips + Eigen::Vector3d(0.45, 0, 0.10))).norm(), 1e-12);
}

TEST(Bvh, WriteReadRoundTripKeepsEveryJointPosition) {
  Result<BvhClip> r = ReadBvhText(kSmall);
  ASSERT_TRUE(r.ok());
  for (double unit : {0.01, 1.0, 0.0254}) {
    BvhWriteOptions o;
    o.metres_per_unit = unit;
    std::string text;
    ASSERT_TRUE(WriteBvhText(r.value.skeleton, r.value.motion, r.value.channels, o, &text).ok());
    BvhReadOptions ro;
    ro.unit_scale = unit;
    Result<BvhClip> back = ReadBvhText(text, ro);
    ASSERT_TRUE(back.ok()) << back.status.message;
    EXPECT_EQ(back.value.channels, r.value.channels);
    PoseTrack a, b;
    ASSERT_TRUE(ForwardKinematics(r.value.skeleton, r.value.motion, &a).ok());
    ASSERT_TRUE(ForwardKinematics(back.value.skeleton, back.value.motion, &b).ok());
    for (size_t i = 0; i < a.positions_ms.size(); ++i) {
      EXPECT_LT((a.positions_ms[i] - b.positions_ms[i]).norm(), kRoundTripTol);
    }
  }
}

TEST(Bvh, WriterFoldsRestRotationsIntoMotion) {
  // A skeleton with non-identity rest frames (as from a Blender armature) writes as BVH and
  // reads back to the same model-space positions.
  Skeleton s;
  s.AddJoint("root", -1, {0, 0, 1}, Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX())));
  s.AddJoint("arm", 0, {0.2, 0.1, 0.3},
             Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 1, 0).normalized())));
  s.AddJoint("hand", 1, {0, 0.3, 0}, Eigen::Quaterniond(Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ())));
  Motion m = Motion::Rest(30, 3, 120);
  for (int f = 0; f < 30; ++f) {
    for (int j = 0; j < 3; ++j) {
      m.rotations[f * 3 + j] =
          Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * f + j, Eigen::Vector3d(j, 1, 2).normalized()));
    }
    m.translations[f * 3] = {0.01 * f, 0, 0};
  }
  std::string text;
  ASSERT_TRUE(WriteBvhText(s, m, {}, BvhWriteOptions{}, &text).ok());
  BvhReadOptions ro;
  ro.unit_scale = 1.0;
  Result<BvhClip> back = ReadBvhText(text, ro);
  ASSERT_TRUE(back.ok()) << back.status.message;
  PoseTrack a, b;
  ASSERT_TRUE(ForwardKinematics(s, m, &a).ok());
  ASSERT_TRUE(ForwardKinematics(back.value.skeleton, back.value.motion, &b).ok());
  for (size_t i = 0; i < a.positions_ms.size(); ++i)
    EXPECT_LT((a.positions_ms[i] - b.positions_ms[i]).norm(), kRoundTripTol);
}

struct BadCase {
  const char* name;
  std::string text;
  const char* expected;  // substring of the message
};

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(Bvh, MalformedFilesNameTheLineAndProblem) {
  const std::string good = kSmall;
  const std::vector<BadCase> cases = {
      {"empty", "", "empty file"},
      {"binary", std::string("HIER\0ARCHY", 10), "NUL byte"},
      {"no hierarchy", "MOTION\nFrames: 1\n", "line 1: expected HIERARCHY"},
      {"truncated hierarchy", good.substr(0, good.find("JOINT Spine")), "file ends inside the HIERARCHY"},
      {"missing motion", good.substr(0, good.find("MOTION")), "file ends before MOTION"},
      {"unknown channel", Replace(good, "Xrotation Yrotation Zrotation", "Xrotation Wrotation Zrotation"),
       "line 9: unknown channel 'Wrotation'"},
      {"bad offset", Replace(good, "OFFSET 10 -45 0", "OFFSET 10 abc 0"), "line 8: OFFSET needs three finite numbers"},
      {"nan value", Replace(good, "5 90 -3 90", "5 nan -3 90"), "line 34: bad value 'nan' in frame 2"},
      {"inf value", Replace(good, "5 90 -3 90", "5 inf -3 90"), "line 34: bad value 'inf'"},
      {"short frame", Replace(good, "0 0 45\r\n", "0 0\r\n"),
       "line 34: frame 2 has 17 values, the hierarchy declares 18"},
      {"truncated data", good.substr(0, good.size() - 10), "frame 2 has"},
      {"no frames", good.substr(0, good.find("0 90 0 0 0 0")), "MOTION holds no frames"},
      {"bad frame time", Replace(good, "Frame Time: 0.0333333", "Frame Time: -1"),
       "Frame Time: needs a positive number"},
      {"zero frame time", Replace(good, "Frame Time: 0.0333333", "Frame Time: 0"),
       "Frame Time: needs a positive number"},
      {"bad frames", Replace(good, "Frames: 2", "Frames: two"), "Frames: needs a whole number"},
      {"unclosed", Replace(good, "}\r\nMOTION", "MOTION"), "MOTION inside an open joint block"},
      {"too many channels", Replace(good, "CHANNELS 3 Yrotation Zrotation", "CHANNELS 9 Yrotation Zrotation"),
       "CHANNELS needs a count from 0 to 6"},
      {"second root", Replace(good, "MOTION", "ROOT Other\n{\nOFFSET 0 0 0\n}\nMOTION"), "a second ROOT"},
      {"short channel list",
       Replace(good, "CHANNELS 3 Yrotation Zrotation Xrotation", "CHANNELS 3 Yrotation Zrotation"),
       "CHANNELS 3 lists only 2 channel names"},
      {"frames past the limit", Replace(good, "Frames: 2", "Frames: 99999999999"),
       "Frames: 99999999999 is more than 2000000000 frames"},
      // Bytes outside printable ASCII are quoted as \xNN, so the message stays readable text.
      {"binary without NUL", "\xff\xfe\x80garbage\n", "line 1: expected HIERARCHY, found '\\xff\\xfe\\x80garbage'"},
      {"latin-1 joint name",
       Replace(good, "JOINT Head",
               "JOINT H\xe9"
               "ad"),
       "joint name 'H\\xe9ad' is not UTF-8 text"},
      {"surrogate in joint name", Replace(good, "JOINT Head", "JOINT H\xed\xa0\x80"),
       "joint name 'H\\xed\\xa0\\x80' is not UTF-8"},
      {"overlong joint name", Replace(good, "JOINT Head", "JOINT H\xc0\xaf"), "joint name 'H\\xc0\\xaf' is not UTF-8"},
  };
  for (const BadCase& c : cases) {
    Result<BvhClip> r = ReadBvhText(c.text);
    EXPECT_FALSE(r.ok()) << c.name;
    EXPECT_NE(r.status.message.find(c.expected), std::string::npos) << c.name << ": " << r.status.message;
  }
}

TEST(Bvh, Utf8JointNamesAreKept) {
  Result<BvhClip> r = ReadBvhText(Replace(kSmall, "JOINT Head", "JOINT T\xc3\xaate \xe9\xa0\xad"));
  ASSERT_TRUE(r.ok()) << r.status.message;
  EXPECT_EQ(r.value.skeleton.names[3], "T\xc3\xaate \xe9\xa0\xad");
}

TEST(Bvh, AbsurdFrameCountAndDeepHierarchyAreSafe) {
  // The header claims two billion frames but holds two: no giant allocation, a warning.
  Result<BvhClip> r = ReadBvhText(Replace(kSmall, "Frames: 2", "Frames: 2000000000"));
  ASSERT_TRUE(r.ok()) << r.status.message;
  EXPECT_EQ(r.value.motion.num_frames, 2);
  ASSERT_EQ(r.value.warnings.size(), 1u);
  EXPECT_NE(r.value.warnings[0].find("header says 2000000000 frames, the file holds 2"), std::string::npos);
  // 20,000 nested joints: the parser and writer do not recurse.
  std::string deep = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
  const int depth = 20000;
  for (int i = 0; i < depth; ++i)
    deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 0.01 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n";
  for (int i = 0; i <= depth; ++i) deep += "}\n";
  deep += "MOTION\nFrames: 1\nFrame Time: 0.01\n";
  for (int i = 0; i <= depth; ++i) deep += "0 0 0 ";
  deep += "\n";
  Result<BvhClip> d = ReadBvhText(deep);
  ASSERT_TRUE(d.ok()) << d.status.message;
  EXPECT_EQ(d.value.skeleton.num_joints(), depth + 1);
  std::string out;
  EXPECT_TRUE(WriteBvhText(d.value.skeleton, d.value.motion, d.value.channels, BvhWriteOptions{}, &out).ok());
}

TEST(Bvh, SlowFrameRatesAreNotRoundedToZero) {
  // Found by the fuzzer: "Frame Time: 903" is 0.0011 fps, not 0.
  Result<BvhClip> r = ReadBvhText(Replace(kSmall, "Frame Time: 0.0333333", "Frame Time: 903"));
  ASSERT_TRUE(r.ok()) << r.status.message;
  EXPECT_NEAR(r.value.motion.fps, 1.0 / 903.0, 1e-12);
  PoseTrack t;
  EXPECT_TRUE(ForwardKinematics(r.value.skeleton, r.value.motion, &t).ok());
}

TEST(Bvh, DetectsUnitsFromBodySize) {
  EXPECT_EQ(DetectBvhUnits(170).name, "cm");
  EXPECT_EQ(DetectBvhUnits(1.7).name, "m");
  EXPECT_EQ(DetectBvhUnits(1700).name, "mm");
  EXPECT_EQ(DetectBvhUnits(66).name, "inch");
  EXPECT_EQ(DetectBvhUnits(25).name, "cmu");
  Result<BvhClip> r = ReadBvhText(kSmall, BvhReadOptions{0.05, true});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value.units.name, "override");
  EXPECT_NEAR(r.value.skeleton.rest_offsets_ls[0].z(), 90 * 0.05, 1e-12);
}

TEST(Bvh, RealClipsReadWithPlausibleUnitsAndRoundTrip) {
  const std::vector<std::pair<std::string, std::string>> clips = {
      {kData + "/bvh/cmu_14_37_drink_soda.bvh", "cm"},
      {kData + "/bvh/cmu_14_04_drink_soda_screw_cap.bvh", "cm"},
      {kData + "/bvh/cmu_14_30_stepstool_hand_on_chin.bvh", "cm"},
      {kData + "/bvh/cmu_131_01_start_walk_stop.bvh", "cmu"},
      {kAssimp + "01_01.bvh", "cmu"},
      {kAssimp + "01_03.bvh", "cmu"},
      {kAssimp + "Boxing_Toes.bvh", "cm"},
  };
  int read = 0;
  std::vector<std::string> missing;
  for (const auto& [path, unit] : clips) {
    if (!Exists(path)) {
      missing.push_back(path);
      continue;
    }
    Result<BvhClip> r = ReadBvhFile(path);
    ASSERT_TRUE(r.ok()) << r.status.message;
    ++read;
    EXPECT_EQ(r.value.units.name, unit) << path;
    PoseTrack t;
    ASSERT_TRUE(ForwardKinematics(r.value.skeleton, r.value.motion, &t).ok());
    double top = -1e9, bottom = 1e9;
    for (int j = 0; j < t.num_joints; ++j) {
      top = std::max(top, t.position(0, j).z());
      bottom = std::min(bottom, t.position(0, j).z());
    }
    // Standing at frame 0 in every clip: a human-sized body, feet near the floor, Z up.
    EXPECT_GT(top - bottom, 1.0) << path;
    EXPECT_LT(top - bottom, 2.0) << path;
    std::string text;
    const BvhWriteOptions wo{r.value.units.metres_per_unit, true, 6};
    ASSERT_TRUE(WriteBvhText(r.value.skeleton, r.value.motion, r.value.channels, wo, &text).ok());
    Result<BvhClip> back = ReadBvhText(text, BvhReadOptions{r.value.units.metres_per_unit, true});
    ASSERT_TRUE(back.ok()) << back.status.message;
    PoseTrack t2;
    ASSERT_TRUE(ForwardKinematics(back.value.skeleton, back.value.motion, &t2).ok());
    double worst = 0;
    for (size_t i = 0; i < t.positions_ms.size(); ++i)
      worst = std::max(worst, (t.positions_ms[i] - t2.positions_ms[i]).norm());
    EXPECT_LT(worst, kRoundTripTol) << path;
    std::printf("[ clip ] %s: %d joints, %d frames @ %.1f fps, units %s, round-trip max error %.2e m\n",
                path.substr(path.rfind('/') + 1).c_str(), t.num_joints, t.num_frames, r.value.motion.fps,
                r.value.units.name.c_str(), worst);
  }
  if (!missing.empty())
    GTEST_SKIP() << "missing " << missing.front() << " and " << missing.size() - 1
                 << " more (../shared/data or assimp-testmodels)";
  EXPECT_EQ(read, static_cast<int>(clips.size()));
}

TEST(Bvh, BoxingToesHeaderDisagreementUsesTheData) {
  const std::string path = kAssimp + "Boxing_Toes.bvh";
  if (!Exists(path)) GTEST_SKIP() << "missing " << path << " (apt-get install assimp-testmodels)";
  Result<BvhClip> r = ReadBvhFile(path);
  ASSERT_TRUE(r.ok()) << r.status.message;
  EXPECT_EQ(r.value.header_frames, 3069);
  EXPECT_EQ(r.value.motion.num_frames, 3070);
  ASSERT_FALSE(r.value.warnings.empty());
}

TEST(Bvh, AtomicWriteNeverTruncatesExistingFile) {
  const std::string path = testing::TempDir() + "/mimic_atomic.bvh";
  ASSERT_TRUE(WriteFileAtomic(path, "old contents").ok());
  Result<BvhClip> r = ReadBvhText(kSmall);
  ASSERT_TRUE(r.ok());
  Motion bad = r.value.motion;
  bad.rotations[1] = Eigen::Quaterniond(0, 0, 0, 0);  // invalid: writing must fail before touching the file
  EXPECT_FALSE(WriteBvhFile(path, r.value.skeleton, bad, {}, BvhWriteOptions{}).ok());
  std::ifstream in(path);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "old contents");
  EXPECT_FALSE(WriteFileAtomic("/nonexistent-dir/x.bvh", "x").ok());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace mimic

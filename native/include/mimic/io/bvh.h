// BVH motion files: reader and writer.
//
// Reading returns the skeleton and motion in Blender's world (Z up, metres): the file's units
// are detected from the rest-pose body size (or overridden) and its Y-up axes turned
// (x, y, z) -> (x, -z, y), as Blender's own importer does. Writing does the reverse.
//
// Accepted: any channel order, 0-6 channels on any joint (position channels replace the
// joint's OFFSET, as in Blender's and assimp's readers), End Sites, CRLF and tabs, joint names
// with spaces, hierarchies of any depth (the parser does not recurse), a "Frames:" header that
// disagrees with the data (the data wins; a warning says so). Refused, with the line number:
// anything else, including non-finite numbers, data lines of the wrong length, joint names that
// are not UTF-8, and "Frames:" past 2e9. Messages quote file bytes outside printable ASCII as \xNN.
#pragma once

#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic {

enum class BvhChannel : int { kXpos = 0, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhReadOptions {
  // Metres per file unit; <= 0 detects it from the body size (DetectBvhUnits).
  double unit_scale = 0.0;
  // Turn Y-up file axes into Blender's Z up. False keeps the file's axes (still scaled).
  bool to_z_up = true;
};

struct BvhUnits {
  double metres_per_unit = 1.0;
  std::string name;  // "m", "cm", "mm", "inch", "cmu" (CMU's 1/0.45 inch), or "override"
};

// Picks the unit that makes `body_extent` (the largest side of the rest pose's bounding box,
// in file units: stature or arm span) closest to a human's 1.6 m.
BvhUnits DetectBvhUnits(double body_extent);

struct BvhClip {
  Skeleton skeleton;  // identity rest rotations; offsets in metres, Z up (see options)
  Motion motion;
  std::vector<std::vector<BvhChannel>> channels;  // per joint, in file order
  BvhUnits units;
  double body_extent = 0.0;  // rest-pose bounding box's largest side, file units
  int header_frames = 0;     // what "Frames:" claimed
  std::vector<std::string> warnings;
};

Result<BvhClip> ReadBvhText(const std::string& text, const BvhReadOptions& options = {});
// Errors start with the path: "<path>:<line>: <problem>".
Result<BvhClip> ReadBvhFile(const std::string& path, const BvhReadOptions& options = {});

struct BvhWriteOptions {
  double metres_per_unit = 1.0;  // file unit (e.g. 0.01 writes centimetres)
  bool from_z_up = true;         // skeleton/motion are in Blender's Z-up world
  int decimals = 6;
};

// Writes any valid skeleton (rest rotations are folded into the motion, since BVH has none).
// `channels` per joint may be empty (defaults: root 6 channels Xpos Ypos Zpos Zrot Xrot Yrot,
// other joints Zrot Xrot Yrot plus positions when animated); a joint's layout is kept when it
// has three distinct rotation channels and zero or three position channels.
Status WriteBvhText(const Skeleton& skeleton, const Motion& motion,
                    const std::vector<std::vector<BvhChannel>>& channels, const BvhWriteOptions& options,
                    std::string* out);
// Writes to a temporary file beside `path` and renames it, so a failure never leaves a
// half-written or truncated result.
Status WriteBvhFile(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                    const std::vector<std::vector<BvhChannel>>& channels, const BvhWriteOptions& options);

// Shared by every writer of the project: temp file + rename.
Status WriteFileAtomic(const std::string& path, const std::string& contents);

}  // namespace mimic

#include "mimic/rig/skeleton.h"

#include <cmath>
#include <unordered_set>

namespace mimic {

int Skeleton::AddJoint(const std::string& name, int parent, const Eigen::Vector3d& offset_ls,
                       const Eigen::Quaterniond& rest_rotation_ls) {
  names.push_back(name);
  parents.push_back(parent);
  rest_offsets_ls.push_back(offset_ls);
  rest_rotations_ls.push_back(rest_rotation_ls);
  end_sites_ls.push_back(Eigen::Vector3d::Zero());
  has_end_site.push_back(0);
  return num_joints() - 1;
}

Status Skeleton::Validate() const {
  const size_t n = names.size();
  if (n == 0) return Status::Invalid("skeleton has no joints");
  if (parents.size() != n || rest_offsets_ls.size() != n || rest_rotations_ls.size() != n || end_sites_ls.size() != n ||
      has_end_site.size() != n) {
    return Status::Invalid("skeleton arrays disagree in length (" + std::to_string(n) + " names)");
  }
  std::unordered_set<std::string> seen;
  for (size_t j = 0; j < n; ++j) {
    const std::string& name = names[j];
    if (name.empty()) return Status::Invalid("joint " + std::to_string(j) + " has no name");
    if (!seen.insert(name).second) return Status::Invalid("duplicate joint name '" + name + "'");
    if (j == 0 && parents[j] != -1) return Status::Invalid("root joint '" + name + "' has a parent");
    if (j > 0 && (parents[j] < 0 || parents[j] >= static_cast<int>(j))) {
      return Status::Invalid("joint '" + name + "' has parent index " + std::to_string(parents[j]) +
                             ", not a joint before it");
    }
    if (!rest_offsets_ls[j].allFinite() || !end_sites_ls[j].allFinite()) {
      return Status::Invalid("joint '" + name + "' has a non-finite offset");
    }
    const Eigen::Quaterniond& q = rest_rotations_ls[j];
    if (!q.coeffs().allFinite() || std::abs(q.squaredNorm() - 1.0) > 1e-6) {
      return Status::Invalid("joint '" + name + "' has a rest rotation that is not a unit quaternion");
    }
  }
  return Status::Ok();
}

bool Skeleton::IsAncestorOrSelf(int ancestor, int joint) const {
  for (int p = joint; p >= 0; p = parents[p]) {
    if (p == ancestor) return true;
  }
  return false;
}

int Skeleton::Find(const std::string& name) const {
  for (int j = 0; j < num_joints(); ++j) {
    if (names[j] == name) return j;
  }
  return -1;
}

std::vector<std::vector<int>> Skeleton::Children() const {
  std::vector<std::vector<int>> children(names.size());
  for (int j = 1; j < num_joints(); ++j) children[parents[j]].push_back(j);
  return children;
}

}  // namespace mimic

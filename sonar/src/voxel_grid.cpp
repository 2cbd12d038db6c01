#include "viso/sonar/voxel_grid.h"

#include <algorithm>
#include <cmath>

namespace viso::sonar {

std::uint64_t VoxelGrid::pack(const Eigen::Vector3i& k) {
  // 21 bits per axis (+-1e6 voxels) is far beyond a sonar's range at any useful voxel size.
  const auto u = [](int v) { return static_cast<std::uint64_t>(v + (1 << 20)) & 0x1FFFFFu; };
  return (u(k.x()) << 42) | (u(k.y()) << 21) | u(k.z());
}

Eigen::Vector3i VoxelGrid::key_of(const Eigen::Vector3f& p) const {
  return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / voxel_m_)),
                         static_cast<int>(std::floor(p.y() / voxel_m_)),
                         static_cast<int>(std::floor(p.z() / voxel_m_)));
}

VoxelGrid::VoxelGrid(const std::vector<Eigen::Vector3f>& points, double voxel_m) : voxel_m_(voxel_m) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    keyed[i] = {pack(key_of(points[i])), static_cast<std::uint32_t>(i)};
  std::sort(keyed.begin(), keyed.end());
  order_.resize(points.size());
  index_.reserve(points.size() / 4 + 1);
  for (std::size_t i = 0; i < keyed.size(); ++i) {
    order_[i] = keyed[i].second;
    if (i == 0 || keyed[i].first != keyed[i - 1].first) {
      Cell c;
      c.key = key_of(points[keyed[i].second]);
      c.begin = static_cast<std::uint32_t>(i);
      index_.emplace(keyed[i].first, static_cast<int>(cells_.size()));
      cells_.push_back(c);
    }
    cells_.back().end = static_cast<std::uint32_t>(i + 1);
  }
}

int VoxelGrid::find(const Eigen::Vector3i& key) const {
  const auto it = index_.find(pack(key));
  return it == index_.end() ? -1 : it->second;
}

}  // namespace viso::sonar

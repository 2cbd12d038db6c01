#include "viso/sonar/voxel_grid.h"

#include <algorithm>
#include <cmath>

namespace viso::sonar {
namespace {

constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // pack() uses 63 bits: never a key
std::uint64_t slot_of(std::uint64_t key) { return (key * 0x9E3779B97F4A7C15ull) >> 20; }  // mixed

}  // namespace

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
  for (std::size_t i = 0; i < keyed.size(); ++i) {
    order_[i] = keyed[i].second;
    if (i == 0 || keyed[i].first != keyed[i - 1].first) {
      Cell c;
      c.key = key_of(points[keyed[i].second]);
      c.begin = static_cast<std::uint32_t>(i);
      cells_.push_back(c);
    }
    cells_.back().end = static_cast<std::uint32_t>(i + 1);
  }
  std::size_t capacity = 16;
  while (capacity < 2 * cells_.size()) capacity *= 2;
  mask_ = capacity - 1;
  slot_key_.assign(capacity, kEmpty);
  slot_cell_.assign(capacity, -1);
  for (std::size_t c = 0; c < cells_.size(); ++c) {
    const std::uint64_t key = pack(cells_[c].key);
    std::uint64_t s = slot_of(key) & mask_;
    while (slot_key_[s] != kEmpty) s = (s + 1) & mask_;
    slot_key_[s] = key;
    slot_cell_[s] = static_cast<int>(c);
  }
}

int VoxelGrid::find(const Eigen::Vector3i& key) const {
  const std::uint64_t k = pack(key);
  for (std::uint64_t s = slot_of(k) & mask_;; s = (s + 1) & mask_) {
    if (slot_key_[s] == k) return slot_cell_[s];
    if (slot_key_[s] == kEmpty) return -1;
  }
}

}  // namespace viso::sonar

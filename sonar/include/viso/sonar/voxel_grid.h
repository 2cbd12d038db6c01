#pragma once
// A sparse voxel grid over a point set: points grouped by voxel, each occupied voxel a contiguous
// range (voxels in key order, points in input order within a voxel). Used for the
// isolated-return test and the surface features (26-neighbourhoods).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace viso::sonar {

class VoxelGrid {
 public:
  struct Cell {
    Eigen::Vector3i key;
    std::uint32_t begin = 0, end = 0;  // range in order()
  };

  // Builds the grid; points must be finite. voxel_m > 0.
  VoxelGrid(const std::vector<Eigen::Vector3f>& points, double voxel_m);

  Eigen::Vector3i key_of(const Eigen::Vector3f& p) const;
  // Index of the cell holding key, or -1.
  int find(const Eigen::Vector3i& key) const;
  const std::vector<Cell>& cells() const { return cells_; }
  // Point indices grouped by cell.
  const std::vector<std::uint32_t>& order() const { return order_; }
  double voxel_m() const { return voxel_m_; }

 private:
  static std::uint64_t pack(const Eigen::Vector3i& k);
  double voxel_m_;
  std::vector<Cell> cells_;
  std::vector<std::uint32_t> order_;
  // Open-addressing hash of the occupied cells (linear probing, at most half full): a
  // surface-feature pass looks up 27 cells per voxel, and std::unordered_map's node lookups
  // were the sonar front-end's largest cost after the k-d tree.
  std::vector<std::uint64_t> slot_key_;  // kEmpty or a packed key
  std::vector<int> slot_cell_;
  std::uint64_t mask_ = 0;
  int shift_ = 64;  // slot = top bits of the mixed key
};

}  // namespace viso::sonar

#include "viso/map/colour_octree.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace viso::map {

ColourOctree::ColourOctree(const OctreeParams& params) : params_(params) {
  if (!(params.resolution_m > 1e-4 && params.resolution_m < 100.0))
    throw std::invalid_argument("ColourOctree: resolution_m must be in (1e-4, 100) m");
  tree_ = std::make_unique<octomap::ColorOcTree>(params.resolution_m);
  tree_->setProbHit(params.prob_hit);
  tree_->setProbMiss(params.prob_miss);
  tree_->setClampingThresMin(params.clamp_min);
  tree_->setClampingThresMax(params.clamp_max);
}

InsertStats ColourOctree::insert(const std::vector<ColouredPoint>& points, const Eigen::Vector3d& p_SoinW) {
  InsertStats st;
  hit_keys_.clear();
  free_keys_.clear();
  hit_list_.clear();
  hit_points_.clear();
  const octomap::point3d origin(p_SoinW.x(), p_SoinW.y(), p_SoinW.z());
  octomap::OcTreeKey k;
  for (const ColouredPoint& cp : points) {
    if (!tree_->coordToKeyChecked(cp.p_W.x(), cp.p_W.y(), cp.p_W.z(), k)) continue;  // outside the key range
    ++st.points;
    ColourSum& s = colours_[k];
    if (cp.from_camera) {
      for (int c = 0; c < 3; ++c) s.cam[c] += cp.rgb[c];
      ++s.n_cam;
    } else {
      s.grey += cp.rgb[0];
      ++s.n_grey;
    }
    if (hit_keys_.insert(k).second) {
      hit_list_.push_back(k);
      hit_points_.push_back(cp.p_W);  // first return in the voxel: its ray is carved
    }
  }
  st.hit_voxels = static_cast<int>(hit_list_.size());

  // Free space along the beams, one ray per distinct hit voxel, subsampled to bound the cost.
  if (params_.carve_free_space && !hit_list_.empty() && params_.max_carve_rays > 0) {
    const size_t stride = (hit_list_.size() + params_.max_carve_rays - 1) / params_.max_carve_rays;
    const float max_len = static_cast<float>(params_.max_carve_range_m);
    for (size_t i = 0; i < hit_points_.size(); i += stride) {
      const octomap::point3d end(hit_points_[i].x(), hit_points_[i].y(), hit_points_[i].z());
      octomap::point3d start = origin;
      const octomap::point3d d = end - origin;
      const float len = d.norm();
      if (len > max_len) start = end - d * (max_len / len);
      if (!tree_->computeRayKeys(start, end, ray_)) continue;
      ++st.carved_rays;
      for (const auto& rk : ray_)
        if (!hit_keys_.count(rk)) free_keys_.insert(rk);
    }
  }
  st.free_voxels = static_cast<int>(free_keys_.size());
  // Lazy updates (inner nodes refreshed by sync() / the periodic prune): misses first, then hits,
  // as octomap::OccupancyOcTreeBase::insertPointCloud does.
  for (const auto& fk : free_keys_) tree_->updateNode(fk, false, true);
  for (const auto& hk : hit_list_) tree_->updateNode(hk, true, true);

  ++scans_;
  if (params_.prune_every_scans > 0 && scans_ % params_.prune_every_scans == 0) {
    tree_->updateInnerOccupancy();
    tree_->prune();
  }
  return st;
}

Rgb ColourOctree::mean_colour(const octomap::OcTreeKey& k, bool* from_camera) const {
  *from_camera = false;
  const auto it = colours_.find(k);
  if (it == colours_.end()) return {128, 128, 128};
  const ColourSum& s = it->second;
  if (s.n_cam > 0) {
    *from_camera = true;
    Rgb c;
    for (int i = 0; i < 3; ++i) c[i] = static_cast<std::uint8_t>(std::lround(s.cam[i] / s.n_cam));
    return c;
  }
  const auto g = static_cast<std::uint8_t>(std::lround(s.n_grey ? s.grey / s.n_grey : 128.0f));
  return {g, g, g};
}

std::vector<MapVoxel> ColourOctree::occupied_voxels() const {
  std::vector<MapVoxel> out;
  const int max_depth = static_cast<int>(tree_->getTreeDepth());
  bool cam = false;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    if (!tree_->isNodeOccupied(*it)) continue;
    const float occ = static_cast<float>(it->getOccupancy());
    const octomap::OcTreeKey base = it.getKey();
    const int depth = static_cast<int>(it.getDepth());
    const int span = 1 << (max_depth - depth);  // leaf size in finest voxels (1 unless pruned)
    // The key of a pruned leaf is its centre key; its finest voxels start span/2 below.
    const int off = span > 1 ? span / 2 : 0;
    for (int dx = 0; dx < span; ++dx)
      for (int dy = 0; dy < span; ++dy)
        for (int dz = 0; dz < span; ++dz) {
          MapVoxel v;
          v.key = octomap::OcTreeKey(base[0] - off + dx, base[1] - off + dy, base[2] - off + dz);
          const octomap::point3d c = tree_->keyToCoord(v.key);
          v.centre_W = Eigen::Vector3f(c.x(), c.y(), c.z());
          v.occupancy = occ;
          v.rgb = mean_colour(v.key, &cam);
          v.from_camera = cam;
          out.push_back(v);
        }
  }
  return out;
}

bool ColourOctree::is_known(const Eigen::Vector3f& p_W) const {
  return tree_->search(p_W.x(), p_W.y(), p_W.z()) != nullptr;
}

void ColourOctree::sync() {
  bool cam = false;
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    if (!tree_->isNodeOccupied(*it)) continue;
    if (it.getDepth() == tree_->getTreeDepth()) {
      const Rgb c = mean_colour(it.getKey(), &cam);
      it->setColor(c[0], c[1], c[2]);
    }
  }
  tree_->updateInnerOccupancy();
  // Colours of pruned (coarser) occupied leaves: mean of their finest voxels.
  for (auto it = tree_->begin_leafs(), end = tree_->end_leafs(); it != end; ++it) {
    if (!tree_->isNodeOccupied(*it) || it.getDepth() == tree_->getTreeDepth()) continue;
    const int span = 1 << (tree_->getTreeDepth() - it.getDepth());
    const octomap::OcTreeKey b = it.getKey();
    float sum[3] = {0, 0, 0};
    int n = 0;
    for (int dx = 0; dx < span; ++dx)
      for (int dy = 0; dy < span; ++dy)
        for (int dz = 0; dz < span; ++dz) {
          const Rgb c = mean_colour(octomap::OcTreeKey(b[0] - span / 2 + dx, b[1] - span / 2 + dy, b[2] - span / 2 + dz), &cam);
          for (int i = 0; i < 3; ++i) sum[i] += c[i];
          ++n;
        }
    it->setColor(static_cast<std::uint8_t>(sum[0] / n), static_cast<std::uint8_t>(sum[1] / n),
                 static_cast<std::uint8_t>(sum[2] / n));
  }
}

void ColourOctree::write_ot(const std::string& path) {
  sync();
  if (!tree_->write(path)) throw std::runtime_error(path + ": cannot write octree");
}

}  // namespace viso::map

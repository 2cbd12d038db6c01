#pragma once
// A k-d tree (nanoflann) over the positions of a set of surface features, for the scan-to-
// keyframe association (III-C.2). Built once per keyframe.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "viso/sonar/surface_features.h"

namespace viso::sonar {

class FeatureIndex {
 public:
  explicit FeatureIndex(const std::vector<SurfaceFeature>& features);
  ~FeatureIndex();
  FeatureIndex(FeatureIndex&&) noexcept;
  FeatureIndex& operator=(FeatureIndex&&) noexcept;

  // All features within radius_m of q (same frame as the features), sorted by distance;
  // pairs of (index, squared distance).
  void radius_search(const Eigen::Vector3d& q, double radius_m,
                     std::vector<std::pair<std::uint32_t, double>>* out) const;
  static constexpr std::size_t kMaxNearest = 64;  // k is capped at this
  // The k features nearest to q closer than radius_m (fewer when fewer are), sorted by
  // distance: the first k of radius_search(q, radius_m). Pairs of (index, squared distance).
  // The search prunes with the radius from the start and with the k-th distance once it has
  // k, so it costs less than both a radius search that returns many and a plain k-NN.
  void nearest(const Eigen::Vector3d& q, std::size_t k, double radius_m,
               std::vector<std::pair<std::uint32_t, double>>* out) const;
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace viso::sonar

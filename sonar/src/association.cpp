#include "viso/sonar/association.h"

#include <cstdint>
#include <limits>

namespace viso::sonar {

std::vector<Correspondence> associate(const std::vector<SurfaceFeature>& cur, const Pose& T_KI,
                                      const std::vector<SurfaceFeature>& key,
                                      const FeatureIndex& index, const AssociationParams& prm) {
  // Best candidate per keyframe feature, so that each is used at most once.
  std::vector<int> owner(key.size(), -1);
  std::vector<double> owner_d(key.size(), std::numeric_limits<double>::infinity());
  std::vector<std::pair<std::uint32_t, double>> hits;
  hits.reserve(32);
  constexpr std::size_t kFirstCandidates = 8;
  const double r2 = prm.radius_m * prm.radius_m;
  for (std::size_t i = 0; i < cur.size(); ++i) {
    const Eigen::Vector3d p_K = T_KI * cur[i].p_So;
    const Eigen::Vector3d n_K = T_KI.R * cur[i].n_So;
    // The nearest keyframe feature with a similar normal within the radius. The few nearest
    // come first (cheap); only when none of them has a similar normal and the farthest of them
    // is still inside the radius can the answer lie beyond them: then the full radius search.
    index.nearest(p_K, kFirstCandidates, prm.radius_m, &hits);
    bool found = false;
    for (const auto& h : hits) {
      if (!(h.second < r2)) break;  // radius_search's strict bound
      if (key[h.first].n_So.dot(n_K) >= prm.min_normal_cos) {
        found = true;
        break;
      }
    }
    if (!found && hits.size() == kFirstCandidates)
      index.radius_search(p_K, prm.radius_m, &hits);
    for (const auto& h : hits) {  // sorted by distance: the first similar normal wins
      if (!(h.second < r2)) break;
      if (key[h.first].n_So.dot(n_K) < prm.min_normal_cos) continue;
      const double d = std::sqrt(h.second);
      if (d < owner_d[h.first]) {
        owner[h.first] = static_cast<int>(i);
        owner_d[h.first] = d;
      }
      break;
    }
  }
  // A current feature may have lost its keyframe feature to a closer one: it stays unmatched.
  std::vector<Correspondence> out;
  for (std::size_t k = 0; k < key.size(); ++k)
    if (owner[k] >= 0) out.push_back({owner[k], static_cast<int>(k), owner_d[k]});
  return out;
}

}  // namespace viso::sonar

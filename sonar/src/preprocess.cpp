#include "viso/sonar/preprocess.h"

#include <algorithm>
#include <cmath>

#include "viso/sonar/voxel_grid.h"

namespace viso::sonar {

SonarScan preprocess_scan(const SonarScan& scan, const PreprocessParams& prm, PreprocessStats* stats) {
  PreprocessStats st;
  st.input = scan.points_So_m.size();
  const bool has_intensity =
      scan.intensity.size() == scan.points_So_m.size() &&
      std::any_of(scan.intensity.begin(), scan.intensity.end(), [](float v) { return v > 0.0f; });

  // Range gate and intensity threshold.
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> inten;
  pts.reserve(st.input);
  inten.reserve(st.input);
  for (std::size_t i = 0; i < st.input; ++i) {
    const Eigen::Vector3f& p = scan.points_So_m[i];
    const double r = p.norm();
    if (!std::isfinite(r) || r < prm.range_min_m || r > prm.range_max_m) {
      ++st.range_gated;
      continue;
    }
    const float v = i < scan.intensity.size() ? scan.intensity[i] : 0.0f;
    if (has_intensity && v < prm.intensity_min) {
      ++st.intensity_gated;
      continue;
    }
    pts.push_back(p);
    inten.push_back(v);
  }

  SonarScan out;
  out.t_ns = scan.t_ns;
  out.source = scan.source;
  if (prm.isolation_min_neighbors <= 0 || prm.isolation_radius_m <= 0.0 || pts.empty()) {
    out.points_So_m = std::move(pts);
    out.intensity = std::move(inten);
  } else {
    // Isolated returns: fewer than N others within the radius (grid of radius-sized cells, so
    // the 27 cells around a point cover its ball).
    const VoxelGrid grid(pts, prm.isolation_radius_m);
    const float r2 = static_cast<float>(prm.isolation_radius_m * prm.isolation_radius_m);
    const int need = prm.isolation_min_neighbors;
    std::vector<char> keep(pts.size(), 0);
    int nb[27];
    for (const VoxelGrid::Cell& cell : grid.cells()) {
      // Each point first counts the others of its own cell (enough for most points of a
      // surface); the 26 cells around are looked up, once per cell, only when some point needs
      // them. The counts stop at `need`, so the order they are taken in does not matter.
      int n_nb = -1, total = 0;
      for (std::uint32_t a = cell.begin; a < cell.end; ++a) {
        const std::uint32_t i = grid.order()[a];
        int n = 0;
        for (std::uint32_t j = cell.begin; j < cell.end && n < need; ++j) {
          const std::uint32_t q = grid.order()[j];
          if (q != i && (pts[q] - pts[i]).squaredNorm() <= r2) ++n;
        }
        if (n < need && n_nb < 0) {
          n_nb = 0;
          for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dz = -1; dz <= 1; ++dz) {
                if (dx == 0 && dy == 0 && dz == 0) continue;
                const int c = grid.find(cell.key + Eigen::Vector3i(dx, dy, dz));
                if (c < 0) continue;
                nb[n_nb++] = c;
                total += static_cast<int>(grid.cells()[c].end - grid.cells()[c].begin);
              }
        }
        if (n < need && static_cast<int>(cell.end - cell.begin) - 1 + total >= need) {
          for (int k = 0; k < n_nb && n < need; ++k) {
            const VoxelGrid::Cell& o = grid.cells()[nb[k]];
            for (std::uint32_t j = o.begin; j < o.end && n < need; ++j)
              if ((pts[grid.order()[j]] - pts[i]).squaredNorm() <= r2) ++n;
          }
        }
        keep[i] = n >= need;
      }
    }
    out.points_So_m.reserve(pts.size());
    out.intensity.reserve(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (!keep[i]) {
        ++st.isolated;
        continue;
      }
      out.points_So_m.push_back(pts[i]);
      out.intensity.push_back(inten[i]);
    }
  }
  st.kept = out.points_So_m.size();
  if (stats) *stats = st;
  return out;
}

}  // namespace viso::sonar

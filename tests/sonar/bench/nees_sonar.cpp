// nees_sonar: Monte-Carlo NEES of the SIO filter (IMU + sonar updater) on the simulated tank.
// Usage: nees_sonar [runs] [seconds] [point_to_plane 0|1] [min_sigma_m] [max_correspondences]
//        [max_curvature_per_m] [pair_sigma_sio_m] [sagitta_noise 0|1] [anchor_noise 0|1] [first_seed]
//        [world_grid 0|1] [max_condition_sio] [planes_only 0|1] [sensor 0|1] [beam_spread_deg]
//        [pair_sigma_rad] [chi2_probability] [quadric_local 0|1] [symmetric_normal 0|1].
//        sensor 1: the scans come from the sensor model of `viso sim` (footprint, range-growing
//        noise, grazing fade, dropouts, water-column echoes; its beam spread 0.8 deg unless
//        beam_spread_deg is given) and the filter keeps its default sensor noise. Prints the average NEES
// of the 6-dof IMU pose (theta_W, p) and of its orientation and position parts over runs and scan
// times, the 95% band of a run-mean and the share of scans inside it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "../sio_sim.h"
#include "viso/filter/chi2.h"

using namespace viso;
using namespace viso::sonar;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 10;
  const double T = argc > 2 ? std::atof(argv[2]) : 6.0;
  SonarUpdaterParams up;
  up.point_to_plane = argc > 3 && std::atoi(argv[3]) != 0;
  if (argc > 4) up.min_sigma_sio_m = std::atof(argv[4]);  // SIO: the floor without a camera
  if (argc > 5) up.max_correspondences = std::atoi(argv[5]);
  if (argc > 6) up.features.max_curvature_per_m = std::atof(argv[6]);
  if (argc > 7) up.pair_sigma_sio_m = std::atof(argv[7]);  // SIO: sio_nees uses without_camera()
  if (argc > 8) up.sagitta_noise = std::atoi(argv[8]) != 0;
  if (argc > 9) up.anchor_noise = std::atoi(argv[9]) != 0;
  const int first_seed = argc > 10 ? std::atoi(argv[10]) : 1000;  // runs use seeds first_seed, first_seed + 1, ...
  if (argc > 11) up.features.world_grid = std::atoi(argv[11]) != 0;
  if (argc > 12) up.max_condition_sio = std::atof(argv[12]);  // SIO: sio_nees uses without_camera()
  const bool planes_only = argc > 13 && std::atoi(argv[13]) != 0;
  testing::SonarModel sim_sensor = testing::simulator_sonar();
  const bool use_sim_sensor = argc > 14 && std::atoi(argv[14]) != 0;
  if (argc > 15) sim_sensor.beam_spread_rad = std::atof(argv[15]) * M_PI / 180.0;
  if (argc > 16) up.pair_sigma_rad = std::atof(argv[16]);
  if (argc > 17) up.chi2_probability = std::atof(argv[17]);  // per-correspondence gate
  if (argc > 18) up.features.quadric_local = std::atoi(argv[18]) != 0;
  if (argc > 19) up.symmetric_normal = std::atoi(argv[19]) != 0;
  const testing::SioNees n = testing::sio_nees(runs, T, up, first_seed, planes_only, use_sim_sensor ? &sim_sensor : nullptr);
  std::printf("SIO %s (min_sigma %.3f m, %d correspondences per keyframe, curvature up to %.1f /m, pair error %.3f m, sagitta noise %s, anchor noise %s, %s voxels, %s sonar, beam spread %.2f deg, %s normals, rows along the %s normal): %d runs x %.0f s (seeds %d-%d), %zu scans\n",
              up.point_to_plane ? "point-to-plane" : "point-to-point", up.min_sigma_sio_m, up.max_correspondences,
              up.features.max_curvature_per_m, up.pair_sigma_sio_m, up.sagitta_noise ? "on" : "off", up.anchor_noise ? "on" : "off",
              up.features.world_grid ? "world" : "sonar-frame", use_sim_sensor ? "viso sim's" : "pencil-beam", use_sim_sensor ? sim_sensor.beam_spread_rad * 180.0 / M_PI : 0.0,
              up.features.quadric_local ? "quadric" : "PCA", up.symmetric_normal ? "mean" : "keyframe's", runs, T, first_seed, first_seed + runs - 1, n.pose.size());
  // Two-sided 95% band of a run-mean of a chi-square NEES with `dof` degrees of freedom.
  auto report = [runs](const char* what, const std::vector<double>& v, int dof) {
    const double lo = filter::chi2_quantile(0.025, dof * runs) / runs, hi = filter::chi2_quantile(0.975, dof * runs) / runs;
    double avg = 0;
    int inside = 0;
    for (double x : v) {
      avg += x;
      inside += x >= lo && x <= hi;
    }
    avg /= v.size();
    std::printf("  %-11s curve, 2 s bins:", what);
    for (std::size_t b = 0; b < v.size(); b += 10) {
      double m = 0;
      std::size_t c = 0;
      for (std::size_t j = b; j < std::min(v.size(), b + 10); ++j) m += v[j], ++c;
      std::printf(" %.2f", m / c);
    }
    std::printf("\n");
    std::printf("  %-11s average NEES %.2f (%d dof), 95%% band %.2f-%.2f, %.1f %% of scans inside\n", what, avg, dof, lo, hi,
                100.0 * inside / v.size());
  };
  std::printf("  sonar updates: chi-square per compressed row %.3f (1 for a consistent noise model)\n",
              n.rows > 0 ? n.chi2_sum / n.rows : 0.0);
  auto per_axis = [](const char* what, const std::vector<Eigen::Vector3d>& v) {
    std::printf("  %s per world axis (1 dof), 2 s bins:", what);
    for (std::size_t b = 0; b < v.size(); b += 10) {
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      std::size_t c = 0;
      for (std::size_t j = b; j < std::min(v.size(), b + 10); ++j) m += v[j], ++c;
      m /= static_cast<double>(c);
      std::printf(" %.1f/%.1f/%.1f", m.x(), m.y(), m.z());
    }
    std::printf("\n");
  };
  per_axis("position", n.pos_axis);
  per_axis("orientation", n.rot_axis);
  if (!n.pos_err2.empty()) {
    const Eigen::Vector3d e = n.pos_err2.back().cwiseSqrt() * 1e3;
    std::printf("  position error at the last scan, RMS over runs: x %.1f, y %.1f, z %.1f mm\n", e.x(), e.y(), e.z());
    const Eigen::Vector3d m = n.pos_err.back() * 1e3;
    std::printf("  position error at the last scan, mean over runs (shared by them): x %.1f, y %.1f, z %.1f mm\n", m.x(), m.y(), m.z());
    std::printf("  position error mean / RMS over runs per world axis, at the end of 2 s bins [mm]:");
    for (std::size_t j = 9; j < n.pos_err.size(); j += 10) {
      const Eigen::Vector3d mj = n.pos_err[j] * 1e3, rj = n.pos_err2[j].cwiseSqrt() * 1e3;
      std::printf(" %.0f/%.0f/%.0f|%.0f/%.0f/%.0f", mj.x(), mj.y(), mj.z(), rj.x(), rj.y(), rj.z());
    }
    std::printf("\n");
  }
  report("pose", n.pose, 6);
  report("orientation", n.rot, 3);
  report("position", n.pos, 3);
  return 0;
}

// Monte-Carlo NEES and timing benchmark of the VIO filter on the feature-level synthetic world:
//   build/tests/filter/bench_filter_nees [runs=10] [duration_s=30] [use_fej=1] [chi2_probability=0.99] [online_calibration=1] [first_seed=100]
//   [max_tracks] (0: no features, the IMU propagation's own consistency) [tank_radius_m=7]
//   [pixel_sigma=1] (simulated, and told to the filter) [sigma_extrinsic_rot_rad] [sigma_extrinsic_pos_m]
//   [vary_trajectory=0] (1: each run flies its own stretch of the loop, drawn from its seed)
// Prints the fraction of timesteps whose run-averaged NEES (position, orientation) lies inside
// the two-sided 95% chi-square band, final errors, and the MSCKF update time per frame; with 20
// runs or more, also how many consecutive sets of 10 (and of 20, 50, 100 runs, when there are two
// or more) pass the test on their own (at least 90% of the timesteps inside their band, position
// and orientation). The errors of one run are correlated over time, so even a consistent filter
// fails some sets, about as often at any set size: `max_tracks` 0 (the IMU propagation alone,
// consistent by construction) gives the rate to compare with. An excess of NEES shows as a rate
// that falls with the set size.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include "sim_vio_run.h"
#include "viso/filter/chi2.h"

using namespace viso;

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 10;
  const double duration = argc > 2 ? std::atof(argv[2]) : 30.0;
  filter::FilterParams fp;
  if (argc > 3) fp.use_fej = std::atoi(argv[3]) != 0;
  vision::MsckfParams mp;
  if (argc > 4) mp.chi2_probability = std::atof(argv[4]);
  if (argc > 10) mp.sigma_extrinsic_rot_rad = std::atof(argv[10]);  // prior of the online extrinsic (and its draw)
  if (argc > 11) mp.sigma_extrinsic_pos_m = std::atof(argv[11]);
  const int seed0 = argc > 6 ? std::atoi(argv[6]) : 100;  // seeds seed0 .. seed0 + runs - 1
  if (argc > 5) {  // online calibration: 0 off, 1 extrinsics and time offset, 2 extrinsics only, 3 time offset only
    const int c = std::atoi(argv[5]);
    mp.calibrate_extrinsics = c == 1 || c == 2;
    mp.calibrate_time_offset = c == 1 || c == 3;
  }
  std::vector<test::VioRunResult> res;
  std::vector<double> times, cpu;
  for (int s = 0; s < runs; ++s) {
    test::SimConfig cfg;
    cfg.duration_s = duration;
    cfg.seed = seed0 + s;
    if (argc > 7) cfg.max_tracks = std::atoi(argv[7]);
    if (argc > 8) cfg.tank_radius_m = std::atof(argv[8]);  // landmark distance (parallax)
    if (argc > 9) cfg.pixel_sigma = mp.sigma_px = std::atof(argv[9]);  // simulated and assumed
    if (argc > 12 && std::atoi(argv[12]) != 0) {
      // Each run flies its own stretch of the loop (its periods 4-15 s repeat only after 1260 s).
      std::mt19937 traj_rng(cfg.seed);
      cfg.trajectory_offset_s = std::uniform_real_distribution<double>(0.0, 1260.0)(traj_rng);
    }
    const test::SimFeatureWorld world(cfg);
    res.push_back(test::run_vio(world, fp, mp, seed0 + s));
    times.insert(times.end(), res.back().update_ms.begin(), res.back().update_ms.end());
    cpu.insert(cpu.end(), res.back().update_cpu_ms.begin(), res.back().update_cpu_ms.end());
    std::printf("run %2d: final err p %.3f m theta %.3f deg, mean NEES p %.2f theta %.2f, td %.4f s, updates %lld, features %lld gated %lld failed %lld, zupts %d\n",
                s, res.back().err_p_m.back(), res.back().err_theta_rad.back() * 180 / M_PI,
                std::accumulate(res.back().nees_p.begin(), res.back().nees_p.end(), 0.0) / res.back().nees_p.size(),
                std::accumulate(res.back().nees_theta.begin(), res.back().nees_theta.end(), 0.0) / res.back().nees_theta.size(),
                res.back().td_est_s, res.back().stats.updates, res.back().stats.measurements, res.back().stats.gated_out, res.back().stats.failed,
                static_cast<int>(res.back().zupts));
  }
  std::size_t T = res[0].t_s.size();
  for (const auto& r : res) T = std::min(T, r.t_s.size());
  // Run-averaged NEES of runs [r0, r1) at each timestep, and the two-sided 95% band of such an
  // average over n runs (3 dof each).
  using Series = std::vector<double> test::VioRunResult::*;
  const auto run_average = [&](int r0, int r1, Series series) {
    std::vector<double> avg(T, 0.0);
    for (int r = r0; r < r1; ++r)
      for (std::size_t k = 0; k < T; ++k) avg[k] += (res[r].*series)[k] / (r1 - r0);
    return avg;
  };
  const auto band = [](int n) {
    return std::make_pair(filter::chi2_quantile(0.025, 3 * n) / n, filter::chi2_quantile(0.975, 3 * n) / n);
  };
  const auto [lo, hi] = band(runs);
  const std::vector<double> np = run_average(0, runs, &test::VioRunResult::nees_p);
  const std::vector<double> nt = run_average(0, runs, &test::VioRunResult::nees_theta);
  const auto count = [&](const std::vector<double>& v, auto pred) {
    return static_cast<int>(std::count_if(v.begin(), v.end(), pred));
  };
  const auto inside = [&](double l, double h) { return [l, h](double x) { return x >= l && x <= h; }; };
  const int in_p = count(np, inside(lo, hi)), in_th = count(nt, inside(lo, hi));
  const int below_p = count(np, [&](double x) { return x < lo; }), above_p = count(np, [&](double x) { return x > hi; });
  const int below_th = count(nt, [&](double x) { return x < lo; }), above_th = count(nt, [&](double x) { return x > hi; });
  const double avg_p = std::accumulate(np.begin(), np.end(), 0.0) / T, avg_th = std::accumulate(nt.begin(), nt.end(), 0.0) / T;
  // The curves' summary: run-averaged NEES, averaged over time bins (where it leaves the band).
  const double bin_s = std::max(1.0, duration / 15.0);
  std::printf("time bins of %.1f s: t_s  NEES_p  NEES_theta (band [%.2f, %.2f])  NEES_tilt (2 dof)  NEES_yaw (1 dof)\n",
              bin_s, lo, hi);
  for (double b0 = 0; b0 < duration; b0 += bin_s) {
    double sp = 0, st = 0, stilt = 0, syaw = 0;
    int cnt = 0;
    for (std::size_t k = 0; k < T; ++k) {
      if (res[0].t_s[k] < b0 || res[0].t_s[k] >= b0 + bin_s) continue;
      for (const auto& r : res) {
        sp += r.nees_p[k] / runs;
        st += r.nees_theta[k] / runs;
        stilt += r.nees_tilt[k] / runs;
        syaw += r.nees_yaw[k] / runs;
      }
      ++cnt;
    }
    if (cnt > 0) std::printf("  %5.1f  %6.2f  %6.2f  %6.2f  %6.2f\n", b0, sp / cnt, st / cnt, stilt / cnt, syaw / cnt);
  }
  // The test on each consecutive set of N runs (10 is its minimum; larger sets have
  // narrower bands, so they detect a smaller excess): share of timesteps whose N-run average NEES
  // lies inside the N-run band, position and orientation. Sets of N are printed when there are at
  // least two of them.
  for (const int set : {10, 20, 50, 100}) {
    if (runs < 2 * set) break;
    const auto [lo_n, hi_n] = band(set);
    int sets = 0, pass_p = 0, pass_th = 0, pass_both = 0;
    std::vector<double> frac_p, frac_th;
    for (int s0 = 0; s0 + set <= runs; s0 += set) {
      const int ip = count(run_average(s0, s0 + set, &test::VioRunResult::nees_p), inside(lo_n, hi_n));
      const int it = count(run_average(s0, s0 + set, &test::VioRunResult::nees_theta), inside(lo_n, hi_n));
      const bool okp = ip >= 0.9 * T, okt = it >= 0.9 * T;
      ++sets;
      pass_p += okp;
      pass_th += okt;
      pass_both += okp && okt;
      frac_p.push_back(100.0 * ip / T);
      frac_th.push_back(100.0 * it / T);
    }
    std::sort(frac_p.begin(), frac_p.end());
    std::sort(frac_th.begin(), frac_th.end());
    std::printf("%d-run sets (band [%.2f, %.2f]): %d of %d have >= 90%% of timesteps inside for both (position %d, orientation %d); "
                "inside, worst / median: position %.1f / %.1f%%, orientation %.1f / %.1f%%\n",
                set, lo_n, hi_n, pass_both, sets, pass_p, pass_th, frac_p.front(), frac_p[frac_p.size() / 2], frac_th.front(), frac_th[frac_th.size() / 2]);
  }
  auto summary = [](std::vector<double> v, double* mean, double* p99) {
    std::sort(v.begin(), v.end());
    *mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
    *p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * v.size()))];
  };
  double mean_ms, p99_ms, mean_cpu, p99_cpu;
  summary(times, &mean_ms, &p99_ms);
  summary(cpu, &mean_cpu, &p99_cpu);
  std::printf("NEES band [%.3f, %.3f] (%d runs, %zu timesteps, fej=%d)\n", lo, hi, runs, T, fp.use_fej ? 1 : 0);
  std::printf("position:    %.1f%% of timesteps inside (%.1f%% below, %.1f%% above), time-average NEES %.2f (ideal 3)\n",
              100.0 * in_p / T, 100.0 * below_p / T, 100.0 * above_p / T, avg_p);
  std::printf("orientation: %.1f%% of timesteps inside (%.1f%% below, %.1f%% above), time-average NEES %.2f (ideal 3)\n",
              100.0 * in_th / T, 100.0 * below_th / T, 100.0 * above_th / T, avg_th);
  std::printf("MSCKF update per frame (clone + update + marginalise): wall mean %.3f ms, p99 %.3f ms; "
              "thread CPU mean %.3f ms, p99 %.3f ms (%zu frames)\n", mean_ms, p99_ms, mean_cpu, p99_cpu, times.size());
  return 0;
}

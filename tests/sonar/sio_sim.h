#pragma once
// Test-only Monte-Carlo of the SIO filter (IMU + sonar updater) on the simulated tank: each run
// draws its initial state and IMU biases from the prior, white IMU noise and bias random walks at
// the ImuNoise densities, sonar scans at 5 Hz with 1 cm range noise (no bearing noise). The filter
// is told that sensor noise (as the IMU's): a NEES tests the estimator's consistency given the
// true noise, not a mismatch between the configured and the simulated sensor. Everything else is
// the caller's configuration (min_sigma_m, the floor for unmodelled errors, included). With a
// `sensor` the scans come from that model instead (simulator_sonar(): the footprint, range-growing
// noise, grazing fade, dropouts and water-column echoes of `viso sim`), and the filter keeps the
// caller's sensor noise (features.range_sigma_m, bearing_sigma_rad), as a real run would. Returns
// the 6-dof pose NEES ([theta_W, p_IinW] of the IMU block) averaged over runs, per scan.
#include <cmath>
#include <random>
#include <vector>

#include "sonar_sim.h"
#include "viso/filter/filter.h"
#include "viso/sonar/sonar_updater.h"

namespace viso::sonar::testing {

// Per-scan NEES averaged over runs: 6-dof pose, and its orientation and position parts (3 dof).
struct SioNees {
  std::vector<double> pose, rot, pos;
  std::vector<Eigen::Vector3d> pos_axis;  // e_i^2 / C_ii of the position per world axis (1 dof each)
  std::vector<Eigen::Vector3d> pos_err2;  // e_i^2 of the position per world axis [m^2]
  std::vector<Eigen::Vector3d> pos_err;   // e_i of the position per world axis [m]: a bias the runs share
  std::vector<Eigen::Vector3d> rot_axis;  // e_i^2 / C_ii of the orientation per world axis (1 dof each)
  double chi2_sum = 0.0;  // r^T S^-1 r of the applied (QR-compressed) sonar updates, summed
  long rows = 0;          // and their rows: chi2_sum / rows is 1 for a consistent noise model
};

// scene: tank_scene(), or with planes_only its floor and walls alone: once the vehicle has turned
// (after about 17 s) only the floor and the y = 6 wall are in view and x is free (a corridor).
inline SioNees sio_nees(int runs, double T, const SonarUpdaterParams& params, int first_seed = 1000,
                        bool planes_only = false, const SonarModel* sensor = nullptr) {
  const Truth tr;
  Scene sc = tank_scene();
  if (planes_only) sc.cylinders.clear(), sc.spheres.clear();
  const Vec3 g_W(0, 0, -9.81);
  const ImuNoise noise;
  const double rate = 200.0;
  constexpr double kRangeSigma = 0.01;  // the simulated sonar's range noise [m]
  SioNees sum;  // per scan index
  for (int run = 0; run < runs; ++run) {
    std::mt19937 rng(first_seed + run);
    std::normal_distribution<double> nd(0.0, 1.0);
    auto g3 = [&](double s) -> Vec3 { return Vec3(nd(rng), nd(rng), nd(rng)) * s; };
    filter::FilterParams fp;
    fp.zupt.enabled = false;
    filter::Filter f(fp, noise);
    SonarUpdaterParams up = params.without_camera();
    up.estimate_extrinsic = false;  // T_ISo known here: the NEES is of the IMU pose alone
    if (!sensor) {
      up.features.range_sigma_m = kRangeSigma;
      up.features.bearing_sigma_rad = 0.0;
    }
    SonarUpdater upd(sim_T_ISo(), up);
    // Initial state drawn from its prior; biases drawn from theirs.
    Eigen::Matrix<double, 15, 1> sig;
    sig << Vec3::Constant(1e-3), Vec3::Constant(1e-3), Vec3::Constant(1e-2), Vec3::Constant(3e-3),
        Vec3::Constant(3e-2);
    Vec3 bg = g3(3e-3), ba = g3(3e-2);  // then random walks at the ImuNoise densities, as the filter models
    filter::ImuState x;
    x.R_WI = so3_exp(g3(1e-3)) * tr.T_WI(0).R;
    x.p_IinW = tr.T_WI(0).p + g3(1e-3);
    x.v_IinW = tr.v_W(0) + g3(1e-2);
    const Eigen::Matrix<double, 15, 15> P = sig.cwiseAbs2().asDiagonal();
    int scan = 0;
    for (int k = 0; k <= static_cast<int>(T * rate); ++k) {
      const double t = k / rate;
      const TimeNs t_ns = static_cast<TimeNs>(std::llround(t * 1e9));
      ImuSample s;
      s.t_ns = t_ns;
      if (k > 0) {
        bg += g3(noise.gyroscope_random_walk / std::sqrt(rate));
        ba += g3(noise.accelerometer_random_walk / std::sqrt(rate));
      }
      s.gyro_radps = tr.w_I() + bg + g3(noise.gyroscope_noise_density * std::sqrt(rate));
      s.accel_mps2 = tr.T_WI(t).R.transpose() * (tr.a_W(t) - g_W) + ba +
                     g3(noise.accelerometer_noise_density * std::sqrt(rate));
      f.feed_imu(s);
      if (k == 0) f.initialize(t_ns, x, P), upd.attach(f);
      if (k > 0 && k % 40 == 0) {
        SonarScan sn = sensor ? simulate_scan(sc, tr.T_WI(t) * sim_T_ISo(), &rng, *sensor)
                              : simulate_scan(sc, tr.T_WI(t) * sim_T_ISo(), &rng, kRangeSigma);
        sn.t_ns = t_ns;
        const filter::UpdateResult u = upd.process(f, sn);
        if (u.applied) sum.chi2_sum += u.chi2, sum.rows += u.rows;
        f.propagate_to(t_ns);
        const auto& st = f.state();
        Eigen::Matrix<double, 6, 1> e;
        e << so3_log(tr.T_WI(t).R * st.imu().value.R_WI.transpose()), tr.T_WI(t).p - st.imu().value.p_IinW;
        const Eigen::Matrix<double, 6, 6> C = st.covariance().topLeftCorner<6, 6>();
        if (static_cast<int>(sum.pose.size()) <= scan) {
          sum.pose.push_back(0.0);
          sum.rot.push_back(0.0);
          sum.pos.push_back(0.0);
          sum.pos_axis.push_back(Eigen::Vector3d::Zero());
          sum.pos_err2.push_back(Eigen::Vector3d::Zero());
          sum.pos_err.push_back(Eigen::Vector3d::Zero());
          sum.rot_axis.push_back(Eigen::Vector3d::Zero());
        }
        sum.rot_axis[scan] += e.head<3>().cwiseAbs2().cwiseQuotient(C.topLeftCorner<3, 3>().diagonal());
        sum.pos_err2[scan] += e.tail<3>().cwiseAbs2();
        sum.pos_err[scan] += e.tail<3>();
        sum.pos_axis[scan] += e.tail<3>().cwiseAbs2().cwiseQuotient(C.bottomRightCorner<3, 3>().diagonal());
        sum.pose[scan] += e.dot(C.ldlt().solve(e));
        sum.rot[scan] += e.head<3>().dot(C.topLeftCorner<3, 3>().ldlt().solve(e.head<3>()));
        sum.pos[scan] += e.tail<3>().dot(C.bottomRightCorner<3, 3>().ldlt().solve(e.tail<3>()));
        ++scan;
      }
    }
  }
  for (auto* v : {&sum.pose, &sum.rot, &sum.pos})
    for (double& x : *v) x /= runs;
  for (Eigen::Vector3d& x : sum.pos_axis) x /= runs;
  for (Eigen::Vector3d& x : sum.pos_err2) x /= runs;
  for (Eigen::Vector3d& x : sum.pos_err) x /= runs;
  for (Eigen::Vector3d& x : sum.rot_axis) x /= runs;
  return sum;
}

inline std::vector<double> sio_pose_nees(int runs, double T, const SonarUpdaterParams& params) {
  return sio_nees(runs, T, params).pose;
}

}  // namespace viso::sonar::testing

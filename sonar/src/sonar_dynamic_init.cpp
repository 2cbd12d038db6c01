#include "viso/sonar/sonar_dynamic_init.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "viso/core/text.h"
#include "viso/filter/gravity_alignment.h"
#include "viso/filter/imu_preintegration.h"

namespace viso::sonar {

SonarDynamicInitializer::SonarDynamicInitializer(const SonarDynamicInitParams& params,
                                                 const SonarOdometryParams& odometry, const Pose& T_ISo,
                                                 const ImuNoise& noise, double gravity_mps2)
    : params_(params), odometry_(odometry), T_ISo_(T_ISo), noise_(noise), gravity_(gravity_mps2) {}

void SonarDynamicInitializer::add_scan(const SonarScan& scan) {
  if (!params_.enabled) return;
  const std::optional<Pose> T = odometry_.process(scan);
  if (!T) {
    poses_.clear();
    return;
  }
  if (!poses_.empty() && scan.t_ns <= poses_.back().first) poses_.clear();
  poses_.emplace_back(scan.t_ns, *T);
  const TimeNs t_keep = scan.t_ns - sec_to_ns(params_.window_s);
  while (poses_.size() > 1 && poses_.front().first < t_keep) poses_.pop_front();
}

filter::MotionNote SonarDynamicInitializer::motion_over(double window_s) const {
  filter::MotionNote note;
  if (poses_.size() < 2) return note;
  const TimeNs t1 = poses_.back().first, t0 = t1 - sec_to_ns(window_s);
  double d_max = 0.0, r_max = 0.0;
  TimeNs t_from = t1;
  for (const auto& p : poses_) {
    if (p.first < t0) continue;
    const Pose D = p.second.inverse() * poses_.back().second;
    d_max = std::max(d_max, D.p.norm());
    r_max = std::max(r_max, so3_log(D.R).norm());
    t_from = std::min(t_from, p.first);
  }
  if (d_max <= params_.still_max_translation_m && r_max * 180.0 / M_PI <= params_.still_max_rotation_deg) return note;
  note.t_from_ns = t_from;
  note.t_to_ns = t1;
  note.reason = "the sonar odometry moved " + strprintf("%.3f m and turned %.2f deg", d_max, r_max * 180.0 / M_PI) +
                strprintf(" in %.2f s", ns_to_sec(t1 - t_from));
  return note;
}

filter::InitResult SonarDynamicInitializer::try_initialize(const filter::ImuBuffer& buffer) const {
  filter::InitResult res;
  std::vector<std::pair<TimeNs, Pose>> sc;
  if (!buffer.empty())
    for (const auto& p : poses_)
      if (p.first >= buffer.oldest_ns() && p.first <= buffer.newest_ns()) sc.push_back(p);
  if (static_cast<int>(sc.size()) < params_.min_scans ||
      ns_to_sec(sc.back().first - sc.front().first) < 0.9 * params_.window_s) {
    res.reason = "sonar dynamic: waiting for " + strprintf("%.1f s of registered scans", params_.window_s);
    return res;
  }
  const int K = static_cast<int>(sc.size());
  const Pose T_SoI = T_ISo_.inverse();
  std::vector<Mat3> R(K);
  std::vector<Vec3> p(K);
  for (int k = 0; k < K; ++k) {
    const Pose T_0I = sc[k].second * T_SoI;
    R[k] = T_0I.R, p[k] = T_0I.p;
  }
  std::vector<std::vector<ImuSample>> seg(K - 1);
  for (int k = 0; k + 1 < K; ++k)
    if (!buffer.between(sc[k].first, sc[k + 1].first, &seg[k])) {
      res.reason = "sonar dynamic: the IMU does not cover the scans";
      return res;
    }
  auto preintegrate = [&](const Vec3& b_g) {
    std::vector<filter::ImuPreintegration> pre;
    for (int k = 0; k + 1 < K; ++k) {
      pre.emplace_back(b_g, Vec3::Zero(), noise_);
      pre.back().integrate(seg[k]);
    }
    return pre;
  };
  // Gyro bias: J_R_bg db = Log(dR^T R_k^T R_k+1), least squares, relinearised once.
  Vec3 b_g = Vec3::Zero();
  Mat3 A = Mat3::Identity();
  double rot_rss = 0.0;
  std::vector<filter::ImuPreintegration> pre;
  for (int it = 0; it < 2; ++it) {
    pre = preintegrate(b_g);
    A.setZero();
    Vec3 b = Vec3::Zero();
    rot_rss = 0.0;
    for (int k = 0; k + 1 < K; ++k) {
      const Vec3 r = so3_log(pre[k].dR().transpose() * R[k].transpose() * R[k + 1]);
      A += pre[k].J_R_bg().transpose() * pre[k].J_R_bg();
      b += pre[k].J_R_bg().transpose() * r;
      rot_rss += r.squaredNorm();
    }
    const Vec3 step = A.ldlt().solve(b);
    if (!step.allFinite()) {
      res.reason = "sonar dynamic: the gyro bias fit failed";
      return res;
    }
    b_g += step;
  }
  pre = preintegrate(b_g);

  // Velocities and gravity (free, then with |g| fixed on the tangent of n).
  const Eigen::Index n_v = 3 * static_cast<Eigen::Index>(K), i_last = n_v - 3;
  auto solve = [&](bool fixed, const Vec3& n, const Eigen::Matrix<double, 3, 2>& Bt, Eigen::VectorXd* x,
                   Eigen::MatrixXd* N_out, double* chi2, int* rows) {
    const Eigen::Index nx = n_v + (fixed ? 2 : 3);
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(nx, nx);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nx);
    std::vector<std::pair<Eigen::MatrixXd, Vec3>> all;
    for (int k = 0; k + 1 < K; ++k) {
      const double dt = pre[k].dt_s(), sba = params_.sigma_accel_bias;
      const Eigen::Matrix<double, 9, 9>& C = pre[k].covariance();
      Eigen::MatrixXd Jp = Eigen::MatrixXd::Zero(3, nx), Jv = Eigen::MatrixXd::Zero(3, nx);
      const Eigen::Index ik = 3 * static_cast<Eigen::Index>(k);
      Jp.block<3, 3>(0, ik) = -dt * Mat3::Identity();
      Jv.block<3, 3>(0, ik) = -Mat3::Identity();
      Jv.block<3, 3>(0, ik + 3) = Mat3::Identity();
      Vec3 yp = R[k] * pre[k].dp() - (p[k + 1] - p[k]);
      Vec3 yv = R[k] * pre[k].dv();
      if (fixed) {
        Jp.block<3, 2>(0, n_v) = -0.5 * dt * dt * Bt;
        Jv.block<3, 2>(0, n_v) = -dt * Bt;
        yp += 0.5 * dt * dt * gravity_ * n;
        yv += dt * gravity_ * n;
      } else {
        Jp.block<3, 3>(0, n_v) = -0.5 * dt * dt * Mat3::Identity();
        Jv.block<3, 3>(0, n_v) = -dt * Mat3::Identity();
      }
      const double var_p = 2.0 * params_.sigma_position_m * params_.sigma_position_m +
                           C.block<3, 3>(6, 6).trace() / 3.0 + std::pow(0.5 * sba * dt * dt, 2);
      const double var_v = C.block<3, 3>(3, 3).trace() / 3.0 + std::pow(sba * dt, 2);
      for (const auto& [J, y, var] : {std::tuple<Eigen::MatrixXd, Vec3, double>{Jp, yp, var_p}, {Jv, yv, var_v}}) {
        N += J.transpose() * J / var;
        rhs += J.transpose() * y / var;
        all.push_back({J / std::sqrt(var), y / std::sqrt(var)});
      }
    }
    *x = N.ldlt().solve(rhs);
    *chi2 = 0.0;
    for (const auto& r : all) *chi2 += (r.first * *x - r.second).squaredNorm();
    *rows = 3 * static_cast<int>(all.size());
    *N_out = N;
  };
  Eigen::VectorXd x;
  Eigen::MatrixXd N;
  double chi2 = 0.0;
  int rows = 0;
  solve(false, Vec3::UnitZ(), Eigen::Matrix<double, 3, 2>::Zero(), &x, &N, &chi2, &rows);
  if (!x.allFinite()) {
    res.reason = "sonar dynamic: the alignment's least squares failed";
    return res;
  }
  const Vec3 g_free = x.tail<3>();
  const double g_err = std::abs(g_free.norm() - gravity_) / gravity_;
  if (!(g_err <= params_.max_gravity_error)) {
    res.reason = "sonar dynamic: gravity from the alignment " +
                 strprintf("%.2f m/s^2 (%.1f %% off %.2f)", g_free.norm(), 100.0 * g_err, gravity_);
    return res;
  }
  Vec3 n = g_free.normalized();
  Eigen::Matrix<double, 3, 2> Bt;
  for (int it = 0; it < 4; ++it) {
    Bt = filter::gravity_tangent_basis(n);
    solve(true, n, Bt, &x, &N, &chi2, &rows);
    if (!x.allFinite()) {
      res.reason = "sonar dynamic: the gravity refinement failed";
      return res;
    }
    if (it < 3) n = (gravity_ * n + Bt * x.tail<2>()).normalized();
  }
  const Vec3 g = gravity_ * n + Bt * x.tail<2>();
  const double chi2_dof = chi2 / std::max(1, rows - static_cast<int>(x.size()));
  const Eigen::MatrixXd Cov = N.inverse() * std::max(1.0, chi2_dof);
  const double sig_v = std::sqrt(Cov.block<3, 3>(i_last, i_last).trace() / 3.0);
  const double sig_tilt = std::sqrt(Cov.bottomRightCorner<2, 2>().trace() / 2.0) / gravity_;
  const double sig_bg = std::sqrt(A.inverse().trace() / 3.0 * rot_rss / std::max(1, 3 * (K - 1) - 3));

  filter::AlignedState a;
  a.R_0I = R[K - 1];
  a.p_IinF0 = p[K - 1];
  a.v_IinF0 = x.segment<3>(i_last);
  a.g_F0 = g;
  a.b_g = b_g;
  a.sigma_tilt_rad = sig_tilt, a.sigma_velocity_mps = sig_v, a.sigma_gyro_bias = sig_bg;
  res = filter::init_from_alignment(a, {params_.min_sigma_roll_pitch_rad, params_.min_sigma_velocity_mps,
                                        params_.min_sigma_gyro_bias, params_.sigma_accel_bias});
  res.t_ns = sc[K - 1].first;
  res.reason = "dynamic (sonar): sonar-inertial alignment of " +
               strprintf("%d scans over %.2f s", K, ns_to_sec(sc[K - 1].first - sc[0].first)) +
               strprintf(" (speed %.2f m/s, unconstrained gravity %.3f m/s^2, chi-square %.2f per dof)",
                         res.x.v_IinW.norm(), g_free.norm(), chi2_dof);
  return res;
}

}  // namespace viso::sonar

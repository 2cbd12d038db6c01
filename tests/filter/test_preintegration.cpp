// IMU preintegration (Forster et al. T-RO 2017): its relative motion against the filter's own
// propagation, its bias Jacobians against numerical differentiation, and its covariance against
// a Monte-Carlo of the white noise it models.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "viso/filter/imu_preintegration.h"
#include "viso/filter/imu_propagator.h"

using namespace viso;
using namespace viso::filter;

namespace {

// A smooth excitation over [0, T] at 200 Hz: rotating about all axes, accelerating.
std::vector<ImuSample> smooth_imu(double T, const Vec3& b_g, const Vec3& b_a) {
  std::vector<ImuSample> v;
  for (int k = 0; k * 0.005 <= T + 1e-9; ++k) {
    const double t = k * 0.005;
    ImuSample s;
    s.t_ns = sec_to_ns(10.0 + t);
    s.gyro_radps = Vec3(0.4 * std::sin(1.3 * t), -0.3 * std::cos(0.7 * t), 0.25 + 0.2 * std::sin(2.1 * t)) + b_g;
    s.accel_mps2 = Vec3(0.8 * std::cos(1.1 * t), 9.6 + 0.5 * std::sin(0.9 * t), -1.2 * std::sin(1.7 * t)) + b_a;
    v.push_back(s);
  }
  return v;
}

Eigen::Matrix<double, 9, 1> delta(const ImuPreintegration& a, const ImuPreintegration& b) {
  Eigen::Matrix<double, 9, 1> d;
  d << so3_log(a.dR().transpose() * b.dR()), b.dv() - a.dv(), b.dp() - a.dp();
  return d;
}

}  // namespace

TEST_CASE("preintegration: the relative motion the filter's propagation integrates", "[filter][preintegration]") {
  const Vec3 b_g(0.01, -0.02, 0.015), b_a(0.1, -0.05, 0.08);
  const auto imu = smooth_imu(1.0, b_g, b_a);
  ImuPreintegration pre(b_g, b_a, ImuNoise{});
  pre.integrate(imu);
  CHECK(pre.dt_s() == Approx(1.0).margin(1e-9));
  ImuState x;
  x.R_WI = so3_exp(Vec3(0.2, -0.1, 0.7));
  x.v_IinW = Vec3(0.3, -0.2, 0.1);
  x.p_IinW = Vec3(1, 2, 3);
  x.b_g = b_g;
  x.b_a = b_a;
  const Vec3 g_W(0, 0, -9.81);
  const ImuState y = integrate(x, imu, g_W);
  const double T = pre.dt_s();
  // The filter integrates by RK4 with interpolated samples, the preintegration by the step means:
  // they agree to the O(dt^2) of a smooth signal (a start-of-step rotation would be 1e-2 off).
  CHECK(so3_log(pre.dR().transpose() * x.R_WI.transpose() * y.R_WI).norm() < 1e-6);
  CHECK((pre.dv() - x.R_WI.transpose() * (y.v_IinW - x.v_IinW - g_W * T)).norm() < 5e-5);
  CHECK((pre.dp() - x.R_WI.transpose() * (y.p_IinW - x.p_IinW - x.v_IinW * T - 0.5 * g_W * T * T)).norm() < 5e-5);
}

TEST_CASE("preintegration: bias Jacobians against numerical differentiation", "[filter][preintegration]") {
  const Vec3 b_g(0.01, -0.02, 0.015), b_a(0.1, -0.05, 0.08);
  const auto imu = smooth_imu(0.8, Vec3::Zero(), Vec3::Zero());
  ImuPreintegration pre(b_g, b_a, ImuNoise{});
  pre.integrate(imu);
  const double eps = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = Vec3::Unit(k) * eps;
    ImuPreintegration pg(b_g + e, b_a, ImuNoise{}), pa(b_g, b_a + e, ImuNoise{});
    pg.integrate(imu);
    pa.integrate(imu);
    const Eigen::Matrix<double, 9, 1> dg = delta(pre, pg) / eps, da = delta(pre, pa) / eps;
    INFO("axis " << k);
    CHECK((dg.head<3>() - pre.J_R_bg().col(k)).norm() < 1e-5 * (1.0 + pre.J_R_bg().col(k).norm()));
    CHECK((dg.segment<3>(3) - pre.J_v_bg().col(k)).norm() < 1e-4 * (1.0 + pre.J_v_bg().col(k).norm()));
    CHECK((dg.tail<3>() - pre.J_p_bg().col(k)).norm() < 1e-4 * (1.0 + pre.J_p_bg().col(k).norm()));
    CHECK(da.head<3>().norm() < 1e-6);
    CHECK((da.segment<3>(3) - pre.J_v_ba().col(k)).norm() < 1e-5);
    CHECK((da.tail<3>() - pre.J_p_ba().col(k)).norm() < 1e-5);
  }
  // The first-order correction to a bias change of realistic size.
  const Vec3 dbg(0.003, -0.002, 0.004), dba(0.02, 0.03, -0.01);
  ImuPreintegration moved(b_g + dbg, b_a + dba, ImuNoise{});
  moved.integrate(imu);
  CHECK(so3_log(pre.dR_at(b_g + dbg).transpose() * moved.dR()).norm() < 1e-5);
  CHECK((pre.dv_at(b_g + dbg, b_a + dba) - moved.dv()).norm() < 1e-4);
  CHECK((pre.dp_at(b_g + dbg, b_a + dba) - moved.dp()).norm() < 1e-4);
}

TEST_CASE("preintegration: covariance against a Monte-Carlo of the white noise", "[filter][preintegration]") {
  ImuNoise noise;
  noise.gyroscope_noise_density = 2e-3;  // larger than EuRoC's, so that the errors dwarf rounding
  noise.accelerometer_noise_density = 2e-2;
  const auto clean = smooth_imu(0.5, Vec3::Zero(), Vec3::Zero());
  ImuPreintegration ref(Vec3::Zero(), Vec3::Zero(), noise);
  ref.integrate(clean);
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0, 1);
  const int runs = 1500;
  Eigen::Matrix<double, 9, 9> C = Eigen::Matrix<double, 9, 9>::Zero();
  for (int r = 0; r < runs; ++r) {
    // Piecewise-constant noise per step, integrated directly with the step means.
    ImuPreintegration pre(Vec3::Zero(), Vec3::Zero(), noise);
    std::vector<ImuSample> step(2);
    for (size_t k = 0; k + 1 < clean.size(); ++k) {
      const double dt = ns_to_sec(clean[k + 1].t_ns - clean[k].t_ns);
      const Vec3 ng = Vec3(N(rng), N(rng), N(rng)) * noise.gyroscope_noise_density / std::sqrt(dt);
      const Vec3 na = Vec3(N(rng), N(rng), N(rng)) * noise.accelerometer_noise_density / std::sqrt(dt);
      step[0] = clean[k];
      step[1] = clean[k + 1];
      for (auto& s : step) s.gyro_radps += ng, s.accel_mps2 += na;
      pre.integrate(step);
    }
    const Eigen::Matrix<double, 9, 1> e = delta(ref, pre);
    C += e * e.transpose();
  }
  C /= runs;
  // Each diagonal entry within 4 standard errors of a variance estimate from `runs` draws.
  const double tol = 4.0 * std::sqrt(2.0 / runs);
  for (int i = 0; i < 9; ++i) {
    INFO("entry " << i << ": monte-carlo " << C(i, i) << ", model " << ref.covariance()(i, i));
    CHECK(C(i, i) / ref.covariance()(i, i) == Approx(1.0).margin(tol));
  }
  // The cross terms that matter (dv-dtheta, dp-dv): correlation within 0.1.
  for (auto ij : {std::pair<int, int>{3, 1}, {6, 3}, {7, 4}, {8, 0}}) {
    const double rho_mc = C(ij.first, ij.second) / std::sqrt(C(ij.first, ij.first) * C(ij.second, ij.second));
    const auto& P = ref.covariance();
    const double rho = P(ij.first, ij.second) / std::sqrt(P(ij.first, ij.first) * P(ij.second, ij.second));
    INFO(ij.first << "," << ij.second << ": " << rho_mc << " vs " << rho);
    CHECK(rho_mc == Approx(rho).margin(0.1));
  }
}

#include "viso/filter/gravity_alignment.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace viso::filter {

Eigen::Matrix<double, 3, 2> gravity_tangent_basis(const Vec3& n) {
  Eigen::Matrix<double, 3, 2> B;
  const Vec3 a = std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  B.col(0) = n.cross(a).normalized();
  B.col(1) = n.cross(B.col(0));
  return B;
}

InitResult init_from_alignment(const AlignedState& s, const AlignedPriors& priors) {
  auto floored = [](double sigma, double floor) { return std::max(std::isfinite(sigma) ? sigma : 0.0, floor); };
  InitResult res;
  const Mat3 R_W0 = Quat::FromTwoVectors(s.g_F0.normalized(), -Vec3::UnitZ()).toRotationMatrix();
  res.x.R_WI = R_W0 * s.R_0I;
  res.x.v_IinW = R_W0 * s.v_IinF0;
  res.x.p_IinW = R_W0 * s.p_IinF0;
  res.x.b_g = s.b_g;
  res.x.b_a.setZero();
  const double s_rp = floored(s.sigma_tilt_rad, priors.min_sigma_roll_pitch_rad);
  Eigen::Matrix<double, 15, 1> sig;
  sig << s_rp, s_rp, 1e-4, Vec3::Constant(1e-4),
      Vec3::Constant(floored(s.sigma_velocity_mps, priors.min_sigma_velocity_mps)),
      Vec3::Constant(floored(s.sigma_gyro_bias, priors.min_sigma_gyro_bias)), Vec3::Constant(priors.sigma_accel_bias);
  res.P = sig.cwiseProduct(sig).asDiagonal();
  res.ok = true;
  return res;
}

}  // namespace viso::filter

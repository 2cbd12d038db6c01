#pragma once
// IMU preintegration on the manifold between two times (Forster, Carlone, Dellaert, Scaramuzza,
// "On-Manifold Preintegration for Real-Time Visual-Inertial Odometry", T-RO 2017).
//
// Between t_i and t_j, at the linearisation biases b_g, b_a, the relative motion measured by the
// IMU alone (Eq. 33):
//   dR = prod Exp((w_k - b_g) dt),  dv = sum dR_ik (a_k - b_a) dt,  dp = sum dv_ik dt + 1/2 dR_ik (a_k - b_a) dt^2
// so that for the states (R, v, p in W, g_W the gravity vector):
//   R_i^T R_j = dR,  R_i^T (v_j - v_i - g dt_ij) = dv,  R_i^T (p_j - p_i - v_i dt_ij - 1/2 g dt_ij^2) = dp.
// A bias change db moves them to first order (Eq. 44): dR Exp(J_R_bg db_g), dv + J_v_bg db_g + J_v_ba db_a,
// dp + J_p_bg db_g + J_p_ba db_a. The covariance of the [dtheta, dv, dp] errors comes from the
// white noise densities (Eq. 62-63, discrete variance density^2 / dt per step). Each step uses
// the mean of its two samples, as the filter's propagation does, and rotates its accel by the
// mid-step rotation (second order; Eq. 33's start-of-step rotation is first order).
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/geometry.h"
#include "viso/core/messages.h"

namespace viso::filter {

class ImuPreintegration {
 public:
  ImuPreintegration(const Vec3& b_g, const Vec3& b_a, const ImuNoise& noise) : b_g_(b_g), b_a_(b_a), noise_(noise) {}
  // Integrates consecutive samples (the first at t_i, the last at t_j; sorted, at least two).
  void integrate(const std::vector<ImuSample>& samples);

  double dt_s() const { return dt_s_; }
  const Mat3& dR() const { return dR_; }
  const Vec3& dv() const { return dv_; }
  const Vec3& dp() const { return dp_; }
  const Vec3& b_g() const { return b_g_; }
  const Vec3& b_a() const { return b_a_; }
  const Mat3& J_R_bg() const { return J_R_bg_; }
  const Mat3& J_v_bg() const { return J_v_bg_; }
  const Mat3& J_v_ba() const { return J_v_ba_; }
  const Mat3& J_p_bg() const { return J_p_bg_; }
  const Mat3& J_p_ba() const { return J_p_ba_; }
  // Covariance of [dtheta (right, on dR), dv, dp].
  const Eigen::Matrix<double, 9, 9>& covariance() const { return cov_; }

  // The preintegrated values at other biases, to first order (Eq. 44).
  Mat3 dR_at(const Vec3& b_g) const { return dR_ * so3_exp(J_R_bg_ * (b_g - b_g_)); }
  Vec3 dv_at(const Vec3& b_g, const Vec3& b_a) const { return dv_ + J_v_bg_ * (b_g - b_g_) + J_v_ba_ * (b_a - b_a_); }
  Vec3 dp_at(const Vec3& b_g, const Vec3& b_a) const { return dp_ + J_p_bg_ * (b_g - b_g_) + J_p_ba_ * (b_a - b_a_); }

 private:
  Vec3 b_g_, b_a_;
  ImuNoise noise_;
  double dt_s_ = 0.0;
  Mat3 dR_ = Mat3::Identity();
  Vec3 dv_ = Vec3::Zero(), dp_ = Vec3::Zero();
  Mat3 J_R_bg_ = Mat3::Zero(), J_v_bg_ = Mat3::Zero(), J_v_ba_ = Mat3::Zero(), J_p_bg_ = Mat3::Zero(),
       J_p_ba_ = Mat3::Zero();
  Eigen::Matrix<double, 9, 9> cov_ = Eigen::Matrix<double, 9, 9>::Zero();
};

}  // namespace viso::filter

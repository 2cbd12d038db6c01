#pragma once
// What the dynamic initialisers (vision/dynamic_initializer.h, sonar/sonar_dynamic_init.h) share
// once their alignment has solved gravity in their own first frame 0: the tangent plane on which
// |g| is held fixed while its direction is refined (VINS-Mono's RefineGravity), and the filter's
// initial state and covariance in the gravity-aligned world W (g along -z, the yaw of frame 0).
#include <Eigen/Core>

#include "viso/core/geometry.h"
#include "viso/filter/static_initializer.h"

namespace viso::filter {

// Two unit vectors orthogonal to the unit vector n and to each other: g = |g| n + B w.
Eigen::Matrix<double, 3, 2> gravity_tangent_basis(const Vec3& n);

// The newest state of an alignment, in frame 0, with the sigmas it found.
struct AlignedState {
  Mat3 R_0I = Mat3::Identity();
  Vec3 p_IinF0 = Vec3::Zero(), v_IinF0 = Vec3::Zero();
  Vec3 g_F0 = Vec3(0.0, 0.0, -9.81);  // gravity in frame 0 (only its direction is used)
  Vec3 b_g = Vec3::Zero();
  double sigma_tilt_rad = 0.0, sigma_velocity_mps = 0.0, sigma_gyro_bias = 0.0;  // NaN counts as 0
};

// The floors of the initial covariance, and the accel bias prior (b_a starts at 0).
struct AlignedPriors {
  double min_sigma_roll_pitch_rad = 0.0, min_sigma_velocity_mps = 0.0, min_sigma_gyro_bias = 0.0;
  double sigma_accel_bias = 0.05;
};

// The state rotated into W, b_a = 0, and a diagonal covariance: the sigmas floored, yaw and
// position 1e-4 (the reference is arbitrary); ok = true, reason and t_ns left to the caller.
InitResult init_from_alignment(const AlignedState& s, const AlignedPriors& priors);

}  // namespace viso::filter

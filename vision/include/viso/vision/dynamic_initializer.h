#pragma once
// Initialisation while moving: the visual-inertial alignment of a few seconds of stereo tracks and
// preintegrated IMU, in the linear form of OpenVINS's dynamic initialiser (Geneva et al., ICRA
// 2020 / OpenVINS "ov_init"), with the stereo rig's second camera as extra bearings.
//
// In the IMU frame I0 of the window's first frame, with the IMU preintegrated from it (rotation
// R_k, position alpha_k, velocity beta_k at frame k, imu_preintegration.h), the IMU position at
// frame k is p_k = v_0 t_k + 1/2 g t_k^2 + alpha_k, linear in the unknown initial velocity v_0
// and gravity g. A feature at p_f seen in camera c (T_IC) at frame k along the normalised bearing
// (x, y, 1) satisfies, with p^C = R_CI R_k^T (p_f - p_k) + p_CI,
//   p^C_x - x p^C_z = 0,   p^C_y - y p^C_z = 0,
// two rows linear in (p_f, v_0, g). Each feature's p_f is eliminated (Schur complement of its 3x3
// block), leaving a 6x6 system in (v_0, g); then |g| is fixed to the configured gravity and its
// direction refined on its tangent plane (VINS-Mono's RefineGravity). The scale comes from the IMU
// and the stereo baseline together; depth comes from the motion's parallax over the window, not
// from one frame's disparity.
//
// The rotations R_k depend on the gyro bias: a Gauss-Newton on b_g (numerical Jacobian of the
// whitened residuals, each evaluation one linear solve) minimises the bearing residuals over it.
// Accepted when the unconstrained |g| is within max_gravity_error of gravity and the residuals'
// RMS, in pixels, is below max_rms_px. The state at the newest frame: R_WI with g along -z (the
// yaw of I0), v, p, the fitted gyro bias, b_a = 0, and a covariance from the least squares
// (floored by the configured sigmas).
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/filter/imu_buffer.h"
#include "viso/filter/static_initializer.h"
#include "viso/vision/feature_track.h"
#include "viso/vision/msckf_updater.h"

namespace viso::vision {

struct DynamicInitParams {
  bool enabled = true;                      // initialise while moving when the static initialiser refuses
  double window_s = 2.0;                    // tracks and IMU aligned
  int min_frames = 10;                      // frames in the window
  int min_observations = 4;                 // bearings (left and right) a feature needs to be used
  int min_features = 25;                    // features used
  int max_features = 150;                   // the longest tracks
  int max_iterations = 5;                   // Gauss-Newton on the gyro bias
  double max_gravity_error = 0.05;          // relative error of the unconstrained |g| accepted
  double max_rms_px = 2.5;                  // RMS of the bearing residuals accepted, px
  double min_sigma_roll_pitch_rad = 0.005;  // floors of the initial covariance
  double min_sigma_velocity_mps = 0.02;
  double min_sigma_gyro_bias = 1e-3;
  double sigma_accel_bias = 0.05;  // prior of the unknown accel bias, m/s^2

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "initialise while moving (visual-inertial alignment) when no still window comes");
    v("window_s", window_s, "seconds of stereo tracks and IMU aligned");
    v("min_frames", min_frames, "frames the alignment needs in its window");
    v("min_observations", min_observations, "bearings (left and right images) a feature needs to be used");
    v("min_features", min_features, "features the alignment needs");
    v("max_features", max_features, "most features used (the longest tracks)");
    v("max_iterations", max_iterations, "Gauss-Newton iterations on the gyro bias");
    v("max_gravity_error", max_gravity_error, "largest relative error of the unconstrained |g| accepted");
    v("max_rms_px", max_rms_px, "largest RMS of the bearing residuals accepted, px");
    v("min_sigma_roll_pitch_rad", min_sigma_roll_pitch_rad, "floor of the initial roll/pitch sigma, rad");
    v("min_sigma_velocity_mps", min_sigma_velocity_mps, "floor of the initial velocity sigma, m/s");
    v("min_sigma_gyro_bias", min_sigma_gyro_bias, "floor of the initial gyro bias sigma, rad/s");
    v("sigma_accel_bias", sigma_accel_bias, "prior sigma of the accel bias, m/s^2");
  }
};

class DynamicInitializer {
 public:
  DynamicInitializer(const DynamicInitParams& params, const StereoRigModel& rig, const ImuNoise& noise,
                     double gravity_mps2);
  // Keeps the frame's bearings; frames older than window_s before it are forgotten.
  void add_frame(const FrameTracks& frame);
  int frames() const { return static_cast<int>(frames_.size()); }
  // The alignment over the window against the IMU in buffer; ok, or why not in reason.
  filter::InitResult try_initialize(const filter::ImuBuffer& buffer) const;

 private:
  DynamicInitParams params_;
  StereoRigModel rig_;
  ImuNoise noise_;
  double gravity_;
  std::deque<FrameTracks> frames_;
};

}  // namespace viso::vision

#pragma once
// Initialisation while moving without a camera (SIO): the scan-to-scan motion of the sonar
// odometry, aligned with the preintegrated IMU (the visual-inertial alignment of VINS-Mono, with
// the sonar's metric poses in place of an up-to-scale structure from motion).
//
// Over the last window_s of registered scans, the IMU poses R_k, p_k in the first scan's frame
// (T_So0_Sok T_SoI) and the IMU preintegrated between consecutive scans (imu_preintegration.h)
// give, per pair, rows linear in the velocities v_k and the gravity g:
//   R_k dp_k = p_{k+1} - p_k - v_k dt - 1/2 g dt^2,   R_k dv_k = v_{k+1} - v_k - g dt,
// weighted by the odometry's position noise and the IMU's densities (plus the accel bias prior).
// The gyro bias is the least-squares fit of the preintegrated rotations to the odometry's; |g|
// is then fixed and its direction refined on its tangent plane. Accepted when the unconstrained
// |g| is within max_gravity_error of gravity.
#include <deque>
#include <string>

#include "viso/core/calibration.h"
#include "viso/filter/imu_buffer.h"
#include "viso/filter/static_initializer.h"
#include "viso/sonar/sonar_odometry.h"

namespace viso::sonar {

struct SonarDynamicInitParams {
  bool enabled = true;              // SIO: initialise while moving when the static initialiser refuses
  double window_s = 3.0;            // registered scans aligned
  int min_scans = 8;                // in the window
  double sigma_position_m = 0.01;   // noise of an odometry position
  double max_gravity_error = 0.05;  // relative error of the unconstrained |g| accepted
  double min_sigma_roll_pitch_rad = 0.01;
  double min_sigma_velocity_mps = 0.03;
  double min_sigma_gyro_bias = 2e-3;
  double sigma_accel_bias = 0.05;  // m/s^2
  // The odometry's veto on the static initialiser's still windows (the camera's, in SIO): a
  // cruise at constant velocity passes any IMU test.
  double still_max_translation_m = 0.02;
  double still_max_rotation_deg = 0.5;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "sio: initialise while moving from the sonar odometry when no still window comes");
    v("window_s", window_s, "seconds of registered scans aligned");
    v("min_scans", min_scans, "registered scans the alignment needs");
    v("sigma_position_m", sigma_position_m, "noise of an odometry position (row weights), m");
    v("max_gravity_error", max_gravity_error, "largest relative error of the unconstrained |g| accepted");
    v("min_sigma_roll_pitch_rad", min_sigma_roll_pitch_rad, "floor of the initial roll/pitch sigma, rad");
    v("min_sigma_velocity_mps", min_sigma_velocity_mps, "floor of the initial velocity sigma, m/s");
    v("min_sigma_gyro_bias", min_sigma_gyro_bias, "floor of the initial gyro bias sigma, rad/s");
    v("sigma_accel_bias", sigma_accel_bias, "prior sigma of the accel bias, m/s^2");
    v("still_max_translation_m", still_max_translation_m,
      "the sonar odometry moved more than this over the static initialiser's window: not still, m");
    v("still_max_rotation_deg", still_max_rotation_deg, "or turned more than this, deg");
  }
};

class SonarDynamicInitializer {
 public:
  // T_ISo: the sonar extrinsic (known in SIO); noise: the IMU's densities.
  SonarDynamicInitializer(const SonarDynamicInitParams& params, const SonarOdometryParams& odometry, const Pose& T_ISo,
                          const ImuNoise& noise, double gravity_mps2);
  // Registers the scan; an unregistered scan restarts the window (the odometry goes on).
  void add_scan(const SonarScan& scan);
  int scans() const { return static_cast<int>(poses_.size()); }
  // The odometry's motion over the last window_s (registered scans only): the note to the static
  // initialiser when it exceeds the still limits, else an empty note.
  filter::MotionNote motion_over(double window_s) const;
  filter::InitResult try_initialize(const filter::ImuBuffer& buffer) const;

 private:
  SonarDynamicInitParams params_;
  SonarOdometry odometry_;
  Pose T_ISo_;
  ImuNoise noise_;
  double gravity_;
  std::deque<std::pair<TimeNs, Pose>> poses_;  // T_So0_Sok of the registered scans in the window
};

}  // namespace viso::sonar

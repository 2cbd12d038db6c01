#pragma once
// Every tunable of the filter, with its default written once (config.h visit pattern).
#include <string>

namespace viso::filter {

struct InitParams {
  double window_s = 1.0;          // still window length
  double max_accel_std = 0.05;    // m/s^2, per axis, over the low-passed window
  double max_gyro_std = 0.01;     // rad/s, per axis, over the low-passed window
  double max_gyro_mean = 0.1;     // rad/s: a constant rotation is not "still"
  double lowpass_hz = 5.0;        // stillness judged below this frequency (0: on the raw samples)
  double noise_margin = 2.0;      // a limit is at least this many low-passed noise stds
  double fallback_after_s = 5.0;  // 0 = never; else init while moving after this long
  double sigma_roll_pitch_rad = 0.01;
  double sigma_yaw_rad = 1e-4;     // yaw is arbitrary: small prior, it is the reference
  double sigma_position_m = 1e-4;  // the origin is arbitrary
  double sigma_velocity_mps = 0.01;
  double sigma_gyro_bias = 2e-3;   // rad/s
  double sigma_accel_bias = 0.05;  // m/s^2
  double fallback_sigma_roll_pitch_rad = 0.05;
  double fallback_sigma_velocity_mps = 0.3;
  double fallback_sigma_gyro_bias = 0.02;

  template <class V>
  void visit(V& v) {
    v("window_s", window_s, "length of the still window, s");
    v("max_accel_std", max_accel_std, "still if the low-passed accel std per axis is below, m/s^2");
    v("max_gyro_std", max_gyro_std, "still if the low-passed gyro std per axis is below, rad/s");
    v("max_gyro_mean", max_gyro_mean, "still if |mean gyro| below, rad/s");
    v("lowpass_hz", lowpass_hz,
      "stillness is judged on the IMU low-passed below this, Hz: vibration above it is averaged out (0: raw)");
    v("noise_margin", noise_margin,
      "the still limits are at least this many times the std of the IMU's white noise after the low-pass");
    v("fallback_after_s", fallback_after_s, "initialise while moving after this long (0: never)");
    v("sigma_roll_pitch_rad", sigma_roll_pitch_rad, "prior sigma of roll/pitch");
    v("sigma_yaw_rad", sigma_yaw_rad, "prior sigma of yaw");
    v("sigma_position_m", sigma_position_m, "prior sigma of position");
    v("sigma_velocity_mps", sigma_velocity_mps, "prior sigma of velocity");
    v("sigma_gyro_bias", sigma_gyro_bias, "prior sigma of gyro bias, rad/s");
    v("sigma_accel_bias", sigma_accel_bias, "prior sigma of accel bias, m/s^2");
    v("fallback_sigma_roll_pitch_rad", fallback_sigma_roll_pitch_rad, "fallback prior sigma roll/pitch");
    v("fallback_sigma_velocity_mps", fallback_sigma_velocity_mps, "fallback prior sigma velocity");
    v("fallback_sigma_gyro_bias", fallback_sigma_gyro_bias, "fallback prior sigma gyro bias");
  }
};

struct ZuptParams {
  bool enabled = true;          // zero-velocity update while the IMU window is still
  double window_s = 0.2;        // detection window
  double max_accel_std = 0.03;  // m/s^2
  double max_gyro_std = 0.005;  // rad/s
  double sigma_velocity_mps = 0.005;
  double rate_hz = 10.0;  // at most this many updates per second
  double chi2_probability = 0.95;
  double delay_s = 0.05;  // applied this long behind the newest IMU sample, so camera
                          // clones (t_cam + t_d, t_d > -delay) are never in the past
  // On a vibrating vehicle (the raw std well above the white noise) the raw test never passes;
  // then the camera decides (its features still over this window), the low-passed IMU below the
  // vibration limits guards against a camera fooled into stillness, and the measurement's sigma
  // grows by the vibration's own velocity (window 0: no ZUPT while vibrating).
  double vibration_window_s = 0.5;
  double vibration_max_accel_std = 0.2;  // m/s^2, low-passed, per axis
  double vibration_max_gyro_std = 0.02;  // rad/s, low-passed, per axis

  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "apply zero-velocity updates when still");
    v("window_s", window_s, "detection window, s");
    v("max_accel_std", max_accel_std, "still if accel std per axis below, m/s^2");
    v("max_gyro_std", max_gyro_std, "still if gyro std per axis below, rad/s");
    v("sigma_velocity_mps", sigma_velocity_mps, "measurement sigma of v = 0");
    v("rate_hz", rate_hz, "maximum update rate, Hz");
    v("chi2_probability", chi2_probability, "gate probability");
    v("delay_s", delay_s, "update time behind the newest IMU sample, s");
    v("vibration_window_s", vibration_window_s,
      "window of the low-passed test that, with the camera seeing its features still, allows ZUPTs while the "
      "IMU vibrates, s (0: none)");
    v("vibration_max_accel_std", vibration_max_accel_std,
      "while vibrating: still if the low-passed accel std per axis is below, m/s^2");
    v("vibration_max_gyro_std", vibration_max_gyro_std,
      "while vibrating: still if the low-passed gyro std per axis is below, rad/s");
  }
};

struct FilterParams {
  double gravity_mps2 = 9.81;
  bool use_fej = true;              // first-estimate Jacobians
  bool joseph_update = false;       // full Joseph form (slower) instead of P - K S K^T
  double max_extrapolate_s = 0.02;  // hold the last IMU sample this long past the buffer
  double imu_buffer_s = 5.0;        // IMU history kept
  // The IMU noise densities come from imu0's sensor.yaml (ImuNoise); these scale them.
  double imu_noise_scale = 1.0;
  double imu_bias_walk_scale = 1.0;
  InitParams init;
  ZuptParams zupt;

  template <class V>
  void visit(V& v) {
    v("gravity_mps2", gravity_mps2, "gravity magnitude, m/s^2");
    v("use_fej", use_fej, "first-estimate Jacobians (observability-consistent)");
    v("joseph_update", joseph_update, "full Joseph covariance update");
    v("max_extrapolate_s", max_extrapolate_s, "hold the newest IMU sample up to this long, s");
    v("imu_buffer_s", imu_buffer_s, "IMU history kept, s");
    v("imu_noise_scale", imu_noise_scale, "scale of the white noise densities");
    v("imu_bias_walk_scale", imu_bias_walk_scale, "scale of the bias random walks");
    v.section("init", init, "static initialisation");
    v.section("zupt", zupt, "zero-velocity updates");
  }
};

}  // namespace viso::filter

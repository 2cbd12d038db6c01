#pragma once
// Static initialisation from the IMU alone.
//
// While the vehicle stands still over a window of window_s, the mean specific force gives
// gravity: R_WI is the smallest rotation that maps the mean accel direction to +z (yaw 0; yaw is
// unobservable anyway), b_g is the mean gyro, b_a = 0, v = 0, p = 0. It initialises as soon as one
// still window is seen, i.e. DURING the still period, so a sequence that never moves still yields
// poses.
//
// "Still" is decided on the signals low-passed below lowpass_hz: vibration (rotors, thrusters, a
// pump: tens of Hz, zero mean) is averaged out, motion (below a few Hz) is not. The accel and
// gyro std per axis of the low-passed window must stay below max_accel_std / max_gyro_std, or
// below noise_margin times the std the IMU's own white noise (sensor.yaml's densities) has after
// the low-pass, whichever is larger, and the mean rotation below max_gyro_mean.
//
// While it moves, try() refuses with a reason ("moving: accel std 0.31 m/s^2 > 0.05"); it also
// refuses a window in which another sensor saw motion (MotionNote: the camera's features moved).
// Fallback (on by default after 5 s; 0 turns it off): if fallback_after_s > 0 and no still window
// was found within that time after the first sample, it initialises from the last window anyway
// (gravity from the mean accel, which is biased by the motion's mean acceleration, b_g = 0, v = 0, and the
// larger fallback prior sigmas), and says so in the result's reason.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/filter/filter_params.h"
#include "viso/filter/imu_buffer.h"
#include "viso/filter/state_block.h"

namespace viso::filter {

struct InitResult {
  bool ok = false;
  bool fallback = false;
  std::string reason;  // why not (when !ok) or how (fallback)
  ImuState x;
  TimeNs t_ns = 0;  // time of x (the last sample of the window)
  Eigen::Matrix<double, 15, 15> P = Eigen::Matrix<double, 15, 15>::Identity();
};

// Motion another sensor saw over [t_from_ns, t_to_ns] (the camera's features,
// vision::ImageMotionMeter): a still window that overlaps it is refused, with the reason.
struct MotionNote {
  TimeNs t_from_ns = 0, t_to_ns = -1;  // empty interval: no note
  std::string reason;                  // "the camera's features moved 6.2 px (median) in 1.00 s"
};

// The per-axis std of accel and gyro over a window after two box averages of `box` samples in
// cascade; noise_gain: the std the filter leaves of unit white noise (sqrt of its squared taps).
struct LowPassStats {
  Vec3 accel = Vec3::Zero(), gyro = Vec3::Zero();
  double noise_gain = 1.0;
};
LowPassStats lowpass_std(const std::vector<const ImuSample*>& window, int box);
// The box length, in samples, of a low-pass below lowpass_hz at rate_hz (1 when lowpass_hz <= 0).
inline int lowpass_box(double rate_hz, double lowpass_hz) {
  return lowpass_hz > 0.0 ? std::max(1, static_cast<int>(std::lround(rate_hz / (2.0 * lowpass_hz)))) : 1;
}

class StaticInitializer {
 public:
  // noise: the IMU's white noise densities as the sensor delivers them (not the filter's scaled
  // model): a refusal says when the noise alone exceeds a limit.
  StaticInitializer(const InitParams& params, const ImuNoise& noise) : params_(params), noise_(noise) {}
  // Inspects the newest window_s of the buffer; first_sample_ns (the stream's first IMU stamp)
  // measures how long it has waited, for the fallback; note: the latest motion another sensor saw.
  InitResult try_initialize(const ImuBuffer& buffer, TimeNs first_sample_ns, const MotionNote& note = {}) const;

 private:
  InitParams params_;
  ImuNoise noise_;
};

}  // namespace viso::filter

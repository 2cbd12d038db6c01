#pragma once
// The DVL's part in starting the filter: it tells motion from stillness (its mean velocity over
// the window against its noise, a veto on the static initialiser's window, as the camera's is), and it starts the
// filter while moving. Between two pings a and b the IMU's preintegration (imu_preintegration.h)
// gives R_a^T (v_b - v_a - g dt) = dv and R_a^T R_b = dR; the DVL gives the body velocities
// u = R_ID v_D - w x p_DinI at both, so in the body frame at a
//     g_a = (dR u_b - u_a - dv) / dt,
// and the attitude that turns g_a to the world's -z is the start's tilt (its yaw is free, as in
// every start). The velocity at b is R_WI(b) u_b. Accuracy: the velocities' noise over dt, about
// 0.01 m/s over 1 s, is 1 mrad of tilt; the accelerometer's bias, b_a / g.
#include <deque>
#include <string>

#include "viso/core/calibration.h"
#include "viso/core/messages.h"
#include "viso/filter/filter_params.h"
#include "viso/filter/imu_buffer.h"
#include "viso/filter/static_initializer.h"

namespace viso::filter {

struct DvlInitParams {
  double window_s = 1.0;           // pings a and b this far apart (at least half of it)
  double still_speed_mps = 0.025;  // moving: the window's mean speed over this and 4 of its sigma
  double sigma_velocity_mps = 0.02;
  double sigma_roll_pitch_rad = 0.01;
  double max_gravity_error_mps2 = 0.5;  // |g_a| this far from g: the DVL and the IMU disagree
};

class DvlInitializer {
 public:
  DvlInitializer(const DvlInitParams& p, const InitParams& init, const SensorInfo& dvl0, const Pose& T_BI,
                 double gravity_mps2);
  void add(const DvlSample& ping);  // valid pings only are kept
  // Motion over the last window_s of pings (empty when they are all still).
  MotionNote motion_over(double window_s) const;
  // The start at the newest ping, from it and the one window_s before it (the IMU may end up to
  // max_extrapolate_ns before the newest ping).
  InitResult try_initialize(const ImuBuffer& buffer, TimeNs max_extrapolate_ns) const;

 private:
  DvlInitParams p_;
  InitParams init_;
  Pose T_ID_;
  TimeNs offset_ns_ = 0;
  double beam_sigma_ = 0.01;
  double g_;
  std::deque<DvlSample> pings_;
};

}  // namespace viso::filter

#include "viso/filter/dvl_initializer.h"

#include <Eigen/Geometry>
#include <cmath>

#include "viso/core/text.h"
#include "viso/filter/imu_preintegration.h"

namespace viso::filter {

DvlInitializer::DvlInitializer(const DvlInitParams& p, const InitParams& init, const SensorInfo& dvl0, const Pose& T_BI,
                               double gravity_mps2)
    : p_(p),
      init_(init),
      T_ID_(T_BI.inverse() * dvl0.T_BS),
      offset_ns_(dvl0.time_offset_ns),
      beam_sigma_(dvl0.dvl ? dvl0.dvl->beam_sigma_m_s : 0.01),
      g_(gravity_mps2) {}

void DvlInitializer::add(const DvlSample& ping) {
  if (!ping.valid || !ping.v_D_mps.allFinite()) return;
  DvlSample d = ping;
  d.t_ns += offset_ns_;  // on the IMU's clock
  if (!pings_.empty() && d.t_ns <= pings_.back().t_ns) pings_.clear();
  pings_.push_back(d);
  while (pings_.size() > 2 && pings_.front().t_ns < d.t_ns - static_cast<TimeNs>(3.0 * p_.window_s * 1e9))
    pings_.pop_front();
}

MotionNote DvlInitializer::motion_over(double window_s) const {
  // Moving: the pings' mean velocity over the window is over still_speed_mps and over 4 of its own
  // sigma (one ping's noise, about 2 cm/s across at 1 cm/s per beam, would veto every other still
  // window).
  MotionNote note;
  if (pings_.empty()) return note;
  const TimeNs t_from = pings_.back().t_ns - static_cast<TimeNs>(window_s * 1e9);
  Vec3 sum = Vec3::Zero();
  double sigma = beam_sigma_;
  int n = 0;
  for (const DvlSample& d : pings_) {
    if (d.t_ns < t_from) continue;
    sum += d.v_D_mps;
    sigma = std::max(sigma, d.fom_mps);
    ++n;
  }
  if (n == 0) return note;
  const double speed = (sum / n).norm();
  if (speed > p_.still_speed_mps && speed > 4.0 * sigma / std::sqrt(static_cast<double>(n))) {
    note.t_from_ns = t_from;
    note.t_to_ns = pings_.back().t_ns;
    note.reason = strprintf("the DVL measured %.3f m/s (mean of %d pings)", speed, n);
  }
  return note;
}

InitResult DvlInitializer::try_initialize(const ImuBuffer& buffer, TimeNs max_extrapolate_ns) const {
  InitResult res;
  if (pings_.size() < 2) {
    res.reason = "DVL start: fewer than two pings with bottom lock";
    return res;
  }
  const DvlSample& b = pings_.back();
  const DvlSample* a = nullptr;
  for (const DvlSample& d : pings_)
    if (d.t_ns <= b.t_ns - static_cast<TimeNs>(p_.window_s * 1e9)) a = &d;
  if (!a) {
    res.reason = "DVL start: pings over less than " + strprintf("%.1f s", p_.window_s);
    return res;
  }
  std::vector<ImuSample> seg;
  ImuSample s_a, s_b;
  if (!buffer.between(a->t_ns, b.t_ns, &seg, max_extrapolate_ns) || !buffer.interpolate(a->t_ns, &s_a) ||
      !buffer.interpolate(b.t_ns, &s_b, max_extrapolate_ns)) {
    res.reason = "DVL start: the IMU does not cover the pings";
    return res;
  }
  ImuPreintegration pre(Vec3::Zero(), Vec3::Zero(), ImuNoise{});
  pre.integrate(seg);
  // The IMU's velocity in its own frame at each ping: the DVL's, less the lever arm's turn.
  const auto body_velocity = [&](const DvlSample& d, const ImuSample& s) {
    return Vec3(T_ID_.R * d.v_D_mps - s.gyro_radps.cross(T_ID_.p));
  };
  const Vec3 u_a = body_velocity(*a, s_a), u_b = body_velocity(b, s_b);
  const double dt = pre.dt_s();
  const Vec3 g_a = (pre.dR() * u_b - u_a - pre.dv()) / dt;
  if (std::abs(g_a.norm() - g_) > p_.max_gravity_error_mps2) {
    res.reason = strprintf("DVL start: gravity from the DVL and the IMU is %.2f m/s^2, not %.2f", g_a.norm(), g_);
    return res;
  }
  const Mat3 R_WIa = Quat::FromTwoVectors(g_a.normalized(), -Vec3::UnitZ()).toRotationMatrix();
  res.x.R_WI = R_WIa * pre.dR();
  res.x.v_IinW = res.x.R_WI * u_b;
  res.x.p_IinW.setZero();
  res.x.b_g.setZero();
  res.x.b_a.setZero();
  Eigen::Matrix<double, 15, 1> sig;
  sig << p_.sigma_roll_pitch_rad, p_.sigma_roll_pitch_rad, init_.sigma_yaw_rad, Vec3::Constant(init_.sigma_position_m),
      Vec3::Constant(std::max(p_.sigma_velocity_mps, 2.0 * b.fom_mps)), Vec3::Constant(init_.fallback_sigma_gyro_bias),
      Vec3::Constant(init_.sigma_accel_bias);
  res.P = sig.cwiseProduct(sig).asDiagonal();
  res.t_ns = b.t_ns;
  res.ok = true;
  res.reason = strprintf("DVL start: moving at %.2f m/s, gravity from %.2f s of DVL and IMU", u_b.norm(), dt);
  return res;
}

}  // namespace viso::filter

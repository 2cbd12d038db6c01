#include "viso/filter/static_initializer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "viso/core/text.h"

namespace viso::filter {

LowPassStats lowpass_std(const std::vector<const ImuSample*>& win, int box) {
  // Two box averages of `box` samples in cascade (a triangle of 2 box - 1 taps): its side lobes
  // are the square of one box's, -27 dB, so a 20 Hz vibration is attenuated 100-fold by a 5 Hz
  // low-pass while motion below 2 Hz passes unchanged.
  LowPassStats out;
  const int n = static_cast<int>(win.size());
  const int m = n - 2 * (box - 1);
  if (m < 2) return out;
  std::vector<Vec3> a1(n - box + 1), g1(n - box + 1);
  Vec3 sa = Vec3::Zero(), sg = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    sa += win[i]->accel_mps2;
    sg += win[i]->gyro_radps;
    if (i >= box) sa -= win[i - box]->accel_mps2, sg -= win[i - box]->gyro_radps;
    if (i >= box - 1) a1[i - box + 1] = sa / box, g1[i - box + 1] = sg / box;
  }
  Vec3 ma = Vec3::Zero(), mg = Vec3::Zero(), qa = Vec3::Zero(), qg = Vec3::Zero();
  sa.setZero(), sg.setZero();
  for (int i = 0; i < static_cast<int>(a1.size()); ++i) {
    sa += a1[i];
    sg += g1[i];
    if (i >= box) sa -= a1[i - box], sg -= g1[i - box];
    if (i < box - 1) continue;
    const Vec3 a2 = sa / box, g2 = sg / box;
    ma += a2, mg += g2;
    qa += a2.cwiseProduct(a2), qg += g2.cwiseProduct(g2);
  }
  ma /= m, mg /= m;
  out.accel = (qa / m - ma.cwiseProduct(ma)).cwiseMax(0.0).cwiseSqrt();
  out.gyro = (qg / m - mg.cwiseProduct(mg)).cwiseMax(0.0).cwiseSqrt();
  // White noise of unit std through the triangle: the square root of the sum of its squared taps.
  double h2 = 0.0;
  for (int k = 1 - box; k <= box - 1; ++k) {
    const double h = static_cast<double>(box - std::abs(k)) / (static_cast<double>(box) * box);
    h2 += h * h;
  }
  out.noise_gain = std::sqrt(h2);
  return out;
}

InitResult StaticInitializer::try_initialize(const ImuBuffer& buffer, TimeNs first_sample_ns,
                                             const MotionNote& note) const {
  InitResult res;
  if (buffer.size() < 10) {
    res.reason = "waiting for IMU data";
    return res;
  }
  const TimeNs t1 = buffer.newest_ns();
  const TimeNs t0 = t1 - static_cast<TimeNs>(params_.window_s * 1e9);
  if (buffer.oldest_ns() > t0) {
    res.reason = "waiting for a full still window";
    return res;
  }
  std::vector<const ImuSample*> win;
  for (const ImuSample& s : buffer.samples())
    if (s.t_ns >= t0) win.push_back(&s);
  const int n = static_cast<int>(win.size());
  Vec3 sa = Vec3::Zero(), sg = Vec3::Zero(), sa2 = Vec3::Zero();
  for (const ImuSample* s : win) {
    sa += s->accel_mps2;
    sg += s->gyro_radps;
    sa2 += s->accel_mps2.cwiseProduct(s->accel_mps2);
  }
  const Vec3 a_mean = sa / n, g_mean = sg / n;
  const Vec3 a_std_raw = (sa2 / n - a_mean.cwiseProduct(a_mean)).cwiseMax(0.0).cwiseSqrt();
  // Stillness is judged on the low-passed signals (docs/tuning.md, "filter"): vibration of
  // rotors, thrusters or a pump is high-frequency with a zero mean, motion is low-frequency.
  const double rate_hz = (n - 1) / params_.window_s;
  const int box = lowpass_box(rate_hz, params_.lowpass_hz);
  if (n < 4 * box) {
    res.reason = "waiting for a full still window";
    return res;
  }
  const LowPassStats lp = lowpass_std(win, box);
  // A limit never falls below what the IMU's own white noise gives after the low-pass
  // (noise_margin times its std), and never widens beyond it: slow smooth motion passes any IMU
  // test, and a vehicle taken as still while it moves starts with a wrong velocity.
  const double sa_lp = noise_.accelerometer_noise_density * std::sqrt(rate_hz) * lp.noise_gain;
  const double sg_lp = noise_.gyroscope_noise_density * std::sqrt(rate_hz) * lp.noise_gain;
  const double lim_a = std::max(params_.max_accel_std, params_.noise_margin * sa_lp);
  const double lim_g = std::max(params_.max_gyro_std, params_.noise_margin * sg_lp);
  const std::string band = params_.lowpass_hz > 0.0 ? strprintf(" (below %.0f Hz)", params_.lowpass_hz) : "";
  std::string moving;
  if (lp.accel.maxCoeff() > lim_a)
    moving = strprintf("moving: accel std %.3f m/s^2 > %.3f", lp.accel.maxCoeff(), lim_a) + band;
  else if (lp.gyro.maxCoeff() > lim_g)
    moving = strprintf("moving: gyro std %.4f rad/s > %.4f", lp.gyro.maxCoeff(), lim_g) + band;
  else if (g_mean.norm() > params_.max_gyro_mean)
    moving = strprintf("moving: mean rotation %.3f rad/s > %.3f", g_mean.norm(), params_.max_gyro_mean);
  else if (a_mean.norm() < 5.0 || a_mean.norm() > 15.0)
    moving = strprintf("accel norm %.2f m/s^2 is not gravity (limit %.0f..15)", a_mean.norm(), 5.0);
  else if (note.t_to_ns > t0 && note.t_from_ns < t1)
    moving = "moving: " + note.reason;
  const double waited_s = ns_to_sec(t1 - first_sample_ns);
  const bool fallback =
      !moving.empty() && params_.fallback_after_s > 0.0 && waited_s >= params_.fallback_after_s && a_mean.norm() > 1.0;
  if (!moving.empty() && !fallback) {
    res.reason = moving;
    return res;
  }
  // Gravity alignment: a_m = R_WI^T (0, 0, g) when still, so R_WI maps a_m's direction to +z.
  const Vec3 a_dir = a_mean.normalized();
  res.x.R_WI = Quat::FromTwoVectors(a_dir, Vec3::UnitZ()).toRotationMatrix();
  res.x.p_IinW.setZero();
  res.x.v_IinW.setZero();
  Eigen::Matrix<double, 15, 1> sig;
  if (!fallback) {
    res.x.b_g = g_mean;
    res.x.b_a.setZero();
    sig << params_.sigma_roll_pitch_rad, params_.sigma_roll_pitch_rad, params_.sigma_yaw_rad,
        Vec3::Constant(params_.sigma_position_m), Vec3::Constant(params_.sigma_velocity_mps),
        Vec3::Constant(params_.sigma_gyro_bias), Vec3::Constant(params_.sigma_accel_bias);
    res.reason = "still for " + strprintf("%.2f s (accel std %.4f m/s^2", params_.window_s, lp.accel.maxCoeff()) +
                 (params_.lowpass_hz > 0.0
                      ? strprintf(" below %.0f Hz, %.3f m/s^2 in all)", params_.lowpass_hz, a_std_raw.maxCoeff())
                      : std::string(")"));
  } else {
    res.x.b_g.setZero();
    res.x.b_a.setZero();
    res.fallback = true;
    sig << params_.fallback_sigma_roll_pitch_rad, params_.fallback_sigma_roll_pitch_rad, params_.sigma_yaw_rad,
        Vec3::Constant(params_.sigma_position_m), Vec3::Constant(params_.fallback_sigma_velocity_mps),
        Vec3::Constant(params_.fallback_sigma_gyro_bias), Vec3::Constant(params_.sigma_accel_bias);
    res.reason = strprintf("fallback: not still after %.1f s (limit %.1f s), initialised while moving", waited_s,
                           params_.fallback_after_s) +
                 " (" + moving + ")";
  }
  res.P = sig.cwiseProduct(sig).asDiagonal();
  res.t_ns = t1;
  res.ok = true;
  return res;
}

}  // namespace viso::filter

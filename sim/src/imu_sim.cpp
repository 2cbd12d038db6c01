#include "viso/sim/imu_sim.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace viso::sim {

namespace {

bool vibrates(const ImuParams& p) {
  for (int k = 0; k < 3; ++k)
    if (p.vibration_accel_mps2[k] != 0.0 || p.vibration_gyro_radps[k] != 0.0) return true;
  return false;
}

void check_vibration(const ImuParams& p) {
  if (p.vibration_accel_mps2.size() != 3 || p.vibration_gyro_radps.size() != 3)
    throw std::invalid_argument("imu.vibration_accel_mps2 / vibration_gyro_radps: expected 3 values");
  if (vibrates(p) && !(p.vibration_hz > 0.0)) throw std::invalid_argument("imu.vibration_hz must be positive");
}

}  // namespace

void imu_vibration(const ImuParams& p, double t_s, Vec3* accel_mps2, Vec3* gyro_radps) {
  accel_mps2->setZero();
  gyro_radps->setZero();
  for (int k = 0; k < 3; ++k) {
    const double w = 2.0 * M_PI * p.vibration_hz * (1.0 + 0.08 * (k - 1)), ph = 1.3 * k;
    (*accel_mps2)[k] = p.vibration_accel_mps2[k] * std::sin(w * t_s + ph);
    (*gyro_radps)[k] = p.vibration_gyro_radps[k] * std::sin(w * t_s + ph + 0.7);
  }
}

ImuSimulator::ImuSimulator(const Trajectory& traj, const ImuParams& p, TimeNs start_ns, std::uint64_t seed)
    : traj_(traj), p_(p), start_ns_(start_ns), rng_(seed * 0x9e3779b97f4a7c15ULL + 0x1111) {
  if (p.rate_hz <= 0) throw std::invalid_argument("imu.rate_hz must be positive");
  if (p.gyro_bias_init.size() != 3 || p.accel_bias_init.size() != 3)
    throw std::invalid_argument("imu.gyro_bias_init / accel_bias_init: expected 3 values");
  check_vibration(p);
  const double dt = 1.0 / p.rate_hz;
  sg_ = p.gyro_noise_density * std::sqrt(p.rate_hz), sa_ = p.accel_noise_density * std::sqrt(p.rate_hz);
  sbg_ = p.gyro_random_walk * std::sqrt(dt), sba_ = p.accel_random_walk * std::sqrt(dt);
  bg_ = Vec3(p.gyro_bias_init[0], p.gyro_bias_init[1], p.gyro_bias_init[2]);
  ba_ = Vec3(p.accel_bias_init[0], p.accel_bias_init[1], p.accel_bias_init[2]);
  period_ns_ = static_cast<TimeNs>(std::llround(1e9 / p.rate_hz));
}

Vec3 ImuSimulator::noise3(double sigma) {
  // One expression, as simulate_imu has always drawn them: the compiler's order of the three
  // draws is then unchanged, and so are the sequences simulated before.
  return Vec3(sigma * N_(rng_), sigma * N_(rng_), sigma * N_(rng_));
}

void ImuSimulator::next(ImuSample* m, GroundTruthState* g) {
  const TimeNs t_ns = start_ns_ + k_ * period_ns_;
  const TrajectoryState s = traj_.state(static_cast<double>(k_ * period_ns_) * 1e-9);
  m->t_ns = t_ns;
  m->gyro_radps = s.omega_I + bg_;
  m->accel_mps2 = s.T_WI.R.transpose() * (s.a_IinW - kGravityW) + ba_;
  if (!p_.noise_free) m->gyro_radps += noise3(sg_), m->accel_mps2 += noise3(sa_);
  if (vibrates(p_)) {
    Vec3 va, vg;
    imu_vibration(p_, static_cast<double>(k_ * period_ns_) * 1e-9, &va, &vg);
    m->accel_mps2 += va;
    m->gyro_radps += vg;
  }
  if (g) {
    g->t_ns = t_ns;
    g->T_WI = s.T_WI;
    g->v_IinW_mps = s.v_IinW;
    g->bias_gyro_radps = bg_;
    g->bias_accel_mps2 = ba_;
  }
  if (!p_.noise_free) bg_ += noise3(sbg_), ba_ += noise3(sba_);
  ++k_;
}

// The whole sequence in one loop of its own, not through ImuSimulator: the sequences simulated so
// far stay bit for bit the same (the compiler fuses multiply-adds differently in the two).
ImuSequence simulate_imu(const Trajectory& traj, const ImuParams& p, double duration_s, TimeNs start_ns,
                         std::uint64_t seed) {
  if (p.rate_hz <= 0) throw std::invalid_argument("imu.rate_hz must be positive");
  if (p.gyro_bias_init.size() != 3 || p.accel_bias_init.size() != 3)
    throw std::invalid_argument("imu.gyro_bias_init / accel_bias_init: expected 3 values");
  check_vibration(p);
  const bool vib = vibrates(p);
  const double dt = 1.0 / p.rate_hz;
  const long long n = static_cast<long long>(std::floor(duration_s * p.rate_hz + 1e-9)) + 1;
  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ULL + 0x1111);
  std::normal_distribution<double> N(0.0, 1.0);
  auto noise3 = [&](double sigma) { return Vec3(sigma * N(rng), sigma * N(rng), sigma * N(rng)); };
  const double sg = p.gyro_noise_density * std::sqrt(p.rate_hz), sa = p.accel_noise_density * std::sqrt(p.rate_hz);
  const double sbg = p.gyro_random_walk * std::sqrt(dt), sba = p.accel_random_walk * std::sqrt(dt);
  Vec3 bg(p.gyro_bias_init[0], p.gyro_bias_init[1], p.gyro_bias_init[2]);
  Vec3 ba(p.accel_bias_init[0], p.accel_bias_init[1], p.accel_bias_init[2]);
  ImuSequence out;
  out.samples.reserve(n);
  out.truth.reserve(n);
  const TimeNs period_ns = static_cast<TimeNs>(std::llround(1e9 / p.rate_hz));
  for (long long k = 0; k < n; ++k) {
    const TimeNs t_ns = start_ns + k * period_ns;
    const TrajectoryState s = traj.state(static_cast<double>(k * period_ns) * 1e-9);
    ImuSample m;
    m.t_ns = t_ns;
    m.gyro_radps = s.omega_I + bg;
    m.accel_mps2 = s.T_WI.R.transpose() * (s.a_IinW - kGravityW) + ba;
    if (!p.noise_free) m.gyro_radps += noise3(sg), m.accel_mps2 += noise3(sa);
    if (vib) {
      Vec3 va, vg;
      imu_vibration(p, static_cast<double>(k * period_ns) * 1e-9, &va, &vg);
      m.accel_mps2 += va;
      m.gyro_radps += vg;
    }
    GroundTruthState g;
    g.t_ns = t_ns;
    g.T_WI = s.T_WI;
    g.v_IinW_mps = s.v_IinW;
    g.bias_gyro_radps = bg;
    g.bias_accel_mps2 = ba;
    out.samples.push_back(m);
    out.truth.push_back(g);
    if (!p.noise_free) bg += noise3(sbg), ba += noise3(sba);
  }
  return out;
}

}  // namespace viso::sim

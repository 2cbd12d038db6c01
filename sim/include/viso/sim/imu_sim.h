#pragma once
// IMU simulation (body = IMU). Per sample k at rate f (dt = 1/f):
//   w_m = w_I + b_g + n_g,   a_m = R_WI^T (a_W - g_W) + b_a + n_a,   g_W = (0, 0, -9.81),
// with discrete white noise n ~ N(0, (density * sqrt(f))^2) and biases following a random walk
// b_{k+1} = b_k + N(0, (random_walk * sqrt(dt))^2) from non-zero initial values (EuRoC-style
// continuous-time densities, as in Kalibr's IMU noise model). The mount's vibration, when set
// (ImuParams::vibration_*), adds per axis k the tone A_k sin(2 pi f_k t + phi_k), f_k =
// vibration_hz (0.92, 1, 1.08)[k], phi_k = 1.3 k (0.7 more for the gyro): it is measured, not flown.
#include <random>
#include <vector>

#include "viso/core/messages.h"
#include "viso/sim/sim_config.h"
#include "viso/sim/trajectory.h"

namespace viso::sim {

inline const Vec3 kGravityW(0.0, 0.0, -9.81);

// The vibration tones at time t (s from the start): accel and gyro, zero when the amplitudes are.
void imu_vibration(const ImuParams& p, double t_s, Vec3* accel_mps2, Vec3* gyro_radps);

struct ImuSequence {
  std::vector<ImuSample> samples;
  std::vector<GroundTruthState> truth;  // same timestamps: pose, velocity, true biases
};

// The same samples one at a time, for streams too long to hold (a mission-length benchmark).
class ImuSimulator {
 public:
  ImuSimulator(const Trajectory& traj, const ImuParams& p, TimeNs start_ns, std::uint64_t seed);
  // The next sample (k / rate after start_ns) and, when g is given, its ground truth.
  void next(ImuSample* m, GroundTruthState* g = nullptr);

 private:
  Vec3 noise3(double sigma);
  const Trajectory& traj_;
  ImuParams p_;
  TimeNs start_ns_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> N_{0.0, 1.0};
  double sg_ = 0, sa_ = 0, sbg_ = 0, sba_ = 0;
  Vec3 bg_, ba_;
  TimeNs period_ns_ = 0;
  long long k_ = 0;
};

// Samples from t = 0 to duration_s (inclusive) at the IMU rate; timestamps start_ns + k / rate.
ImuSequence simulate_imu(const Trajectory& traj, const ImuParams& p, double duration_s, TimeNs start_ns,
                         std::uint64_t seed);

}  // namespace viso::sim

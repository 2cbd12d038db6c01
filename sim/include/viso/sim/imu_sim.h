#pragma once
// IMU simulation (body = IMU). Per sample k at rate f (dt = 1/f):
//   w_m = w_I + b_g + n_g,   a_m = R_WI^T (a_W - g_W) + b_a + n_a,   g_W = (0, 0, -9.81),
// with discrete white noise n ~ N(0, (density * sqrt(f))^2) and biases following a random walk
// b_{k+1} = b_k + N(0, (random_walk * sqrt(dt))^2) from non-zero initial values (EuRoC-style
// continuous-time densities, as in Kalibr's IMU noise model).
#include <vector>

#include "viso/core/messages.h"
#include "viso/sim/sim_config.h"
#include "viso/sim/trajectory.h"

namespace viso::sim {

inline const Vec3 kGravityW(0.0, 0.0, -9.81);

struct ImuSequence {
  std::vector<ImuSample> samples;
  std::vector<GroundTruthState> truth;  // same timestamps: pose, velocity, true biases
};

// Samples from t = 0 to duration_s (inclusive) at the IMU rate; timestamps start_ns + k / rate.
ImuSequence simulate_imu(const Trajectory& traj, const ImuParams& p, double duration_s, TimeNs start_ns,
                         std::uint64_t seed);

}  // namespace viso::sim

#pragma once
// `viso bench init`: start-up as users meet it. For each kind of start, on several seeds, a
// simulated sequence is rendered and run through the estimator (VIO, the map off): the time from
// the first measurement to the first pose, how it started (still, dynamic, fallback), and the
// accuracy over the sequence (ATE after the position-and-yaw alignment).
//   still     standing still for 3 s, no vibration (the presets' start)
//   rotor     the same with an MAV's rotor vibration on the IMU, at the level of the real EuRoC
//             recording (accel 0.4 / 1.5 / 0.22 m/s^2, gyro 0.11 / 0.02 / 0.027 rad/s, 18 Hz)
//   thruster  the same with a thruster's (accel 0.5 m/s^2, gyro 0.01 rad/s per axis, 45 Hz)
//   moving    moving from the first sample (no still period, a 0.2 s speed-up)
#include <string>
#include <vector>

namespace viso::cli {

struct BenchInitArgs {
  std::vector<std::string> starts = {"still", "rotor", "thruster", "moving"};
  std::vector<int> seeds = {1, 2, 3};
  double duration_s = 30.0;
  std::string preset = "tank_normal";
  std::string out = "out/bench_init";  // sequences and runs, one folder each
};

// Returns the exit code (0 when every run produced a trajectory).
int bench_init(const BenchInitArgs& args);

}  // namespace viso::cli

#include "viso/tools/bench_init.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "viso/core/errors.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/run.h"

namespace viso::cli {
namespace {

namespace fs = std::filesystem;

// The simulator's configuration for one kind of start (bench_init.h).
sim::SimConfig start_config(const std::string& start, const std::string& preset, double duration_s, int seed) {
  sim::SimConfig c = sim::make_preset(preset);
  c.duration_s = duration_s;
  c.seed = seed;
  if (start == "rotor") {
    c.imu.vibration_accel_mps2 = {0.4, 1.5, 0.22};
    c.imu.vibration_gyro_radps = {0.11, 0.02, 0.027};
    c.imu.vibration_hz = 18.0;
  } else if (start == "thruster") {
    c.imu.vibration_accel_mps2 = {0.5, 0.5, 0.5};
    c.imu.vibration_gyro_radps = {0.01, 0.01, 0.01};
    c.imu.vibration_hz = 45.0;
  } else if (start == "moving") {
    c.trajectory.still_s = 0.0;
    c.trajectory.ramp_s = 0.2;
  } else if (start != "still") {
    throw InputError("bench init: unknown start '" + start + "' (still, rotor, thruster, moving)");
  }
  return c;
}

std::string how_started(const std::string& status) {
  if (status.find("still for") != std::string::npos) return "still";
  if (status.find("dynamic") != std::string::npos) return "dynamic";
  if (status.find("fallback") != std::string::npos) return "fallback";
  return "never";
}

}  // namespace

int bench_init(const BenchInitArgs& args) {
  for (const std::string& s : args.starts) (void)start_config(s, args.preset, args.duration_s, 1);  // names first
  std::printf("bench init: %s, %.0f s, VIO, seeds", args.preset.c_str(), args.duration_s);
  for (int s : args.seeds) std::printf(" %d", s);
  std::printf("\n\n| start | seed | first pose after (s) | how | ATE (m) | ATE (%% of path) | rotation (deg) |\n");
  std::printf("|---|---:|---:|---|---:|---:|---:|\n");
  std::fflush(stdout);
  struct Sum {
    double init_s = 0.0, ate_pct = 0.0;
    int n = 0;
  };
  std::map<std::string, Sum> sums;
  int failures = 0;
  for (const std::string& start : args.starts) {
    for (int seed : args.seeds) {
      const std::string name = start + "_seed" + std::to_string(seed);
      const fs::path seq = fs::path(args.out) / name / "seq";
      fs::remove_all(seq);
      sim::simulate_sequence(start_config(start, args.preset, args.duration_s, seed), seq.string());
      RunOptions o;
      o.sequence = seq.string();
      o.out_dir = (fs::path(args.out) / name / "run").string();
      o.config.run.mode = "vio";
      o.config.run.build_map = false;
      o.write_map = false;
      o.plots = false;
      const RunResult r = run_sequence(o);
      if (!r.accuracy || r.init_after_s < 0) {
        ++failures;
        std::printf("| %s | %d | - | %s | - | - | - |\n", start.c_str(), seed, how_started(r.init_status).c_str());
        continue;
      }
      std::printf("| %s | %d | %.2f | %s | %.4f | %.3f | %.3f |\n", start.c_str(), seed, r.init_after_s,
                  how_started(r.init_status).c_str(), r.accuracy->ate.trans.rmse, r.trans_rmse_percent,
                  r.accuracy->ate.rot.rmse);
      std::fflush(stdout);
      Sum& s = sums[start];
      s.init_s += r.init_after_s;
      s.ate_pct += r.trans_rmse_percent;
      ++s.n;
    }
  }
  std::printf("\nmeans: ");
  for (const std::string& start : args.starts) {
    const Sum& s = sums[start];
    if (s.n > 0) std::printf("%s first pose %.2f s, ATE %.3f %%;  ", start.c_str(), s.init_s / s.n, s.ate_pct / s.n);
  }
  std::printf("\n");
  return failures == 0 ? 0 : 1;
}

}  // namespace viso::cli

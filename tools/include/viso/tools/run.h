#pragma once
// `viso run` as a library call (also used by `viso demo` and the benchmarks): replays a sequence
// folder through System and writes the run's outputs (docs/architecture.md "Outputs of one run").
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "viso/core/timing.h"
#include "viso/estimator/system_config.h"
#include "viso/map/metrics.h"
#include "viso/tools/eval_report.h"

namespace viso {

struct RunOptions {
  std::string sequence;  // folder (EuRoC layout + sonar0)
  std::string out_dir;   // created if missing
  SystemConfig config;
  bool write_map = true;  // map.ot / map_cloud.ply / map_mesh.ply / renders (when a map is built)
  bool plots = true;      // matplotlib plots into out_dir/plots
  std::string argv0;      // to find scripts/plot_eval.py
};

struct StageTiming {
  std::string stage;
  TimingStats stats;
};

struct RunResult {
  std::string mode;
  double sequence_s = 0.0;       // sensor time replayed
  double wall_s = 0.0;           // processing time (reading included)
  double realtime_factor = 0.0;  // sequence_s / wall_s
  double peak_rss_mib = 0.0;
  std::vector<StageTiming> timings;
  std::optional<eval::MethodResult> accuracy;  // against ground truth when present
  double path_length_m = 0.0;                  // of the ground truth over the estimate's span
  double trans_rmse_percent = 0.0;             // translation RMSE / path length * 100
  // The same errors after a full SE(3) alignment (the VIO/VISO runs align 4-DoF by default:
  // position and yaw, the directions a VIO cannot observe); for the SIO run, equal to the above.
  double trans_rmse_se3_m = 0.0, rot_rmse_se3_deg = 0.0;
  std::optional<map::MapMetrics> map_metrics;     // against world/mesh.ply when present
  std::vector<std::string> warnings;              // data skipped, vision lost, ... (a few of each kind)
  std::map<std::string, long long> event_counts;  // events by kind (event_kind_name)
  std::vector<std::string> outputs;               // files written, relative to out_dir
  std::vector<std::string> plots;
  std::string init_status;
  double init_after_s = -1.0;  // from the first measurement to the initialisation (-1: never)
  long long poses = 0;
  long long sonar_scans = 0, sonar_skipped = 0;  // scans after initialisation; left out by sonar.max_rate_hz
  double sonar_max_rate_hz = 0.0;
};

// progress(fraction, text) is called now and then. Throws InputError for a bad sequence.
RunResult run_sequence(const RunOptions& opt, const std::function<void(double, const std::string&)>& progress = {});

}  // namespace viso

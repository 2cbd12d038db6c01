// `viso bench`: the benchmark entry point (not part of ctest). Simulates a sequence (timing the
// simulator), then replays it through each mode on one core and prints time per stage (mean,
// p99), the real-time factor and peak memory.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/core/utility.hpp>

#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/commands.h"
#include "viso/tools/progress.h"
#include "viso/tools/run.h"

namespace fs = std::filesystem;

namespace viso::cli {
namespace {

struct BenchArgs {
  std::string seq;
  std::string out = "out/bench";
  std::string preset = "tank_normal";
  double duration_s = 60.0;
  std::vector<std::string> modes = {"vio", "viso", "sio"};
  int threads = 1;
  std::vector<std::string> configs;  // each one's runs interleaved with the others'
  int repeat = 1;
};

int run_bench(const BenchArgs& a) {
  // Configs are loaded (and refused) before anything runs. With several, or with --repeat, the
  // runs alternate A B A B: this machine's speed drifts, and only interleaved figures compare.
  std::vector<std::pair<std::string, SystemConfig>> configs;
  for (const auto& c : a.configs) configs.emplace_back(fs::path(c).stem().string(), load_system_config(c));
  if (configs.empty()) configs.emplace_back("", SystemConfig{});
  cv::setNumThreads(a.threads);
  std::string seq = a.seq;
  if (seq.empty()) {
    seq = (fs::path(a.out) / ("sequence_" + a.preset)).string();
    fs::remove_all(seq);
    sim::SimConfig sc = sim::make_preset(a.preset);
    sc.duration_s = a.duration_s;
    ProgressBar bar("bench: simulating " + a.preset);
    const auto s = sim::simulate_sequence(sc, seq, [&bar](double f, const char* st) { bar.update(f, st); });
    bar.finish();
    std::printf("simulator (%s, %.0f s, %d threads): %lld stereo pairs, %lld sonar scans, %lld IMU samples\n",
                a.preset.c_str(), a.duration_s, sc.threads, s.stereo_frames, s.sonar_scans, s.imu_samples);
    std::printf("  total %.1f s (world %.1f, imu %.1f, camera %.1f, sonar %.1f); %.2f s per simulated second\n",
                s.seconds_total, s.seconds_world, s.seconds_imu, s.seconds_camera, s.seconds_sonar,
                s.seconds_total / a.duration_s);
  }
  std::printf("pipeline on %s, OpenCV threads %d\n", seq.c_str(), a.threads);
  struct Job {
    std::string mode;
    int rep;
    std::size_t cfg;
  };
  std::vector<Job> jobs;  // per mode: rep 1 of every config, then rep 2, ... (A B A B)
  for (const auto& mode : a.modes)
    for (int rep = 0; rep < a.repeat; ++rep)
      for (std::size_t c = 0; c < configs.size(); ++c) jobs.push_back({mode, rep, c});
  for (const Job& job : jobs) {
    const std::string& mode = job.mode;
    const int rep = job.rep;
    const auto& [cfg_name, cfg] = configs[job.cfg];
    RunOptions o;
    o.sequence = seq;
    o.config = cfg;
    std::string label = mode;
    if (!cfg_name.empty()) label += " [" + cfg_name + "]";
    if (a.repeat > 1) label += " (" + std::to_string(rep + 1) + "/" + std::to_string(a.repeat) + ")";
    o.out_dir = (fs::path(a.out) / (cfg_name.empty() ? mode : mode + "_" + cfg_name)).string();
    o.config.run.mode = mode;
    o.config.run.build_map = mode != "vio";
    o.config.run.decode_ahead_frames = 0;  // one core: the images are decoded in line
    o.plots = false;
    const RunResult r = run_sequence(o);
    std::printf("%s: %.1f s of data in %.2f s = %.1fx real time, peak memory %.0f MiB\n", label.c_str(), r.sequence_s,
                r.wall_s, r.realtime_factor, r.peak_rss_mib);
    for (const auto& t : r.timings)
      if (t.stats.count())
        std::printf("  %-18s n %6zu  mean %8.3f ms  p99 %8.3f ms  total %8.1f ms\n", t.stage.c_str(), t.stats.count(),
                    t.stats.mean_ms(), t.stats.p99_ms(), t.stats.total_ms());
    // Real-time factors on one core from the stage totals: the estimator alone (what a vehicle
    // running on decoded camera frames and sonar packets pays), with the dataset's PNG/PCD
    // decoding added, and the map on its own.
    double est_ms = 0, read_ms = 0, map_ms = 0;
    for (const auto& t : r.timings) {
      if (t.stage.find('.') != std::string::npos) continue;  // a part of another stage
      if (t.stage == "read") read_ms = t.stats.total_ms();
      else if (t.stage == "map") map_ms = t.stats.total_ms();
      else est_ms += t.stats.total_ms();
    }
    const double data_ms = 1e3 * r.sequence_s;
    if (est_ms > 0) {
      std::printf("  real-time factor on one core: estimator %.1fx (%.1f ms per second of data); with dataset decoding %.1fx",
                  data_ms / est_ms, 1e3 * est_ms / data_ms, data_ms / (est_ms + read_ms));
      if (map_ms > 0) std::printf(", map alone %.2fx", data_ms / map_ms);
      std::printf("\n");
    }
    if (r.accuracy)
      std::printf("  accuracy: translation RMSE %.4f m (%.3f %% of %.1f m), rotation RMSE %.3f deg\n",
                  r.accuracy->ate.trans.rmse, r.trans_rmse_percent, r.path_length_m, r.accuracy->ate.rot.rmse);
  }
  return 0;
}

}  // namespace

void register_bench(CLI::App& app, ExitCode& rc) {
  auto a = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "Benchmarks: simulator speed, time per stage per mode, real-time factor, memory");
  cmd->add_option("--seq", a->seq, "existing sequence to replay (default: simulate one)");
  cmd->add_option("--out", a->out, "working folder")->capture_default_str();
  cmd->add_option("--preset", a->preset, "simulator preset when simulating")->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "seconds to simulate")->capture_default_str();
  cmd->add_option("--modes", a->modes, "modes to run (vio viso sio, or vio,sio)")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::IsMember({"viso", "vio", "sio"}));
  cmd->add_option("--threads", a->threads, "OpenCV threads (1 = the one-core figure)")->capture_default_str();
  cmd->add_option("--config", a->configs,
                  "YAML config over the defaults; repeat it to compare configs (runs interleaved); the bench sets "
                  "mode, build_map (off for vio) and decode-ahead (in line) itself");
  cmd->add_option("--repeat", a->repeat, "runs per mode and config, alternating")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->callback([&rc, a]() {
    try {
      rc.value = run_bench(*a);
    } catch (const std::exception& e) {
      std::cerr << "viso bench: " << e.what() << "\n";
      rc.value = 1;
    }
  });
}

}  // namespace viso::cli

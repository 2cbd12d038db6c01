// `viso bench`: the benchmarks (not part of ctest), all registered in register_bench below.
//   viso bench [options]        the pipeline: simulates a sequence (timing the simulator), then
//                               replays it through each mode on one core and prints time per
//                               stage (mean, p99), the real-time factor and peak memory
//   viso bench sonar-nees ...   Monte-Carlo NEES of the SIO filter (bench_nees.h)
//   viso bench filter-nees ...  Monte-Carlo NEES and update time of the VIO filter (bench_nees.h)
//   viso bench memory ...       RSS over a mission-length run in memory (bench_memory.h)
// The NEES benchmarks take the estimator's parameters from --config FILE and --set
// section.key=value (config_args.h).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <opencv2/core/utility.hpp>

#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/bench_init.h"
#include "viso/tools/bench_memory.h"
#include "viso/tools/bench_nees.h"
#include "viso/tools/commands.h"
#include "viso/tools/config_args.h"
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
  std::vector<std::string> sets;     // --set, over each config (or the defaults)
  int repeat = 1;
};

int run_bench(const BenchArgs& a) {
  // Configs are loaded (and refused) before anything runs. With several, or with --repeat, the
  // runs alternate A B A B: this machine's speed drifts, and only interleaved figures compare.
  std::vector<std::pair<std::string, SystemConfig>> configs;
  for (const auto& c : a.configs) configs.emplace_back(fs::path(c).stem().string(), load_config({c, a.sets}));
  if (configs.empty()) configs.emplace_back("", load_config({"", a.sets}));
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
    std::string dir = mode;
    if (const auto plus = dir.find('+'); plus != std::string::npos) dir[plus] = '_';
    o.out_dir = (fs::path(a.out) / (cfg_name.empty() ? dir : dir + "_" + cfg_name)).string();
    // "MODE+nav": the mode with the depth sensor and the DVL.
    const bool nav = mode.size() > 4 && mode.compare(mode.size() - 4, 4, "+nav") == 0;
    o.config.run.mode = nav ? mode.substr(0, mode.size() - 4) : mode;
    if (nav) o.config.run.use_depth = o.config.run.use_dvl = true;
    o.config.run.build_map = mode_uses_sonar(o.config.run.mode);  // vio and dr: no map
    o.config.run.decode_ahead_frames = 0;                         // one core: the images are decoded in line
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
      if (t.stage == "read")
        read_ms = t.stats.total_ms();
      else if (t.stage == "map")
        map_ms = t.stats.total_ms();
      else
        est_ms += t.stats.total_ms();
    }
    const double data_ms = 1e3 * r.sequence_s;
    if (est_ms > 0) {
      std::printf(
          "  real-time factor on one core: estimator %.1fx (%.1f ms per second of data); with dataset decoding %.1fx",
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

// Runs one benchmark, reporting an exception as "viso NAME: ..." with exit code 1.
void run_reporting(ExitCode& rc, const std::string& name, const std::function<int()>& run) {
  try {
    rc.value = run();
  } catch (const std::exception& e) {
    std::cerr << "viso " << name << ": " << e.what() << "\n";
    rc.value = 1;
  }
}

// `viso bench` alone: the pipeline.
void add_pipeline(CLI::App* cmd, ExitCode& rc) {
  auto a = std::make_shared<BenchArgs>();
  cmd->add_option("--seq", a->seq, "existing sequence to replay (default: simulate one)");
  cmd->add_option("--out", a->out, "working folder")->capture_default_str();
  cmd->add_option("--preset", a->preset, "simulator preset when simulating")->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "seconds to simulate")->capture_default_str();
  cmd->add_option("--modes", a->modes,
                  "modes to run (vio viso sio dr, or vio,sio; MODE+nav adds the depth sensor and the DVL)")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::IsMember({"viso", "vio", "sio", "dr", "viso+nav", "vio+nav", "sio+nav"}));
  cmd->add_option("--threads", a->threads, "OpenCV threads (1 = the one-core figure)")->capture_default_str();
  cmd->add_option("--config", a->configs,
                  "YAML config over the defaults; repeat it to compare configs (runs interleaved); the bench sets "
                  "mode, build_map (off for vio) and decode-ahead (in line) itself");
  cmd->add_option("--set", a->sets, "override one config value, section.key=value, in every config; repeatable")
      ->allow_extra_args(false);
  cmd->add_option("--repeat", a->repeat, "runs per mode and config, alternating")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  // CLI11 runs this callback after a subcommand's too: the pipeline runs only without one.
  cmd->callback([&rc, a, cmd]() {
    if (!cmd->get_subcommands().empty()) return;
    run_reporting(rc, "bench", [&a] { return run_bench(*a); });
  });
}

// A Monte-Carlo NEES subcommand: --config and --set (into args->config), --runs, --seconds (into
// *seconds), --first-seed; after the parse `run` is called. Returns it for its own flags.
template <class Args>
CLI::App* add_nees_command(CLI::App* bench, ExitCode& rc, const std::string& name, const std::string& what,
                           const std::shared_ptr<Args>& args, double* seconds, int (*run)(const Args&)) {
  auto config = std::make_shared<ConfigArgs>();
  auto* cmd = bench->add_subcommand(name, what);
  add_config_options(cmd, config.get());
  cmd->add_option("--runs", args->runs, "Monte-Carlo runs")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--seconds", *seconds, "simulated seconds per run")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--first-seed", args->first_seed, "seed of the first run (the others follow)")->capture_default_str();
  cmd->callback([&rc, name, args, config, run]() {
    run_reporting(rc, "bench " + name, [&] {
      args->config = load_config(*config);
      return run(*args);
    });
  });
  return cmd;
}

void add_sonar_nees(CLI::App* bench, ExitCode& rc) {
  auto a = std::make_shared<SonarNeesArgs>();
  auto* cmd = add_nees_command(
      bench, rc, "sonar-nees",
      "Monte-Carlo NEES of the SIO filter (IMU + sonar updater) on a simulated tank; the updater's parameters "
      "from the config's sonar section (its *_sio values)",
      a, &a->seconds, bench_sonar_nees);
  cmd->add_flag("--planes-only", a->planes_only, "the tank's floor and walls alone (no pillars, no boulders)");
  auto* sim_sensor = cmd->add_flag("--sim-sensor", a->sim_sensor,
                                   "scans from viso sim's sonar model instead of a pencil beam with 1 cm range noise");
  char spread[32];
  std::snprintf(spread, sizeof spread, "%.2f", a->sensor.beam_spread_rad * 180.0 / M_PI);
  cmd->add_option_function<double>(
         "--beam-spread-deg", [a](double deg) { a->sensor.beam_spread_rad = deg * M_PI / 180.0; },
         std::string("beam spread of viso sim's sonar model [deg] (default ") + spread + ")")
      ->needs(sim_sensor);
}

void add_filter_nees(CLI::App* bench, ExitCode& rc) {
  auto a = std::make_shared<FilterNeesArgs>();
  sim::FeatureWorldConfig& w = a->world;
  auto* cmd = add_nees_command(
      bench, rc, "filter-nees",
      "Monte-Carlo NEES and MSCKF update time of the VIO filter on a feature-level simulated world; the filter's "
      "parameters from the config's filter and msckf sections",
      a, &w.duration_s, bench_filter_nees);
  cmd->add_option("--max-tracks", w.max_tracks, "features per frame (0: none, the IMU propagation alone)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--tank-radius", w.tank_radius_m, "distance of the landmarks (parallax) [m]")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--pixel-sigma", w.pixel_sigma, "simulated pixel noise [px] (the filter assumes msckf.sigma_px)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--vary-trajectory", a->vary_trajectory,
                "each run flies its own stretch of the loop, drawn from its seed");
}

// viso bench memory: a mission-length SIO run in memory, RSS every minute (bench_memory.h).
void add_memory(CLI::App* bench, ExitCode& rc) {
  auto m = std::make_shared<BenchMemoryArgs>();
  auto* mem = bench->add_subcommand("memory", "RSS and map size over a mission-length run (IMU and sonar, in memory)");
  mem->add_option("--minutes", m->minutes, "minutes of sensor data")->capture_default_str()->check(CLI::PositiveNumber);
  mem->add_option("--preset", m->preset, "simulator preset (its world, trajectory and sensors)")->capture_default_str();
  mem->add_flag("--map", m->map, "build the dense map from the scans at the estimated poses");
  mem->add_flag("--map-truth", m->map_truth, "build it at the true poses instead (the map's own growth)");
  mem->add_option("--every", m->report_every_min, "minutes of data between lines")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  mem->add_option("--seed", m->seed, "simulator seed")->capture_default_str();
  mem->callback([&rc, m]() { run_reporting(rc, "bench memory", [&m] { return bench_memory(*m); }); });
}

// viso bench init: start-up on each kind of start, several seeds (bench_init.h).
void add_init(CLI::App* bench, ExitCode& rc) {
  auto a = std::make_shared<BenchInitArgs>();
  auto* cmd = bench->add_subcommand(
      "init", "time to the first pose and accuracy for still, vibrating (rotor, thruster) and moving starts");
  cmd->add_option("--starts", a->starts, "kinds of start")
      ->capture_default_str()
      ->delimiter(',')
      ->check(CLI::IsMember({"still", "rotor", "thruster", "moving"}));
  cmd->add_option("--seeds", a->seeds, "simulator seeds")->capture_default_str()->delimiter(',');
  cmd->add_option("--duration", a->duration_s, "seconds simulated per run")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--preset", a->preset, "simulator preset")->capture_default_str();
  cmd->add_option("--out", a->out, "working folder")->capture_default_str();
  cmd->callback([&rc, a]() { run_reporting(rc, "bench init", [&a] { return bench_init(*a); }); });
}

}  // namespace

void register_bench(CLI::App& app, ExitCode& rc) {
  auto* cmd = app.add_subcommand("bench",
                                 "Benchmarks: simulator speed, time per stage per mode, real-time factor, "
                                 "memory (no subcommand); sonar-nees, filter-nees, memory, init");
  cmd->require_subcommand(0, 1);
  add_pipeline(cmd, rc);
  // The subcommands of `viso bench`, registered here and nowhere else: add_NAME(cmd, rc), each
  // a subcommand whose callback calls one int bench_NAME(const Args&) through run_reporting.
  add_sonar_nees(cmd, rc);
  add_filter_nees(cmd, rc);
  add_memory(cmd, rc);
  add_init(cmd, rc);
}

}  // namespace viso::cli

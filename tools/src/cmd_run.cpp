// `viso run SEQ --mode viso|vio|sio --out DIR [--config FILE] [--set key=value ...]`.
#include <cstdio>
#include <iostream>
#include <memory>

#include "viso/io/csv.h"
#include "viso/tools/commands.h"
#include "viso/tools/config_args.h"
#include "viso/tools/progress.h"
#include "viso/tools/run.h"

namespace viso::cli {

namespace {
struct RunArgs {
  std::string seq, out = "out/run", mode;
  std::vector<std::string> sensors;
  ConfigArgs config;
  bool no_plots = false, no_map = false, quiet = false, realtime = false;
};

void print_summary(const RunResult& r, const std::string& out) {
  std::printf("viso run: %s, %.1f s of data in %.1f s (%.1fx real time), %lld poses, peak %.0f MiB\n", r.mode.c_str(),
              r.sequence_s, r.wall_s, r.realtime_factor, r.poses, r.peak_rss_mib);
  std::printf("  %s\n", r.init_status.c_str());
  for (const auto& t : r.timings)
    if (t.stats.count() > 0)
      std::printf("  %-18s %7zu x  mean %7.3f ms  p99 %7.3f ms\n", t.stage.c_str(), t.stats.count(), t.stats.mean_ms(),
                  t.stats.p99_ms());
  if (r.accuracy)
    std::printf("  accuracy (%s aligned): translation RMSE %.4f m (%.3f %% of %.1f m), rotation RMSE %.3f deg\n",
                eval::alignment_name(r.accuracy->paired.alignment), r.accuracy->ate.trans.rmse, r.trans_rmse_percent,
                r.path_length_m, r.accuracy->ate.rot.rmse);
  if (r.accuracy && r.accuracy->paired.alignment != eval::Alignment::kSE3 && r.path_length_m > 0)
    std::printf("  accuracy (se3 aligned): translation RMSE %.4f m (%.3f %%), rotation RMSE %.3f deg\n",
                r.trans_rmse_se3_m, 100.0 * r.trans_rmse_se3_m / r.path_length_m, r.rot_rmse_se3_deg);
  if (r.sonar_skipped > 0)
    std::printf("  sonar: %lld of %lld scans left out of the sonar update by its %.0f Hz cap (sonar.max_rate_hz)\n",
                r.sonar_skipped, r.sonar_scans, r.sonar_max_rate_hz);
  if (r.map_metrics)
    std::printf("  map: accuracy mean %.3f m, median %.3f m, completeness %.1f %%, colour error %.1f\n",
                r.map_metrics->accuracy_mean_m, r.map_metrics->accuracy_median_m, 100 * r.map_metrics->completeness,
                r.map_metrics->colour_error_mean);
  if (!r.warnings.empty()) {
    std::printf("  %zu warnings (all in report.json):\n", r.warnings.size());
    for (size_t i = 0; i < r.warnings.size() && i < 8; ++i) std::printf("    %s\n", r.warnings[i].c_str());
  }
  std::printf("  outputs in %s: report.md, report.json, trajectory.txt, ...\n", out.c_str());
}
}  // namespace

void register_run(CLI::App& app, ExitCode& rc) {
  auto a = std::make_shared<RunArgs>();
  auto* cmd = app.add_subcommand(
      "run", "Run the estimator on a sequence folder and write trajectory, calibration, map, report");
  cmd->add_option("SEQ", a->seq, "sequence folder (EuRoC layout, optionally with sonar0)")->required();
  cmd->add_option("--mode", a->mode,
                  "viso (camera+IMU+sonar), vio (camera+IMU), sio (sonar+IMU), dr (dead reckoning: IMU+depth+DVL); "
                  "default from config")
      ->check(CLI::IsMember({"viso", "vio", "sio", "dr"}));
  cmd->add_option("--sensors", a->sensors, "navigation sensors added to the mode: depth (depth0), dvl (dvl0)")
      ->delimiter(',')
      ->check(CLI::IsMember({"depth", "dvl"}));
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  add_config_options(cmd, &a->config);
  cmd->add_flag("--no-plots", a->no_plots, "do not draw the PNG plots");
  cmd->add_flag("--no-map", a->no_map, "do not build the dense map");
  cmd->add_flag("--realtime", a->realtime, "pace the replay at sensor time");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([&rc, a]() {
    try {
      RunOptions o;
      o.sequence = a->seq;
      o.out_dir = a->out;
      o.config = load_config(a->config);
      if (!a->mode.empty()) o.config.run.mode = a->mode;
      for (const std::string& s : a->sensors)
        if (s == "depth")
          o.config.run.use_depth = true;
        else if (s == "dvl")
          o.config.run.use_dvl = true;
      if (a->no_map) o.config.run.build_map = false;
      if (a->realtime) o.config.run.realtime = true;
      o.plots = !a->no_plots;
      ProgressBar bar("viso run " + o.config.run.mode, !a->quiet);
      const RunResult r = run_sequence(o, [&bar](double f, const std::string& s) { bar.update(f, s); });
      bar.finish();
      print_summary(r, a->out);
      // A run without a single pose has failed, whatever it wrote: scripts must see it.
      if (r.poses == 0) std::cerr << "viso run: no poses estimated (" << r.init_status << ")\n";
      rc.value = r.poses > 0 ? 0 : 2;
    } catch (const std::exception& e) {
      std::cerr << "viso run: " << e.what() << "\n";
      rc.value = 1;
    }
  });
}

}  // namespace viso::cli

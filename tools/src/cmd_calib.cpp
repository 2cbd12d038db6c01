// `viso calib SEQ --out DIR [--init FILE] [--max-seconds S] [--config FILE]`: the sonar-camera
// calibration alone (paper Section III-B): VIO + standalone sonar odometry -> coarse hand-eye ->
// refined registration on the camera's landmarks -> online refinement in the filter.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "viso/io/csv.h"
#include "viso/tools/calibration_run.h"
#include "viso/tools/commands.h"

namespace viso::cli {

namespace {
struct CalibArgs {
  std::string seq, out = "out/calib", init, config;
  double max_seconds = 0.0;
  bool no_overlays = false;
};

void print_result(const CalibrationRunResult& r, const std::string& out) {
  std::printf("viso calib: %.1f s of data, %lld sonar scans (%lld not registered by the sonar odometry)\n", r.data_s,
              r.scans, r.odometry_failures);
  std::printf("  session: %s\n", r.status.c_str());
  if (r.calibration_s >= 0) std::printf("  start-up calibration done after %.1f s of data\n", r.calibration_s);
  for (const auto& s : r.stages) {
    if (!s.estimate) {
      std::printf("  %-8s none: %s\n", s.name.c_str(), s.status.c_str());
      continue;
    }
    const calib::Mat6& C = s.estimate->covariance;
    std::printf("  %-8s %5.1f s of data, sigma %.2f deg / %.1f cm", s.name.c_str(), s.estimate->data_s,
                std::sqrt(C.bottomRightCorner<3, 3>().trace()) * 180.0 / M_PI,
                100.0 * std::sqrt(C.topLeftCorner<3, 3>().trace()));
    if (s.error)
      std::printf(", error vs truth %.3f deg / %.2f cm", s.error->rotation_deg, 100.0 * s.error->translation_m);
    std::printf("\n");
    if (s.estimate->status != "ok") std::printf("           %s\n", s.estimate->status.c_str());
  }
  if (!r.T_C0So_true) std::printf("  (no world/truth.yaml T_C0So: no errors)\n");
  for (size_t i = 0; i < r.warnings.size() && i < 10; ++i) std::printf("  warning: %s\n", r.warnings[i].c_str());
  std::printf("  outputs in %s:", out.c_str());
  for (const auto& o : r.outputs) std::printf(" %s", o.c_str());
  std::printf("\n");
}
}  // namespace

void register_calib(CLI::App& app, ExitCode& rc) {
  auto a = std::make_shared<CalibArgs>();
  auto* cmd = app.add_subcommand("calib", "Calibrate the sonar-camera extrinsic T_C0So (coarse, refined, online)");
  cmd->add_option("SEQ", a->seq, "sequence folder with cam0, cam1, imu0 and sonar0")->required();
  cmd->add_option("--out", a->out, "output folder (calibration.yaml, overlay_*.png)")->capture_default_str();
  cmd->add_option("--init", a->init, "calibration.yaml whose T_C0So starts the refined stage (skips the coarse one)");
  cmd->add_option("--max-seconds", a->max_seconds, "use at most this much of the sequence (0: all)");
  cmd->add_option("--config", a->config, "YAML config over the defaults (calib section: calib/calib_params.h)");
  cmd->add_flag("--no-overlays", a->no_overlays, "do not draw the overlay images");
  cmd->callback([&rc, a]() {
    try {
      CalibrationRunOptions o;
      o.sequence = a->seq;
      o.out_dir = a->out;
      o.init_file = a->init;
      o.max_seconds = a->max_seconds;
      o.config = load_system_config(a->config);
      o.overlays = !a->no_overlays;
      const CalibrationRunResult r = run_calibration(o);
      print_result(r, a->out);
      // Success: the start-up calibration produced an extrinsic.
      rc.value = (r.file.refined || r.file.coarse) ? 0 : 3;
    } catch (const std::exception& e) {
      std::cerr << "viso calib: " << e.what() << "\n";
      rc.value = 1;
    }
  });
}

}  // namespace viso::cli

// `viso demo [--out DIR]`: simulate a default tank sequence, run VISO, VIO, SIO, each with the
// depth sensor and the DVL too, and dead reckoning on it, evaluate them together, build the map
// and mesh, and write one report.md with the comparison table, the plots, the map renders and
// where everything is.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "viso/calib/calibration_yaml.h"
#include "viso/calib/overlay.h"
#include "viso/io/csv.h"
#include "viso/io/dataset.h"
#include "viso/io/pcd.h"
#include "viso/io/trajectory_io.h"
#include "viso/sim/presets.h"
#include "viso/sim/simulate.h"
#include "viso/tools/commands.h"
#include "viso/tools/eval_report.h"
#include "viso/tools/progress.h"
#include "viso/tools/run.h"
#include "viso/tools/sequence_reader.h"

namespace fs = std::filesystem;

namespace viso::cli {
namespace {

struct DemoArgs {
  std::string out = "out/demo";
  std::string preset = "tank_normal";
  double duration_s = 30.0;
  int seed = 1;
  bool keep = false;
};

int run_demo(const DemoArgs& a, const std::string& argv0) {
  const auto t0 = std::chrono::steady_clock::now();
  const fs::path out(a.out);
  fs::create_directories(out);
  const fs::path seq = out / "sequence";

  // 1. Simulate.
  sim::SimConfig sc = sim::make_preset(a.preset);
  sc.duration_s = a.duration_s;
  sc.seed = static_cast<unsigned>(a.seed);
  if (!a.keep || !fs::exists(seq / "mav0")) {
    fs::remove_all(seq);
    ProgressBar bar("demo: simulating " + a.preset);
    sim::simulate_sequence(sc, seq.string(), [&bar](double f, const char* stage) { bar.update(f, stage); });
  }

  // 2. Run the modes, each alone and with the depth sensor and the DVL, and dead reckoning.
  struct Run {
    std::string mode, dir, label;
    bool nav;
  };
  const std::vector<Run> runs = {{"viso", "viso", "VISO", false},
                                 {"vio", "vio", "VIO", false},
                                 {"sio", "sio", "SIO", false},
                                 {"viso", "viso_nav", "VISO+depth+DVL", true},
                                 {"vio", "vio_nav", "VIO+depth+DVL", true},
                                 {"sio", "sio_nav", "SIO+depth+DVL", true},
                                 {"dr", "dr", "DR", false}};
  std::vector<std::string> modes;
  std::vector<RunResult> results;
  for (const Run& run : runs) {
    RunOptions o;
    o.sequence = seq.string();
    o.out_dir = (out / run.dir).string();
    o.config.run.mode = run.mode;
    o.config.run.use_depth = o.config.run.use_dvl = run.nav;
    o.config.run.build_map = run.dir == "viso";
    o.plots = false;
    o.argv0 = argv0;
    ProgressBar bar("demo: running " + run.label);
    results.push_back(run_sequence(o, [&bar](double f, const std::string& s) { bar.update(f, s); }));
    modes.push_back(run.dir);
  }

  // 3. Evaluate together.
  eval::SequenceReport sr;
  sr.sequence = a.preset;
  sr.ref_path = (seq / "mav0" / "state_groundtruth_estimate0" / "data.csv").string();
  sr.params.align = "posyaw";
  sr.params.max_dt_s = 0.02;
  const Trajectory gt = read_trajectory(sr.ref_path);
  for (size_t i = 0; i < modes.size(); ++i) {
    const std::string est = (out / modes[i] / "trajectory.txt").string();
    try {
      auto m = eval::evaluate(gt, read_trajectory(est), runs[i].label, sr.params);
      m.est_path = est;
      sr.methods.push_back(std::move(m));
    } catch (const std::exception& e) {
      sr.warnings.push_back(modes[i] + ": not evaluated: " + e.what());
    }
  }
  const fs::path ev = out / "evaluation";
  const auto plots = eval::write_evaluation(ev.string(), {sr}, true);

  // 4. Calibration overlay: sonar points of a mid-sequence scan on the left image nearest in
  // time, with the final online sonar-camera extrinsic of the VISO run.
  std::string overlay_note;
  try {
    const calib::CalibrationFile cf = calib::read_calibration_yaml((out / "viso" / "calibration.yaml").string());
    std::optional<Pose> T_BC0, T_BSo;
    for (const auto& e : cf.sensors) {
      if (e.name == "cam0") T_BC0 = e.T_BS;
      if (e.name == "sonar0") T_BSo = e.T_BS;
    }
    DatasetReaderOptions ro = sequence_reader_options();
    ro.load_images = false;
    DatasetReader reader(seq.string(), ro);
    const auto& scans = reader.sonar_index();
    const auto& cams = reader.cam0_index();
    if (T_BC0 && T_BSo && !scans.empty() && !cams.empty() && reader.rig().cam0->camera) {
      const FileRow& scan_row = scans[scans.size() / 2];
      const FileRow* best = &cams.front();
      for (const auto& c : cams)
        if (std::llabs(c.t_ns - scan_row.t_ns) < std::llabs(best->t_ns - scan_row.t_ns)) best = &c;
      SonarScan scan;
      read_pcd((seq / "mav0" / "sonar0" / "data" / scan_row.file).string(), &scan);
      const cv::Mat img = cv::imread((seq / "mav0" / "cam0" / "data" / best->file).string(), cv::IMREAD_COLOR);
      int n = 0;
      const cv::Mat ov = calib::draw_sonar_overlay(img, *reader.rig().cam0->camera, T_BC0->inverse() * *T_BSo,
                                                   scan.points_So_m, {}, &n);
      cv::imwrite((out / "viso" / "overlay_online.png").string(), ov);
      overlay_note = std::to_string(n) + " sonar points of the scan at t = " +
                     std::to_string(ns_to_sec(scan_row.t_ns - scans.front().t_ns)) +
                     " s projected with the final online T_C0So";
    }
  } catch (const std::exception& e) {
    overlay_note = std::string("overlay not drawn: ") + e.what();
  }

  // 5. One report.
  std::ofstream md(out / "report.md");
  md << "# VISO-F demo\n\n";
  md << "Simulated `" << a.preset << "` sequence, " << a.duration_s << " s, seed " << a.seed
     << " (folder `sequence/`, ground truth in `sequence/mav0/state_groundtruth_estimate0`).\n\n";
  md << "## Accuracy (translation RMSE m, rotation RMSE deg; 4-DoF position + yaw alignment)\n\n";
  md << eval::format_table({sr}) << "\n";
  md << "| mode | translation RMSE, % of distance | real-time factor (wall) | poses | warnings "
        "|\n|---|---|---|---|---|\n";
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    char row[256];
    std::snprintf(row, sizeof row, "| %s | %.3f | %.1fx | %d | %zu |\n", modes[i].c_str(), r.trans_rmse_percent,
                  r.realtime_factor, static_cast<int>(r.poses), r.warnings.size());
    md << row;
  }
  md << "\n";
  if (plots.ok) {
    md << "## Plots\n\n";
    for (const auto& p : plots.files) md << "![" << p << "](evaluation/" << p << ")\n";
  } else {
    md << "Plots not drawn: " << plots.message << "\n";
  }
  const auto& v = results[0];
  if (v.map_metrics) {
    md << "\n## Dense map (VISO poses)\n\n";
    md << "Accuracy mean " << v.map_metrics->accuracy_mean_m << " m, median " << v.map_metrics->accuracy_median_m
       << " m; completeness " << 100 * v.map_metrics->completeness << " %; colour error "
       << v.map_metrics->colour_error_mean << " (0-255).\n\n";
  }
  for (const char* png : {"map_top.png", "map_side.png"})
    if (fs::exists(out / "viso" / png)) md << "![" << png << "](viso/" << png << ")\n";
  md << "\n## Sonar-camera overlay\n\n" << overlay_note << " (colour = range).\n\n";
  if (fs::exists(out / "viso" / "overlay_online.png")) md << "![overlay](viso/overlay_online.png)\n";
  md << "\n## Warnings per mode\n\n";
  for (size_t i = 0; i < results.size(); ++i) {
    md << "- " << modes[i] << ": " << results[i].warnings.size() << " warnings";
    for (size_t k = 0; k < results[i].warnings.size() && k < 3; ++k) md << "; " << results[i].warnings[k];
    md << "\n";
  }
  md << "\n## Where everything is\n\n- `viso/`, `vio/`, `sio/`, `*_nav/` (with depth and DVL), `dr/`: each run's "
        "trajectory, calibration.yaml, report\n"
        "- `viso/map.ot`, `viso/map_cloud.ply`, `viso/map_mesh.ply`: the dense map\n"
        "- `evaluation/`: the comparison report and plots\n";
  md.close();

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\n%s\n", eval::format_table({sr}).c_str());
  std::printf("demo finished in %.1f s. Report: %s\n", wall, (out / "report.md").string().c_str());
  std::printf(
      "  runs: %s/{viso,vio,sio,viso_nav,vio_nav,sio_nav,dr}/  map: %s/viso/map_mesh.ply  plots: "
      "%s/evaluation/plots/\n",
      a.out.c_str(), a.out.c_str(), a.out.c_str());
  return 0;
}

}  // namespace

void register_demo(CLI::App& app, ExitCode& rc) {
  auto a = std::make_shared<DemoArgs>();
  auto argv0 = std::make_shared<std::string>(app.get_name());
  auto* cmd = app.add_subcommand("demo",
                                 "Simulate a tank sequence, run VISO/VIO/SIO (alone and with depth and DVL) and DR, "
                                 "evaluate, map, write report.md");
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--preset", a->preset, "simulator preset")->capture_default_str();
  cmd->add_option("--duration", a->duration_s, "seconds to simulate")->capture_default_str();
  cmd->add_option("--seed", a->seed, "random seed")->capture_default_str();
  cmd->add_flag("--keep-sequence", a->keep, "reuse an already simulated sequence in OUT/sequence");
  cmd->callback([&rc, a, argv0]() {
    try {
      rc.value = run_demo(*a, *argv0);
    } catch (const std::exception& e) {
      std::cerr << "viso demo: " << e.what() << "\n";
      rc.value = 1;
    }
  });
}

}  // namespace viso::cli

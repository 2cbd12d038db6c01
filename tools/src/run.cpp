#include "viso/tools/run.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "viso/calib/calibration_yaml.h"
#include "viso/calib/se3_covariance.h"
#include "viso/estimator/system.h"
#include "viso/io/config.h"
#include "viso/io/csv.h"
#include "viso/io/dataset.h"
#include "viso/io/trajectory_io.h"
#include "viso/map/triangle_mesh.h"
#include "viso/tools/event_text.h"
#include "viso/tools/sequence_reader.h"
#include "viso/tools/timing_json.h"

namespace fs = std::filesystem;

namespace viso {
namespace {

void write_run_report(const std::string& dir, const RunOptions& opt, const RunResult& r, const System& sys) {
  nlohmann::json j;
  j["sequence"] = opt.sequence;
  j["mode"] = r.mode;
  std::ostringstream cfg;
  {
    config::Writer w(cfg);
    SystemConfig c = opt.config;
    c.visit(w);
  }
  j["settings_yaml"] = cfg.str();
  j["sequence_s"] = r.sequence_s;
  j["wall_s"] = r.wall_s;
  j["realtime_factor"] = r.realtime_factor;
  j["peak_rss_mib"] = r.peak_rss_mib;
  j["init_status"] = r.init_status;
  j["init_after_s"] = r.init_after_s;
  j["poses"] = r.poses;
  for (const auto& t : r.timings) j["timings"][t.stage] = timing_json(t.stats);
  const auto& c = sys.counts();
  j["counts"] = {{"imu", c.imu},
                 {"frames", c.frames},
                 {"scans", c.scans},
                 {"imu_refused", c.imu_refused},
                 {"frames_before_init", c.frames_before_init},
                 {"scans_before_init", c.scans_before_init},
                 {"features_tracked_per_frame", c.frames ? double(c.features_tracked) / c.frames : 0.0},
                 {"visual_updates", c.visual_updates},
                 {"visual_features_gated", c.visual_gated},
                 {"visual_gate_full_tests", c.visual_gate_full_tests},
                 {"visual_features_failed", c.visual_failed},
                 {"visual_features_no_parallax", c.visual_no_parallax},
                 {"zero_velocity_updates", c.zupts},
                 {"zero_velocity_updates_vibrating", c.zupts_vibrating},
                 {"sonar_updates", c.sonar_updates},
                 {"sonar_features", c.sonar_features},
                 {"sonar_inliers", c.sonar_inliers},
                 {"sonar_correspondences_gated", c.sonar_gated},
                 {"sonar_degenerate_directions", c.sonar_degenerate_directions},
                 {"sonar_weak_scans", c.sonar_weak_scans},
                 {"sonar_weak_stretches", c.sonar_weak_stretches},
                 {"sonar_scans_skipped", c.sonar_skipped},
                 {"sonar_bias_chi2_max", c.sonar_bias_chi2_max},
                 {"sonar_bias_stretches", c.sonar_bias_stretches},
                 {"depth_samples", c.depth},
                 {"depth_updates", c.depth_updates},
                 {"depth_gated", c.depth_gated},
                 {"dvl_pings", c.dvl},
                 {"dvl_updates", c.dvl_updates},
                 {"dvl_gated", c.dvl_gated}};
  if (const auto* d = sys.depth()) {
    // The depth model's check: normalised innovations near mean 0 and mean square 1 when the
    // density, the surface pressure and the lever arm are right.
    j["depth"] = {{"surface_z_m", d->surface_z_m()},         {"sigma_m", d->sigma_m()},
                  {"innovation_mean", d->innovation_mean()}, {"innovation_nis_mean", d->innovation_nis_mean()},
                  {"innovations", d->innovations()},         {"skipped_late", d->skipped_late()}};
  }
  if (const auto* d = sys.dvl()) {
    // The DVL's calibration as estimated: its rotation from sensor.yaml's and its scale error.
    const Pose T_ID = d->T_ID();
    j["dvl"] = {{"scale_error", d->scale()},
                {"T_ID_position_m", {T_ID.p.x(), T_ID.p.y(), T_ID.p.z()}},
                {"pings_invalid", d->pings_invalid()},
                {"beams_used", d->beams_used()},
                {"beams_gated", d->beams_gated()},
                {"skipped_late", d->skipped_late()},
                {"depth_vertical_scale", d->vertical_scale()},
                {"depth_vertical_scale_sigma", d->vertical_scale_sigma()}};
  }
  if (r.accuracy) {
    j["accuracy"] = eval::to_json(*r.accuracy);
    j["accuracy"]["path_length_m"] = r.path_length_m;
    j["accuracy"]["trans_rmse_percent_of_path"] = r.trans_rmse_percent;
    j["accuracy"]["se3_aligned"] = {
        {"trans_rmse_m", r.trans_rmse_se3_m},
        {"trans_rmse_percent_of_path", r.path_length_m > 0 ? 100.0 * r.trans_rmse_se3_m / r.path_length_m : 0.0},
        {"rot_rmse_deg", r.rot_rmse_se3_deg}};
  }
  if (r.map_metrics) {
    const auto& m = *r.map_metrics;
    j["map"] = {{"points", m.map_points},
                {"accuracy_mean_m", m.accuracy_mean_m},
                {"accuracy_median_m", m.accuracy_median_m},
                {"completeness", m.completeness},
                {"colour_error_mean", m.colour_error_mean}};
  }
  j["warnings"] = r.warnings;
  j["events"] = r.event_counts;
  j["outputs"] = r.outputs;
  j["plots"] = r.plots;
  std::ofstream(fs::path(dir) / "report.json") << j.dump(2) << "\n";

  std::ofstream md(fs::path(dir) / "report.md");
  md << "# VISO-F run: " << r.mode << " on " << fs::path(opt.sequence).filename().string() << "\n\n";
  md << "- sequence: `" << opt.sequence << "` (" << r.sequence_s << " s of data)\n";
  md << "- processing: " << r.wall_s << " s wall, " << r.realtime_factor << "x real time, peak memory "
     << r.peak_rss_mib << " MiB\n";
  md << "- initialisation: " << r.init_status << "\n- poses written: " << r.poses << "\n\n";
  if (r.accuracy) {
    md << "## Accuracy against ground truth (" << r.accuracy->paired.size() << " poses, alignment "
       << eval::alignment_name(r.accuracy->paired.alignment)
       << (r.accuracy->paired.by_orientation ? ", rotation from the orientations: the reference moves too little" : "")
       << ")\n\n";
    md << "| metric | rmse | mean | median | max |\n|---|---|---|---|---|\n";
    const auto& a = r.accuracy->ate;
    md << "| ATE translation (m) | " << a.trans.rmse << " | " << a.trans.mean << " | " << a.trans.median << " | "
       << a.trans.max << " |\n";
    md << "| ATE rotation (deg) | " << a.rot.rmse << " | " << a.rot.mean << " | " << a.rot.median << " | " << a.rot.max
       << " |\n\n";
    md << "Path length " << r.path_length_m << " m; translation RMSE " << r.trans_rmse_percent
       << " % of the distance travelled.\n\n";
  } else {
    md << "No ground truth in the sequence: no accuracy figures.\n\n";
  }
  md << "## Timings per stage\n\n| stage | count | mean (ms) | p99 (ms) |\n|---|---|---|---|\n";
  for (const auto& t : r.timings)
    md << "| " << t.stage << " | " << t.stats.count() << " | " << t.stats.mean_ms() << " | " << t.stats.p99_ms()
       << " |\n";
  md << "\n## Counts\n\n";
  for (auto it = j["counts"].begin(); it != j["counts"].end(); ++it)
    md << "- " << it.key() << ": " << it.value() << "\n";
  if (r.map_metrics) {
    const auto& m = *r.map_metrics;
    md << "\n## Map against world/mesh.ply\n\n- " << m.map_points << " occupied voxels; accuracy mean "
       << m.accuracy_mean_m << " m, median " << m.accuracy_median_m << " m; completeness " << 100.0 * m.completeness
       << " %; colour error " << m.colour_error_mean << " (0-255)\n";
  }
  md << "\n## Warnings\n\n";
  if (r.warnings.empty()) md << "none\n";
  for (size_t i = 0; i < r.warnings.size() && i < 50; ++i) md << "- " << r.warnings[i] << "\n";
  if (r.warnings.size() > 50) md << "- ... " << r.warnings.size() - 50 << " more in report.json\n";
  if (!r.plots.empty()) {
    md << "\n## Plots\n\n";
    for (const auto& p : r.plots) md << "![" << p << "](" << p << ")\n";
  }
  md << "\n## Outputs\n\n";
  for (const auto& o : r.outputs) md << "- `" << o << "`\n";
}

}  // namespace

RunResult run_sequence(const RunOptions& opt, const std::function<void(double, const std::string&)>& progress) {
  RunResult r;
  r.mode = opt.config.run.mode;
  if (!is_known_mode(r.mode)) throw InputError("run: mode must be viso, vio, sio or dr, got '" + r.mode + "'");
  fs::create_directories(opt.out_dir);
  // Estimator and reader events, kept as text up to a few of each kind and counted; the run's
  // own notes (no initialisation, plots or evaluation skipped) after them.
  EventLog events;
  std::vector<std::string> warnings;
  auto on_event = [&events](const Event& e) { events.add(e); };

  DatasetReaderOptions ro = sequence_reader_options();
  ro.use_cameras = mode_uses_camera(r.mode) || opt.config.run.build_map;
  ro.decode_ahead_frames = std::max(opt.config.run.decode_ahead_frames, 0);
  ro.decode_threads = std::max(opt.config.run.decode_threads, 1);
  // Colour is used only to colour the map and the calibration's overlay; otherwise the images
  // are decoded straight to grey, as a mono camera stream would deliver them.
  ro.grey_images = !opt.config.run.build_map && opt.config.calib.sonar_extrinsic_known;
  // Colour kept for the map or the calibration: the decoding threads also make the grey copies
  // the front-end tracks on (the same bgr_to_grey it would run, so the estimate is the same).
  ro.grey_copies = !ro.grey_images && mode_uses_camera(r.mode);
  ro.use_depth = opt.config.run.use_depth || mode_uses_depth_dvl(r.mode);
  ro.use_dvl = opt.config.run.use_dvl || mode_uses_depth_dvl(r.mode);
  DatasetReader reader(opt.sequence, ro, on_event);
  System sys(opt.config, reader.rig());
  sys.set_event_callback(on_event);
  // The poses are written as they come; the tool keeps the update-rate trajectory (one pose per
  // camera or sonar update) for the evaluation, the IMU-rate one only in its file.
  const fs::path out(opt.out_dir);
  TumWriter traj_file((out / "trajectory.txt").string(), false);
  TumWriter traj_cov_file((out / "trajectory_cov.txt").string(), true);
  TumWriter imu_file((out / "trajectory_imu.txt").string(), false);
  Trajectory traj;
  sys.set_pose_sink([&](const StampedPose& p, const Mat6& C) {
    traj_file.write(p);
    traj_cov_file.write(p, &C);
    traj.poses.push_back(p);
    traj.covariance.push_back(C);
  });
  sys.set_imu_pose_callback([&imu_file](const filter::PoseOutput& o) { imu_file.write({o.t_ns, o.T_WI}); });

  // Sequence span for the progress bar: the IMU index is streamed, so use the camera/sonar span.
  TimeNs t_first = -1, t_last = -1;
  if (!reader.cam0_index().empty())
    t_first = reader.cam0_index().front().t_ns, t_last = reader.cam0_index().back().t_ns;
  if (!reader.sonar_index().empty()) {
    t_first = t_first < 0 ? reader.sonar_index().front().t_ns : std::min(t_first, reader.sonar_index().front().t_ns);
    t_last = std::max(t_last, reader.sonar_index().back().t_ns);
  }
  // The run ends with the last measurement of the sensors the mode uses: IMU samples after it
  // would only integrate the IMU open-loop (a real EuRoC folder has 140 s of IMU after its last
  // image), so they are counted, not used, and the run says so (docs/architecture.md).
  TimeNs t_last_used = -1;
  if (mode_uses_camera(r.mode) && !reader.cam0_index().empty()) t_last_used = reader.cam0_index().back().t_ns;
  if (mode_uses_sonar(r.mode) && !reader.sonar_index().empty())
    t_last_used = std::max(t_last_used, reader.sonar_index().back().t_ns);
  if (mode_uses_depth_dvl(r.mode) && !reader.dvl_samples().empty()) {
    t_last_used = std::max(t_last_used, reader.dvl_samples().back().t_ns);
    if (t_first < 0) t_first = reader.dvl_samples().front().t_ns, t_last = reader.dvl_samples().back().t_ns;
  }
  long long imu_after_end = 0;
  TimeNs t_imu_after_last = -1;
  const auto wall0 = std::chrono::steady_clock::now();
  Measurement m;
  TimeNs t0 = -1, t_end = 0;
  TimingStats read_ms;
  for (;;) {
    bool got;
    {
      ScopedTimer t(&read_ms);
      got = reader.next(&m);
    }
    if (!got) break;
    const TimeNs t = timestamp_of(m);
    if (t_last_used >= 0 && t > t_last_used) {
      if (std::holds_alternative<ImuSample>(m)) ++imu_after_end, t_imu_after_last = t;
      continue;
    }
    if (t0 < 0) t0 = t;
    t_end = t;
    if (opt.config.run.realtime) {
      const auto due = wall0 + std::chrono::nanoseconds(t - t0);
      std::this_thread::sleep_until(due);
    }
    sys.feed(m);
    if (progress && !std::holds_alternative<ImuSample>(m) && t_last > t_first)
      progress(std::clamp(double(t - t_first) / double(t_last - t_first), 0.0, 1.0),
               sys.initialized() ? "" : "(initialising: " + sys.init_status() + ")");
  }
  if (imu_after_end > 0) {
    char buf[320];
    std::snprintf(buf, sizeof(buf),
                  "%lld IMU samples (%.1f s) after the last %s measurement (t = %s s) not used: the run ends there",
                  imu_after_end, ns_to_sec(t_imu_after_last - t_last_used),
                  mode_uses_depth_dvl(r.mode)                           ? "DVL"
                  : mode_uses_camera(r.mode) && mode_uses_sonar(r.mode) ? "camera or sonar"
                  : mode_uses_camera(r.mode)                            ? "camera"
                                                                        : "sonar",
                  format_ns_as_seconds(t_last_used).c_str());
    on_event(make_event(t_last_used, EventKind::DataNote, Sensor::Imu,
                        {static_cast<double>(imu_after_end), ns_to_sec(t_imu_after_last - t_last_used), 0, 0, 0, 0},
                        buf));
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.sequence_s = t0 < 0 ? 0.0 : ns_to_sec(t_end - t0);
  r.realtime_factor = r.wall_s > 0 ? r.sequence_s / r.wall_s : 0.0;
  r.init_status = sys.initialized() ? "initialised at t = " + std::to_string(ns_to_sec(sys.counts().init_t_ns)) +
                                          " s: " + sys.init_status()
                                    : "never initialised: " + sys.init_status();
  if (!sys.initialized()) warnings.push_back("the filter never initialised: " + sys.init_status());
  if (sys.initialized() && t0 >= 0) r.init_after_s = ns_to_sec(sys.counts().init_t_ns - t0);
  r.timings.push_back({"read", read_ms});
  r.timings.push_back({"imu", sys.imu_timing()});
  if (const auto* v = sys.visual()) {
    r.timings.push_back({"visual_frontend", v->frontend_timing()});
    r.timings.push_back({"visual_frontend.preprocess", v->frontend_preprocess_timing()});
    r.timings.push_back({"visual_frontend.temporal", v->frontend_temporal_timing()});
    r.timings.push_back({"visual_frontend.detect", v->frontend_detect_timing()});
    r.timings.push_back({"visual_frontend.stereo", v->frontend_stereo_timing()});
    r.timings.push_back({"visual_update", v->update_timing()});
  }
  if (sys.sonar()) {
    r.timings.push_back({"sonar", sys.sonar_timing()});
    // Parts of "sonar" (names with a dot are inside another stage; totals must not add them).
    r.timings.push_back({"sonar.features", sys.sonar_features_timing()});
    r.timings.push_back({"sonar.association", sys.sonar_association_timing()});
    r.timings.push_back({"sonar.update", sys.sonar_update_timing()});
  }
  if (sys.calibration()) r.timings.push_back({"calibration", sys.calib_timing()});
  if (sys.mapper()) r.timings.push_back({"map", sys.map_timing()});

  // Outputs.
  r.poses = static_cast<long long>(traj.size());
  r.sonar_scans = sys.counts().scans - sys.counts().scans_before_init;
  r.sonar_skipped = sys.counts().sonar_skipped;
  r.sonar_max_rate_hz = opt.config.sonar.max_rate_hz;
  traj_file.close();
  traj_cov_file.close();
  imu_file.close();
  r.outputs = {"trajectory.txt", "trajectory_cov.txt", "trajectory_imu.txt"};

  calib::CalibrationFile cal;
  const auto& rig = reader.rig();
  if (const auto* v = sys.visual()) {
    for (int k = 0; k < 2; ++k) {
      calib::SensorExtrinsic e;
      e.name = k == 0 ? "cam0" : "cam1";
      e.T_BS = rig.imu0.T_BS * v->msckf().T_IC(k);
      if (const auto* b = v->msckf().extrinsic_block(k); b && sys.filter().initialized() && b->offset() >= 0)
        e.covariance =
            calib::filter_to_right_translation_first(sys.filter().state().marginal_covariance({b}), e.T_BS.R);
      e.time_offset_s = v->msckf().time_offset_s();
      cal.sensors.push_back(e);
    }
  } else {
    for (const auto* s : {&rig.cam0, &rig.cam1})
      if (*s) cal.sensors.push_back({(*s)->name, (*s)->T_BS, Mat6::Zero(), ns_to_sec((*s)->time_offset_ns)});
  }
  if (rig.sonar0) {
    calib::SensorExtrinsic e{"sonar0", rig.sonar0->T_BS, Mat6::Zero(), ns_to_sec(rig.sonar0->time_offset_ns)};
    if (const auto* so = sys.sonar()) {
      e.T_BS = rig.imu0.T_BS * so->T_ISo();
      if (const auto* b = so->extrinsic_block(); b && sys.filter().initialized() && b->offset() >= 0)
        e.covariance =
            calib::filter_to_right_translation_first(sys.filter().state().marginal_covariance({b}), e.T_BS.R);
    }
    cal.sensors.push_back(e);
  }
  if (const auto* c = sys.calibration(); c && sys.visual())  // start-up sonar-camera calibration
    fill_sonar_camera(*c, sys.filter(), sys.visual()->msckf().T_IC(0), sys.sonar(),
                      traj.empty() ? 0 : traj.poses.back().t_ns, &cal);
  write_calibration_yaml((out / "calibration.yaml").string(), cal);
  r.outputs.push_back("calibration.yaml");

  if (auto* mapper = sys.mapper()) {
    mapper->finish();
    if (opt.write_map) {
      mapper->export_all(opt.out_dir);
      for (const char* f : {"map.ot", "map_cloud.ply", "map_mesh.ply", "map_top.png", "map_side.png"})
        if (fs::exists(out / f)) r.outputs.push_back(f);
    }
  }

  // Accuracy against ground truth.
  if (!reader.ground_truth().empty() && traj.size() >= 3) {
    Trajectory gt;
    for (const auto& g : reader.ground_truth()) gt.poses.push_back({g.t_ns, g.T_WI});
    eval::EvalParams ep;
    ep.align = r.mode == "sio" ? "se3" : "posyaw";  // dr: yaw and position unobservable, as in vio
    ep.max_dt_s = 0.02;
    try {
      r.accuracy = eval::evaluate(gt, traj, r.mode, ep);
      // Distance travelled: ground truth over the paired span.
      const auto& P = r.accuracy->paired.T_ref;
      for (size_t i = 1; i < P.size(); ++i) r.path_length_m += (P[i].p - P[i - 1].p).norm();
      r.trans_rmse_percent = r.path_length_m > 0 ? 100.0 * r.accuracy->ate.trans.rmse / r.path_length_m : 0.0;
      r.trans_rmse_se3_m = r.accuracy->ate.trans.rmse;
      r.rot_rmse_se3_deg = r.accuracy->ate.rot.rmse;
      if (ep.align != "se3") {
        eval::EvalParams ep_se3 = ep;
        ep_se3.align = "se3";
        const eval::MethodResult se3 = eval::evaluate(gt, traj, r.mode, ep_se3);
        r.trans_rmse_se3_m = se3.ate.trans.rmse;
        r.rot_rmse_se3_deg = se3.ate.rot.rmse;
      }
      if (opt.plots) {
        eval::SequenceReport sr;
        sr.sequence = fs::path(opt.sequence).filename().string();
        sr.ref_path = opt.sequence;
        sr.params = ep;
        sr.methods.push_back(*r.accuracy);
        eval::write_plot_data(opt.out_dir, {sr});
        const std::string script = eval::find_plot_script(opt.argv0);
        if (script.empty()) {
          warnings.push_back("plots skipped: scripts/plot_eval.py not found");
        } else {
          const auto po = eval::run_plot_script(script, opt.out_dir);
          if (po.ok)
            r.plots = po.files;
          else
            warnings.push_back("plots skipped: " + po.message);
        }
      }
    } catch (const InputError& e) {
      warnings.push_back(std::string("evaluation skipped: ") + e.what());
    }
  }
  // Map against the true surface: the map is in the estimate's world frame, so the true mesh is
  // brought into it with the trajectory alignment (identity without ground truth).
  const fs::path gt_mesh = fs::path(opt.sequence) / "world" / "mesh.ply";
  if (auto* mapper = sys.mapper(); mapper && fs::exists(gt_mesh)) {
    map::TriangleMesh mesh = map::read_ply_mesh(gt_mesh.string());
    if (r.accuracy) {
      const auto& A = r.accuracy->paired.T_ref_est;  // p_ref = s R p_est + t
      for (auto& v : mesh.vertices) v = (A.R.transpose() * (v.cast<double>() - A.t) / A.s).cast<float>();
    }
    r.map_metrics = mapper->metrics(mesh);
  }
  r.peak_rss_mib = peak_rss_mib();
  r.warnings = events.lines();
  r.warnings.insert(r.warnings.end(), warnings.begin(), warnings.end());
  for (int k = 0; k < kEventKinds; ++k)
    if (events.counts()[k] > 0) r.event_counts[event_kind_name(static_cast<EventKind>(k))] = events.counts()[k];
  r.outputs.push_back("report.json");
  r.outputs.push_back("report.md");
  write_run_report(opt.out_dir, opt, r, sys);
  return r;
}

}  // namespace viso

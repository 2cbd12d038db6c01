// run_calibration (calibration_run.h): the `viso calib` pipeline over one sequence.
#include <filesystem>

#include <yaml-cpp/yaml.h>

#include <opencv2/imgcodecs.hpp>

#include "viso/calib/overlay.h"
#include "viso/estimator/calibration_runner.h"
#include "viso/estimator/system.h"
#include "viso/io/csv.h"
#include "viso/io/dataset.h"
#include "viso/tools/calibration_run.h"
#include "viso/tools/event_text.h"
#include "viso/tools/sequence_reader.h"

namespace fs = std::filesystem;

namespace viso {
namespace {

// The start of --init: online > refined > coarse of a calibration.yaml, else its cam0 / sonar0
// sensors (T_C0So = T_BC0^-1 T_BSo). A zero covariance gets a loose one (3 cm, 2 deg).
std::pair<Pose, calib::Mat6> init_from_file(const std::string& path) {
  const calib::CalibrationFile f = calib::read_calibration_yaml(path);
  std::optional<calib::SonarCameraEstimate> e = f.online ? f.online : (f.refined ? f.refined : f.coarse);
  Pose T;
  calib::Mat6 C = calib::Mat6::Zero();
  if (e) {
    T = e->T_C0So, C = e->covariance;
  } else {
    const calib::SensorExtrinsic *cam = nullptr, *so = nullptr;
    for (const auto& s : f.sensors) {
      if (s.name == "cam0") cam = &s;
      if (s.name == "sonar0") so = &s;
    }
    if (!cam || !so) throw InputError(path + ": --init needs sonar_camera estimates or cam0 and sonar0 sensors");
    T = cam->T_BS.inverse() * so->T_BS;
  }
  if (C.isZero()) {
    const double st = 0.03, sr = 2.0 * M_PI / 180.0;
    C.diagonal() << st * st, st * st, st * st, sr * sr, sr * sr, sr * sr;
  }
  return {T, C};
}

}  // namespace

CalibrationRunResult run_calibration(const CalibrationRunOptions& opt) {
  CalibrationRunResult r;
  SystemConfig cfg = opt.config;
  cfg.run.mode = "viso";
  cfg.run.build_map = false;
  cfg.run.realtime = false;
  cfg.calib.sonar_extrinsic_known = false;  // sonar0/sensor.yaml's extrinsic is ignored
  fs::create_directories(opt.out_dir);
  DatasetReaderOptions ro = sequence_reader_options();
  EventLog events;
  auto on_event = [&events](const Event& e) { events.add(e); };
  DatasetReader reader(opt.sequence, ro, on_event);
  const RigCalibration& rig = reader.rig();
  if (!rig.cam0 || !rig.cam0->camera) throw InputError(opt.sequence + ": viso calib needs cam0 with intrinsics");
  System sys(cfg, rig);
  sys.set_event_callback(on_event);
  CalibrationRunner* run = sys.calibration();
  if (!opt.init_file.empty()) {
    const auto [T, C] = init_from_file(opt.init_file);
    run->start_from(T, C);
  }
  Measurement m;
  TimeNs t0 = -1, t_last = 0;
  while (reader.next(&m)) {
    const TimeNs t = timestamp_of(m);
    if (t0 < 0) t0 = t;
    if (opt.max_seconds > 0 && ns_to_sec(t - t0) > opt.max_seconds) break;
    t_last = t;
    sys.feed(m);
  }
  r.data_s = t0 < 0 ? 0.0 : ns_to_sec(t_last - t0);
  r.calibration_s = run->seconds_to_done();
  r.status = run->status();
  r.odometry_failures = run->odometry_failures();
  r.scans = run->scans();
  r.warnings = events.lines();
  if (!sys.initialized()) r.warnings.push_back("the filter never initialised: " + sys.init_status());

  // calibration.yaml: sensors (the VIO's camera extrinsics, the online sonar one) and stages.
  const Pose T_IC0 = sys.visual()->msckf().T_IC(0);
  for (int k = 0; k < 2; ++k)
    r.file.sensors.push_back({k == 0 ? "cam0" : "cam1", rig.imu0.T_BS * sys.visual()->msckf().T_IC(k),
                              calib::Mat6::Zero(), sys.visual()->msckf().time_offset_s()});
  if (const auto* so = sys.sonar())
    r.file.sensors.push_back({"sonar0", rig.imu0.T_BS * so->T_ISo(), calib::Mat6::Zero(), 0.0});
  fill_sonar_camera(*run, sys.filter(), T_IC0, sys.sonar(), t_last, &r.file);
  calib::write_calibration_yaml((fs::path(opt.out_dir) / "calibration.yaml").string(), r.file);
  r.outputs.push_back("calibration.yaml");

  r.T_C0So_true = read_truth_T_C0So(opt.sequence);
  auto stage = [&](const char* name, const std::optional<calib::SonarCameraEstimate>& e, const std::string& st) {
    StageReport s{name, e, e ? e->status : st, std::nullopt};
    if (e && r.T_C0So_true) s.error = extrinsic_error(e->T_C0So, *r.T_C0So_true);
    r.stages.push_back(s);
  };
  stage("coarse", r.file.coarse, r.file.coarse_status);
  stage("refined", r.file.refined, r.file.refined_status);
  stage("online", r.file.online, r.file.online_status);

  // Overlays: the same image / scan with each available extrinsic.
  const auto& pair = run->overlay_pair();
  if (opt.overlays && pair) {
    const CameraIntrinsics& K = *rig.cam0->camera;
    cv::Mat img[2];
    const char* names[2] = {"coarse", "refined"};
    const std::optional<calib::SonarCameraEstimate>* est[2] = {&r.file.coarse, &r.file.refined};
    for (int k = 0; k < 2; ++k) {
      if (!*est[k]) continue;
      img[k] = draw_overlay(*pair, K, (*est[k])->T_C0So);
      const std::string f = std::string("overlay_") + names[k] + ".png";
      cv::imwrite((fs::path(opt.out_dir) / f).string(), img[k]);
      r.outputs.push_back(f);
    }
    if (!img[0].empty() && !img[1].empty()) {
      cv::imwrite((fs::path(opt.out_dir) / "overlay_coarse_refined.png").string(),
                  calib::side_by_side(img[0], "coarse", img[1], "refined"));
      r.outputs.push_back("overlay_coarse_refined.png");
    }
    if (r.file.online) {
      cv::imwrite((fs::path(opt.out_dir) / "overlay_online.png").string(),
                  draw_overlay(*pair, K, r.file.online->T_C0So));
      r.outputs.push_back("overlay_online.png");
    }
  } else if (opt.overlays) {
    r.warnings.push_back("no overlay: no sonar scan close to a camera image during the calibration");
  }
  return r;
}

ExtrinsicError extrinsic_error(const Pose& T_est, const Pose& T_true) {
  return {rotation_angle_between(T_est.R, T_true.R) * 180.0 / M_PI, (T_est.p - T_true.p).norm()};
}

std::optional<Pose> read_truth_T_C0So(const std::string& sequence_dir) {
  const std::filesystem::path f = std::filesystem::path(sequence_dir) / "world" / "truth.yaml";
  if (!std::filesystem::exists(f)) return std::nullopt;
  try {
    const YAML::Node n = YAML::LoadFile(f.string())["T_C0So"];
    if (!n || !n["data"]) return std::nullopt;
    const auto d = n["data"].as<std::vector<double>>();
    if (d.size() != 16) return std::nullopt;
    Eigen::Matrix4d T;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T(r, c) = d[4 * r + c];
    return Pose::from_matrix(T);
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

}  // namespace viso

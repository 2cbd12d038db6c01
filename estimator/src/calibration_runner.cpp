#include "viso/estimator/calibration_runner.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "viso/calib/overlay.h"
#include "viso/sonar/preprocess.h"

namespace viso {

CalibrationRunner::CalibrationRunner(const calib::CalibParams& params, const sonar::SonarOdometryParams& odometry)
    : params_(params), session_(params), odometry_(odometry), preprocess_(odometry.preprocess) {}

void CalibrationRunner::on_frame(TimeNs t_ns, const Pose& T_WC0, const std::vector<Vec3>& new_p_FinW,
                                 const cv::Mat& left) {
  if (done()) return;
  if (t_first_ns_ < 0) t_first_ns_ = t_ns;
  session_.add_camera_pose(t_ns, T_WC0);
  last_left_ = left;
  last_left_ns_ = t_ns;
  last_T_WC_ = T_WC0;
  // Sliding window of landmarks (newest max_landmarks within landmark_window_s), handed to the
  // refined stage about once a second.
  for (const Vec3& p : new_p_FinW)
    if (p.allFinite()) landmarks_.emplace_back(t_ns, p);
  const auto& s = params_.session;
  while (!landmarks_.empty() && (landmarks_.front().first < t_ns - sec_to_ns(s.landmark_window_s) ||
                                 static_cast<int>(landmarks_.size()) > s.max_landmarks))
    landmarks_.pop_front();
  if (last_landmark_push_ns_ < 0 || t_ns - last_landmark_push_ns_ >= sec_to_ns(1.0)) {
    std::vector<Vec3> p_LinW;
    p_LinW.reserve(landmarks_.size());
    for (const auto& l : landmarks_) p_LinW.push_back(l.second);
    session_.set_landmarks(std::move(p_LinW));
    last_landmark_push_ns_ = t_ns;
  }
  session_.update();
}

bool CalibrationRunner::on_scan(const SonarScan& scan, const Pose& T_WC0_at_ping) {
  if (done()) return false;
  ++scans_;
  if (t_first_ns_ < 0) t_first_ns_ = scan.t_ns;
  // The camera pose at the ping keeps the session's camera track current up to the ping time.
  session_.add_camera_pose(scan.t_ns, T_WC0_at_ping);
  if (const auto T_So0So = odometry_.process(scan))
    session_.add_sonar_pose(scan.t_ns, *T_So0So);
  else
    ++odometry_failures_;
  const SonarScan clean = sonar::preprocess_scan(scan, preprocess_);
  session_.add_sonar_scan(scan.t_ns, clean.points_So_m);
  // Overlay pair: the scan with the most returns seen next to a recent image.
  if (!last_left_.empty() && std::llabs(scan.t_ns - last_left_ns_) < sec_to_ns(0.1) &&
      (!overlay_ || clean.points_So_m.size() > overlay_->points_So_m.size())) {
    overlay_ = OverlayPair{last_left_, last_T_WC_, T_WC0_at_ping, clean.points_So_m, last_left_ns_, scan.t_ns};
  }
  session_.update();
  if (done()) {
    t_done_ns_ = scan.t_ns;
    return true;
  }
  return false;
}

std::string CalibrationRunner::status() const {
  std::string s = session_.status();
  if (session_.stage() == calib::Stage::Coarse && scans_ >= 10 && 2 * odometry_failures_ > scans_)
    s += "; the sonar odometry registered only " + std::to_string(scans_ - odometry_failures_) + " of " +
         std::to_string(scans_) +
         " scans (too few surface features, or one plane in view), so the hand-eye stage has no sonar motion";
  return s;
}

cv::Mat draw_overlay(const OverlayPair& pair, const CameraIntrinsics& K, const Pose& T_C0So, int* n_drawn) {
  // Points into the camera at the image time: T_Cimage_So = T_WCimage^-1 T_WCping T_C0So.
  const Pose T_CimgSo = pair.T_WC_image.inverse() * pair.T_WC_scan * T_C0So;
  return calib::draw_sonar_overlay(pair.left, K, T_CimgSo, pair.points_So_m, {}, n_drawn);
}

void fill_sonar_camera(const CalibrationRunner& run, const filter::Filter& filter, const Pose& T_IC0,
                       const sonar::SonarUpdater* sonar, TimeNs t_last_ns, calib::CalibrationFile* file) {
  run.session().fill(file);
  file->online.reset();
  if (!run.done()) {
    file->online_status = "not run: calibration not finished (" + run.status() + ")";
    return;
  }
  const filter::PoseBlock* b = sonar ? sonar->extrinsic_block() : nullptr;
  if (!b || b->offset() < 0 || !filter.initialized()) {
    file->online_status = sonar ? "not run: the sonar extrinsic is not a filter state (sonar.estimate_extrinsic)"
                                : "not run: no calibration result to seed the sonar updater";
    return;
  }
  // Right perturbation of T_ISo = T_IC0 T_C0So equals that of T_C0So (T_IC0 held fixed).
  const Pose T_ISo = sonar->T_ISo();
  calib::SonarCameraEstimate e;
  e.T_C0So = T_IC0.inverse() * T_ISo;
  e.covariance = calib::filter_to_right_translation_first(filter.state().marginal_covariance({b}), T_ISo.R);
  e.data_s = std::max(0.0, ns_to_sec(t_last_ns - run.done_t_ns()));
  e.status = "ok";
  file->online = e;
}

}  // namespace viso

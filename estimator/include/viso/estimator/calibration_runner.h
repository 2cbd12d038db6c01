#pragma once
// CalibrationRunner: the glue between the running VIO and the sonar-camera calibration session
// (calib/sonar_camera_calibration.h, paper Section III-B). The System feeds it, while the
// extrinsic is unknown, the left-camera pose at every frame (T_WC0 = T_WI T_IC0) with the MSCKF's
// newly triangulated landmarks, and every sonar scan with the camera pose at the ping time. It
// runs the standalone sonar odometry (sonar::SonarOdometry) for the coarse hand-eye stage, keeps
// a sliding window of landmarks for the refined stage, and keeps one image / scan pair for the
// overlay figure. Once done(), prior() seeds the filter's T_ISo block.
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "viso/calib/calibration_yaml.h"
#include "viso/calib/sonar_camera_calibration.h"
#include "viso/core/calibration.h"
#include "viso/core/messages.h"
#include "viso/estimator/system_config.h"
#include "viso/filter/filter.h"
#include "viso/sonar/sonar_odometry.h"
#include "viso/sonar/sonar_updater.h"

namespace viso {

struct OverlayPair {
  cv::Mat left;     // left image (grey or BGR)
  Pose T_WC_image;  // camera pose at the image time
  Pose T_WC_scan;   // camera pose at the ping time
  std::vector<Eigen::Vector3f> points_So_m;
  TimeNs t_image_ns = -1, t_scan_ns = -1;
};

class CalibrationRunner {
 public:
  CalibrationRunner(const calib::CalibParams& params, const sonar::SonarOdometryParams& odometry);

  // Skip the coarse stage (`viso calib --init FILE`).
  void start_from(const Pose& T_C0So, const calib::Mat6& covariance) { session_.start_from(T_C0So, covariance); }

  // Per stereo frame once the VIO runs: left-camera pose, the landmarks the MSCKF triangulated
  // in this update (world frame), and the left image (kept by reference for the overlay).
  void on_frame(TimeNs t_ns, const Pose& T_WC0, const std::vector<Vec3>& new_p_FinW, const cv::Mat& left);
  // Per sonar scan: the camera pose at the ping time. Returns true when the calibration just
  // finished (stage Done) with this scan.
  bool on_scan(const SonarScan& scan, const Pose& T_WC0_at_ping);

  bool done() const { return session_.stage() == calib::Stage::Done; }
  const calib::SonarCameraCalibration& session() const { return session_; }
  calib::ExtrinsicPrior prior() const { return session_.prior(); }
  double seconds_to_done() const {
    return t_done_ns_ < 0 || t_first_ns_ < 0 ? -1.0 : ns_to_sec(t_done_ns_ - t_first_ns_);
  }
  TimeNs done_t_ns() const { return t_done_ns_; }
  long long odometry_failures() const { return odometry_failures_; }
  // The session's status, and while the coarse stage waits on a sonar odometry that registers
  // few scans, that too (a sonar that sees one plane gives the hand-eye no motion).
  std::string status() const;
  long long scans() const { return scans_; }
  const std::optional<OverlayPair>& overlay_pair() const { return overlay_; }

 private:
  calib::CalibParams params_;
  calib::SonarCameraCalibration session_;
  sonar::SonarOdometry odometry_;
  sonar::PreprocessParams preprocess_;
  std::deque<std::pair<TimeNs, Vec3>> landmarks_;
  TimeNs last_landmark_push_ns_ = -1;
  cv::Mat last_left_;
  TimeNs last_left_ns_ = -1;
  Pose last_T_WC_;
  std::optional<OverlayPair> overlay_;
  TimeNs t_first_ns_ = -1, t_done_ns_ = -1;
  long long odometry_failures_ = 0, scans_ = 0;
};

// Overlay figure of one image / scan pair with an extrinsic T_C0So (points of the scan moved to
// the image time with the camera motion between ping and image).
cv::Mat draw_overlay(const OverlayPair& pair, const CameraIntrinsics& K, const Pose& T_C0So, int* n_drawn = nullptr);

// sonar_camera coarse / refined (from the session) and online (the filter's T_ISo block after the
// hand-over, T_C0So = T_IC0^-1 T_ISo, data seconds from the hand-over to t_last_ns) of a run.
void fill_sonar_camera(const CalibrationRunner& run, const filter::Filter& filter, const Pose& T_IC0,
                       const sonar::SonarUpdater* sonar, TimeNs t_last_ns, calib::CalibrationFile* file);

}  // namespace viso

#include "viso/calib/coarse_calibrator.h"

#include <cmath>

namespace viso::calib {

void CoarseCalibrator::add_camera_pose(TimeNs t_ns, const Pose& T_WC) {
  if (!camera_.empty() && t_ns <= camera_.back().first) return;  // out of order: ignored
  camera_.emplace_back(t_ns, T_WC);
  try_pair_pending();
  // Keep what a pending sonar pose may still need, plus a short history.
  const TimeNs keep_from =
      sonar_pending_.empty() ? t_ns - sec_to_ns(2.0 * params_.max_interpolation_gap_s)
                             : sonar_pending_.front().first - sec_to_ns(params_.max_interpolation_gap_s);
  while (camera_.size() > 2 && camera_[1].first < keep_from) camera_.pop_front();
}

void CoarseCalibrator::add_sonar_pose(TimeNs t_ns, const Pose& T_So0So) {
  if (!sonar_pending_.empty() && t_ns <= sonar_pending_.back().first) return;
  sonar_pending_.emplace_back(t_ns, T_So0So);
  try_pair_pending();
}

void CoarseCalibrator::try_pair_pending() {
  const TimeNs max_gap = sec_to_ns(params_.max_interpolation_gap_s);
  while (!sonar_pending_.empty()) {
    const auto [t, T_So0So] = sonar_pending_.front();
    if (camera_.empty() || camera_.back().first < t) return;  // wait for a later camera pose
    sonar_pending_.pop_front();
    if (camera_.front().first > t) continue;  // older than every camera pose: cannot pair
    size_t k = 0;
    while (camera_[k].first < t) ++k;  // first camera pose at or after t (exists, see above)
    if (camera_[k].first == t) {
      add_pair(t, camera_[k].second, T_So0So);
      continue;
    }
    const auto& a = camera_[k - 1];
    const auto& b = camera_[k];
    if (b.first - a.first > max_gap) continue;  // camera track lost around t
    const double s =
        static_cast<double>(t - a.first) / static_cast<double>(b.first - a.first);
    add_pair(t, interpolate(a.second, b.second, s), T_So0So);
  }
}

void CoarseCalibrator::add_pair(TimeNs t_ns, const Pose& T_WC, const Pose& T_So0So) {
  if (!keyframes_.empty()) {
    const Stamped& last = keyframes_.back();
    const Pose A = last.T_WC.inverse() * T_WC;
    const double rot_deg = so3_log(A.R).norm() * 180.0 / M_PI;
    if (rot_deg < params_.keyframe_rotation_deg && A.p.norm() < params_.keyframe_translation_m)
      return;
    for (const Stamped& k : keyframes_)
      motions_.push_back({k.T_WC.inverse() * T_WC, k.T_So0So.inverse() * T_So0So});
    while (static_cast<int>(motions_.size()) > params_.max_motions)
      motions_.erase(motions_.begin());
  }
  if (first_t_ns_ < 0) first_t_ns_ = t_ns;
  last_t_ns_ = t_ns;
  keyframes_.push_back({t_ns, T_WC, T_So0So});
  while (static_cast<int>(keyframes_.size()) > std::max(1, params_.max_stride))
    keyframes_.pop_front();
}

double CoarseCalibrator::data_seconds() const {
  return first_t_ns_ < 0 ? 0.0 : ns_to_sec(last_t_ns_ - first_t_ns_);
}

void CoarseCalibrator::reset() {
  camera_.clear();
  sonar_pending_.clear();
  keyframes_.clear();
  motions_.clear();
  first_t_ns_ = last_t_ns_ = -1;
}

}  // namespace viso::calib

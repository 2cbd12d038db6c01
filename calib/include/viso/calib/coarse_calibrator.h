#pragma once
// Start-up collector for the coarse stage: camera poses T_WC (VIO, camera rate) and sonar poses
// T_So0Soi (standalone sonar odometry, sonar rate) arrive separately; the camera pose is
// interpolated at each sonar time, pose pairs are kept as keyframes once the rig has rotated or
// moved enough, and relative motions (A_i, B_i) are formed between each new keyframe and the last
// `max_stride` ones. solve() runs the hand-eye solver (hand_eye.h) and says "not yet" until the
// motions excite every direction.
#include <deque>
#include <vector>

#include "viso/calib/hand_eye.h"
#include "viso/calib/pose_buffer.h"
#include "viso/core/time.h"

namespace viso::calib {

class CoarseCalibrator {
 public:
  explicit CoarseCalibrator(HandEyeParams params = {});

  // Camera pose T_WC (left camera in the VIO world) at t_ns; times must increase.
  void add_camera_pose(TimeNs t_ns, const Pose& T_WC);
  // Sonar pose T_So0Soi (sonar odometry frame) at t_ns; paired once a camera pose follows it.
  void add_sonar_pose(TimeNs t_ns, const Pose& T_So0So);
  // Both poses already at the same time (e.g. a pipeline that interpolates itself).
  void add_pair(TimeNs t_ns, const Pose& T_WC, const Pose& T_So0So);

  // Hand-eye on everything collected so far; ok = false with the reason while not excited.
  HandEyeResult solve(const TranslationPrior* prior = nullptr) const {
    return solve_hand_eye(motions_, params_, prior);
  }

  const std::vector<RelativeMotion>& motions() const { return motions_; }
  int pairs_kept() const { return static_cast<int>(keyframes_.size()); }
  // Seconds of data between the first and the last pose pair used.
  double data_seconds() const;
  void reset();

 private:
  struct Stamped {
    TimeNs t_ns;
    Pose T_WC, T_So0So;
  };
  void try_pair_pending();

  HandEyeParams params_;
  PoseBuffer camera_;  // recent camera poses for interpolation
  std::deque<std::pair<TimeNs, Pose>> sonar_pending_;
  std::deque<Stamped> keyframes_;  // last max_stride kept pairs
  std::vector<RelativeMotion> motions_;
  TimeNs first_t_ns_ = -1, last_t_ns_ = -1;
};

}  // namespace viso::calib

#pragma once
// Trajectory evaluation, step 1: pair estimate poses with reference poses and align the estimate
// to the reference frame.
//
// Alignment (the estimate x_i onto the reference y_i, positions only):
//  - kSE3 / kSim3: Umeyama, "Least-squares estimation of transformation parameters between two
//    point patterns", PAMI 1991, Eq. (40)-(42): minimises sum ||y_i - (s R x_i + t)||^2, s = 1 for SE(3);
//  - kPosYaw: 4-DoF, a rotation about the gravity axis z and a translation: the unobservable
//    directions of visual-inertial odometry (the right choice for VIO/VISO);
//  - kNone: identity.
#include <string>
#include <vector>

#include "viso/io/trajectory_io.h"

namespace viso::eval {

enum class Alignment { kNone, kSE3, kSim3, kPosYaw };

const char* alignment_name(Alignment a);             // "none", "se3", "sim3", "posyaw"
Alignment parse_alignment(const std::string& name);  // throws InputError for other names

// y = s R x + t, mapping the estimate's world frame into the reference's world frame.
struct Sim3 {
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  double s = 1.0;

  Vec3 operator*(const Vec3& x) const { return s * (R * x) + t; }
  // Applies to a pose T_WB of the estimate: rotation R R_WB, position s R p + t.
  Pose apply(const Pose& T_WB) const { return Pose(Mat3(R * T_WB.R), Vec3(s * (R * T_WB.p) + t)); }
};

// Umeyama on paired points (same size, >= 3 for a unique rotation). Throws InputError when the
// sizes differ, there are fewer than 2 points, or the estimate's points are all equal.
Sim3 umeyama(const std::vector<Vec3>& x_est, const std::vector<Vec3>& y_ref, bool with_scale);
// Yaw about z plus translation, closed form: theta = atan2(sum (x cross y)_z, sum (x . y)_xy) on the
// centred points.
Sim3 align_posyaw(const std::vector<Vec3>& x_est, const std::vector<Vec3>& y_ref);
Sim3 estimate_alignment(const std::vector<Vec3>& x_est, const std::vector<Vec3>& y_ref, Alignment a);

struct AssociateParams {
  double max_dt_s = 0.01;          // largest |t_est + offset - t_ref| accepted
  double est_time_offset_s = 0.0;  // added to the estimate's timestamps before matching
};

// Index pairs (ref_index[k], est_index[k]), increasing in est_index.
struct Association {
  std::vector<size_t> ref_index;
  std::vector<size_t> est_index;
  size_t size() const { return est_index.size(); }
};

// With timestamps on both sides: each estimate pose takes the nearest reference pose in time, kept
// when within max_dt_s (O(n log m)). When either trajectory has no timestamps (KITTI): by index,
// which needs equal pose counts (InputError otherwise).
Association associate(const Trajectory& ref, const Trajectory& est, const AssociateParams& p = {});

// The paired poses after association and alignment: what every metric works on.
struct PairedTrajectories {
  std::vector<TimeNs> t_ns;   // estimate time of each pair (row index for KITTI)
  std::vector<Pose> T_ref;    // reference pose T_WB
  std::vector<Pose> T_est;    // estimate pose, aligned into the reference's world frame
  std::vector<Mat6> cov_est;  // empty, or the estimate's covariance moved into that frame
  bool has_timestamps = true;
  Alignment alignment = Alignment::kNone;
  Sim3 T_ref_est;  // the alignment applied
  // true when the reference moved too little (spread below kMinSpreadForPositionAlignment_m) for
  // a rotation from positions, and the SE(3) or yaw rotation came from the paired orientations.
  bool by_orientation = false;
  size_t size() const { return t_ns.size(); }
};

// Below this RMS distance of the reference positions from their centroid, a rotation fitted to the
// positions is dominated by their noise (a vehicle standing still): SE(3) and posyaw then take the
// rotation from the paired orientations instead, R = argmax sum tr(R_ref R_est^T R^T).
inline constexpr double kMinSpreadForPositionAlignment_m = 0.25;
// The rotation (about z only for posyaw) that best maps the estimate's orientations onto the
// reference's, and the translation that maps the estimate's centroid onto the reference's.
Sim3 align_by_orientation(const std::vector<Pose>& T_est, const std::vector<Pose>& T_ref, bool yaw_only);

// Associates, estimates the alignment from the paired positions, applies it. Throws InputError
// when fewer than 3 pairs are found (message gives both time ranges and max_dt).
PairedTrajectories pair_and_align(const Trajectory& ref, const Trajectory& est, Alignment alignment,
                                  const AssociateParams& p = {});

}  // namespace viso::eval

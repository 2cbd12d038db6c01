#pragma once
// Coarse sonar-camera calibration: hand-eye A_i X = X B_i (paper Section III-B, Eq. 4), where
// A_i = T_C(i-1)Ci is a camera relative motion (from the VIO), B_i = T_So(i-1)Soi the sonar's
// relative motion over the same interval (from the standalone sonar odometry) and X = T_CSo.
// Closed-form rotation (Kabsch on the rotation vectors: log R_A = R_X log R_B), linear
// least-squares translation ((R_A - I) t_X = R_X t_B - t_A), then robust Gauss-Newton on Eq. 4.
#include <string>
#include <vector>

#include "viso/calib/calib_params.h"
#include "viso/calib/se3_covariance.h"
#include "viso/core/geometry.h"

namespace viso::calib {

struct RelativeMotion {
  Pose A;  // T_C(i-1)Ci
  Pose B;  // T_So(i-1)Soi
};

// How well the motions constrain X. Never solve when `sufficient` is false.
struct Excitation {
  Eigen::Vector3d rotation_sv_deg = Eigen::Vector3d::Zero();  // singular values of [theta a^T]
  double translation_information = 0.0;                       // sqrt(lambda_min(sum (R_A - I)^T (R_A - I)))
  double total_translation_m = 0.0;                           // sum of |t_A|
  int motions = 0;
  int rotating_motions = 0;  // motions above min_motion_rotation_deg
  // The least excited directions: the rotation axis (in the camera frame) about which the
  // motions turned least, and the camera-frame direction of t_CSo they constrain least (under
  // pure yaw: along the yaw axis, where (R_A - I) t = 0).
  Eigen::Vector3d weakest_rotation_axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d weakest_translation_dir = Eigen::Vector3d::UnitZ();
  bool sufficient = false;
  bool rotation_sufficient = false;  // the rotation checks pass (the translation may not)
  std::string reason;                // why not, in words (empty when sufficient)
  std::string observable;            // what the motions make observable, in words
};

Excitation check_excitation(const std::vector<RelativeMotion>& motions, const HandEyeParams& p);

// Closed-form R_CSo from the rotation axes (Kabsch / orthogonal Procrustes on log R).
Mat3 hand_eye_rotation(const std::vector<RelativeMotion>& motions, double min_rotation_rad);
// Linear least-squares t_CSo given R_CSo; prior_weight > 0 adds prior_weight |t - t_prior|^2
// (in the rows' unit weight) for motions that leave a direction of t unconstrained.
Vec3 hand_eye_translation(const std::vector<RelativeMotion>& motions, const Mat3& R_CSo,
                          const Vec3& t_prior = Vec3::Zero(), double prior_weight = 0.0);

// Eq. 4 residual of one motion, r = (t(A X) - t(X B), log(R(A X)^T R(X B))), unwhitened, and its
// Jacobian with respect to the right perturbation of X (se3_covariance.h).
Vec6 hand_eye_residual(const RelativeMotion& m, const Pose& X, Mat6* d_res_d_x = nullptr);

struct HandEyeResult {
  bool ok = false;
  std::string reason;              // why not ok ("not yet: ...") or empty
  Pose T_CSo;                      // valid only when ok
  Mat6 covariance = Mat6::Zero();  // right perturbation of T_CSo, residual-variance scaled
  Excitation excitation;
  Pose T_CSo_closed_form;  // before the nonlinear refinement
  int iterations = 0;
  int inliers = 0;            // motions with Huber weight 1
  double whitened_rms = 0.0;  // RMS of whitened residual norms / sqrt(6)
  // Solved with the translation prior because the motions did not constrain it (its weakest
  // direction is excitation.weakest_translation_dir); the covariance includes the prior.
  bool translation_from_prior = false;
};

// A prior on t_CSo for motions that constrain the rotation but not the translation: the mean
// (sensor.yaml's, or zero) and an isotropic sigma.
struct TranslationPrior {
  Eigen::Vector3d t_CSo_m = Eigen::Vector3d::Zero();
  double sigma_m = 0.3;
};

// Excitation check, closed form, robust refinement. Returns ok = false with the reason instead
// of a poorly constrained answer; with a translation prior, motions whose rotation is excited
// but whose translation is not are solved with it (translation_from_prior).
HandEyeResult solve_hand_eye(const std::vector<RelativeMotion>& motions, const HandEyeParams& p,
                             const TranslationPrior* prior = nullptr);

}  // namespace viso::calib

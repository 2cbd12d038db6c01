#pragma once
// The sonar measurement as a filter linear system (III-C.4 in the MSCKF): for each inlier
// correspondence between keyframe k (clone T_WIk) and the current scan i (clone T_WIi), the
// residual r = -E of sonar_residual.h (or its point-to-plane row), H over
// [clone_k..., clone_i, T_ISo], whitened by the measurement covariance (so the noise is unit and
// the system can be QR-compressed), each correspondence gated by chi-square on its own
// innovation covariance S = H P H^T + R (P: marginal covariance of the involved blocks).
#include <vector>

#include "viso/filter/linear_system.h"
#include "viso/filter/state.h"
#include "viso/sonar/association.h"
#include "viso/sonar/surface_features.h"

namespace viso::sonar {

struct SonarPairObservation {
  const filter::PoseBlock* clone_k = nullptr;     // keyframe clone T_WIk
  const std::vector<SurfaceFeature>* features_k = nullptr;
  std::vector<Correspondence> corrs;              // inliers, cur -> current scan's features
};

struct SonarSystemOptions {
  bool point_to_plane = false;
  // Jacobians at the blocks' first estimates (fej), residual at their values: the FEJ rule of
  // the filter (imu_propagator.h), so the sonar rows keep the unobservable global position and
  // yaw directions of the linearised system.
  bool use_fej = true;
  double chi2_probability = 0.95;  // per-correspondence gate (<= 0: no gate)
  double min_sigma_m = 0.01;       // floor of the per-axis measurement sigma [m]
};

struct SonarSystemStats {
  int correspondences = 0, gated_out = 0, rows = 0;
};

// ext: the online extrinsic block T_ISo, or nullptr to hold T_ISo_fixed constant.
filter::LinearSystem build_sonar_system(const filter::State& state, const filter::PoseBlock& clone_i,
                                        const std::vector<SurfaceFeature>& features_i,
                                        const std::vector<SonarPairObservation>& pairs,
                                        const filter::PoseBlock* ext, const Pose& T_ISo_fixed,
                                        const SonarSystemOptions& options, SonarSystemStats* stats);

}  // namespace viso::sonar

#include "viso/sonar/keyframe_matcher.h"

namespace viso::sonar {

KeyframeMatch match_to_keyframe(const std::vector<SurfaceFeature>& cur, const Pose& T_KI_prior,
                                const SonarKeyframe& kf, const MatchParams& prm) {
  KeyframeMatch m;
  if (!kf.index || cur.empty() || kf.features.empty()) return m;
  const auto first = associate(cur, T_KI_prior, kf.features, *kf.index, prm.association);
  m.candidates = static_cast<int>(first.size());
  const RansacResult r1 = ransac_rigid(cur, kf.features, first, prm.ransac);
  if (!r1.ok) return m;
  const Pose d = T_KI_prior.inverse() * r1.T_SoK_SoI;
  if (d.p.norm() > prm.max_prior_translation_m ||
      rotation_angle_between(Mat3::Identity(), d.R) > prm.max_prior_rotation_rad)
    return m;
  AssociationParams ap = prm.association;
  ap.radius_m = prm.refine_radius_m;
  const auto second = associate(cur, r1.T_SoK_SoI, kf.features, *kf.index, ap);
  const RansacResult r2 = ransac_rigid(cur, kf.features, second, prm.ransac);
  if (!r2.ok) return m;
  m.ok = true;
  m.T_SoK_SoI = r2.T_SoK_SoI;
  m.rejected = static_cast<int>(second.size() - r2.inliers.size());
  m.inliers = r2.inliers;
  return m;
}

}  // namespace viso::sonar

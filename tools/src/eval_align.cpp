#include "viso/tools/eval_align.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "viso/io/csv.h"

namespace viso::eval {
namespace {

void check_sizes(const std::vector<Vec3>& x, const std::vector<Vec3>& y) {
  if (x.size() != y.size())
    throw InputError("alignment: " + std::to_string(x.size()) + " estimate points but " + std::to_string(y.size()) +
                     " reference points");
  if (x.size() < 2) throw InputError("alignment: needs at least 2 paired points, got " + std::to_string(x.size()));
}

Vec3 mean_of(const std::vector<Vec3>& v) {
  Vec3 m = Vec3::Zero();
  for (const auto& a : v) m += a;
  return m / static_cast<double>(v.size());
}

}  // namespace

const char* alignment_name(Alignment a) {
  switch (a) {
    case Alignment::kSE3: return "se3";
    case Alignment::kSim3: return "sim3";
    case Alignment::kPosYaw: return "posyaw";
    default: return "none";
  }
}

Alignment parse_alignment(const std::string& name) {
  if (name == "none") return Alignment::kNone;
  if (name == "se3") return Alignment::kSE3;
  if (name == "sim3") return Alignment::kSim3;
  if (name == "posyaw") return Alignment::kPosYaw;
  throw InputError("unknown alignment '" + name + "' (expected se3, sim3, posyaw or none)");
}

Sim3 umeyama(const std::vector<Vec3>& x_est, const std::vector<Vec3>& y_ref, bool with_scale) {
  check_sizes(x_est, y_ref);
  const double n = static_cast<double>(x_est.size());
  const Vec3 mu_x = mean_of(x_est), mu_y = mean_of(y_ref);
  double sigma2_x = 0.0;         // Eq. (36)
  Mat3 Sigma_xy = Mat3::Zero();  // Eq. (38)
  for (size_t i = 0; i < x_est.size(); ++i) {
    const Vec3 dx = x_est[i] - mu_x;
    sigma2_x += dx.squaredNorm();
    Sigma_xy += (y_ref[i] - mu_y) * dx.transpose();
  }
  sigma2_x /= n;
  Sigma_xy /= n;
  if (sigma2_x <= 1e-300) throw InputError("alignment: the estimate's positions are all equal");
  Eigen::JacobiSVD<Mat3> svd(Sigma_xy, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 S = Mat3::Identity();  // Eq. (39): reflection guard
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(2, 2) = -1.0;
  Sim3 T;
  T.R = svd.matrixU() * S * svd.matrixV().transpose();                                  // Eq. (40)
  T.s = with_scale ? (svd.singularValues().asDiagonal() * S).trace() / sigma2_x : 1.0;  // Eq. (42)
  T.t = mu_y - T.s * T.R * mu_x;                                                        // Eq. (41)
  return T;
}

Sim3 align_posyaw(const std::vector<Vec3>& x_est, const std::vector<Vec3>& y_ref) {
  check_sizes(x_est, y_ref);
  const Vec3 mu_x = mean_of(x_est), mu_y = mean_of(y_ref);
  // max over theta of sum y^T Rz(theta) x (xy parts): tan(theta) = sum (x cross y)_z / sum (x . y)_xy.
  double c = 0.0, s = 0.0;
  for (size_t i = 0; i < x_est.size(); ++i) {
    const Vec3 x = x_est[i] - mu_x, y = y_ref[i] - mu_y;
    c += x.x() * y.x() + x.y() * y.y();
    s += x.x() * y.y() - x.y() * y.x();
  }
  const double theta = (c == 0.0 && s == 0.0) ? 0.0 : std::atan2(s, c);
  Sim3 T;
  T.R = Eigen::AngleAxisd(theta, Vec3::UnitZ()).toRotationMatrix();
  T.t = mu_y - T.R * mu_x;
  return T;
}

Sim3 align_by_orientation(const std::vector<Pose>& T_est, const std::vector<Pose>& T_ref, bool yaw_only) {
  if (T_est.size() != T_ref.size() || T_est.empty())
    throw InputError("alignment by orientation: needs equal, non-zero pose counts");
  Mat3 M = Mat3::Zero();
  Vec3 mu_x = Vec3::Zero(), mu_y = Vec3::Zero();
  for (size_t i = 0; i < T_est.size(); ++i) {
    M += T_ref[i].R * T_est[i].R.transpose();
    mu_x += T_est[i].p, mu_y += T_ref[i].p;
  }
  mu_x /= static_cast<double>(T_est.size()), mu_y /= static_cast<double>(T_est.size());
  Sim3 T;
  if (yaw_only) {
    // max over theta of tr(Rz(theta)^T M): tan(theta) = (M10 - M01) / (M00 + M11).
    T.R = Eigen::AngleAxisd(std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1)), Vec3::UnitZ()).toRotationMatrix();
  } else {
    // The rotation nearest M in the Frobenius norm (its polar factor).
    Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 S = Mat3::Identity();
    if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(2, 2) = -1.0;
    T.R = svd.matrixU() * S * svd.matrixV().transpose();
  }
  T.t = mu_y - T.R * mu_x;
  return T;
}

Sim3 estimate_alignment(const std::vector<Vec3>& x_est, const std::vector<Vec3>& y_ref, Alignment a) {
  switch (a) {
    case Alignment::kSE3: return umeyama(x_est, y_ref, false);
    case Alignment::kSim3: return umeyama(x_est, y_ref, true);
    case Alignment::kPosYaw: return align_posyaw(x_est, y_ref);
    default: return Sim3();
  }
}

Association associate(const Trajectory& ref, const Trajectory& est, const AssociateParams& p) {
  Association a;
  if (!ref.has_timestamps || !est.has_timestamps) {
    if (ref.size() != est.size())
      throw InputError("pairing by index (no timestamps in " + (ref.has_timestamps ? est.source : ref.source) +
                       ") needs equal pose counts: reference " + std::to_string(ref.size()) + ", estimate " +
                       std::to_string(est.size()));
    for (size_t i = 0; i < est.size(); ++i) {
      a.ref_index.push_back(i);
      a.est_index.push_back(i);
    }
    return a;
  }
  const TimeNs offset_ns = sec_to_ns(p.est_time_offset_s);
  const TimeNs max_dt_ns = sec_to_ns(p.max_dt_s);
  const auto& R = ref.poses;
  for (size_t i = 0; i < est.size(); ++i) {
    const TimeNs t = est.poses[i].t_ns + offset_ns;
    auto it = std::lower_bound(R.begin(), R.end(), t, [](const StampedPose& sp, TimeNs v) { return sp.t_ns < v; });
    size_t best = R.size();
    TimeNs best_dt = 0;
    if (it != R.end()) {
      best = static_cast<size_t>(it - R.begin());
      best_dt = it->t_ns - t;
    }
    if (it != R.begin()) {
      const TimeNs dt = t - std::prev(it)->t_ns;
      if (best == R.size() || dt <= best_dt) {
        best = static_cast<size_t>(std::prev(it) - R.begin());
        best_dt = dt;
      }
    }
    if (best < R.size() && best_dt <= max_dt_ns) {
      a.ref_index.push_back(best);
      a.est_index.push_back(i);
    }
  }
  return a;
}

PairedTrajectories pair_and_align(const Trajectory& ref, const Trajectory& est, Alignment alignment,
                                  const AssociateParams& p) {
  const Association a = associate(ref, est, p);
  if (a.size() < 3) {
    throw InputError(
        "only " + std::to_string(a.size()) + " poses of " + est.source + " match " + ref.source + " within " +
        std::to_string(p.max_dt_s) + " s (estimate " + format_ns_as_seconds(est.poses.front().t_ns) + " .. " +
        format_ns_as_seconds(est.poses.back().t_ns) + " s, reference " + format_ns_as_seconds(ref.poses.front().t_ns) +
        " .. " + format_ns_as_seconds(ref.poses.back().t_ns) + " s)");
  }
  PairedTrajectories out;
  out.has_timestamps = ref.has_timestamps && est.has_timestamps;
  out.alignment = alignment;
  std::vector<Vec3> x(a.size()), y(a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    x[k] = est.poses[a.est_index[k]].T_WB.p;
    y[k] = ref.poses[a.ref_index[k]].T_WB.p;
  }
  const Vec3 mu_y = mean_of(y);
  double spread2 = 0.0;
  for (const Vec3& v : y) spread2 += (v - mu_y).squaredNorm();
  const double spread_m = std::sqrt(spread2 / static_cast<double>(y.size()));
  if ((alignment == Alignment::kSE3 || alignment == Alignment::kPosYaw) &&
      spread_m < kMinSpreadForPositionAlignment_m) {
    std::vector<Pose> Te(a.size()), Tr(a.size());
    for (size_t k = 0; k < a.size(); ++k) {
      Te[k] = est.poses[a.est_index[k]].T_WB;
      Tr[k] = ref.poses[a.ref_index[k]].T_WB;
    }
    out.T_ref_est = align_by_orientation(Te, Tr, alignment == Alignment::kPosYaw);
    out.by_orientation = true;
  } else {
    out.T_ref_est = estimate_alignment(x, y, alignment);
  }
  out.t_ns.resize(a.size());
  out.T_ref.resize(a.size());
  out.T_est.resize(a.size());
  // The covariance of (dtheta body, dp world): dtheta is unchanged, dp turns with s R.
  Mat6 J = Mat6::Identity();
  J.bottomRightCorner<3, 3>() = out.T_ref_est.s * out.T_ref_est.R;
  for (size_t k = 0; k < a.size(); ++k) {
    out.t_ns[k] = est.poses[a.est_index[k]].t_ns;
    out.T_ref[k] = ref.poses[a.ref_index[k]].T_WB;
    out.T_est[k] = out.T_ref_est.apply(est.poses[a.est_index[k]].T_WB);
    if (est.has_covariance()) out.cov_est.push_back(J * est.covariance[a.est_index[k]] * J.transpose());
  }
  return out;
}

}  // namespace viso::eval

#include "viso/vision/dynamic_initializer.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "viso/core/text.h"
#include "viso/filter/gravity_alignment.h"
#include "viso/filter/imu_preintegration.h"

namespace viso::vision {
namespace {

struct Bearing {
  int frame = 0, cam = 0;
  Eigen::Vector2d xy;
};

// The IMU from the first frame to each frame k: R_k (I0 <- Ik), alpha_k, beta_k in I0.
struct ImuChain {
  std::vector<Mat3> R;
  std::vector<Vec3> alpha, beta;
};

// Least squares in x = [v_0, g] (free) or [v_0, w] with g = G n + B w (fixed norm), the features
// eliminated. Residuals are the algebraic rows (p^C_x - x p^C_z, p^C_y - y p^C_z).
struct Solution {
  bool ok = false;
  Eigen::VectorXd x;
  Eigen::MatrixXd H;         // normal matrix of x (after the elimination)
  Eigen::VectorXd residual;  // all rows, feature by feature
  std::vector<Vec3> p_f;     // per used feature (NaN when dropped)
  int unknowns = 0;          // x and the features' 3 each
};

}  // namespace

DynamicInitializer::DynamicInitializer(const DynamicInitParams& params, const StereoRigModel& rig,
                                       const ImuNoise& noise, double gravity_mps2)
    : params_(params), rig_(rig), noise_(noise), gravity_(gravity_mps2) {}

void DynamicInitializer::add_frame(const FrameTracks& frame) {
  if (!params_.enabled) return;
  if (!frames_.empty() && frame.t_ns <= frames_.back().t_ns) frames_.clear();
  frames_.push_back(frame);
  const TimeNs t_keep = frame.t_ns - sec_to_ns(params_.window_s);
  while (frames_.size() > 1 && frames_.front().t_ns < t_keep) frames_.pop_front();
}

filter::InitResult DynamicInitializer::try_initialize(const filter::ImuBuffer& buffer) const {
  filter::InitResult res;
  if (!params_.enabled) {
    res.reason = "dynamic initialisation off";
    return res;
  }
  const TimeNs td_ns = static_cast<TimeNs>(std::llround(rig_.time_offset_s * 1e9));
  std::vector<const FrameTracks*> fr;
  if (!buffer.empty())
    for (const FrameTracks& f : frames_)
      if (f.t_ns + td_ns >= buffer.oldest_ns() && f.t_ns + td_ns <= buffer.newest_ns()) fr.push_back(&f);
  if (static_cast<int>(fr.size()) < params_.min_frames ||
      ns_to_sec(fr.back()->t_ns - fr.front()->t_ns) < 0.9 * params_.window_s) {
    res.reason = "dynamic: waiting for " + strprintf("%.1f s of tracked stereo frames", params_.window_s);
    return res;
  }
  const int K = static_cast<int>(fr.size());
  std::vector<double> t(K);
  for (int k = 0; k < K; ++k) t[k] = ns_to_sec(fr[k]->t_ns - fr[0]->t_ns);

  // Features: bearings per id, the longest tracks first.
  std::map<std::uint64_t, std::vector<Bearing>> by_id;
  for (int k = 0; k < K; ++k)
    for (const FeatureObservation& o : fr[k]->observations) {
      if (!o.xy_left.allFinite()) continue;
      by_id[o.id].push_back({k, 0, o.xy_left});
      if (o.has_right && o.xy_right.allFinite()) by_id[o.id].push_back({k, 1, o.xy_right});
    }
  std::vector<const std::vector<Bearing>*> feats;
  for (const auto& kv : by_id) {
    const auto& b = kv.second;
    if (static_cast<int>(b.size()) >= params_.min_observations && b.front().frame != b.back().frame)
      feats.push_back(&b);
  }
  std::sort(feats.begin(), feats.end(), [](const auto* a, const auto* b) { return a->size() > b->size(); });
  if (static_cast<int>(feats.size()) > params_.max_features) feats.resize(params_.max_features);
  if (static_cast<int>(feats.size()) < params_.min_features) {
    res.reason = "dynamic: " + strprintf("%d features tracked over the window (%d needed)",
                                         static_cast<int>(feats.size()), params_.min_features);
    return res;
  }

  std::vector<std::vector<ImuSample>> seg(K - 1);
  for (int k = 0; k + 1 < K; ++k)
    if (!buffer.between(fr[k]->t_ns + td_ns, fr[k + 1]->t_ns + td_ns, &seg[k])) {
      res.reason = "dynamic: the IMU does not cover the frames";
      return res;
    }
  auto chain = [&](const Vec3& b_g) {
    ImuChain c;
    filter::ImuPreintegration pre(b_g, Vec3::Zero(), noise_);
    c.R.push_back(Mat3::Identity());
    c.alpha.push_back(Vec3::Zero());
    c.beta.push_back(Vec3::Zero());
    for (int k = 0; k + 1 < K; ++k) {
      pre.integrate(seg[k]);
      c.R.push_back(pre.dR());
      c.alpha.push_back(pre.dp());
      c.beta.push_back(pre.dv());
    }
    return c;
  };
  const Pose T_IC[2] = {rig_.T_IC0, rig_.T_IC1};
  Mat3 R_CI[2];
  Vec3 p_CI[2];
  for (int c = 0; c < 2; ++c) {
    R_CI[c] = T_IC[c].R.transpose();
    p_CI[c] = -(R_CI[c] * T_IC[c].p);
  }
  // fixed: g = gravity n + B w with n, B given; else g free.
  auto solve = [&](const ImuChain& ch, bool fixed, const Vec3& n, const Eigen::Matrix<double, 3, 2>& Bt) {
    Solution s;
    const int nx = fixed ? 5 : 6;
    s.H = Eigen::MatrixXd::Zero(nx, nx);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nx);
    struct Rows {
      Eigen::MatrixXd A, B;
      Eigen::VectorXd y;
      Mat3 AtA_inv;
      bool used = false;
    };
    std::vector<Rows> rows(feats.size());
    for (size_t f = 0; f < feats.size(); ++f) {
      const auto& bs = *feats[f];
      Rows& r = rows[f];
      const int m = 2 * static_cast<int>(bs.size());
      r.A.resize(m, 3);
      r.B.resize(m, nx);
      r.y.resize(m);
      for (size_t i = 0; i < bs.size(); ++i) {
        const Bearing& b = bs[i];
        Eigen::Matrix<double, 2, 3> M;
        M << 1, 0, -b.xy.x(), 0, 1, -b.xy.y();
        const Eigen::Matrix<double, 2, 3> Q = M * R_CI[b.cam] * ch.R[b.frame].transpose();
        const double tk = t[b.frame];
        r.A.block<2, 3>(2 * i, 0) = Q;
        r.B.block<2, 3>(2 * i, 0) = -tk * Q;
        Eigen::Vector2d y = Q * ch.alpha[b.frame] - M * p_CI[b.cam];
        if (fixed) {
          r.B.block<2, 2>(2 * i, 3) = -0.5 * tk * tk * Q * Bt;
          y += 0.5 * tk * tk * gravity_ * Q * n;
        } else {
          r.B.block<2, 3>(2 * i, 3) = -0.5 * tk * tk * Q;
        }
        r.y.segment<2>(2 * i) = y;
      }
      const Mat3 AtA = r.A.transpose() * r.A;
      const Eigen::SelfAdjointEigenSolver<Mat3> es(AtA);
      if (!(es.eigenvalues()(0) > 1e-8 * es.eigenvalues()(2))) continue;  // no parallax
      r.AtA_inv = AtA.inverse();
      r.used = true;
      const Eigen::MatrixXd AtB = r.A.transpose() * r.B;
      const Vec3 Aty = r.A.transpose() * r.y;
      s.H += r.B.transpose() * r.B - AtB.transpose() * r.AtA_inv * AtB;
      rhs += r.B.transpose() * r.y - AtB.transpose() * r.AtA_inv * Aty;
      s.unknowns += 3;
    }
    s.x = s.H.ldlt().solve(rhs);
    if (!s.x.allFinite()) return s;
    s.unknowns += nx;
    std::vector<double> res_all;
    s.p_f.assign(feats.size(), Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
    for (size_t f = 0; f < feats.size(); ++f) {
      const Rows& r = rows[f];
      if (!r.used) continue;
      s.p_f[f] = r.AtA_inv * (r.A.transpose() * (r.y - r.B * s.x));
      const Eigen::VectorXd e = r.A * s.p_f[f] + r.B * s.x - r.y;
      res_all.insert(res_all.end(), e.data(), e.data() + e.size());
    }
    s.residual = Eigen::Map<Eigen::VectorXd>(res_all.data(), static_cast<Eigen::Index>(res_all.size()));
    s.ok = s.residual.size() > s.unknowns;
    return s;
  };
  const Eigen::Matrix<double, 3, 2> no_B = Eigen::Matrix<double, 3, 2>::Zero();

  // Gauss-Newton on the gyro bias over the free-gravity solution's residuals.
  Vec3 b_g = Vec3::Zero();
  Mat3 JtJ = Mat3::Identity();
  for (int it = 0; it < params_.max_iterations; ++it) {
    const Solution s0 = solve(chain(b_g), false, Vec3::UnitZ(), no_B);
    if (!s0.ok) break;
    Eigen::MatrixXd J(s0.residual.size(), 3);
    const double eps = 1e-5;
    bool same_rows = true;
    for (int a = 0; a < 3; ++a) {
      const Solution s1 = solve(chain(b_g + eps * Vec3::Unit(a)), false, Vec3::UnitZ(), no_B);
      if (!s1.ok || s1.residual.size() != s0.residual.size()) {
        same_rows = false;
        break;
      }
      J.col(a) = (s1.residual - s0.residual) / eps;
    }
    if (!same_rows) break;
    JtJ = J.transpose() * J;
    const Vec3 step = -JtJ.ldlt().solve(J.transpose() * s0.residual);
    if (!step.allFinite()) break;
    b_g += step;
    if (step.norm() < 1e-6) break;
  }
  const ImuChain ch = chain(b_g);
  const Solution free = solve(ch, false, Vec3::UnitZ(), no_B);
  if (!free.ok) {
    res.reason = "dynamic: the alignment's least squares failed (too little parallax)";
    return res;
  }
  const Vec3 g_free = free.x.tail<3>();
  const double g_err = std::abs(g_free.norm() - gravity_) / gravity_;
  if (!(g_err <= params_.max_gravity_error)) {
    res.reason = "dynamic: gravity from the alignment " +
                 strprintf("%.2f m/s^2 (%.1f %% off %.2f)", g_free.norm(), 100.0 * g_err, gravity_);
    return res;
  }
  // |g| fixed, its direction refined.
  Vec3 n = g_free.normalized();
  Solution fixed;
  Eigen::Matrix<double, 3, 2> Bt;
  for (int it = 0; it < 4; ++it) {
    Bt = filter::gravity_tangent_basis(n);
    fixed = solve(ch, true, n, Bt);
    if (!fixed.ok) {
      res.reason = "dynamic: the gravity refinement failed";
      return res;
    }
    if (it < 3) n = (gravity_ * n + Bt * fixed.x.tail<2>()).normalized();
  }
  const Vec3 g = gravity_ * n + Bt * fixed.x.tail<2>();
  const Vec3 v0 = fixed.x.head<3>();
  const double tK = t[K - 1];
  const Vec3 v_K = v0 + g * tK + ch.beta[K - 1];
  const Vec3 p_K = v0 * tK + 0.5 * g * tK * tK + ch.alpha[K - 1];

  // The bearings' residuals in pixels, against the solution.
  double sq = 0.0;
  int nobs = 0, behind = 0;
  for (size_t f = 0; f < feats.size(); ++f) {
    if (!fixed.p_f[f].allFinite()) continue;
    for (const Bearing& b : *feats[f]) {
      const double tk = t[b.frame];
      const Vec3 p_k = v0 * tk + 0.5 * g * tk * tk + ch.alpha[b.frame];
      const Vec3 pc = R_CI[b.cam] * ch.R[b.frame].transpose() * (fixed.p_f[f] - p_k) + p_CI[b.cam];
      ++nobs;
      if (!(pc.z() > 0.0)) {
        ++behind;
        continue;
      }
      sq += (pc.head<2>() / pc.z() - b.xy).squaredNorm();
    }
  }
  const double rms_px = nobs > behind ? rig_.fu0 * std::sqrt(sq / (nobs - behind)) : 1e9;
  if (!(rms_px <= params_.max_rms_px) || behind > nobs / 10) {
    res.reason =
        "dynamic: the bearings do not fit " + strprintf("(residual RMS %.2f px, %d behind the camera)", rms_px, behind);
    return res;
  }

  // Covariance of x from the algebraic rows' own scatter; v_K = v_0 + (G n + B w) t_K + beta.
  const double dof = std::max(1.0, double(fixed.residual.size() - fixed.unknowns));
  const double s2 = fixed.residual.squaredNorm() / dof;
  const Eigen::MatrixXd Cx = fixed.H.inverse() * s2;
  Eigen::Matrix<double, 3, 5> Jv;
  Jv << Mat3::Identity(), tK * Bt;
  const Mat3 Cv = Jv * Cx * Jv.transpose();
  const double sig_v = std::sqrt(Cv.trace() / 3.0);
  const double sig_tilt = std::sqrt(Cx.bottomRightCorner<2, 2>().trace() / 2.0) / gravity_;
  const double sig_bg = std::sqrt((JtJ.inverse() * s2).trace() / 3.0);

  filter::AlignedState a;
  a.R_0I = ch.R[K - 1];
  a.p_IinF0 = p_K;
  a.v_IinF0 = v_K;
  a.g_F0 = n;  // the refined direction
  a.b_g = b_g;
  a.sigma_tilt_rad = sig_tilt, a.sigma_velocity_mps = sig_v, a.sigma_gyro_bias = sig_bg;
  res = filter::init_from_alignment(a, {params_.min_sigma_roll_pitch_rad, params_.min_sigma_velocity_mps,
                                        params_.min_sigma_gyro_bias, params_.sigma_accel_bias});
  res.t_ns = fr[K - 1]->t_ns + td_ns;
  res.reason = "dynamic: visual-inertial alignment of " +
               strprintf("%d features over %d frames (%.2f s)", static_cast<int>(feats.size()), K, tK) +
               strprintf(", speed %.2f m/s, unconstrained gravity %.3f m/s^2, bearing residual %.2f px",
                         res.x.v_IinW.norm(), g_free.norm(), rms_px);
  return res;
}

}  // namespace viso::vision

#include "viso/calib/hand_eye.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>

namespace viso::calib {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kRadToDeg = 180.0 / M_PI;

std::string fmt(double x) {
  std::ostringstream o;
  o.precision(3);
  o << x;
  return o.str();
}

// Whitening weights (diagonal of the information matrix) of the Eq. 4 residual.
Vec6 information_diagonal(const HandEyeParams& p) {
  const double it = 1.0 / (p.translation_sigma_m * p.translation_sigma_m);
  const double sr = p.rotation_sigma_deg * kDegToRad;
  const double ir = 1.0 / (sr * sr);
  Vec6 w;
  w << it, it, it, ir, ir, ir;
  return w;
}

}  // namespace

Excitation check_excitation(const std::vector<RelativeMotion>& motions, const HandEyeParams& p) {
  Excitation e;
  e.motions = static_cast<int>(motions.size());
  Mat3 S = Mat3::Zero();  // sum of (theta a)(theta a)^T = S_stack^T S_stack
  Mat3 T = Mat3::Zero();  // sum (R_A - I)^T (R_A - I)
  const double min_rot = p.min_motion_rotation_deg * kDegToRad;
  for (const auto& m : motions) {
    const Vec3 phi = so3_log(m.A.R);
    if (phi.norm() >= min_rot) ++e.rotating_motions;
    S += phi * phi.transpose();
    const Mat3 D = m.A.R - Mat3::Identity();
    T += D.transpose() * D;
    e.total_translation_m += m.A.p.norm();
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(S), et(T);
  const Vec3 ls = es.eigenvalues().cwiseMax(0.0);  // ascending
  e.rotation_sv_deg = Vec3(std::sqrt(ls(2)), std::sqrt(ls(1)), std::sqrt(ls(0))) * kRadToDeg;
  e.translation_information = std::sqrt(std::max(0.0, et.eigenvalues()(0)));
  e.weakest_rotation_axis = es.eigenvectors().col(0);
  e.weakest_translation_dir = et.eigenvectors().col(0);
  {
    const Vec3& a = e.weakest_rotation_axis;
    const Vec3& d = e.weakest_translation_dir;
    e.observable = "rotation excitation " + fmt(e.rotation_sv_deg(0)) + " / " + fmt(e.rotation_sv_deg(1)) + " / " +
                   fmt(e.rotation_sv_deg(2)) + " deg (least about (" + fmt(a.x()) + ", " + fmt(a.y()) + ", " +
                   fmt(a.z()) + ") in the camera frame); translation information " + fmt(e.translation_information) +
                   " along (" + fmt(d.x()) + ", " + fmt(d.y()) + ", " + fmt(d.z()) + ")";
  }

  std::string why;
  if (e.motions < p.min_motions)
    why = "only " + std::to_string(e.motions) + " of " + std::to_string(p.min_motions) + " relative motions";
  else if (e.rotation_sv_deg(0) < p.min_second_axis_rotation_deg)
    why = "no rotation (largest axis excitation " + fmt(e.rotation_sv_deg(0)) + " deg)";
  else if (e.rotation_sv_deg(1) < p.min_second_axis_rotation_deg)
    why = "rotation about one axis only (second axis excitation " + fmt(e.rotation_sv_deg(1)) + " deg < " +
          fmt(p.min_second_axis_rotation_deg) + ")";
  e.rotation_sufficient = why.empty();
  if (e.rotation_sufficient) {
    if (e.translation_information < p.min_translation_information)
      why = "translation poorly constrained (information " + fmt(e.translation_information) + " < " +
            fmt(p.min_translation_information) + ")";
    else if (e.total_translation_m < p.min_total_translation_m)
      why = "too little travel (" + fmt(e.total_translation_m) + " m)";
  }
  e.sufficient = why.empty();
  if (!e.sufficient) e.reason = "not yet: " + why;
  return e;
}

Mat3 hand_eye_rotation(const std::vector<RelativeMotion>& motions, double min_rotation_rad) {
  // R_A = R_X R_B R_X^T, hence log R_A = R_X log R_B: orthogonal Procrustes on the rotation
  // vectors (each already weighted by its angle).
  Mat3 H = Mat3::Zero();
  for (const auto& m : motions) {
    const Vec3 alpha = so3_log(m.A.R), beta = so3_log(m.B.R);
    if (alpha.norm() < min_rotation_rad) continue;
    H += beta * alpha.transpose();
  }
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixV() * D * svd.matrixU().transpose();
}

Vec3 hand_eye_translation(const std::vector<RelativeMotion>& motions, const Mat3& R_CSo, const Vec3& t_prior,
                          double prior_weight) {
  // (R_A - I) t_X = R_X t_B - t_A, stacked; normal equations (3x3), plus prior_weight (t - t_prior).
  Mat3 N = prior_weight * Mat3::Identity();
  Vec3 b = prior_weight * t_prior;
  for (const auto& m : motions) {
    const Mat3 D = m.A.R - Mat3::Identity();
    N += D.transpose() * D;
    b += D.transpose() * (R_CSo * m.B.p - m.A.p);
  }
  return N.ldlt().solve(b);
}

Vec6 hand_eye_residual(const RelativeMotion& m, const Pose& X, Mat6* d_res_d_x) {
  // Eq. 4: A X = X B. Translation and rotation parts of (A X) vs (X B).
  const Mat3 E0 = (m.A.R * X.R).transpose() * X.R * m.B.R;
  Vec6 r;
  r.head<3>() = (m.A.R * X.p + m.A.p) - (X.R * m.B.p + X.p);
  r.tail<3>() = so3_log(E0);
  if (d_res_d_x) {
    // Right perturbation X * (Exp(phi), rho): t_X += R_X rho, R_X <- R_X Exp(phi).
    // E(phi) = Exp(-phi) E0 Exp(R_B^T phi) ~= E0 Exp((R_B^T - E0^T) phi).
    d_res_d_x->setZero();
    d_res_d_x->block<3, 3>(0, 0) = (m.A.R - Mat3::Identity()) * X.R;
    d_res_d_x->block<3, 3>(0, 3) = X.R * skew(m.B.p);
    d_res_d_x->block<3, 3>(3, 3) = so3_right_jacobian_inv(r.tail<3>()) * (m.B.R.transpose() - E0.transpose());
  }
  return r;
}

HandEyeResult solve_hand_eye(const std::vector<RelativeMotion>& motions, const HandEyeParams& p,
                             const TranslationPrior* prior) {
  HandEyeResult res;
  res.excitation = check_excitation(motions, p);
  const bool use_prior = !res.excitation.sufficient && res.excitation.rotation_sufficient && prior;
  if (!res.excitation.sufficient && !use_prior) {
    res.reason = res.excitation.reason;
    return res;
  }
  res.translation_from_prior = use_prior;
  const Vec6 info = information_diagonal(p);
  // The prior's weight in the whitened cost, and in the closed form's unit-weight rows.
  const double w_prior = use_prior ? 1.0 / (prior->sigma_m * prior->sigma_m) : 0.0;
  const Vec3 t_prior = use_prior ? Vec3(prior->t_CSo_m) : Vec3::Zero();
  Pose X;
  X.R = hand_eye_rotation(motions, p.min_motion_rotation_deg * kDegToRad);
  X.p = hand_eye_translation(motions, X.R, t_prior, w_prior / info(0));
  res.T_CSo_closed_form = X;

  // Robust cost: sum of Huber(e_i), e_i the whitened residual norm of motion i.
  auto evaluate = [&](const Pose& Xe, Mat6* H, Vec6* g, int* inliers, double* sum_e2) {
    double cost = 0.0;
    if (H) H->setZero();
    if (g) g->setZero();
    if (inliers) *inliers = 0;
    if (sum_e2) *sum_e2 = 0.0;
    Mat6 J;
    for (const auto& m : motions) {
      const Vec6 r = hand_eye_residual(m, Xe, H ? &J : nullptr);
      const double e2 = r.dot(info.asDiagonal() * r);
      const double e = std::sqrt(e2);
      const double w = e <= p.huber_k ? 1.0 : p.huber_k / e;
      cost += e <= p.huber_k ? 0.5 * e2 : p.huber_k * (e - 0.5 * p.huber_k);
      if (inliers && w == 1.0) ++*inliers;
      if (sum_e2) *sum_e2 += w * e2;
      if (H) {
        const Eigen::Matrix<double, 6, 6> JtW = J.transpose() * info.asDiagonal();
        *H += w * JtW * J;
        *g += w * JtW * r;
      }
    }
    if (w_prior > 0.0) {
      // (t_X - t_prior) / sigma; d t_X / d rho = R_X under the right perturbation.
      const Vec3 r = Xe.p - t_prior;
      cost += 0.5 * w_prior * r.squaredNorm();
      if (H) {
        H->topLeftCorner<3, 3>() += w_prior * Xe.R.transpose() * Xe.R;
        g->head<3>() += w_prior * Xe.R.transpose() * r;
      }
    }
    return cost;
  };

  // Levenberg-Marquardt on the right perturbation of X (IRLS weights per iteration).
  double lambda = 1e-4;
  Mat6 H;
  Vec6 g;
  double cost = evaluate(X, &H, &g, nullptr, nullptr);
  for (res.iterations = 0; res.iterations < p.max_iterations; ++res.iterations) {
    Mat6 Hd = H;
    Hd.diagonal() += lambda * H.diagonal().cwiseMax(1e-9);
    const Vec6 delta = -Hd.ldlt().solve(g);
    if (!delta.allFinite()) break;
    const Pose Xn = retract_right(X, delta);
    Mat6 Hn;
    Vec6 gn;
    const double cn = evaluate(Xn, &Hn, &gn, nullptr, nullptr);
    if (cn <= cost) {
      X = Xn, H = Hn, g = gn;
      const bool small = delta.norm() < 1e-10 || cost - cn < 1e-12 * (1.0 + cost);
      cost = cn;
      lambda = std::max(1e-9, lambda * 0.3);
      if (small) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e8) break;
    }
  }
  double sum_e2 = 0.0;
  evaluate(X, &H, &g, &res.inliers, &sum_e2);
  const int n = static_cast<int>(motions.size());
  res.whitened_rms = std::sqrt(sum_e2 / (6.0 * n));
  if (!(res.whitened_rms <= p.max_whitened_rms)) {
    res.reason = "refused: whitened RMS residual " + fmt(res.whitened_rms) + " > " + fmt(p.max_whitened_rms) +
                 " (inconsistent motions or wrong time association)";
    return res;
  }
  // Covariance: inverse Gauss-Newton Hessian scaled by the residual variance factor.
  const double dof = std::max(1, 6 * n - 6);
  res.covariance = H.inverse() * (sum_e2 / dof);
  res.T_CSo = X;
  res.ok = res.covariance.allFinite();
  if (!res.ok) res.reason = "refused: singular information matrix";
  return res;
}

}  // namespace viso::calib

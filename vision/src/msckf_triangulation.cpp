#include "viso/vision/msckf_triangulation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

namespace viso::vision {
namespace {

// Sum of squared normalised reprojection errors and the Gauss-Newton system for p_FinW.
double reprojection(const std::vector<BearingView>& views, const Vec3& p, double min_depth, Mat3* JtJ, Vec3* Jtr,
                    bool* in_front) {
  double cost = 0.0;
  JtJ->setZero();
  Jtr->setZero();
  *in_front = true;
  for (const BearingView& v : views) {
    const Mat3 R_CW = v.T_WC.R.transpose();
    const Vec3 p_C = R_CW * (p - v.T_WC.p);
    if (p_C.z() < min_depth) {
      *in_front = false;
      return 1e30;
    }
    const double iz = 1.0 / p_C.z();
    const Eigen::Vector2d e = v.xy - Eigen::Vector2d(p_C.x() * iz, p_C.y() * iz);
    cost += e.squaredNorm();
    Eigen::Matrix<double, 2, 3> d_z_d_pC;
    d_z_d_pC << iz, 0.0, -p_C.x() * iz * iz, 0.0, iz, -p_C.y() * iz * iz;
    const Eigen::Matrix<double, 2, 3> J = d_z_d_pC * R_CW;  // d h / d p_FinW
    *JtJ += J.transpose() * J;
    *Jtr += J.transpose() * e;
  }
  return cost;
}

}  // namespace

bool triangulate(const std::vector<BearingView>& views, const TriangulationParams& params, Vec3* p_FinW,
                 bool* no_parallax) {
  if (no_parallax) *no_parallax = false;
  if (views.size() < 2) return false;
  // Linear: sum_i (I - b b^T)(p - c_i) = 0 with b_i the unit bearing in W.
  Mat3 A = Mat3::Zero();
  Vec3 rhs = Vec3::Zero();
  for (const BearingView& v : views) {
    const Vec3 b = (v.T_WC.R * Vec3(v.xy.x(), v.xy.y(), 1.0)).normalized();
    const Mat3 Pb = Mat3::Identity() - b * b.transpose();
    A += Pb;
    rhs += Pb * v.T_WC.p;
  }
  Eigen::SelfAdjointEigenSolver<Mat3> es(A);
  const double ev_min = es.eigenvalues()(0), ev_max = es.eigenvalues()(2);
  if (!(ev_min > 0.0) || ev_max / ev_min > params.max_condition) {
    if (no_parallax) *no_parallax = true;
    return false;
  }
  Vec3 p = A.ldlt().solve(rhs);
  if (!p.allFinite()) return false;

  // Levenberg-Marquardt on the 3D point.
  bool ok = false;
  Mat3 JtJ;
  Vec3 Jtr;
  double cost = reprojection(views, p, params.min_depth_m, &JtJ, &Jtr, &ok);
  if (!ok) return false;
  double lambda = 1e-3;
  for (int it = 0; it < params.max_iterations; ++it) {
    Mat3 Aug = JtJ;
    Aug.diagonal() *= (1.0 + lambda);
    const Vec3 dp = Aug.ldlt().solve(Jtr);
    if (!dp.allFinite()) return false;
    const Vec3 p_new = p + dp;
    bool ok_new = false;
    Mat3 JtJ_new;
    Vec3 Jtr_new;
    const double cost_new = reprojection(views, p_new, params.min_depth_m, &JtJ_new, &Jtr_new, &ok_new);
    if (ok_new && cost_new < cost) {
      const bool converged = dp.norm() < 1e-8 * (1.0 + p.norm()) || cost - cost_new < 1e-14;
      p = p_new;
      cost = cost_new;
      JtJ = JtJ_new;
      Jtr = Jtr_new;
      lambda = std::max(lambda * 0.1, 1e-8);
      if (converged) break;
    } else {
      lambda *= 10.0;
      if (lambda > 1e6) break;
    }
  }
  // Checks: depth in every view, rms reprojection error.
  for (const BearingView& v : views) {
    const double z = (v.T_WC.R.transpose() * (p - v.T_WC.p)).z();
    if (z < params.min_depth_m || z > params.max_depth_m) return false;
  }
  if (std::sqrt(cost / views.size()) > params.max_reproj_error) return false;
  *p_FinW = p;
  return true;
}

}  // namespace viso::vision

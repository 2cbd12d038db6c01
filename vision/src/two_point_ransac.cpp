#include "viso/vision/two_point_ransac.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace viso::vision {

int TwoPointRansac::score(const Eigen::Vector3d& t, double thr_n,
                          std::vector<std::uint8_t>* mask) const {
  int n_in = 0;
  const double thr2 = thr_n * thr_n;
  for (size_t i = 0; i < y_.size(); ++i) {
    const Eigen::Vector3d l = t.cross(y_[i]);  // epipolar line of y in the current image
    const double d = x_[i].dot(l);
    const double ll = l.x() * l.x() + l.y() * l.y();
    // d^2 / ll < thr^2; a vanishing line (y along t, at the epipole) is consistent with any x.
    const bool ok = d * d <= thr2 * ll;
    if (mask) (*mask)[i] = ok;
    n_in += ok;
  }
  return n_in;
}

TwoPointRansacResult TwoPointRansac::run(const std::vector<Eigen::Vector2d>& xy_prev,
                                         const std::vector<Eigen::Vector2d>& xy_cur,
                                         const Eigen::Matrix3d& R_prev_cur, double threshold_px,
                                         double focal_px, double confidence, int max_iterations,
                                         std::vector<std::uint8_t>* inlier) {
  if (xy_prev.size() != xy_cur.size())
    throw std::invalid_argument("TwoPointRansac: previous and current point counts differ");
  const size_t n = xy_prev.size();
  inlier->assign(n, 1);
  TwoPointRansacResult res;
  if (n < 3) {
    res.num_inliers = static_cast<int>(n);
    return res;
  }
  const Eigen::Matrix3d R_cur_prev = R_prev_cur.transpose();
  y_.resize(n);
  x_.resize(n);
  a_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    y_[i] = R_cur_prev * xy_prev[i].homogeneous();
    x_[i] = xy_cur[i].homogeneous();
    a_[i] = y_[i].cross(x_[i]);  // t . a_i = 0
  }
  const double thr_n = threshold_px / focal_px;

  std::uniform_int_distribution<size_t> pick(0, n - 1);
  int best = -1;
  Eigen::Vector3d best_t = Eigen::Vector3d::UnitZ();
  int needed = max_iterations;
  int it = 0;
  for (; it < needed && it < max_iterations; ++it) {
    const size_t i = pick(rng_);
    size_t j = pick(rng_);
    if (j == i) j = (i + 1) % n;
    Eigen::Vector3d t = a_[i].cross(a_[j]);  // orthogonal to both constraints
    const double tn = t.norm();
    if (tn < 1e-12) continue;
    t /= tn;
    const int s = score(t, thr_n, nullptr);
    if (s > best) {
      best = s;
      best_t = t;
      // Iterations for `confidence` of drawing two inliers at the current inlier ratio.
      const double w = static_cast<double>(s) / static_cast<double>(n);
      const double p_fail = 1.0 - w * w;
      if (p_fail <= 1e-12) {
        needed = it + 1;
      } else {
        const double k = std::log(1.0 - confidence) / std::log(p_fail);
        needed = static_cast<int>(std::min<double>(max_iterations, std::ceil(k)));
      }
    }
  }
  res.iterations = it;
  if (best < 0) {  // every pair degenerate (all points on one line through the epipole)
    res.num_inliers = static_cast<int>(n);
    return res;
  }
  score(best_t, thr_n, inlier);

  // Refine t on the inliers: the unit vector minimising sum (t . a_i)^2.
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i)
    if ((*inlier)[i]) M.noalias() += a_[i] * a_[i].transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  const Eigen::Vector3d t_ref = es.eigenvectors().col(0);
  const int s_ref = score(t_ref, thr_n, nullptr);
  if (s_ref >= best) {
    best = s_ref;
    best_t = t_ref;
    score(best_t, thr_n, inlier);
  }
  res.t_dir = best_t;
  res.num_inliers = best;
  return res;
}

}  // namespace viso::vision

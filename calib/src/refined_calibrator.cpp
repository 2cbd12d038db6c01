#include "viso/calib/refined_calibrator.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <nanoflann.hpp>
#include <sstream>

namespace viso::calib {
namespace {

struct CloudAdaptor {
  const std::vector<Vec3>* pts;
  size_t kdtree_get_point_count() const { return pts->size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return (*pts)[i](static_cast<int>(d)); }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                        CloudAdaptor, 3>;

struct Correspondence {
  int frame;
  int point;     // sonar point index in the frame
  int landmark;  // landmark index
};

std::string fmt(double x) {
  std::ostringstream o;
  o.precision(3);
  o << x;
  return o.str();
}

}  // namespace

struct RefinedCalibrator::Frame {
  Pose T_WC;
  std::vector<Vec3> points_So;  // sonar frame, kd-tree over them (fixed: the landmarks move)
  CloudAdaptor adaptor;
  KdTree tree;
  Frame(const Pose& T, std::vector<Vec3> pts)
      : T_WC(T), points_So(std::move(pts)), adaptor{&points_So},
        tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
};

RefinedCalibrator::RefinedCalibrator(RefineParams params) : params_(params) {}
RefinedCalibrator::~RefinedCalibrator() = default;
RefinedCalibrator::RefinedCalibrator(RefinedCalibrator&&) noexcept = default;
RefinedCalibrator& RefinedCalibrator::operator=(RefinedCalibrator&&) noexcept = default;

int RefinedCalibrator::frames() const { return static_cast<int>(frames_.size()); }

void RefinedCalibrator::clear() {
  frames_.clear();
  landmarks_.clear();
}

void RefinedCalibrator::add_frame(const Pose& T_WC, const std::vector<Eigen::Vector3f>& pts) {
  std::vector<Vec3> d;
  d.reserve(pts.size());
  for (const auto& p : pts) d.push_back(p.cast<double>());
  add_frame(T_WC, d);
}

void RefinedCalibrator::add_frame(const Pose& T_WC, const std::vector<Vec3>& pts) {
  const size_t n = pts.size();
  const size_t max_n = static_cast<size_t>(std::max(1, params_.max_points_per_frame));
  const size_t stride = n > max_n ? (n + max_n - 1) / max_n : 1;
  std::vector<Vec3> kept;
  kept.reserve(n / stride + 1);
  for (size_t i = 0; i < n; i += stride)
    if (pts[i].allFinite()) kept.push_back(pts[i]);
  if (kept.empty()) return;
  frames_.push_back(std::make_unique<Frame>(T_WC, std::move(kept)));
  while (static_cast<int>(frames_.size()) > std::max(1, params_.max_frames))
    frames_.erase(frames_.begin());
}

void RefinedCalibrator::set_landmarks(std::vector<Vec3> p_LinW) { landmarks_ = std::move(p_LinW); }

void RefinedCalibrator::add_landmarks(const std::vector<Vec3>& p_LinW) {
  landmarks_.insert(landmarks_.end(), p_LinW.begin(), p_LinW.end());
}

RefineResult RefinedCalibrator::solve(const Pose& T_CSo_start) const {
  RefineResult res;
  res.T_CSo = T_CSo_start;
  if (frames_.empty() || landmarks_.empty()) {
    res.reason = "not yet: no sonar frames or no landmarks";
    return res;
  }
  const double huber = params_.huber_m;
  std::vector<Correspondence> corr;

  // Eq. 5-6: landmarks into each frame's sonar frame, paired with the nearest sonar point when
  // it lies within `radius`.
  auto associate = [&](const Pose& X, double radius) {
    corr.clear();
    const double r2 = radius * radius;
    for (int f = 0; f < static_cast<int>(frames_.size()); ++f) {
      const Frame& fr = *frames_[f];
      const Pose T_SoW = (fr.T_WC * X).inverse();
      for (int l = 0; l < static_cast<int>(landmarks_.size()); ++l) {
        const Vec3 q = T_SoW * landmarks_[l];
        unsigned int idx = 0;
        double d2 = 0.0;
        if (fr.tree.knnSearch(q.data(), 1, &idx, &d2) == 1 && d2 <= r2)
          corr.push_back({f, static_cast<int>(idx), l});
      }
    }
  };
  // Huber-weighted normal equations of r = T_WCi X p_So - p_L (world frame), right
  // perturbation of X: d r / d rho = R_WC R_X, d r / d phi = -R_WC R_X skew(p_So).
  auto normal_equations = [&](const Pose& X, Mat6* H, Vec6* g, double* sum_wr2, int* inl) {
    H->setZero();
    g->setZero();
    double cost = 0.0;
    *sum_wr2 = 0.0;
    *inl = 0;
    Eigen::Matrix<double, 3, 6> J;
    for (const auto& c : corr) {
      const Frame& fr = *frames_[c.frame];
      const Vec3& p = fr.points_So[c.point];
      const Mat3 R = fr.T_WC.R * X.R;
      const Vec3 r = fr.T_WC * (X * p) - landmarks_[c.landmark];
      const double e = r.norm();
      const double w = e <= huber ? 1.0 : huber / e;
      cost += e <= huber ? 0.5 * e * e : huber * (e - 0.5 * huber);
      if (w == 1.0) ++*inl;
      J.leftCols<3>() = R;
      J.rightCols<3>() = -R * skew(p);
      *H += w * J.transpose() * J;
      *g += w * J.transpose() * r;
      *sum_wr2 += w * e * e;
    }
    return cost;
  };

  Pose X = T_CSo_start;
  double radius = params_.radius_start_m;
  associate(X, radius);
  {
    double s = 0.0;
    for (const auto& c : corr)
      s += (frames_[c.frame]->T_WC * (X * frames_[c.frame]->points_So[c.point]) -
            landmarks_[c.landmark]).squaredNorm();
    res.rmse_start_m = corr.empty() ? 0.0 : std::sqrt(s / corr.size());
  }
  Mat6 H;
  Vec6 g;
  double sum_wr2 = 0.0;
  int inliers = 0;
  bool last_radius = false;
  while (true) {
    for (int pass = 0; pass < params_.max_passes; ++pass) {
      associate(X, radius);
      ++res.passes;
      if (static_cast<int>(corr.size()) < params_.min_correspondences) {
        res.reason = "not yet: " + std::to_string(corr.size()) + " landmark-sonar pairs within " +
                     fmt(radius) + " m (need " + std::to_string(params_.min_correspondences) + ")";
        res.T_CSo = T_CSo_start;
        return res;
      }
      double step = 0.0;
      double cost = normal_equations(X, &H, &g, &sum_wr2, &inliers);
      for (int it = 0; it < params_.gauss_newton_steps; ++it) {
        Mat6 Hd = H;
        Hd.diagonal() += 1e-9 * (1.0 + H.diagonal().maxCoeff()) * Vec6::Ones();
        const Vec6 delta = -Hd.ldlt().solve(g);
        if (!delta.allFinite()) break;
        const Pose Xn = retract_right(X, delta);
        Mat6 Hn;
        Vec6 gn;
        double sn = 0.0;
        int in = 0;
        const double cn = normal_equations(Xn, &Hn, &gn, &sn, &in);
        if (cn > cost) break;  // no improvement on these pairs: re-associate
        X = Xn, H = Hn, g = gn, sum_wr2 = sn, inliers = in, cost = cn;
        step = std::max(step, delta.norm());
        if (delta.norm() < params_.converged_step) break;
      }
      if (step < params_.converged_step) break;  // associations stable: next radius
    }
    if (last_radius) break;
    radius *= params_.radius_shrink;
    if (radius <= params_.radius_end_m) {
      radius = params_.radius_end_m;
      last_radius = true;
    }
  }

  res.correspondences = static_cast<int>(corr.size());
  res.rmse_final_m = inliers > 0 ? std::sqrt(sum_wr2 / corr.size()) : 0.0;
  Eigen::SelfAdjointEigenSolver<Mat6> es(H);
  // Rotation rows are in metres per radian: a lever of about 1 m makes both comparable.
  res.min_information = es.eigenvalues()(0);
  if (!(res.min_information > params_.min_information)) {
    res.reason = "degenerate: structure does not constrain all 6 DoF (min eigenvalue " +
                 fmt(res.min_information) + "); view more non-parallel surfaces";
    res.T_CSo = T_CSo_start;
    return res;
  }
  // Covariance: inverse Gauss-Newton Hessian times the residual variance (3 per pair, 6 DoF).
  const double dof = std::max(1.0, 3.0 * corr.size() - 6.0);
  res.covariance = H.inverse() * (sum_wr2 / dof);
  res.T_CSo = X;
  res.ok = true;
  return res;
}

}  // namespace viso::calib

#include "viso/core/calibration.h"

namespace viso {

Eigen::Vector2d CameraIntrinsics::distort_project(const Eigen::Vector2d& xy_n,
                                                  Eigen::Matrix2d* d_px_d_xyn) const {
  const double x = xy_n.x(), y = xy_n.y();
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  if (d_px_d_xyn) {
    const double d_radial_dr2 = k1 + 2.0 * k2 * r2;
    Eigen::Matrix2d J;  // d(xd, yd) / d(x, y)
    J(0, 0) = radial + 2.0 * x * x * d_radial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x;
    J(0, 1) = 2.0 * x * y * d_radial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    J(1, 0) = 2.0 * x * y * d_radial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y;
    J(1, 1) = radial + 2.0 * y * y * d_radial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x;
    J.row(0) *= fu;
    J.row(1) *= fv;
    *d_px_d_xyn = J;
  }
  return Eigen::Vector2d(fu * xd + cu, fv * yd + cv);
}

bool CameraIntrinsics::project(const Eigen::Vector3d& p_C, Eigen::Vector2d* px) const {
  if (p_C.z() <= 1e-6) return false;
  *px = distort_project(p_C.head<2>() / p_C.z());
  return true;
}

Eigen::Vector2d CameraIntrinsics::undistort(const Eigen::Vector2d& px) const {
  const Eigen::Vector2d xd((px.x() - cu) / fu, (px.y() - cv) / fv);
  // Gauss-Newton on distort_project(xy) = px, started at the distorted coordinates.
  Eigen::Vector2d xy = xd;
  for (int it = 0; it < 20; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d err = distort_project(xy, &J) - px;
    if (err.squaredNorm() < 1e-18) break;
    xy -= J.lu().solve(err);
  }
  return xy;
}

}  // namespace viso

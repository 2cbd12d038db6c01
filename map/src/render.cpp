#include "viso/map/render.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

namespace viso::map {

cv::Mat render_map(const std::vector<MapVoxel>& voxels, double res, View view, int ppv) {
  ppv = std::max(1, ppv);
  if (voxels.empty()) return cv::Mat(64, 64, CV_8UC3, cv::Scalar(40, 40, 40));
  // Image axes (u right, v up) and depth d towards the viewer, in voxel units.
  auto uvd = [&](const MapVoxel& v) {
    const Eigen::Vector3f c = v.centre_W / static_cast<float>(res);
    return view == View::kTop ? Eigen::Vector3f(c.x(), c.y(), c.z()) : Eigen::Vector3f(c.x(), c.z(), -c.y());
  };
  Eigen::Vector3f lo = uvd(voxels[0]), hi = lo;
  for (const auto& v : voxels) {
    lo = lo.cwiseMin(uvd(v));
    hi = hi.cwiseMax(uvd(v));
  }
  const int W = std::min(4000, static_cast<int>(std::lround(hi.x() - lo.x())) + 3) * ppv;
  const int H = std::min(4000, static_cast<int>(std::lround(hi.y() - lo.y())) + 3) * ppv;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(40, 40, 40));
  std::vector<float> depth(static_cast<size_t>(W) * H, -std::numeric_limits<float>::infinity());
  const float drange = std::max(1.0f, hi.z() - lo.z());
  for (const auto& v : voxels) {
    const Eigen::Vector3f q = uvd(v);
    const int u0 = static_cast<int>(std::lround(q.x() - lo.x()) + 1) * ppv;
    const int v0 = H - (static_cast<int>(std::lround(q.y() - lo.y()) + 2) * ppv);
    const float shade = 0.55f + 0.45f * (q.z() - lo.z()) / drange;  // nearer = brighter
    const cv::Vec3b bgr(static_cast<uchar>(v.rgb[2] * shade), static_cast<uchar>(v.rgb[1] * shade),
                        static_cast<uchar>(v.rgb[0] * shade));
    for (int y = std::max(0, v0); y < std::min(H, v0 + ppv); ++y)
      for (int x = std::max(0, u0); x < std::min(W, u0 + ppv); ++x) {
        float& d = depth[static_cast<size_t>(y) * W + x];
        if (q.z() <= d) continue;
        d = q.z();
        img.at<cv::Vec3b>(y, x) = bgr;
      }
  }
  return img;
}

}  // namespace viso::map

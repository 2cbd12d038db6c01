#pragma once
// Multi-view, stereo-aided feature triangulation for the MSCKF: linear (DLT on the bearings of
// every view, left and right cameras) then Gauss-Newton (Levenberg-Marquardt damped) on the 3D
// point in the world, minimising the normalised-coordinate reprojection error. Checks depth,
// parallax (conditioning) and the final reprojection error.
#include <Eigen/Core>
#include <vector>

#include "viso/core/geometry.h"

namespace viso::vision {

struct TriangulationParams {
  int max_iterations = 10;
  double min_depth_m = 0.1;
  double max_depth_m = 60.0;
  double max_condition = 1e6;      // of the linear system (parallax check)
  double max_reproj_error = 0.01;  // rms, normalised coordinates (~5 px at f=460)

  template <class V>
  void visit(V& v) {
    v("max_iterations", max_iterations, "Gauss-Newton iterations");
    v("min_depth_m", min_depth_m, "nearest accepted depth, m");
    v("max_depth_m", max_depth_m, "farthest accepted depth, m");
    v("max_condition", max_condition, "largest accepted condition number (parallax)");
    v("max_reproj_error", max_reproj_error, "largest rms reprojection error, normalised");
  }
};

// A bearing observation: camera pose T_WC and normalised coordinates.
struct BearingView {
  Pose T_WC;
  Eigen::Vector2d xy;
};

// Returns false (and leaves p_FinW) when the feature fails any check; *no_parallax (when given)
// tells whether it failed for lack of parallax (the views' rays nearly parallel: a camera that
// did not move and a feature without a stereo match), which says nothing about the feature.
bool triangulate(const std::vector<BearingView>& views, const TriangulationParams& params, Vec3* p_FinW,
                 bool* no_parallax = nullptr);

}  // namespace viso::vision

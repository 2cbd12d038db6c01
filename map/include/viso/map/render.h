#pragma once
// Orthographic splat renders of the coloured map for reports: each occupied voxel is a square of
// px_per_voxel pixels; the voxel nearest the viewer wins, shaded a little by depth.
#include <opencv2/core/mat.hpp>
#include <vector>

#include "viso/map/colour_octree.h"

namespace viso::map {

enum class View { kTop, kSide };  // kTop: looking down -z (x right, y up); kSide: looking along +y (x right, z up)

// BGR image (dark grey background); empty map -> a small background image.
cv::Mat render_map(const std::vector<MapVoxel>& voxels, double resolution_m, View view, int px_per_voxel = 4);

}  // namespace viso::map

#pragma once
// Image motion from the feature tracks, for the static initialiser.
//
// An IMU alone cannot tell smooth slow motion from standing still: a vehicle gliding at 0.15 m/s
// passes a 1 s accel-std test whenever it neither speeds up nor turns, and a filter started then
// with v = 0 under a tight prior fights its camera afterwards. Its camera can tell: while it stands
// still its features stay put to the tracker's jitter (a few tenths of a pixel), while at 0.05 m/s
// past a wall 3 m away they move 7 px a second. ImageMotionMeter keeps the tracks of the frames in
// the still window and measures, between the newest frame and each older one that shares enough
// features with it, the median displacement of those features; the largest is the window's image
// motion. Comparing positions directly (not summing frame-to-frame steps) keeps the tracker's jitter
// from adding up. Too few shared features (dark, turbid) means no evidence either way.
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "viso/core/time.h"
#include "viso/vision/feature_track.h"

namespace viso::vision {

struct ImageMotionParams {
  bool enabled = true;         // the camera can veto a still window of the initialiser
  double max_median_px = 2.0;  // median feature motion above this over the window: moving
  int min_features = 20;       // fewer features shared by two frames: that pair is not judged
  template <class V>
  void visit(V& v) {
    v("enabled", enabled, "the camera's feature motion can refuse a still window of the initialiser");
    v("max_median_px", max_median_px,
      "median feature motion over the still window above which the camera is moving, px");
    v("min_features", min_features, "features two frames must share to be compared");
  }
};

struct ImageMotion {
  TimeNs t_from_ns = 0, t_to_ns = 0;  // the compared frames with the largest motion
  double median_px = 0.0;
  int features = 0;        // features those two frames share
  TimeNs t_oldest_ns = 0;  // the oldest frame compared: median_px bounds the motion since then
};

class ImageMotionMeter {
 public:
  // px_per_unit: cam0's focal length, from normalised image coordinates to pixels.
  ImageMotionMeter(const ImageMotionParams& params, double px_per_unit) : params_(params), px_per_unit_(px_per_unit) {}
  // Adds a frame's tracks and forgets frames older than window_s before it.
  void add(const FrameTracks& frame, double window_s);
  // The largest median motion between the newest frame and an older one in the window sharing at
  // least min_features with it; empty when no older frame does.
  std::optional<ImageMotion> motion() const;
  const ImageMotionParams& params() const { return params_; }

 private:
  struct Frame {
    TimeNs t_ns = 0;
    std::vector<std::pair<std::uint64_t, Eigen::Vector2d>> xy;  // sorted by feature id
  };
  ImageMotionParams params_;
  double px_per_unit_;
  std::deque<Frame> frames_;
};

}  // namespace viso::vision

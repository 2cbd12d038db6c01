#include "viso/vision/image_motion.h"

#include <algorithm>

namespace viso::vision {

void ImageMotionMeter::add(const FrameTracks& frame, double window_s) {
  Frame f;
  f.t_ns = frame.t_ns;
  f.xy.reserve(frame.observations.size());
  for (const FeatureObservation& o : frame.observations)
    if (o.xy_left.allFinite()) f.xy.emplace_back(o.id, o.xy_left);
  std::sort(f.xy.begin(), f.xy.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // A frame out of order starts the window again (the meter compares forward in time only).
  if (!frames_.empty() && f.t_ns <= frames_.back().t_ns) frames_.clear();
  frames_.push_back(std::move(f));
  const TimeNs t_keep = frames_.back().t_ns - sec_to_ns(window_s);
  while (frames_.size() > 1 && frames_.front().t_ns < t_keep) frames_.pop_front();
}

std::optional<ImageMotion> ImageMotionMeter::motion() const {
  if (frames_.size() < 2) return std::nullopt;
  const Frame& newest = frames_.back();
  std::optional<ImageMotion> best;
  std::vector<double> d_px;
  for (std::size_t k = 0; k + 1 < frames_.size(); ++k) {
    const Frame& old = frames_[k];
    d_px.clear();
    // Both lists are sorted by id: one merge pass finds the shared features.
    auto a = old.xy.begin(), b = newest.xy.begin();
    while (a != old.xy.end() && b != newest.xy.end()) {
      if (a->first < b->first) {
        ++a;
      } else if (b->first < a->first) {
        ++b;
      } else {
        d_px.push_back(px_per_unit_ * (b->second - a->second).norm());
        ++a;
        ++b;
      }
    }
    if (static_cast<int>(d_px.size()) < std::max(1, params_.min_features)) continue;
    const auto mid = d_px.begin() + static_cast<std::ptrdiff_t>(d_px.size() / 2);
    std::nth_element(d_px.begin(), mid, d_px.end());
    const TimeNs t_oldest = best ? best->t_oldest_ns : old.t_ns;
    if (!best || *mid > best->median_px) best = ImageMotion{old.t_ns, newest.t_ns, *mid, static_cast<int>(d_px.size())};
    best->t_oldest_ns = t_oldest;
  }
  return best;
}

}  // namespace viso::vision

#include "viso/map/sequence_mapping.h"

#include <algorithm>
#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace viso::map {

PoseTimeline::PoseTimeline(std::vector<StampedPose> poses, double max_gap_s)
    : max_gap_ns_(sec_to_ns(max_gap_s)) {
  poses.erase(std::remove_if(poses.begin(), poses.end(),
                             [](const StampedPose& s) { return !s.T_WB.R.allFinite() || !s.T_WB.p.allFinite(); }),
              poses.end());
  std::stable_sort(poses.begin(), poses.end(), [](const StampedPose& a, const StampedPose& b) { return a.t_ns < b.t_ns; });
  if (poses.size() < 2) throw std::invalid_argument("PoseTimeline: fewer than 2 finite poses");
  poses_ = std::move(poses);
}

std::optional<Pose> PoseTimeline::at(TimeNs t_ns) const {
  if (t_ns < poses_.front().t_ns || t_ns > poses_.back().t_ns) return std::nullopt;
  auto hi = std::lower_bound(poses_.begin(), poses_.end(), t_ns,
                             [](const StampedPose& s, TimeNs t) { return s.t_ns < t; });
  if (hi->t_ns == t_ns) return hi->T_WB;
  const auto lo = hi - 1;  // hi > begin: t_ns > front
  const TimeNs span = hi->t_ns - lo->t_ns;
  if (span > max_gap_ns_) return std::nullopt;
  return interpolate(lo->T_WB, hi->T_WB, double(t_ns - lo->t_ns) / double(span));
}

SequenceMapStats map_sequence(DatasetReader& reader, const PoseTimeline& T_WI, Mapper& mapper,
                              const std::function<void(double)>& progress) {
  const RigCalibration& rig = reader.rig();
  if (!rig.sonar0) throw std::invalid_argument(reader.path() + ": the sequence has no sonar0");
  const Pose T_IB = rig.imu0.T_BS.inverse();
  const Pose T_ISo = T_IB * rig.sonar0->T_BS;
  const std::optional<Pose> T_IC = rig.cam0 ? std::optional<Pose>(T_IB * rig.cam0->T_BS) : std::nullopt;
  const size_t n_scans = reader.sonar_index().size();
  // The mapper colours a scan with the newest image at or before it (the stream is in time
  // order), so only those images need decoding: about one in four at 20 Hz camera, 5 Hz sonar.
  std::vector<TimeNs> wanted;  // sensor-clock stamps of the images to decode, sorted
  if (rig.cam0) {
    std::vector<TimeNs> cam;
    for (const auto& r : reader.cam0_index()) cam.push_back(r.t_ns + rig.cam0->time_offset_ns);
    std::sort(cam.begin(), cam.end());
    for (const auto& r : reader.sonar_index()) {
      const TimeNs t = r.t_ns + rig.sonar0->time_offset_ns;
      auto it = std::upper_bound(cam.begin(), cam.end(), t);
      if (it != cam.begin()) wanted.push_back(*(it - 1) - rig.cam0->time_offset_ns);
    }
    std::sort(wanted.begin(), wanted.end());
  }
  const auto wall0 = std::chrono::steady_clock::now();
  SequenceMapStats st;
  TimeNs first_scan = -1, last_scan = -1;
  Measurement m;
  while (reader.next(&m)) {
    if (auto* f = std::get_if<StereoFrame>(&m)) {
      ++st.images;
      if (!T_IC || !std::binary_search(wanted.begin(), wanted.end(), f->t_ns)) continue;
      const TimeNs t = f->t_ns + rig.cam0->time_offset_ns;
      const auto T = T_WI.at(t);
      if (!T) continue;
      cv::Mat left = f->left;
      if (left.empty() && !f->left_path.empty()) left = cv::imread(f->left_path, cv::IMREAD_COLOR);
      if (left.empty()) continue;
      mapper.add_image(t, left, *T * *T_IC);
      ++st.images_used;
    } else if (auto* s = std::get_if<SonarScan>(&m)) {
      ++st.scans;
      s->t_ns += rig.sonar0->time_offset_ns;
      if (const auto T = T_WI.at(s->t_ns)) {
        mapper.add_scan(*s, *T * T_ISo);
        ++st.scans_used;
        if (first_scan < 0) first_scan = s->t_ns;
        last_scan = s->t_ns;
      }
      if (progress && n_scans > 0) progress(std::min(1.0, double(st.scans) / double(n_scans)));
    }
  }
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (st.scans_used >= 2) {
    st.sensor_span_s = ns_to_sec(last_scan - first_scan);
    st.scan_period_s = st.sensor_span_s / double(st.scans_used - 1);
  }
  return st;
}

}  // namespace viso::map

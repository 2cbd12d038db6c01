#include "viso/tools/event_text.h"

#include <cmath>
#include <cstdio>

namespace viso {

std::string describe(const Event& e) {
  char buf[400];
  const double t = ns_to_sec(e.t_ns);
  const auto& v = e.values;
  switch (e.kind) {
    case EventKind::DataSkipped:
    case EventKind::DataGap:
    case EventKind::DataNote: return e.detail;
    case EventKind::StartWhileMoving:
      return "the filter started while moving (" + e.detail + "); filter.init.fallback_after_s sets when, 0 never";
    case EventKind::VisionLost:
      std::snprintf(buf, sizeof(buf), "t = %.3f s: vision lost (%s)", t,
                    v[0] > 0.5 ? "most features rejected by triangulation or the gate" : "too few tracked features");
      return buf;
    case EventKind::VisionRegained: std::snprintf(buf, sizeof(buf), "t = %.3f s: vision regained", t); return buf;
    case EventKind::SonarLost:
      std::snprintf(
          buf, sizeof(buf),
          "t = %.3f s: sonar lost (%.0f scans without an update; last scan: %.0f features, %.0f inliers, %.0f "
          "gated out)",
          t, v[0], v[1], v[2], v[3]);
      return buf;
    case EventKind::SonarRegained: std::snprintf(buf, sizeof(buf), "t = %.3f s: sonar regained", t); return buf;
    case EventKind::SonarWeakGeometry:
      std::snprintf(buf, sizeof(buf),
                    "t = %.3f s: over the last %.1f s the sonar left a direction of the motion weakly constrained in "
                    "%.0f %% of the scans (a wall or the floor alone in view); without a camera the position along it "
                    "follows the IMU and may drift more than its covariance says",
                    t, v[0], 100.0 * v[1]);
      return buf;
    case EventKind::SonarBias:
      std::snprintf(
          buf, sizeof(buf),
          "t = %.3f s: over the last %.1f s the sonar corrected the position by (%.3f, %.3f, %.3f) m, one way, "
          "chi-square %.0f against their covariance (limit %.0f): the covariance is too small and the position "
          "is drifting",
          t, v[0], v[3], v[4], v[5], v[1], v[2]);
      return buf;
    case EventKind::Diverged:
      std::snprintf(buf, sizeof(buf), "t = %.3f s: the estimate has diverged (speed %.1f m/s > %.1f m/s)", t, v[0],
                    v[1]);
      return buf;
    case EventKind::CalibrationDone:
      std::snprintf(buf, sizeof(buf),
                    "t = %.3f s: sonar-camera calibration done (%s); sonar updater seeded (sigma %.2f deg, %.1f cm)", t,
                    e.detail.c_str(), v[0] * 180.0 / M_PI, 100.0 * v[1]);
      return buf;
    case EventKind::CalibrationFailed:
      std::snprintf(buf, sizeof(buf),
                    "t = %.3f s: sonar-camera calibration ended without a result (%s); sonar not used", t,
                    e.detail.c_str());
      return buf;
    case EventKind::SensorSilent:
      std::snprintf(buf, sizeof(buf), "t = %.3f s: %s silent: nothing for %.1f s (the estimate goes on without it)", t,
                    sensor_name(e.sensor), v[0]);
      return buf;
    case EventKind::SensorResumed:
      std::snprintf(buf, sizeof(buf), "t = %.3f s: %s delivers again after %.1f s", t, sensor_name(e.sensor), v[0]);
      return buf;
    case EventKind::DvlLost:
      std::snprintf(buf, sizeof(buf),
                    "t = %.3f s: DVL bottom lock lost (no valid ping for %.1f s: too high, too close or over a "
                    "steep bottom); the velocity follows the other sensors",
                    t, v[0]);
      return buf;
    case EventKind::DvlRegained:
      std::snprintf(buf, sizeof(buf), "t = %.3f s: DVL bottom lock regained after %.1f s", t, v[0]);
      return buf;
    case EventKind::DvlBeamGated:
      std::snprintf(buf, sizeof(buf),
                    "t = %.3f s: DVL beam %.0f refused by the gate in %.0f pings in a row (a fish, the wall, a "
                    "blocked or failing transducer)",
                    t, v[0], v[1]);
      return buf;
    case EventKind::DepthScaleSuspect:
      std::snprintf(buf, sizeof(buf),
                    "t = %.3f s: the depth sensor's vertical velocity is %+.1f %% (+- %.1f) of the DVL's over %.0f "
                    "pings: check depth0's fluid_density_kg_m3 (997 fresh, 1025 sea water) and gravity_m_s2",
                    t, 100.0 * v[0], 100.0 * v[1], v[2]);
      return buf;
  }
  return std::string(event_kind_name(e.kind)) + ": " + e.detail;
}

void EventLog::add(const Event& e) {
  const long long n = ++counts_[static_cast<int>(e.kind)];
  if (n <= keep_) kept_.push_back(describe(e));
}

std::vector<std::string> EventLog::lines() const {
  std::vector<std::string> out = kept_;
  for (int k = 0; k < kEventKinds; ++k)
    if (counts_[k] > keep_)
      out.push_back("... and " + std::to_string(counts_[k] - keep_) + " more " +
                    event_kind_name(static_cast<EventKind>(k)) + " events");
  return out;
}

}  // namespace viso

#include "viso/core/events.h"

namespace viso {

const char* event_kind_name(EventKind kind) {
  switch (kind) {
    case EventKind::DataSkipped: return "data_skipped";
    case EventKind::DataGap: return "data_gap";
    case EventKind::DataNote: return "data_note";
    case EventKind::StartWhileMoving: return "start_while_moving";
    case EventKind::VisionLost: return "vision_lost";
    case EventKind::VisionRegained: return "vision_regained";
    case EventKind::SonarLost: return "sonar_lost";
    case EventKind::SonarRegained: return "sonar_regained";
    case EventKind::SonarWeakGeometry: return "sonar_weak_geometry";
    case EventKind::SonarBias: return "sonar_bias";
    case EventKind::Diverged: return "diverged";
    case EventKind::CalibrationDone: return "calibration_done";
    case EventKind::CalibrationFailed: return "calibration_failed";
    case EventKind::SensorSilent: return "sensor_silent";
    case EventKind::SensorResumed: return "sensor_resumed";
    case EventKind::DvlLost: return "dvl_lost";
    case EventKind::DvlRegained: return "dvl_regained";
    case EventKind::DvlBeamGated: return "dvl_beam_gated";
    case EventKind::DepthScaleSuspect: return "depth_scale_suspect";
  }
  return "unknown";
}

const char* sensor_name(Sensor sensor) {
  switch (sensor) {
    case Sensor::None: return "none";
    case Sensor::Imu: return "imu0";
    case Sensor::Cam0: return "cam0";
    case Sensor::Cam1: return "cam1";
    case Sensor::Stereo: return "stereo";
    case Sensor::Sonar: return "sonar0";
    case Sensor::GroundTruth: return "ground_truth";
    case Sensor::Estimator: return "estimator";
    case Sensor::Depth: return "depth0";
    case Sensor::Dvl: return "dvl0";
  }
  return "unknown";
}

Sensor sensor_of_path(const std::string& path) {
  // The last folder named like a sensor wins (a sequence may itself sit in a folder "cam0").
  struct Name {
    const char* folder;
    Sensor sensor;
  };
  static constexpr Name kNames[] = {{"imu0", Sensor::Imu},
                                    {"cam0", Sensor::Cam0},
                                    {"cam1", Sensor::Cam1},
                                    {"sonar0", Sensor::Sonar},
                                    {"depth0", Sensor::Depth},
                                    {"dvl0", Sensor::Dvl},
                                    {"state_groundtruth_estimate0", Sensor::GroundTruth}};
  Sensor found = Sensor::None;
  std::size_t best = std::string::npos;
  for (const Name& n : kNames) {
    const std::string key = std::string(n.folder) + "/";
    for (std::size_t p = path.find(key); p != std::string::npos; p = path.find(key, p + 1)) {
      const bool starts = p == 0 || path[p - 1] == '/';
      if (starts && (best == std::string::npos || p > best)) best = p, found = n.sensor;
    }
  }
  return found;
}

}  // namespace viso

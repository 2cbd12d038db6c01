#pragma once
// Typed events: everything a run has to tell its user besides the poses (data skipped, the filter
// started while moving, a sensor lost or regained, weak geometry, a biased stretch, divergence,
// the start-up calibration's end). Libraries make them; the command line and the reports format
// them (tools/event_text.h). Tests assert on kinds and numbers, not on sentences.
#include <array>
#include <cstdint>
#include <string>
#include <utility>

#include "viso/core/time.h"

namespace viso {

enum class EventKind : std::uint8_t {
  DataSkipped,       // a row, file, image or scan that could not be used; detail: "file:line: why",
                     // values[0]: the line (0 when the message names none)
  DataGap,           // a gap in a sensor's data; values[0]: line, values[1]: gap [s]
  DataNote,          // data used with a change (non-finite points dropped, a folder ignored)
  StartWhileMoving,  // the filter initialised by its fallback, not from a still window
  VisionLost,        // values[0]: 1 when most features were rejected, 0 when too few were tracked;
                     // values[1]: stereo features tracked in the frame
  VisionRegained,
  SonarLost,  // values: scans without an update, last scan's features, inliers, gated out
  SonarRegained,
  SonarWeakGeometry,  // values: window [s], share of weak scans
  SonarBias,          // values: window [s], chi-square, limit, summed correction x, y, z [m]
  Diverged,           // values: speed [m/s], limit [m/s]
  CalibrationDone,    // values: extrinsic prior sigma [rad], [m]; detail: stage and status
  CalibrationFailed,  // detail: the calibration's status
  SensorSilent,       // a live source delivered nothing for a while; values[0]: seconds since its last data
  SensorResumed,      // it delivers again; values[0]: the silence [s]
  DvlLost,            // the DVL's bottom lock lost; values[0]: seconds without a valid ping
  DvlRegained,        // values[0]: the time without bottom lock [s]
  DvlBeamGated,       // a beam refused repeatedly; values[0]: beam, values[1]: pings in a row
  // The depth's vertical velocity disagrees with the DVL's by a scale (a wrong fluid density or
  // gravity); values[0]: the scale (the depth's over the DVL's, less 1), [1]: its sigma, [2]: pings.
  DepthScaleSuspect,
};
inline constexpr int kEventKinds = static_cast<int>(EventKind::DepthScaleSuspect) + 1;

enum class Sensor : std::uint8_t { None, Imu, Cam0, Cam1, Stereo, Sonar, GroundTruth, Estimator, Depth, Dvl };

struct Event {
  TimeNs t_ns = -1;  // sensor time it refers to (-1: none, e.g. a file that could not be read)
  EventKind kind = EventKind::DataNote;
  Sensor sensor = Sensor::None;
  std::array<double, 6> values{};  // kind-specific numbers (see EventKind)
  std::string detail;              // file:line and reason for data events; else a short note
};

// An event of `kind` from `sensor` at t_ns with its kind's numbers (EventKind) and detail.
inline Event make_event(TimeNs t_ns, EventKind kind, Sensor sensor, std::array<double, 6> values = {},
                        std::string detail = {}) {
  Event e;
  e.t_ns = t_ns;
  e.kind = kind;
  e.sensor = sensor;
  e.values = values;
  e.detail = std::move(detail);
  return e;
}

// Stable lower-case names ("vision_lost", "cam0"), for reports and JSON.
const char* event_kind_name(EventKind kind);
const char* sensor_name(Sensor sensor);
// The sensor a sequence-folder path belongs to ("mav0/cam1/data/1.png" -> Cam1), from its folder.
Sensor sensor_of_path(const std::string& path);

}  // namespace viso

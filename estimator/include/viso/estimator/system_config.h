#pragma once
// Every parameter of the system in one struct tree; config/default.yaml is its dump
// (`viso config`), and a test checks that the file and the defaults agree.
#include <string>

#include "viso/calib/calib_params.h"
#include "viso/estimator/live_params.h"
#include "viso/filter/depth_updater.h"
#include "viso/filter/dvl_initializer.h"
#include "viso/filter/dvl_updater.h"
#include "viso/filter/filter_health.h"
#include "viso/filter/filter_params.h"
#include "viso/map/map_params.h"
#include "viso/sonar/sonar_dynamic_init.h"
#include "viso/sonar/sonar_health.h"
#include "viso/sonar/sonar_updater.h"
#include "viso/vision/dynamic_initializer.h"
#include "viso/vision/frontend_params.h"
#include "viso/vision/image_motion.h"
#include "viso/vision/msckf_updater.h"
#include "viso/vision/visual_pipeline.h"

namespace viso {

struct RunParams {
  std::string mode = "viso";    // viso | vio | sio | dr
  bool build_map = true;        // colour octree + mesh from the sonar scans
  bool realtime = false;        // pace the replay at sensor time instead of as fast as possible
  int decode_ahead_frames = 8;  // stereo pairs decoded ahead on worker threads (0: in line)
  int decode_threads = 2;       // those worker threads (PNG decoding costs more than the estimator)
  bool use_depth = false;       // the pressure depth sensor (depth0) updates the filter too
  bool use_dvl = false;         // the DVL (dvl0) updates the filter too
  double nav_hold_s = 0.05;     // depth and DVL samples wait this long for earlier-taken frames (System::feed)
  template <class V>
  void visit(V& v) {
    v("mode", mode,
      "viso (camera + IMU + sonar), vio (camera + IMU), sio (sonar + IMU) or dr (dead reckoning: IMU + depth + "
      "DVL)");
    v("use_depth", use_depth, "add the pressure depth sensor's updates (depth0) to any mode");
    v("use_dvl", use_dvl, "add the DVL's updates (dvl0) to any mode");
    v("nav_hold_s", nav_hold_s,
      "depth and DVL samples wait this long for camera frames taken before them (a negative camera time "
      "offset) [s]");
    v("build_map", build_map, "build the colour octree and mesh from the sonar scans");
    v("realtime", realtime, "pace the replay at sensor time");
    v("decode_ahead_frames", decode_ahead_frames, "stereo pairs decoded ahead on worker threads (0: in line)");
    v("decode_threads", decode_threads, "worker threads decoding the stereo pairs ahead");
  }
};

// The health monitors' parameters under one config section, `health` (docs/tuning.md "health"):
// the sonar's (sonar_health.h) and the divergence test's (filter_health.h).
struct HealthParams {
  sonar::SonarHealthParams sonar;
  filter::DivergenceParams divergence;
  template <class V>
  void visit(V& v) {
    sonar.visit(v);
    divergence.visit(v);
  }
};

struct SystemConfig {
  RunParams run;
  filter::FilterParams filter;
  filter::DepthParams depth;
  filter::DvlParams dvl;
  vision::StereoFrontendParams frontend;
  vision::MsckfParams msckf;
  vision::VisionHealthParams vision_health;
  vision::ImageMotionParams init_camera;
  vision::DynamicInitParams init_dynamic;
  sonar::SonarDynamicInitParams init_dynamic_sonar;
  sonar::SonarUpdaterParams sonar;
  HealthParams health;
  map::MapParams map;
  calib::CalibParams calib;
  live::RuntimeParams live;
  live::OdometryParams mavlink;

  template <class V>
  void visit(V& v) {
    v.section("run", run, "what runs");
    v.section("filter", filter, "MSCKF core: IMU propagation, initialisation, zero-velocity updates");
    v.section("frontend", frontend, "stereo visual front-end");
    v.section("msckf", msckf, "MSCKF visual updater");
    v.section("vision_health", vision_health, "when the vision is declared lost");
    v.section("init_camera", init_camera, "the camera's check on the static initialiser's still windows");
    v.section("init_dynamic", init_dynamic, "initialisation while moving (visual-inertial alignment)");
    v.section("init_dynamic_sonar", init_dynamic_sonar,
              "sio: initialisation while moving (the sonar odometry aligned with the IMU)");
    v.section("sonar", sonar, "sonar front-end and updater (paper III-C)");
    v.section("depth", depth, "the pressure depth sensor's updater (with run.use_depth)");
    v.section("dvl", dvl, "the DVL's updater (with run.use_dvl)");
    v.section("health", health, "when the sonar is declared lost and the estimate diverged");
    v.section("map", map, "photometric dense map");
    v.section("calib", calib, "sonar-camera calibration (paper III-B)");
    v.section("live", live, "viso live: queues and the merge of the sources");
    v.section("mavlink", mavlink, "viso live: the ODOMETRY feed to the autopilot");
  }
};

// Loads a config file over the defaults (unknown keys / wrong types: InputError naming both);
// an empty path gives the defaults. Validates the values that have a fixed set of choices.
SystemConfig load_system_config(const std::string& path);

// True for the modes the system runs: viso, vio, sio, dr.
bool is_known_mode(const std::string& mode);
// Whether a mode runs the camera's updates (viso, vio) or the sonar's (viso, sio); dr runs
// neither, and always the depth sensor and the DVL (mode_uses_depth_dvl).
inline bool mode_uses_camera(const std::string& mode) { return mode == "viso" || mode == "vio"; }
inline bool mode_uses_sonar(const std::string& mode) { return mode == "viso" || mode == "sio"; }
inline bool mode_uses_depth_dvl(const std::string& mode) { return mode == "dr"; }

}  // namespace viso

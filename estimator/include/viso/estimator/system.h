#pragma once
// System: the pipeline that wires the modules together (docs/architecture.md "Data flow"). It
// routes each measurement and owns no estimation logic: IMU -> Filter::feed_imu (IMU-rate pose
// feed), stereo frame -> the visual updater, sonar scan -> the sonar updater and its health
// monitor; estimated poses -> the map and the pose sink; typed events -> the event callback.
// It keeps no trajectory and no event list, so its memory does not grow with the mission.
// Replaying a dataset and running live are the same calls to feed().
#include <array>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/events.h"
#include "viso/core/messages.h"
#include "viso/core/timing.h"
#include "viso/core/trajectory.h"
#include "viso/estimator/calibration_runner.h"
#include "viso/estimator/system_config.h"
#include "viso/filter/filter.h"
#include "viso/filter/filter_health.h"
#include "viso/map/mapper.h"
#include "viso/sonar/sonar_health.h"
#include "viso/sonar/sonar_updater.h"
#include "viso/vision/image_motion.h"
#include "viso/vision/visual_pipeline.h"

namespace viso {

struct SystemCounts {
  long long imu = 0, frames = 0, scans = 0;
  long long depth = 0, depth_updates = 0, depth_gated = 0;  // pressure samples; of them, updates and gated
  long long dvl = 0, dvl_updates = 0, dvl_gated = 0;        // DVL pings; of them, updates and gated
  long long imu_refused = 0;                                // out of order / not finite
  long long frames_before_init = 0;
  long long scans_before_init = 0;
  long long features_tracked = 0;  // sum over frames of tracked features
  long long visual_updates = 0, visual_gated = 0, visual_failed = 0, visual_no_parallax = 0, visual_gate_full_tests = 0;
  long long zupts = 0, zupts_vibrating = 0;  // zero-velocity updates; of them, on a vibrating IMU
  long long sonar_updates = 0, sonar_gated = 0, sonar_inliers = 0, sonar_features = 0;
  long long sonar_degenerate_directions = 0;  // scan-pair motion directions left to the IMU (sonar.max_condition)
  long long sonar_weak_scans = 0;             // scans all of whose pairs left a direction weakly constrained
  long long sonar_weak_stretches = 0;         // without a camera: weak stretches reported (health.weak_geometry_s)
  long long sonar_skipped = 0;                // scans left out of the sonar update by sonar.max_rate_hz
  // Without a camera: the largest bias statistic of a full window (health.bias_window_s), and
  // the stretches reported (health.bias_chi2).
  double sonar_bias_chi2_max = 0.0;
  long long sonar_bias_stretches = 0;
  TimeNs init_t_ns = -1;
  long long poses = 0;                          // poses delivered to the sink
  std::array<long long, kEventKinds> events{};  // events delivered, by kind
};

// The pose of one camera or sonar update: body (IMU) in world, and its covariance over
// [dtheta_B, dp_W] (rotation error in the body frame, then position).
using PoseSink = std::function<void(const StampedPose& pose, const Mat6& covariance)>;
// The map's input for another thread: an image with its camera pose T_WC0, or a scan with its
// sonar pose T_WSo (the mapper's add_image / add_scan arguments).
struct MapWork {
  TimeNs t_ns = 0;
  cv::Mat image;                  // empty for a scan
  std::optional<SonarScan> scan;  // empty for an image
  Pose T_WS;                      // T_WC0 or T_WSo
};
using MapSink = std::function<void(MapWork&& work)>;
using EventCallback = std::function<void(const Event&)>;

class System {
 public:
  System(const SystemConfig& config, const RigCalibration& rig);
  ~System();

  // The one entry point, in timestamp order.
  void feed(const Measurement& m);
  // Called at IMU rate with the predicted pose (for a controller).
  void set_imu_pose_callback(std::function<void(const filter::PoseOutput&)> cb);
  // Called with one pose per camera or sonar update, in time order.
  void set_pose_sink(PoseSink sink) { pose_sink_ = std::move(sink); }
  // Called with every event as it happens (vision / sonar lost and regained, weak geometry, a
  // biased stretch, divergence, start while moving, the start-up calibration's end).
  void set_event_callback(EventCallback cb) { event_cb_ = std::move(cb); }
  // With a sink, the map's work goes to it instead of into mapper() (which the sink's thread
  // then feeds; the estimate is the same, since the map never feeds back into it).
  void set_map_sink(MapSink sink) { map_sink_ = std::move(sink); }

  bool initialized() const { return filter_.initialized(); }
  // Before initialisation, why not yet (the static initialiser's reason, and the dynamic one's
  // when it was tried); after, how it started.
  std::string init_status() const {
    return !filter_.initialized() && !dynamic_status_.empty() ? filter_.init_status() + "; " + dynamic_status_
                                                              : filter_.init_status();
  }
  const SystemCounts& counts() const { return counts_; }
  const filter::Filter& filter() const { return filter_; }
  const vision::VisualPipeline* visual() const { return visual_.get(); }
  const sonar::SonarUpdater* sonar() const { return sonar_.get(); }
  const filter::DepthUpdater* depth() const { return depth_.get(); }
  const filter::DvlUpdater* dvl() const { return dvl_.get(); }
  const TimingStats& sonar_timing() const { return sonar_ms_; }
  // The sonar's parts (thread CPU time per scan: preprocessing and surface features, keyframe
  // association and RANSAC, residuals and update); their sum is inside sonar_timing().
  const TimingStats& sonar_features_timing() const { return sonar_features_ms_; }
  const TimingStats& sonar_association_timing() const { return sonar_association_ms_; }
  const TimingStats& sonar_update_timing() const { return sonar_update_ms_; }
  map::Mapper* mapper() { return mapper_.get(); }
  const map::Mapper* mapper() const { return mapper_.get(); }
  const SystemConfig& config() const { return config_; }
  const RigCalibration& rig() const { return rig_; }
  // Start-up sonar-camera calibration (config calib.sonar_extrinsic_known = false, viso mode):
  // null otherwise. The sonar updater is created once it is done, seeded with its prior.
  const CalibrationRunner* calibration() const { return calib_.get(); }
  CalibrationRunner* calibration() { return calib_.get(); }
  const TimingStats& imu_timing() const { return imu_ms_; }
  const TimingStats& map_timing() const { return map_ms_; }
  const TimingStats& calib_timing() const { return calib_ms_; }

 private:
  void on_imu(const ImuSample& s);
  void on_frame(const StereoFrame& f);
  void on_scan(const SonarScan& s);
  void on_pressure(const PressureSample& p);
  void on_dvl(const DvlSample& d);
  // Depth and DVL samples wait in nav_pending_ until the camera and sonar measurements taken
  // before them are in (see feed); flush_nav runs those at IMU time t_imu_ns or before.
  void flush_nav(TimeNs t_imu_ns);
  TimeNs nav_imu_time(const Measurement& m) const;
  void record_pose(TimeNs t_ns);
  void map_image(TimeNs t_ns, const cv::Mat& image, const Pose& T_WC);
  void map_scan(const SonarScan& s, const Pose& T_WSo);
  void note_image_motion();
  void note_camera_still();
  void try_dynamic_init();
  void try_sonar_dynamic_init(const SonarScan& s);
  bool static_sees_motion() const;  // the static initialiser's last refusal was motion
  // Starts the filter from a dynamic initialiser's result when it is ok; keeps its reason.
  void start_from_alignment(const filter::InitResult& r);
  void on_initialized(TimeNs t_ns);
  void note_sonar_step(TimeNs t_ns, const sonar::SonarUpdateStep& st);  // timings, counts, health
  void start_sonar_from_calibration();
  void emit(const Event& e);

  SystemConfig config_;
  RigCalibration rig_;
  filter::Filter filter_;
  std::unique_ptr<vision::VisualPipeline> visual_;
  std::unique_ptr<vision::ImageMotionMeter> image_motion_;              // before initialisation only
  std::unique_ptr<vision::DynamicInitializer> dynamic_init_;            // before initialisation only
  std::unique_ptr<sonar::SonarDynamicInitializer> sonar_dynamic_init_;  // sio, before initialisation
  std::string dynamic_status_;
  std::unique_ptr<sonar::SonarUpdater> sonar_;
  std::unique_ptr<filter::DepthUpdater> depth_;       // with run.use_depth
  std::unique_ptr<filter::DvlUpdater> dvl_;           // with run.use_dvl
  std::unique_ptr<filter::DvlInitializer> dvl_init_;  // with the DVL, before initialisation
  std::unique_ptr<map::Mapper> mapper_;
  std::unique_ptr<CalibrationRunner> calib_;
  sonar::SonarHealth sonar_health_;
  filter::DivergenceMonitor divergence_;
  std::vector<Event> pending_;  // the sonar health's events of one scan
  PoseSink pose_sink_;
  MapSink map_sink_;
  EventCallback event_cb_;
  TimeNs last_pose_t_ns_ = -1;
  std::deque<Measurement> nav_pending_;
  SystemCounts counts_;
  TimingStats imu_ms_, map_ms_, sonar_ms_, calib_ms_;
  TimingStats sonar_features_ms_, sonar_association_ms_, sonar_update_ms_;
};

}  // namespace viso

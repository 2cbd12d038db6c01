#pragma once
// The visual updater as the System sees it: one UpdaterFor<StereoFrame> that runs the stereo
// front-end (with the gyro-integrated rotation prior) and hands its tracks to the MSCKF updater.
// It also watches the tracking quality and says when the vision is lost (dark, turbid, blackout)
// so that a run never degrades silently.
#include <string>

#include "viso/core/calibration.h"
#include "viso/core/timing.h"
#include "viso/filter/filter.h"
#include "viso/filter/updater.h"
#include "viso/vision/frontend_params.h"
#include "viso/vision/msckf_updater.h"
#include "viso/vision/stereo_frontend.h"

namespace viso::vision {

struct VisionHealthParams {
  int min_tracked = 15;       // fewer stereo-tracked features than this: the frame is "weak"
  int lost_after_frames = 10; // this many weak frames in a row: vision lost
  template <class V>
  void visit(V& v) {
    v("min_tracked", min_tracked, "a frame with fewer tracked features is weak");
    v("lost_after_frames", lost_after_frames, "weak frames in a row before vision is declared lost");
  }
};

struct VisionEvent {
  TimeNs t_ns = 0;
  bool lost = false;  // true: vision lost at t; false: regained at t
};

class VisualPipeline : public filter::UpdaterFor<StereoFrame> {
 public:
  VisualPipeline(const StereoFrontendParams& fe, const MsckfParams& msckf, const VisionHealthParams& health,
                 const RigCalibration& rig);
  std::string name() const override { return "visual"; }
  void attach(filter::Filter& f) override;
  // Tracks the frame (also before the filter is initialised, so tracks exist at start-up) and,
  // once attached, updates the filter.
  filter::UpdateResult process(filter::Filter& f, const StereoFrame& frame) override;

  const FrameTracks& last_tracks() const { return tracks_; }
  const MsckfUpdater& msckf() const { return msckf_; }
  const StereoFrontend& frontend() const { return frontend_; }
  const TimingStats& frontend_timing() const { return frontend_ms_; }
  const TimingStats& update_timing() const { return update_ms_; }
  bool vision_lost() const { return lost_; }
  const std::vector<VisionEvent>& events() const { return events_; }
  long long weak_frames() const { return weak_frames_total_; }

 private:
  Eigen::Matrix3d rotation_prior(const filter::Filter& f, TimeNs t0, TimeNs t1) const;

  StereoFrontend frontend_;
  MsckfUpdater msckf_;
  VisionHealthParams health_;
  bool attached_ = false;
  bool have_prev_ = false;
  TimeNs prev_t_ns_ = 0;
  FrameTracks tracks_;
  TimingStats frontend_ms_, update_ms_;
  int weak_run_ = 0;
  long long weak_frames_total_ = 0;
  bool lost_ = false;
  std::vector<VisionEvent> events_;
};

// The updater's rig model from a sequence's calibration (cam0, cam1 required).
StereoRigModel stereo_rig_model(const RigCalibration& rig);

}  // namespace viso::vision

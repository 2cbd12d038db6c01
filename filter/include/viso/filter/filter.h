#pragma once
// The filter facade: IMU buffer + initialisation + propagation + the clone window + the state.
//
// How a caller (the System, an updater) uses it:
//   Filter f(params, imu_noise);
//   f.set_pose_callback([](const PoseOutput& o) { ... });      // IMU-rate feed for a controller
//   f.feed_imu(sample);                 // every IMU sample; initialises itself when still
//   if (!f.initialized()) -> f.init_status() says why
//   updaters are owned by the caller: call updater.attach(f) once f.initialized() turns true,
//   then route each measurement m to its updater: updater.process(f, m).
// Inside an updater:
//   f.propagate_to(t_imu_ns)            // mean + covariance to an exact time (interpolated IMU)
//   CloneBlock* c = f.augment_clone(t_sensor_ns, "cam", td)  // propagates to t_sensor + t_d and
//                                       // clones T_WI there, with d clone / d t_d when td given
//   c->offset(), c->value (T_WI), c->fej            // index in P and linearisation points
//   f.clones("cam")                      // that group's clones, oldest first
//   f.update(ls, chi2_limit)             // EKF update, LinearSystem over chosen blocks
//   f.marginalize(c)                     // drops a clone (or any block) from the state
//   f.add_block(std::make_unique<PoseBlock>("T_ISo", T_ISo), cov6)  // new calibration block
// The state only moves forward in time: propagate_to(t) with t < imu().t_ns is refused
// (returns false).
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/messages.h"
#include "viso/filter/filter_params.h"
#include "viso/filter/imu_buffer.h"
#include "viso/filter/imu_rate_prediction.h"
#include "viso/filter/state.h"
#include "viso/filter/static_initializer.h"

namespace viso::filter {

class Filter {
 public:
  Filter(const FilterParams& params, const ImuNoise& imu_noise);

  // --- IMU stream -------------------------------------------------------------------------
  // Buffers the sample; before initialisation, tries the static initialiser; after, predicts
  // the IMU-rate pose (mean: RK4 from the state; covariance: the IMU block propagated) and calls
  // the pose callback; applies a zero-velocity update when enabled and still. Refused samples
  // (out of order, not finite) return false.
  bool feed_imu(const ImuSample& s);
  void set_pose_callback(std::function<void(const PoseOutput&)> cb) { pose_cb_ = std::move(cb); }

  bool initialized() const { return state_ != nullptr; }
  const std::string& init_status() const { return init_status_; }
  // Before initialisation: motion another sensor saw (the camera's features); the static
  // initialiser refuses still windows that overlap it. The note reaching furthest is kept.
  void note_motion(const MotionNote& note) {
    if (note.t_to_ns >= motion_note_.t_to_ns) motion_note_ = note;
  }
  // After initialisation: another sensor saw no motion over [t_from_ns, t_to_ns] (the camera's
  // features stayed put). Under vibration a zero-velocity update needs it (ZuptParams).
  void note_still(TimeNs t_from_ns, TimeNs t_to_ns) {
    still_from_ns_ = t_from_ns;
    still_to_ns_ = t_to_ns;
  }
  // Zero-velocity updates applied on a vibrating IMU with the camera's confirmation (a subset of
  // zupt_count()).
  long long zupt_vibration_count() const { return zupt_vibration_count_; }
  // Initialises explicitly (ground truth, another initialiser). Drops any previous state.
  // how: the status it reports afterwards.
  void initialize(TimeNs t_ns, const ImuState& x, const Eigen::Matrix<double, 15, 15>& P,
                  const std::string& how = "initialised");

  // --- state access ----------------------------------------------------------------------
  State& state();
  const State& state() const;
  const ImuBuffer& imu_buffer() const { return buffer_; }
  const FilterParams& params() const { return params_; }
  const ImuNoise& imu_noise() const { return noise_; }
  Vec3 gravity_W() const { return Vec3(0.0, 0.0, -params_.gravity_mps2); }

  // --- operations used by updaters -------------------------------------------------------
  bool propagate_to(TimeNs t_ns);
  // The IMU pose at t_ns >= the state's time, integrated from the current estimate without
  // changing the filter (for outputs, e.g. a camera pose for the map in SIO mode, which must not
  // split the propagation or move the FEJ points). false if the IMU does not cover t_ns.
  bool predict_pose(TimeNs t_ns, Pose* T_WI) const;
  // Propagates to t_sensor + t_d (t_d = td->value(0) in s, or 0) and adds a clone of T_WI,
  // named "<group>_<t_sensor_ns>". With td, the clone's cross-covariance includes
  // d clone / d t_d = [w_W; v_W] (OpenVINS augment_clone). nullptr if the IMU does not cover it.
  // pose_noise_I (6x6, error [dtheta_I, dp_I] in the IMU frame, rotated into the clone's
  // [dtheta_W, dp_IinW] here), when given, is independent noise added to the clone: the clone then
  // stands for the sensor's own registration of that instant (a sonar scan's anchor, whose feature
  // noise every later use of the scan shares), not for the IMU pose alone.
  CloneBlock* augment_clone(TimeNs t_sensor_ns, const std::string& group, const VectorBlock* td = nullptr,
                            const Eigen::Matrix<double, 6, 6>* pose_noise_I = nullptr);
  std::vector<CloneBlock*> clones(const std::string& group) const;  // oldest first
  CloneBlock* clone_at(const std::string& group, TimeNs t_sensor_ns) const;
  UpdateResult update(const LinearSystem& ls, double chi2_limit = 0.0);
  void marginalize(const StateBlock* block);
  template <class B>
  B* add_block(std::unique_ptr<B> block, const Eigen::MatrixXd& cov) {
    return state().add_block(std::move(block), cov);
  }

  // Bias-corrected angular velocity in I at time t (interpolated), for time-offset Jacobians.
  bool angular_velocity_at(TimeNs t_ns, Vec3* w_I) const;

  // How far past its newest IMU sample the filter extrapolates (filter.max_extrapolate_s).
  TimeNs max_extrapolate_ns() const { return static_cast<TimeNs>(params_.max_extrapolate_s * 1e9); }

  // Number of zero-velocity updates applied so far.
  long long zupt_count() const { return zupt_count_; }

 private:
  // The IMU samples from the state's time to t_ns > it (ImuBuffer::between, extrapolating at
  // most max_extrapolate_s); false if the buffer does not cover them.
  bool segment_from_state(TimeNs t_ns, std::vector<ImuSample>* seg) const;
  void predict_output(const ImuSample& s);
  void try_zupt();
  // The vibration path of try_zupt: the extra measurement variance when [t0, t_new] is still
  // below the low-pass and the camera saw it still, or a negative value when not.
  double vibration_zupt_var(TimeNs t_new, TimeNs t_upd) const;

  FilterParams params_;
  ImuNoise noise_;
  ImuBuffer buffer_;
  StaticInitializer initializer_;
  MotionNote motion_note_;
  std::unique_ptr<State> state_;
  std::string init_status_ = "no IMU data yet";
  std::function<void(const PoseOutput&)> pose_cb_;
  // IMU-rate prediction from the state's time to the newest sample (reset by propagate_to).
  ImuRatePrediction pred_;
  long long zupt_count_ = 0;
  long long zupt_vibration_count_ = 0;
  TimeNs still_from_ns_ = 0, still_to_ns_ = -1;
  TimeNs first_imu_ns_ = -1;
  TimeNs last_zupt_ns_ = 0;
};

}  // namespace viso::filter

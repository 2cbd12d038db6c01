#include "viso/estimator/system.h"

#include <cmath>
#include <cstdio>

#include "viso/core/errors.h"

namespace viso {

System::System(const SystemConfig& config, const RigCalibration& rig)
    : config_(config),
      rig_(rig),
      filter_(config.filter, rig.imu0.imu.value_or(ImuNoise{})),
      sonar_health_(config.health.sonar, config.run.mode != "sio"),
      divergence_(config.health.divergence) {
  const std::string& mode = config_.run.mode;
  const bool use_camera = mode_uses_camera(mode);
  const bool use_sonar = mode_uses_sonar(mode);
  if (use_camera) {
    if (!rig_.cam0 || !rig_.cam1)
      throw InputError("mode '" + mode + "' needs a stereo camera (cam0 and cam1), which this sequence lacks");
    visual_ = std::make_unique<vision::VisualPipeline>(config_.frontend, config_.msckf, config_.vision_health, rig_);
    if (config_.init_camera.enabled && rig_.cam0->camera)
      image_motion_ = std::make_unique<vision::ImageMotionMeter>(config_.init_camera, rig_.cam0->camera->fu);
    if (config_.init_dynamic.enabled)
      dynamic_init_ = std::make_unique<vision::DynamicInitializer>(config_.init_dynamic, vision::stereo_rig_from(rig_),
                                                                   filter_.imu_noise(), config_.filter.gravity_mps2);
  }
  if (use_sonar) {
    if (!rig_.sonar0) throw InputError("mode '" + mode + "' needs a sonar (sonar0), which this sequence lacks");
    if (!config_.calib.sonar_extrinsic_known) {
      // Calibrated at start-up; sonar0/sensor.yaml's T_BS is not used.
      if (!use_camera)
        throw InputError(
            "mode '" + mode +
            "': an unknown sonar extrinsic (calib.sonar_extrinsic_known: false) needs the camera (mode viso)");
      calib_ = std::make_unique<CalibrationRunner>(config_.calib, sonar::SonarOdometryParams{});
    } else {
      const Pose T_ISo = rig_.imu0.T_BS.inverse() * rig_.sonar0->T_BS;
      sonar_ =
          std::make_unique<sonar::SonarUpdater>(T_ISo, use_camera ? config_.sonar : config_.sonar.without_camera());
      if (!use_camera && config_.init_dynamic_sonar.enabled)
        sonar_dynamic_init_ =
            std::make_unique<sonar::SonarDynamicInitializer>(config_.init_dynamic_sonar, sonar::SonarOdometryParams{},
                                                             T_ISo, filter_.imu_noise(), config_.filter.gravity_mps2);
    }
  }
  const char* why = mode_uses_depth_dvl(mode) ? "mode dr" : "run.use_depth";
  if (config_.run.use_depth || mode_uses_depth_dvl(mode)) {
    if (!rig_.depth0 || !rig_.depth0->pressure)
      throw InputError(std::string(why) + ": the depth sensor (depth0/sensor.yaml, sensor_type pressure) is missing");
    depth_ = std::make_unique<filter::DepthUpdater>(config_.depth, *rig_.depth0, rig_.imu0.T_BS);
  }
  if (config_.run.use_dvl || mode_uses_depth_dvl(mode)) {
    if (!rig_.dvl0 || !rig_.dvl0->dvl)
      throw InputError(std::string(mode_uses_depth_dvl(mode) ? "mode dr" : "run.use_dvl") +
                       ": the DVL (dvl0/sensor.yaml, sensor_type dvl) is missing");
    filter::DvlParams dp = config_.dvl;
    dp.check_depth_scale = static_cast<bool>(depth_);  // a wrong density shows against the DVL
    dvl_ = std::make_unique<filter::DvlUpdater>(dp, *rig_.dvl0, rig_.imu0.T_BS);
    dvl_init_ = std::make_unique<filter::DvlInitializer>(filter::DvlInitParams{}, config_.filter.init, *rig_.dvl0,
                                                         rig_.imu0.T_BS, config_.filter.gravity_mps2);
  }
  if (config_.run.build_map && rig_.sonar0)
    mapper_ = std::make_unique<map::Mapper>(config_.map, rig_.cam0 ? rig_.cam0->camera : std::nullopt);
}

System::~System() = default;

void System::set_imu_pose_callback(std::function<void(const filter::PoseOutput&)> cb) {
  filter_.set_pose_callback(std::move(cb));
}

void System::feed(const Measurement& m) {
  // A camera frame is taken at its stamp plus the camera's time offset, which may be negative: a
  // depth or DVL sample stamped just before the frame can come after the frame was taken. Run at
  // once, its update would carry the state past the frame's time, and the frame could not be
  // cloned. So those samples wait until a clone-making measurement taken after them, or IMU data
  // run.nav_hold_s past them, comes; dead reckoning, with no clones, runs them at once.
  if (const auto* s = std::get_if<ImuSample>(&m)) {
    on_imu(*s);
    flush_nav(s->t_ns - static_cast<TimeNs>(config_.run.nav_hold_s * 1e9));
  } else if (const auto* f = std::get_if<StereoFrame>(&m)) {
    const double td_s = visual_ ? visual_->msckf().time_offset_s() : 0.0;
    flush_nav(f->t_ns + static_cast<TimeNs>(std::llround(td_s * 1e9)));
    on_frame(*f);
  } else if (const auto* c = std::get_if<SonarScan>(&m)) {
    flush_nav(c->t_ns);
    on_scan(*c);
  } else if (std::holds_alternative<PressureSample>(m) || std::holds_alternative<DvlSample>(m)) {
    nav_pending_.push_back(m);
    if (!visual_ && !sonar_ && !calib_) flush_nav(nav_imu_time(m));
  }
}

TimeNs System::nav_imu_time(const Measurement& m) const {
  if (const auto* d = std::get_if<DvlSample>(&m)) return d->t_ns + (rig_.dvl0 ? rig_.dvl0->time_offset_ns : 0);
  return timestamp_of(m);
}

void System::flush_nav(TimeNs t_imu_ns) {
  while (!nav_pending_.empty() && nav_imu_time(nav_pending_.front()) <= t_imu_ns) {
    if (const auto* p = std::get_if<PressureSample>(&nav_pending_.front()))
      on_pressure(*p);
    else if (const auto* d = std::get_if<DvlSample>(&nav_pending_.front()))
      on_dvl(*d);
    nav_pending_.pop_front();
  }
}

void System::on_dvl(const DvlSample& d) {
  ++counts_.dvl;
  if (!dvl_) return;
  if (dvl_init_ && !filter_.initialized()) {
    // The DVL's velocity vetoes a still window that moved; without a camera (whose alignment
    // starts a moving VIO) it starts the filter while moving.
    dvl_init_->add(d);
    const filter::MotionNote note = dvl_init_->motion_over(config_.filter.init.window_s);
    if (note.t_to_ns >= note.t_from_ns) filter_.note_motion(note);
    if (!visual_ && static_sees_motion())
      start_from_alignment(dvl_init_->try_initialize(filter_.imu_buffer(), filter_.max_extrapolate_ns()));
  }
  const filter::UpdateResult r = dvl_->process(filter_, d);
  if (r.applied) ++counts_.dvl_updates;
  if (r.chi2_limit > 0 && !r.applied) ++counts_.dvl_gated;
  for (const Event& e : dvl_->take_events()) emit(e);
  // Dead reckoning has no camera or sonar update to record its poses at: they come at the pings.
  if (mode_uses_depth_dvl(config_.run.mode) && filter_.initialized() && filter_.propagate_to(d.t_ns))
    record_pose(d.t_ns);
}

void System::on_pressure(const PressureSample& p) {
  ++counts_.depth;
  if (!depth_) return;
  const filter::UpdateResult r = depth_->process(filter_, p);
  if (r.applied) ++counts_.depth_updates;
  if (r.chi2_limit > 0 && !r.applied) ++counts_.depth_gated;
}

void System::on_imu(const ImuSample& s) {
  ++counts_.imu;
  ScopedTimer t(&imu_ms_);
  const bool was_init = filter_.initialized();
  if (!filter_.feed_imu(s)) ++counts_.imu_refused;
  if (!was_init && filter_.initialized()) on_initialized(s.t_ns);
  counts_.zupts = filter_.zupt_count();
  counts_.zupts_vibrating = filter_.zupt_vibration_count();
}

void System::on_initialized(TimeNs t_ns) {
  counts_.init_t_ns = t_ns;
  if (visual_) visual_->attach(filter_);
  if (sonar_) sonar_->attach(filter_);
  if (dvl_) dvl_->attach(filter_);
  dynamic_init_.reset();
  sonar_dynamic_init_.reset();
  dvl_init_.reset();
  if (filter_.init_status().rfind("fallback", 0) == 0) {
    emit(make_event(t_ns, EventKind::StartWhileMoving, Sensor::Imu,
                    {config_.filter.init.fallback_after_s, 0, 0, 0, 0, 0}, filter_.init_status()));
  }
}

bool System::static_sees_motion() const { return filter_.init_status().rfind("moving", 0) == 0; }

void System::start_from_alignment(const filter::InitResult& r) {
  dynamic_status_ = r.reason;
  if (!r.ok) return;
  filter_.initialize(r.t_ns, r.x, r.P, r.reason);
  on_initialized(r.t_ns);
}

void System::try_dynamic_init() {
  // The visual-inertial alignment, while the static initialiser sees motion.
  dynamic_init_->add_frame(visual_->last_tracks());
  if (static_sees_motion()) start_from_alignment(dynamic_init_->try_initialize(filter_.imu_buffer()));
}

void System::try_sonar_dynamic_init(const SonarScan& s) {
  // SIO: the sonar odometry aligned with the IMU, while the static initialiser sees motion; its
  // motion over the still window is the veto the camera gives in VIO.
  sonar_dynamic_init_->add_scan(s);
  const filter::MotionNote note = sonar_dynamic_init_->motion_over(config_.filter.init.window_s);
  if (note.t_to_ns >= note.t_from_ns) filter_.note_motion(note);
  if (static_sees_motion()) start_from_alignment(sonar_dynamic_init_->try_initialize(filter_.imu_buffer()));
}

void System::on_frame(const StereoFrame& f) {
  ++counts_.frames;
  if (!visual_) {
    // SIO with a map: the image only colours the map; its pose is predicted, so that building
    // the map leaves the estimate exactly as without it.
    Pose T_WI;
    if (mapper_ && filter_.initialized() && filter_.predict_pose(f.t_ns, &T_WI))
      map_image(f.t_ns, f.left, T_WI * rig_.imu0.T_BS.inverse() * rig_.cam0->T_BS);
    return;
  }
  if (!filter_.initialized()) ++counts_.frames_before_init;
  visual_->process(filter_, f);
  if (image_motion_) filter_.initialized() ? note_camera_still() : note_image_motion();
  if (dynamic_init_ && !filter_.initialized()) try_dynamic_init();
  counts_.features_tracked += static_cast<long long>(visual_->last_tracks().observations.size());
  const auto& st = visual_->stats();
  counts_.visual_updates = st.updates;
  counts_.visual_gated = st.gated_out;
  counts_.visual_gate_full_tests = visual_->msckf().gate_full_tests();
  counts_.visual_failed = st.failed;
  counts_.visual_no_parallax = st.no_parallax;
  for (const Event& e : visual_->new_events()) emit(e);
  if (!filter_.initialized()) return;
  if (calib_ && !calib_->done())
    calib_->on_frame(f.t_ns, filter_.state().imu().value.T_WI() * visual_->msckf().T_IC(0),
                     visual_->msckf().last_p_FinW(), f.left);
  record_pose(f.t_ns);
  if (mapper_) map_image(f.t_ns, f.left, filter_.state().imu().value.T_WI() * visual_->msckf().T_IC(0));
}

void System::map_image(TimeNs t_ns, const cv::Mat& image, const Pose& T_WC) {
  if (map_sink_) {
    MapWork w;
    w.t_ns = t_ns, w.image = image, w.T_WS = T_WC;
    map_sink_(std::move(w));
    return;
  }
  mapper_->add_image(t_ns, image, T_WC);
}

void System::map_scan(const SonarScan& s, const Pose& T_WSo) {
  if (map_sink_) {
    MapWork w;
    w.t_ns = s.t_ns, w.scan = s, w.T_WS = T_WSo;
    map_sink_(std::move(w));
    return;
  }
  ScopedTimer t(&map_ms_);
  mapper_->add_scan(s, T_WSo);
}

void System::note_image_motion() {
  // The camera's veto on a still window: features that moved more than the limit over the
  // initialiser's window mean the vehicle moves, whatever the IMU's statistics say.
  const double window_s = config_.filter.init.window_s;
  image_motion_->add(visual_->last_tracks(), window_s);
  const std::optional<vision::ImageMotion> m = image_motion_->motion();
  if (!m || !(m->median_px > image_motion_->params().max_median_px)) return;
  char buf[200];
  std::snprintf(buf, sizeof(buf), "the camera's features moved %.1f px (median of %d) in %.2f s > %.1f px",
                m->median_px, m->features, ns_to_sec(m->t_to_ns - m->t_from_ns), image_motion_->params().max_median_px);
  filter::MotionNote note;
  note.t_from_ns = m->t_from_ns;
  note.t_to_ns = m->t_to_ns;
  note.reason = buf;
  filter_.note_motion(note);
}

void System::note_camera_still() {
  // After initialisation, features that stayed put over the ZUPT's vibration window let the
  // filter apply zero-velocity updates on a vibrating IMU (ZuptParams::vibration_window_s).
  const double window_s = config_.filter.zupt.vibration_window_s;
  if (!(window_s > 0.0) || !config_.filter.zupt.enabled) return;
  image_motion_->add(visual_->last_tracks(), window_s);
  const std::optional<vision::ImageMotion> m = image_motion_->motion();
  if (m && m->median_px <= image_motion_->params().max_median_px) filter_.note_still(m->t_oldest_ns, m->t_to_ns);
}

void System::on_scan(const SonarScan& s) {
  ++counts_.scans;
  if (!filter_.initialized()) {
    ++counts_.scans_before_init;
    if (sonar_dynamic_init_) try_sonar_dynamic_init(s);
    return;
  }
  if (calib_ && !sonar_) {
    // Calibrating: the scan feeds the calibration only (no map with an unknown extrinsic).
    if (calib_->done() || !filter_.propagate_to(s.t_ns)) return;
    const Pose T_WC0 = filter_.state().imu().value.T_WI() * visual_->msckf().T_IC(0);
    bool finished;
    {
      ScopedTimer t(&calib_ms_);
      finished = calib_->on_scan(s, T_WC0);
    }
    if (finished) start_sonar_from_calibration();
    return;
  }
  if (sonar_) {
    // The `sonar` stage times the processed scans only: a scan skipped by sonar.max_rate_hz costs
    // nothing, and counting it would halve the time per scan at 20 Hz.
    bool skipped = false;
    {
      ScopedTimer t(&sonar_ms_);
      sonar_->process(filter_, s);
      skipped = sonar_->last_step().skipped;
      if (skipped) t.cancel();
    }
    if (skipped)
      ++counts_.sonar_skipped;
    else
      note_sonar_step(s.t_ns, sonar_->last_step());
  } else if (!filter_.propagate_to(s.t_ns)) {
    return;
  }
  // A scan that made no clone (too few features, or skipped by sonar.max_rate_hz) left the state
  // at the last update: bring it to the ping, so that the pose recorded under the ping's stamp is
  // the pose at the ping.
  if (sonar_ && filter_.propagate_to(s.t_ns)) record_pose(s.t_ns);
  if (mapper_) {
    const Pose T_ISo = sonar_ ? sonar_->T_ISo() : rig_.imu0.T_BS.inverse() * rig_.sonar0->T_BS;
    map_scan(s, filter_.state().imu().value.T_WI() * T_ISo);
  }
}

void System::note_sonar_step(TimeNs t_ns, const sonar::SonarUpdateStep& st) {
  sonar_features_ms_.add_ms(st.features_ms);
  sonar_association_ms_.add_ms(st.association_ms);
  sonar_update_ms_.add_ms(st.update_ms);
  counts_.sonar_updates += st.result.applied ? 1 : 0;
  counts_.sonar_gated += st.gated_out;
  counts_.sonar_degenerate_directions += st.degenerate_directions;
  counts_.sonar_inliers += st.inliers;
  counts_.sonar_features += st.features;
  pending_.clear();
  sonar_health_.observe(t_ns, st, &pending_);
  const sonar::SonarHealthCounts& h = sonar_health_.counts();
  counts_.sonar_weak_scans = h.weak_scans;
  counts_.sonar_weak_stretches = h.weak_stretches;
  counts_.sonar_bias_stretches = h.bias_stretches;
  counts_.sonar_bias_chi2_max = h.bias_chi2_max;
  for (const Event& e : pending_) emit(e);
}

void System::emit(const Event& e) {
  ++counts_.events[static_cast<int>(e.kind)];
  if (event_cb_) event_cb_(e);
}

void System::start_sonar_from_calibration() {
  const calib::ExtrinsicPrior prior = calib_->prior();
  if (prior.source.empty()) {
    emit(make_event(calib_->done_t_ns(), EventKind::CalibrationFailed, Sensor::Sonar, {}, calib_->status()));
    return;
  }
  // Hand-over: T_ISo = T_IC0 T_C0So with T_IC0 fixed, so the right-perturbation covariance of
  // T_C0So is that of T_ISo, which seeds the extrinsic block whole (the event reports the largest
  // sigma of each part).
  const Mat6& C = prior.covariance;
  sonar::SonarUpdaterParams p = config_.sonar;
  p.extrinsic_sigma_m = std::sqrt(C.topLeftCorner<3, 3>().diagonal().maxCoeff());
  p.extrinsic_sigma_rad = std::sqrt(C.bottomRightCorner<3, 3>().diagonal().maxCoeff());
  const Pose T_ISo = visual_->msckf().T_IC(0) * prior.T_CSo;
  sonar_ = std::make_unique<sonar::SonarUpdater>(T_ISo, p);
  if (config_.calib.session.seed_full_covariance)
    sonar_->set_extrinsic_prior(calib::right_translation_first_to_filter(C, T_ISo.R));
  sonar_->attach(filter_);
  emit(make_event(calib_->done_t_ns(), EventKind::CalibrationDone, Sensor::Sonar,
                  {p.extrinsic_sigma_rad, p.extrinsic_sigma_m, 0, 0, 0, 0}, prior.source + ", " + calib_->status()));
}

void System::record_pose(TimeNs t_ns) {
  const auto& imu = filter_.state().imu();
  if (const std::optional<Event> e = divergence_.check(t_ns, imu.value.v_IinW)) emit(*e);
  if (last_pose_t_ns_ >= t_ns) return;
  last_pose_t_ns_ = t_ns;
  StampedPose sp;
  sp.t_ns = t_ns;
  sp.T_WB = imu.value.T_WI();
  // Filter: R_true = Exp(dtheta_W) R_est (error_state.h); the trajectory's covariance is in the
  // body frame: dtheta_B = R_est^T dtheta_W.
  const Eigen::MatrixXd& P = filter_.state().covariance();
  const int o = imu.offset();
  Mat6 C;
  C.topLeftCorner<3, 3>() = P.block<3, 3>(o + filter::ImuBlock::kTheta, o + filter::ImuBlock::kTheta);
  C.topRightCorner<3, 3>() = P.block<3, 3>(o + filter::ImuBlock::kTheta, o + filter::ImuBlock::kP);
  C.bottomLeftCorner<3, 3>() = P.block<3, 3>(o + filter::ImuBlock::kP, o + filter::ImuBlock::kTheta);
  C.bottomRightCorner<3, 3>() = P.block<3, 3>(o + filter::ImuBlock::kP, o + filter::ImuBlock::kP);
  Mat6 A = Mat6::Identity();
  A.topLeftCorner<3, 3>() = sp.T_WB.R.transpose();
  ++counts_.poses;
  if (pose_sink_) pose_sink_(sp, A * C * A.transpose());
}

}  // namespace viso

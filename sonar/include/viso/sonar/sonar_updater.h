#pragma once
// The sonar updater (its own estimator for the sonar measurement, behind the filter's updater
// interface, filter/updater.h). Per scan:
//   preprocess -> surface features (III-C.1) -> clone T_WI at the ping time (group "sonar")
//   -> for each of the last K keyframes: association with the IMU-propagated prior (III-C.2),
//      RANSAC (III-C.3) -> point-to-point (or point-to-plane) residuals with Jacobians to both
//      clones and the online extrinsic T_ISo (III-C.4), chi-square gated -> one EKF update
//   -> keyframe policy: the scan becomes a keyframe (its clone stays in the window, the oldest
//      keyframe's clone is marginalised beyond K) or its clone is marginalised.
#include <limits>
#include <memory>
#include <string>

#include "viso/core/geometry.h"
#include "viso/core/messages.h"
#include "viso/filter/filter.h"
#include "viso/filter/updater.h"
#include "viso/sonar/keyframe_matcher.h"
#include "viso/sonar/keyframes.h"
#include "viso/sonar/preprocess.h"
#include "viso/sonar/sonar_measurement.h"
#include "viso/sonar/surface_features.h"

namespace viso::sonar {

struct SonarUpdaterParams {
  PreprocessParams preprocess;
  // Voxels in the world frame at the scan's predicted pose (SurfaceFeatureParams::world_grid): a
  // scan and its keyframes then average the same patches of a curved surface. With voxels in the
  // sonar frame they average patches up to a voxel apart, and the tangent-plane row misses a
  // pillar's or a boulder's surface by the sagitta between them, an error of one sign per surface
  // that every later scan against that keyframe repeats (the SIO Monte-Carlo's position NEES ran
  // to 3-4 per axis along the direction only the pillars constrain). On its own this needs
  // max_condition: world voxels follow the predicted pose, and along a corridor's free direction
  // what little the rows say then comes from the prediction itself (SIO tank_normal slid 0.9 m
  // in 6 s along a wall with 3.5 cm sigma, 2.0 % of distance, without it).
  //
  // The local quadric (SurfaceFeatureParams::quadric_local) for the normal and the surface point
  // on curved neighbourhoods, with the rows along the mean normal (symmetric_normal below): on a
  // pillar of the test tank (radius 0.6 m) the PCA normals were 10 deg RMS off the surface normal
  // at the feature and the features 4 mm inside it (noise-free returns), 0.5 deg and 0.2 mm with
  // the quadric. That error, the same in every run for the same path, was the SIO's shared
  // world-x drift with the footprint sonar of `viso sim` (100 runs: -53 -> -10 mm at 30 s,
  // position NEES 5.6 -> 3.4; see docs/measurements.md, 2026-12-24 evening).
  SurfaceFeatureParams features = [] {
    SurfaceFeatureParams f;
    f.world_grid = true;
    f.quadric_local = true;
    return f;
  }();
  KeyframeParams keyframes;
  MatchParams match;
  // Residual: point-to-plane by default. The paper's point-to-point residual between voxel means
  // is biased on this sensor: the voxels are cut in each scan's own sonar frame, so along a
  // surface a voxel mean moves with the sonar and the tangential part of E says "no motion"
  // (measured on 60 s tank_normal: SIO 9.4 % of distance with point-to-point, 0.25 % with
  // point-to-plane, which keeps only the component along the keyframe normal).
  bool point_to_plane = true;
  bool estimate_extrinsic = true;   // T_ISo as an online state block
  bool use_fej = true;              // Jacobians at first estimates (sonar_measurement.h)
  // Prior of a T_ISo taken from the config (a calibrated rig, as the cameras' 5 mrad / 5 mm);
  // after the sonar-camera calibration its own covariance is used instead.
  double extrinsic_sigma_rad = 0.005;  // its prior sigma, rotation
  double extrinsic_sigma_m = 0.01;     // and translation
  double chi2_probability = 0.95;   // per-correspondence gate
  // Floor of the measurement sigma per axis [m]. With a camera the floor is 1.5 cm: the beam
  // footprint biases a return's range by an amount that changes with the incidence angle and
  // that nothing models, and where the camera is good that bias, not the vision, limits VISO
  // (60 s, 1 cm -> 1.5 cm: VISO tank_normal 0.046 -> 0.036 % of distance, seed 2 0.052 ->
  // 0.029 %, tank_dark 0.171 -> 0.145 %, tank_dark seed 2 0.163 -> 0.171 %). Without a camera
  // (SIO) the floor is 2 cm. It was 1 cm (the reason given at pair_sigma_sio_m), which held on
  // the simulator's default sonar but not on narrower or coarser ones: 40 s sequences with a
  // 60 x 20 deg field of view ran away at 10 and 76 % of distance, a sonar tilted 35 deg down at
  // 7.5 %, and on a 0.8 deg footprint the position NEES was 29-47 % inside the band. With 2 cm
  // (2026-12-18): those 2.5 / 2.7 / 4.1 %, the mean over 16 sequences of other sonars, mountings
  // and paths 2.76 -> 1.11 % (median 0.43 -> 0.36 %), nine 60 s tank_normal / lake / turbid runs
  // the same on average (0.204 %), the footprint NEES 50-78 % inside; 1.5 cm and 2.5-3 cm did worse
  // on the 16 (2.22, 1.65, 1.39 %).
  double min_sigma_m = 0.015;
  double min_sigma_sio_m = 0.02;
  // Point-to-plane rows: the sagitta of the surface between the matched points (estimated from
  // the angle between their normals) counted as noise. The tangent plane of a keyframe feature
  // misses a curved surface by about that much at the current feature: on the tank's cylinders
  // and boulders (radius 0.3-1 m) and 10-25 cm apart, 0.5-10 cm, as large as the floor. Off by
  // default: it makes the SIO position NEES less over-confident (20 runs: 54 -> 65 % inside,
  // orientation 89 -> 77 %) but costs accuracy (60 s SIO tank_normal seeds 1-3 0.24 / 0.24 /
  // 0.78 % -> 0.55 / 0.15 / 0.91 %; VISO tank_dark 0.21 %): the sonar rows' error is shared
  // within a scan pair more than it is per row (nees_sonar's chi-square per row is 0.1).
  bool sagitta_noise = false;
  // Point-to-plane rows along the matched features' mean normal (symmetric_plane_residual): on a
  // pillar or a boulder the keyframe's tangent plane misses the current feature by the sagitta
  // between them, one sign for every feature of a convex object; along the mean normal the
  // residual of two points of a circle is zero. It needs normals that are the surface's at the
  // feature (features.quadric_local): with the PCA normals it made the SIO NEES worse (100 runs,
  // pencil beam, 2 mm floor: position 3.40 -> 5.37, x error RMS 10 -> 36 mm).
  bool symmetric_normal = true;
  int max_correspondences = 120;    // per keyframe, evenly subsampled inliers (cost bound)
  // Each scan's clone gets its features' registration error as noise (scan_anchor_noise_I), so
  // that the error every pair with that scan shares is counted once, not once per pair: a scan is
  // matched against up to K keyframes, and a keyframe against every later scan while it is in
  // the window (about 25 scans at 0.25 m/s, 5 Hz, 0.3 m keyframe spacing, K = 4). Measured
  // (60 s, seed 1; before -> after, with pair_sigma_m 0.02 -> 0 for VISO): VISO tank_normal
  // 0.058 -> 0.034 % (VIO 0.036 %), seeds 2 / 3 0.046 / 0.055 -> 0.048 / 0.036 %, tank_dark
  // 0.180 -> 0.192 %, tank_blackout 0.103 -> 0.045 %, lake 0.101 -> 0.065 %, tank_turbid
  // 0.054 -> 0.069 %; SIO lake 0.74 -> 0.32 %, tank_normal seeds 1-3 0.24 / 0.24 / 0.78 ->
  // 0.31 / 0.23 / 0.70 %; SIO NEES (nees_sonar 20 30 1) position 54 -> 80 % of scans inside the
  // band, orientation 89 -> 58 % (now under-confident late in the run).
  bool anchor_noise = true;
  // An extra error a scan pair's rows share (sonar_measurement.h), 1 sigma; off by default since
  // anchor_noise models the shared error (it was 2 cm for VISO before, see above). The beam footprint
  // scatters a return 5-20 cm along its beam at 45-80 deg incidence, and every voxel of a scan
  // cuts that slab the same way for a given viewing geometry: the rows of one pair are not
  // independent, and hundreds of them must not claim millimetre relative motion. 2 cm is the
  // low end of the features' measured rms error against the true surface (2.3-5.5 cm); on
  // tank_normal it halves the sonar extrinsic's vertical drift (1.9 -> 1.0 cm). A shared
  // rotation is off: it throws away the sonar's attitude information (tank_dark 0.17 -> 0.21 %).
  // Without a camera (SIO) nothing else measures the motion, the shared error is a slowly
  // varying bias that a white per-pair term cannot separate from motion, and down-weighting the
  // sonar only hands the translation to the IMU: SIO is more accurate without it (60 s tank
  // seeds 1-3 0.24 / 0.24 / 0.78 % against 0.41 / 0.25 / 2.4 % with 2 cm), so SIO uses
  // pair_sigma_sio_m.
  double pair_sigma_rad = 0.0;
  double pair_sigma_m = 0.0;
  double pair_sigma_sio_m = 0.0;
  int min_inliers = 15;             // fewer: that keyframe gives no residuals
  // Degenerate geometry (SonarSystemOptions::max_condition): a pair's rows are projected out along
  // the directions of the scan's motion that they constrain more than this many times worse (in
  // sigma) than the best one; 0 keeps everything. Along a wall, a floor or a corridor one
  // direction is 20-40 times weaker than the others (tank_normal 24-29 s: 21-37 mm against about
  // 1 mm per scan), and what the rows say there comes from a few features on small or curved
  // structure and from the keyframes' normal errors: SIO slid along it by 0.18 m (sonar-frame
  // voxels) or 0.9 m (world voxels) with the filter claiming 3.5 cm. Measured with world voxels,
  // 60 s sequences seed 1 / seed 2 (% of distance): VISO tank_normal 0.041 / 0.031 -> 0.032 /
  // 0.033, tank_dark 0.075 / 0.057 -> 0.058 / 0.054, lake 0.078 / 0.077 -> 0.075 / 0.058,
  // tank_blackout 0.045 / 0.036 -> 0.051 / 0.037 (10; 20 is worse with a camera: 0.038 / 0.056,
  // 0.065 / 0.071, 0.088 / 0.073, 0.033 / 0.065). Without a camera the dropped directions are the
  // IMU's alone, so SIO keeps more: 20 (SIO tank_normal 0.332 / 0.138 -> 0.076 / 0.122 %, lake
  // 0.198 / 0.146 -> 0.184 / 0.170 %; 10: 0.100 / 0.163, 0.253 / 0.228 %). A direction is dropped
  // only while the filter knows it better than the rows claim to (sonar_measurement.cpp): after
  // a start while moving the IMU alone carried a 2.6 deg tilt error along a wall and SIO ran 360 m
  // away on the never-still, noisier-IMU wall survey; kept there, 0.61 % (1.10 % without any
  // projection), and SIO tank_normal 0.076 -> 0.064 %, the wall survey 0.72 -> 0.49 %.
  double max_condition = 10.0;
  double max_condition_sio = 20.0;  // the same in SIO mode (no camera)
  // Scans processed per second at most (0: every scan). A scan that comes sooner than 0.9 /
  // max_rate_hz after the last processed one is skipped by process() (SonarUpdateStep::skipped;
  // the map still takes it). The Sonar 3D-15's 40 x 40 deg mode pings at 20 Hz, and a scan costs
  // about 3 ms (features, association, update): 60 ms per second of data, VISO at 8.5x real time
  // on one core. Capped at 10 Hz it runs at 11.7x, at about the same accuracy (60 s, 40 x 40 deg
  // at 20 Hz, seed 1 unless said; all scans -> 10 Hz, % of distance, position-yaw aligned: VISO
  // tank_normal 0.062 -> 0.051, tank_dark 0.204 -> 0.269, tank_dark seed 2 0.150 -> 0.145,
  // tank_blackout 0.069 -> 0.076, VIO there 0.043, 0.313, 0.307, 0.177; SIO with the 90 x 40 deg
  // field of view at 20 Hz, seeds 1 / 2, 0.126 / 0.109 -> 0.084 / 0.142). A 5 Hz cap cost SIO
  // accuracy (0.223 / 0.185). The 90 x 40 deg mode's 5 Hz is never capped; 0 processes every scan.
  double max_rate_hz = 10.0;
  // The parameters of an updater that runs without a camera (SIO).
  SonarUpdaterParams without_camera() const {
    SonarUpdaterParams p = *this;
    p.pair_sigma_m = pair_sigma_sio_m;
    p.min_sigma_m = min_sigma_sio_m;
    p.max_condition = max_condition_sio;
    return p;
  }
  template <class V>
  void visit(V& v) {
    v.section("preprocess", preprocess, "scan preprocessing");
    v.section("features", features, "voxel surface features");
    v.section("keyframes", keyframes, "sonar keyframes");
    v.section("match", match, "scan-to-keyframe matching");
    v("point_to_plane", point_to_plane, "point-to-plane residual instead of point-to-point");
    v("estimate_extrinsic", estimate_extrinsic, "estimate T_ISo online");
    v("use_fej", use_fej, "first-estimate Jacobians for the sonar rows");
    v("extrinsic_sigma_rad", extrinsic_sigma_rad, "prior sigma of the T_ISo rotation [rad]");
    v("extrinsic_sigma_m", extrinsic_sigma_m, "prior sigma of the T_ISo translation [m]");
    v("chi2_probability", chi2_probability, "per-correspondence chi-square gate");
    v("min_sigma_m", min_sigma_m, "floor of the measurement sigma [m]");
    v("min_sigma_sio_m", min_sigma_sio_m, "the same in SIO mode (no camera) [m]");
    v("sagitta_noise", sagitta_noise, "point-to-plane: count the surface's sagitta between matched points as noise");
    v("symmetric_normal", symmetric_normal, "point-to-plane along the mean normal of the matched features (exact on spheres and cylinders)");
    v("max_correspondences", max_correspondences, "residuals per keyframe at most");
    v("anchor_noise", anchor_noise, "add each scan's feature registration error to its clone (shared by all its pairs)");
    v("pair_sigma_rad", pair_sigma_rad, "error shared by a scan pair's rows, rotation, 1 sigma [rad]");
    v("pair_sigma_m", pair_sigma_m, "error shared by a scan pair's rows, translation, 1 sigma [m]");
    v("pair_sigma_sio_m", pair_sigma_sio_m, "the same in SIO mode (no camera) [m]");
    v("min_inliers", min_inliers, "inliers needed from a keyframe");
    v("max_condition", max_condition,
      "a scan pair tells nothing along motions it constrains this many times worse (sigma) than its best one (0: off)");
    v("max_condition_sio", max_condition_sio, "the same in SIO mode (no camera)");
    v("max_rate_hz", max_rate_hz, "scans processed per second at most; the others are skipped (0: every scan)");
  }
};

// Timings (thread CPU ms) and counts of the last process() call.
struct SonarUpdateStep {
  double features_ms = 0, association_ms = 0, update_ms = 0;
  int points = 0, features = 0, keyframes_matched = 0, inliers = 0, rows = 0, gated_out = 0;
  int degenerate_directions = 0;  // directions projected out of its pairs (max_condition)
  double min_pair_condition = std::numeric_limits<double>::quiet_NaN();  // SonarSystemStats'
  bool new_keyframe = false;
  bool skipped = false;  // within the rate limit of the last processed scan (max_rate_hz)
  filter::UpdateResult result;
};

class SonarUpdater : public filter::UpdaterFor<SonarScan> {
 public:
  // T_ISo: the sonar extrinsic (IMU <- sonar), from the config or the calibration.
  explicit SonarUpdater(const Pose& T_ISo, SonarUpdaterParams params = {});

  std::string name() const override { return "sonar"; }
  void attach(filter::Filter& filter) override;  // adds the T_ISo block when estimated
  filter::UpdateResult process(filter::Filter& filter, const SonarScan& scan) override;

  Pose T_ISo() const;  // current estimate
  const filter::PoseBlock* extrinsic_block() const { return ext_; }
  const SonarUpdateStep& last_step() const { return step_; }
  const SonarKeyframes& keyframes() const { return keyframes_; }
  static constexpr const char* kGroup = "sonar";

 private:
  // 1-sigma displacement of features at range_m that the relative uncertainty of the two clones
  // implies (MatchParams::single_pass_max_sigma_m); -1 when that option is off.
  double prior_sigma_m(const filter::Filter& f, const filter::CloneBlock& key, const filter::CloneBlock& cur,
                       double range_m) const;

  SonarUpdaterParams p_;
  Pose T_ISo_fixed_;
  filter::PoseBlock* ext_ = nullptr;
  SonarKeyframes keyframes_;
  SonarUpdateStep step_;
  TimeNs last_processed_ns_ = -1;  // the last scan not skipped by max_rate_hz
};

}  // namespace viso::sonar

#pragma once
// The DVL's update (docs/data_formats.md, "Depth and DVL"). The instrument D at p_DinI on the IMU
// moves at u_I = R_WI^T v_IinW + w_I x p_DinI (w_I the bias-corrected gyro: the lever arm term),
// seen in D as v_D = R_ID^T u_I; beam i, of unit direction d_i in D, measures
//     v_i = (1 + k) d_i^T R_ID^T u_I + n_i,         n_i ~ N(0, beam_sigma^2),
// with k the scale factor error of all beams. A source that gives only v_D (a ROS twist) is used
// as three rows with its own sigma. Jacobians (error_state.h), with A = (1 + k) d_i^T R_ID^T:
//     d / d dtheta_W = A R_WI^T [v_IinW]x,   d / d dv = A R_WI^T,   d / d db_g = A [p_DinI]x,
//     d / d dphi_I (R_ID's error) = A [u_I]x,   d / d dp_DinI = A [w_I]x,   d / d k = d_i^T R_ID^T u_I.
// T_ID and k are state blocks ("dvl_extrinsic", "dvl_scale") with priors from sensor.yaml when
// estimated (DvlParams), constants otherwise.
//
// Outliers: each beam is tested alone (chi-square, 1 dof) and refused beams are left out of the
// ping's joint update, which is gated again over its rows. Health: a ping without a valid velocity
// for lost_after_s is a lost bottom lock (DvlLost, then DvlRegained); a beam refused in
// beam_gated_events pings in a row is reported once (DvlBeamGated).
//
// The depth's scale (a wrong fluid density is a scale of every depth change): where a depth
// sensor holds the vertical, the filter's vertical velocity is the depth's, and a scale error s
// of the depth shows in the DVL's innovations, not in the depth's own (which follow it). Each ping
// gives the vertical-velocity error its rows imply, dv_k = (h^T S^-1 r) / (h^T S^-1 h) with h the
// rows' column of the world-z velocity, of variance 1 / (h^T S^-1 h). Over the pings, weighted by
// the vertical velocity v_k the filter holds, s^ = -sum(dv_k v_k a_k) / sum(v_k^2 a_k) and its
// sigma 1 / sqrt(sum(v_k^2 a_k)): a matched filter for dv = -s v, zero-mean under a right model.
// With check_depth_scale, |s^| over vertical_check_sigma sigmas and vertical_check_min is
// reported once (DepthScaleSuspect).
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "viso/core/calibration.h"
#include "viso/core/events.h"
#include "viso/core/messages.h"
#include "viso/filter/updater.h"

namespace viso::filter {

struct DvlParams {
  bool estimate_extrinsic = true;  // T_ID online (a pose block), else sensor.yaml's
  double extrinsic_rotation_sigma_deg = 2.0;
  double extrinsic_position_sigma_m = 0.01;
  bool estimate_scale = true;  // k online, prior sigma max(|scale_error|, scale_sigma_min)
  double scale_sigma_min = 0.002;
  double chi2_p = 0.999;
  double lost_after_s = 1.0;           // no valid ping for this long: bottom lock lost
  int beam_gated_events = 10;          // a beam refused in this many pings in a row is reported
  double twist_sigma_min_mps = 0.005;  // floor of a velocity-only ping's sigma
  bool check_depth_scale = false;      // set by the System when a depth sensor is used
  double vertical_check_sigma = 5.0;
  double vertical_check_min = 0.005;

  template <class V>
  void visit(V& v) {
    v("estimate_extrinsic", estimate_extrinsic, "estimate the DVL's pose on the IMU online");
    v("extrinsic_rotation_sigma_deg", extrinsic_rotation_sigma_deg, "prior sigma of its rotation [deg]");
    v("extrinsic_position_sigma_m", extrinsic_position_sigma_m, "prior sigma of its lever arm [m]");
    v("estimate_scale", estimate_scale, "estimate the beams' scale factor error online");
    v("scale_sigma_min", scale_sigma_min, "least prior sigma of the scale factor error");
    v("chi2_p", chi2_p, "chi-square gate probability of a beam and of a ping");
    v("lost_after_s", lost_after_s, "no valid ping for this long is a lost bottom lock [s]");
    v("beam_gated_events", beam_gated_events, "pings in a row a beam is refused before it is reported");
    v("twist_sigma_min_mps", twist_sigma_min_mps, "least sigma of a velocity-only ping (a ROS twist) [m/s]");
    v("vertical_check_sigma", vertical_check_sigma,
      "sigmas of the depth's scale against the DVL's vertical velocity that report it (a wrong density)");
    v("vertical_check_min", vertical_check_min, "least depth scale error reported");
  }
};

class DvlUpdater : public UpdaterFor<DvlSample> {
 public:
  // dvl0: the DVL's sensor.yaml (T_BS and the DVL keys); T_BI: imu0's T_BS.
  DvlUpdater(const DvlParams& params, const SensorInfo& dvl0, const Pose& T_BI);
  std::string name() const override { return "dvl"; }
  void attach(Filter& filter) override;
  UpdateResult process(Filter& filter, const DvlSample& m) override;

  // The model of one beam of direction d_D: its velocity for the IMU at x turning at w_I (bias
  // corrected), the DVL at T_ID and scale error k, and the Jacobians over the IMU block's error,
  // [dphi_I, dp_DinI] of T_ID, and k.
  struct BeamJacobians {
    Eigen::Matrix<double, 1, 15> imu;
    Eigen::Matrix<double, 1, 6> extrinsic;
    double scale = 0.0;
  };
  static double predicted_beam(const ImuState& x, const Vec3& w_I, const Pose& T_ID, double k, const Vec3& d_D,
                               BeamJacobians* J = nullptr);

  // Events since the last call (bottom lock lost and regained, a beam gated repeatedly).
  std::vector<Event> take_events();
  Pose T_ID() const;     // the estimate (sensor.yaml's when not estimated)
  double scale() const;  // k
  long long pings_invalid() const { return pings_invalid_; }
  long long beams_used() const { return beams_used_; }
  long long beams_gated() const { return beams_gated_; }
  long long skipped_late() const { return skipped_late_; }
  bool bottom_lock() const { return !lost_; }
  // The depth's vertical velocity over the DVL's, less 1 (s^ above), and its sigma (infinite
  // before any vertical motion).
  double vertical_scale() const { return vz_den_ > 0.0 ? -vz_num_ / vz_den_ : 0.0; }
  double vertical_scale_sigma() const {
    return vz_den_ > 0.0 ? 1.0 / std::sqrt(vz_den_) : std::numeric_limits<double>::infinity();
  }

 private:
  DvlParams p_;
  DvlSensorParams sensor_;
  Pose T_ID_prior_;
  TimeNs time_offset_ns_ = 0;
  std::array<Vec3, 4> d_D_;
  long long pings_invalid_ = 0, beams_used_ = 0, beams_gated_ = 0, skipped_late_ = 0;
  TimeNs last_valid_ns_ = std::numeric_limits<TimeNs>::min();
  bool lost_ = false;
  std::array<int, 4> gated_in_row_{};
  double vz_num_ = 0.0, vz_den_ = 0.0;
  long long vz_pings_ = 0;
  bool scale_reported_ = false;
  std::vector<Event> events_;
  const PoseBlock* extrinsic_ = nullptr;
  const VectorBlock* scale_ = nullptr;
};

}  // namespace viso::filter

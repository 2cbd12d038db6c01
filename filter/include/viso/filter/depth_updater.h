#pragma once
// The pressure sensor's update (docs/data_formats.md, "Depth and DVL"): the depth below the
// surface, d = (pressure - surface_pressure) / (rho g), is the water surface's world height less
// the sensor's,
//     d = z_s - e_z^T (p_IinW + R_WI p_SinI),
// with p_SinI the sensor's lever arm in the IMU frame (it matters when the vehicle pitches).
// Jacobians (error_state.h): d d / d dtheta_W = e_z^T [R_WI p_SinI]x, d d / d dp = -e_z^T,
// d d / d z_s = 1. The surface height z_s is told (DepthParams::surface_known) or estimated:
// a state block augmented at the first sample, z_s = d_0 + z_S(0), with that sample's noise and
// its correlation with the pose, so that the world frame keeps its origin at the start.
//
// Each sample is gated by chi-square (1 dof); its normalised innovation r / sqrt(S) is kept
// (innovation_mean(), innovation_nis_mean()). A wrong density, a scale of every depth change, does
// not show there: where the depth holds the vertical, the filter follows it and the innovations
// stay white. It shows against the DVL's vertical velocity (dvl_updater.h, DepthScaleSuspect).
#include <cmath>
#include <limits>
#include <optional>

#include "viso/core/calibration.h"
#include "viso/core/messages.h"
#include "viso/filter/updater.h"

namespace viso::filter {

struct DepthParams {
  bool surface_known = false;      // the water surface's world height is water_surface_z_m
  double water_surface_z_m = 0.0;  // (the world frame is the start pose's, gravity-aligned)
  double chi2_p = 0.999;
  double min_period_s = 0.02;  // samples closer than this to the last update are skipped (at most 50 Hz)

  template <class V>
  void visit(V& v) {
    v("surface_known", surface_known, "the surface height is told (water_surface_z_m), not estimated");
    v("water_surface_z_m", water_surface_z_m, "the water surface's world height when told [m]");
    v("chi2_p", chi2_p, "chi-square gate probability of a depth sample (1 dof)");
    v("min_period_s", min_period_s, "shortest time between two depth updates [s]");
  }
};

class DepthUpdater : public UpdaterFor<PressureSample> {
 public:
  // depth0: the sensor's sensor.yaml (T_BS and the pressure keys); T_BI: imu0's T_BS.
  DepthUpdater(const DepthParams& params, const SensorInfo& depth0, const Pose& T_BI);
  std::string name() const override { return "depth"; }
  UpdateResult process(Filter& filter, const PressureSample& m) override;

  // The model: the depth of a sensor at p_SinI on the IMU at x under a surface at z_s, and its
  // Jacobian over the IMU block's error [dtheta_W, dp, dv, db_g, db_a] (d / d z_s is 1).
  static double predicted_depth(const ImuState& x, const Vec3& p_SinI, double z_s,
                                Eigen::Matrix<double, 1, 15>* H_imu = nullptr);
  // The depth of a pressure reading [m, positive down].
  double depth_m(double pressure_pa) const {
    return (pressure_pa - sensor_.surface_pressure_pa) / (sensor_.fluid_density_kg_m3 * sensor_.gravity_m_s2);
  }
  double sigma_m() const { return sigma_m_; }
  // The surface height: told, or the estimate after the last sample (NaN before the first).
  double surface_z_m() const { return p_.surface_known ? p_.water_surface_z_m : surface_est_; }
  // Mean and count of the normalised innovations r / sqrt(S) of the samples tested (gated ones
  // included): near 0 with the right model.
  double innovation_mean() const { return n_innov_ > 0 ? sum_innov_ / n_innov_ : 0.0; }
  // Their mean square (the normalised innovation squared): near 1 with the right model.
  double innovation_nis_mean() const { return n_innov_ > 0 ? sum_nis_ / n_innov_ : 0.0; }
  long long innovations() const { return n_innov_; }
  long long skipped_late() const { return skipped_late_; }

 private:
  DepthParams p_;
  PressureSensorParams sensor_;
  Vec3 p_SinI_;
  double sigma_m_;
  double surface_est_ = std::numeric_limits<double>::quiet_NaN();  // the block "depth_surface"'s value
  TimeNs last_update_t_ = std::numeric_limits<TimeNs>::min();
  double sum_innov_ = 0.0, sum_nis_ = 0.0;
  long long n_innov_ = 0, skipped_late_ = 0;
};

}  // namespace viso::filter

#include "viso/filter/dvl_updater.h"

#include <cmath>

#include "viso/filter/chi2.h"
#include "viso/filter/filter.h"

namespace viso::filter {

namespace {
constexpr const char* kExtrinsicBlock = "dvl_extrinsic";
constexpr const char* kScaleBlock = "dvl_scale";
constexpr double kDeg = M_PI / 180.0;
}  // namespace

double DvlUpdater::predicted_beam(const ImuState& x, const Vec3& w_I, const Pose& T_ID, double k, const Vec3& d_D,
                                  BeamJacobians* J) {
  const Vec3 v_I = x.R_WI.transpose() * x.v_IinW;
  const Vec3 u_I = v_I + w_I.cross(T_ID.p);  // the DVL's velocity, in I
  const Eigen::RowVector3d dR = d_D.transpose() * T_ID.R.transpose();
  if (J) {
    const Eigen::RowVector3d A = (1.0 + k) * dR;
    J->imu.setZero();
    // R_WI = Exp(dtheta) R^: R_WI^T v = R^T (v - dtheta x v) = R^T v + R^T [v]x dtheta.
    J->imu.block<1, 3>(0, ImuBlock::kTheta) = A * x.R_WI.transpose() * skew(x.v_IinW);
    J->imu.block<1, 3>(0, ImuBlock::kV) = A * x.R_WI.transpose();
    // w = w_m - b_g, so w x p = -p x w moves by p x db_g.
    J->imu.block<1, 3>(0, ImuBlock::kBg) = A * skew(T_ID.p);
    J->extrinsic.block<1, 3>(0, 0) = A * skew(u_I);  // R_ID = Exp(dphi) R^: R_ID^T u = R^T u + R^T [u]x dphi
    J->extrinsic.block<1, 3>(0, 3) = A * skew(w_I);  // w x (p + dp)
    J->scale = dR * u_I;
  }
  return (1.0 + k) * dR * u_I;
}

DvlUpdater::DvlUpdater(const DvlParams& params, const SensorInfo& dvl0, const Pose& T_BI)
    : p_(params),
      sensor_(dvl0.dvl.value_or(DvlSensorParams{})),
      T_ID_prior_(T_BI.inverse() * dvl0.T_BS),
      time_offset_ns_(dvl0.time_offset_ns) {
  for (int i = 0; i < 4; ++i) d_D_[static_cast<std::size_t>(i)] = dvl_beam_direction_D(i, sensor_.beam_angle_deg);
}

void DvlUpdater::attach(Filter& f) {
  if (p_.estimate_extrinsic) {
    Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
    const double sr = p_.extrinsic_rotation_sigma_deg * kDeg, sp = p_.extrinsic_position_sigma_m;
    cov.diagonal() << sr * sr, sr * sr, sr * sr, sp * sp, sp * sp, sp * sp;
    extrinsic_ = f.add_block(std::make_unique<PoseBlock>(kExtrinsicBlock, T_ID_prior_), cov);
  }
  if (p_.estimate_scale) {
    const double s = std::max(std::abs(sensor_.scale_error), p_.scale_sigma_min);
    scale_ = f.add_block(std::make_unique<VectorBlock>(kScaleBlock, Eigen::VectorXd::Zero(1)),
                         Eigen::MatrixXd::Constant(1, 1, s * s));
  }
}

Pose DvlUpdater::T_ID() const { return extrinsic_ ? extrinsic_->value : T_ID_prior_; }
double DvlUpdater::scale() const { return scale_ ? scale_->value(0) : 0.0; }

std::vector<Event> DvlUpdater::take_events() {
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

UpdateResult DvlUpdater::process(Filter& f, const DvlSample& m) {
  ++stats_.measurements;
  const TimeNs t = m.t_ns + time_offset_ns_;
  if (!m.valid) {
    ++pings_invalid_;
    if (!lost_ && last_valid_ns_ != std::numeric_limits<TimeNs>::min() &&
        t - last_valid_ns_ > static_cast<TimeNs>(p_.lost_after_s * 1e9)) {
      lost_ = true;
      events_.push_back(make_event(m.t_ns, EventKind::DvlLost, Sensor::Dvl, {ns_to_sec(t - last_valid_ns_)}));
    }
    return {};
  }
  if (lost_) {
    lost_ = false;
    events_.push_back(make_event(m.t_ns, EventKind::DvlRegained, Sensor::Dvl, {ns_to_sec(t - last_valid_ns_)}));
  }
  last_valid_ns_ = t;
  if (!f.initialized()) return {};
  State& st = f.state();
  Vec3 w_I;
  if (t < st.imu().t_ns || !f.propagate_to(t) || !f.angular_velocity_at(t, &w_I)) {
    ++skipped_late_;
    return {};
  }
  const ImuState& x = st.imu().value;
  const Pose T_ID = this->T_ID();
  const double k = scale();

  // The rows: the valid beams, or v_D's three axes for a velocity-only source.
  std::vector<Vec3> dirs;
  std::vector<double> meas;
  std::vector<int> beam_of;
  double sigma = sensor_.beam_sigma_m_s;
  if (m.has_beams) {
    for (int i = 0; i < 4; ++i)
      if (m.beams[static_cast<std::size_t>(i)].valid) {
        dirs.push_back(d_D_[static_cast<std::size_t>(i)]);
        meas.push_back(m.beams[static_cast<std::size_t>(i)].velocity_mps);
        beam_of.push_back(i);
      }
  } else {
    for (int a = 0; a < 3; ++a) {
      dirs.push_back(Vec3::Unit(a));
      meas.push_back(m.v_D_mps(a));
      beam_of.push_back(-1);
    }
    sigma = std::max(m.fom_mps, p_.twist_sigma_min_mps);
  }
  const int n = static_cast<int>(dirs.size());
  LinearSystem ls;
  ls.blocks = {&st.imu()};
  if (extrinsic_) ls.blocks.push_back(extrinsic_);
  if (scale_) ls.blocks.push_back(scale_);
  const int cols = ls.cols();
  ls.H = Eigen::MatrixXd::Zero(n, cols);
  ls.r = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    BeamJacobians J;
    const double pred = predicted_beam(x, w_I, T_ID, k, dirs[static_cast<std::size_t>(i)], &J);
    ls.r(i) = meas[static_cast<std::size_t>(i)] - pred;
    ls.H.block(i, 0, 1, 15) = J.imu;
    if (extrinsic_) ls.H.block(i, 15, 1, 6) = J.extrinsic;
    if (scale_) ls.H(i, extrinsic_ ? 21 : 15) = J.scale;
  }
  ls.noise_var = sigma * sigma;

  // Each beam alone against the gate; the refused ones are left out of the ping.
  const Eigen::MatrixXd S = ls.H * st.marginal_covariance(ls.blocks) * ls.H.transpose();
  const double gate1 = chi2_quantile(p_.chi2_p, 1);
  std::vector<int> keep;
  for (int i = 0; i < n; ++i) {
    const bool ok = ls.r(i) * ls.r(i) / (S(i, i) + ls.noise_var) < gate1;
    const int b = beam_of[static_cast<std::size_t>(i)];
    if (ok) {
      keep.push_back(i);
      if (b >= 0) gated_in_row_[static_cast<std::size_t>(b)] = 0;
      continue;
    }
    ++beams_gated_;
    if (b >= 0 && ++gated_in_row_[static_cast<std::size_t>(b)] == p_.beam_gated_events)
      events_.push_back(make_event(m.t_ns, EventKind::DvlBeamGated, Sensor::Dvl,
                                   {static_cast<double>(b), static_cast<double>(p_.beam_gated_events)}));
  }
  if (keep.empty()) {
    ++stats_.gated_out;
    return {};
  }
  if (static_cast<int>(keep.size()) < n) {
    LinearSystem kept;
    kept.blocks = ls.blocks;
    kept.noise_var = ls.noise_var;
    kept.H.resize(static_cast<int>(keep.size()), cols);
    kept.r.resize(static_cast<int>(keep.size()));
    for (std::size_t j = 0; j < keep.size(); ++j) {
      kept.H.row(static_cast<int>(j)) = ls.H.row(keep[j]);
      kept.r(static_cast<int>(j)) = ls.r(keep[j]);
    }
    ls = std::move(kept);
  }
  // The vertical-velocity error the kept rows imply, for the depth's scale (see the header); their
  // innovation covariance is the kept part of the one the beams were gated with.
  {
    Eigen::MatrixXd Sk(ls.rows(), ls.rows());
    for (std::size_t i = 0; i < keep.size(); ++i)
      for (std::size_t j = 0; j < keep.size(); ++j)
        Sk(static_cast<int>(i), static_cast<int>(j)) = S(keep[i], keep[j]) + (i == j ? ls.noise_var : 0.0);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(Sk);
    const Eigen::VectorXd h = ls.H.col(ImuBlock::kV + 2);
    const double a = h.dot(ldlt.solve(h));
    const double vz = x.v_IinW.z();
    if (a > 0.0 && std::isfinite(a)) {
      const double dv = h.dot(ldlt.solve(ls.r)) / a;
      vz_num_ += dv * vz * a;
      vz_den_ += vz * vz * a;
      ++vz_pings_;
    }
    const double s_hat = vertical_scale(), s_sigma = vertical_scale_sigma();
    if (p_.check_depth_scale && !scale_reported_ && std::abs(s_hat) > p_.vertical_check_sigma * s_sigma &&
        std::abs(s_hat) > p_.vertical_check_min) {
      scale_reported_ = true;
      events_.push_back(make_event(m.t_ns, EventKind::DepthScaleSuspect, Sensor::Depth,
                                   {s_hat, s_sigma, static_cast<double>(vz_pings_)}));
    }
  }
  const UpdateResult r = f.update(ls, chi2_quantile(p_.chi2_p, ls.rows()));
  if (r.applied) {
    ++stats_.updates;
    stats_.rows += ls.rows();
    beams_used_ += ls.rows();
  } else {
    ++stats_.gated_out;
  }
  return r;
}

}  // namespace viso::filter

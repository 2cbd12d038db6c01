#include "viso/vision/msckf_updater.h"

#include <algorithm>
#include <chrono>
#include <unordered_set>

#include "viso/core/errors.h"
#include "viso/core/timing.h"

namespace viso::vision {

using filter::CloneBlock;
using filter::LinearSystem;
using filter::StateBlock;

StereoRigModel stereo_rig_from(const RigCalibration& rig) {
  if (!rig.cam0 || !rig.cam1 || !rig.cam0->camera || !rig.cam1->camera)
    throw InputError("stereo rig: cam0 and cam1 camera sensor.yaml files are required");
  StereoRigModel m;
  const Pose T_IB = rig.imu0.T_BS.inverse();
  m.T_IC0 = T_IB * rig.cam0->T_BS;
  m.T_IC1 = T_IB * rig.cam1->T_BS;
  m.fu0 = rig.cam0->camera->fu;
  m.fu1 = rig.cam1->camera->fu;
  m.cam0 = *rig.cam0->camera;
  m.cam1 = *rig.cam1->camera;
  m.time_offset_s = ns_to_sec(rig.cam0->time_offset_ns - rig.imu0.time_offset_ns);
  return m;
}

MsckfUpdater::MsckfUpdater(const MsckfParams& params, const StereoRigModel& rig)
    : params_(params), rig_(rig), T_C0C1_(rig.T_IC0.inverse() * rig.T_IC1), chi2_(params.chi2_probability, 300) {}

void MsckfUpdater::attach(filter::Filter& f) {
  if (params_.calibrate_extrinsics) {
    Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();
    C.diagonal() << Vec3::Constant(params_.sigma_extrinsic_rot_rad * params_.sigma_extrinsic_rot_rad),
        Vec3::Constant(params_.sigma_extrinsic_pos_m * params_.sigma_extrinsic_pos_m);
    ext_[0] = f.add_block(std::make_unique<filter::PoseBlock>("T_IC0", rig_.T_IC0), C);
    if (!params_.stereo_rig_fixed) ext_[1] = f.add_block(std::make_unique<filter::PoseBlock>("T_IC1", rig_.T_IC1), C);
  }
  if (params_.calibrate_time_offset) {
    td_ =
        f.add_block(std::make_unique<filter::VectorBlock>("t_d_cam", Eigen::VectorXd::Constant(1, rig_.time_offset_s)),
                    Eigen::MatrixXd::Constant(1, 1, params_.sigma_time_offset_s * params_.sigma_time_offset_s));
  }
}

Pose MsckfUpdater::T_IC(int cam) const {
  if (ext_[cam]) return ext_[cam]->value;
  if (cam == 1 && ext_[0]) return ext_[0]->value * T_C0C1_;
  return cam == 0 ? rig_.T_IC0 : rig_.T_IC1;
}

double MsckfUpdater::time_offset_s() const { return td_ ? td_->value(0) : rig_.time_offset_s; }

bool MsckfUpdater::linearize(const filter::Filter& f, const std::vector<MsckfObservation>& obs, const Vec3& p_FinW,
                             bool use_fej, FeatureLinearization* out) const {
  out->blocks.clear();
  int rows = 0;
  for (const MsckfObservation& o : obs) {
    const CloneBlock* c = f.clone_at("cam", o.t_ns);
    if (!c) return false;
    out->blocks.push_back(c);
    rows += o.has_right ? 4 : 2;
  }
  const int nc = static_cast<int>(out->blocks.size());
  const int col_ext = 6 * nc;
  if (ext_[0]) out->blocks.push_back(ext_[0]);
  if (ext_[1]) out->blocks.push_back(ext_[1]);
  const int cols = col_ext + (ext_[0] ? 6 : 0) + (ext_[1] ? 6 : 0);
  out->H_x.setZero(rows, cols);
  out->H_f.setZero(rows, 3);
  out->r.setZero(rows);
  // Whitening of an observation's rows to the pixel noise over cam0's focal length (StereoRigModel).
  const auto whitening = [&](int cam, const Eigen::Vector2d& xy) -> Eigen::Matrix2d {
    const std::optional<CameraIntrinsics>& K = cam == 0 ? rig_.cam0 : rig_.cam1;
    if (!K) return Eigen::Matrix2d::Identity() * ((cam == 0 ? rig_.fu0 : rig_.fu1) / rig_.fu0);
    Eigen::Matrix2d J;
    K->distort_project(xy, &J);
    return J / rig_.fu0;
  };
  int row = 0;
  for (int i = 0; i < nc; ++i) {
    const MsckfObservation& o = obs[i];
    const CloneBlock* c = static_cast<const CloneBlock*>(out->blocks[i]);
    const Pose& T_lin = use_fej ? c->fej : c->value;
    const Vec3 p_I = c->value.R.transpose() * (p_FinW - c->value.p);
    const Vec3 p_I_lin = T_lin.R.transpose() * (p_FinW - T_lin.p);
    for (int cam = 0; cam < (o.has_right ? 2 : 1); ++cam) {
      const Pose T = T_IC(cam);
      const Vec3 p_C = T.R.transpose() * (p_I - T.p);
      const Vec3 p_C_lin = T.R.transpose() * (p_I_lin - T.p);
      if (p_C.z() < 1e-3 || p_C_lin.z() < 1e-3) return false;
      const Eigen::Vector2d& z = cam == 0 ? o.xy_left : o.xy_right;
      const Eigen::Matrix2d W = whitening(cam, z);
      out->r.segment<2>(row) = W * (z - p_C.head<2>() / p_C.z());
      const double iz = 1.0 / p_C_lin.z();
      Eigen::Matrix<double, 2, 3> d_z_d_pC;
      d_z_d_pC << iz, 0.0, -p_C_lin.x() * iz * iz, 0.0, iz, -p_C_lin.y() * iz * iz;
      d_z_d_pC = W * d_z_d_pC;
      const Eigen::Matrix<double, 2, 3> d_z_d_pI = d_z_d_pC * T.R.transpose();
      // p_I = R_WI^T (p_F - p_I): with R_WI = Exp(dtheta) R̂, d p_I / d dtheta = R̂^T [p_F - p_I]x.
      out->H_x.block<2, 3>(row, 6 * i) = d_z_d_pI * T_lin.R.transpose() * skew(p_FinW - T_lin.p);
      out->H_x.block<2, 3>(row, 6 * i + 3) = -d_z_d_pI * T_lin.R.transpose();
      out->H_f.block<2, 3>(row, 0) = d_z_d_pI * T_lin.R.transpose();
      if (ext_[cam]) {
        // p_C = R_IC^T (p_I - p_CinI), R_IC = Exp(dphi) R̂_IC.
        const int ce = col_ext + 6 * cam;
        out->H_x.block<2, 3>(row, ce) = d_z_d_pC * T.R.transpose() * skew(p_I_lin - T.p);
        out->H_x.block<2, 3>(row, ce + 3) = -d_z_d_pC * T.R.transpose();
      } else if (cam == 1 && ext_[0]) {
        // T_IC1 = T_IC0 T_C0C1: R_IC1 = Exp(dphi) R̂_IC1, p_C1inI = p̂_C1inI + dp - [R̂_IC0 p_C1inC0]x dphi,
        // so the rotation column pivots about cam0's centre.
        out->H_x.block<2, 3>(row, col_ext) = d_z_d_pC * T.R.transpose() * skew(p_I_lin - ext_[0]->value.p);
        out->H_x.block<2, 3>(row, col_ext + 3) = -d_z_d_pC * T.R.transpose();
      }
      row += 2;
    }
  }
  return true;
}

void MsckfUpdater::use_features(filter::Filter& f, const std::vector<std::uint64_t>& ids, LinearSystem* stacked) {
  const std::vector<CloneBlock*> clones = f.clones("cam");
  // Global block list: all camera clones then the extrinsics.
  std::vector<const StateBlock*> blocks(clones.begin(), clones.end());
  if (ext_[0]) blocks.push_back(ext_[0]);
  if (ext_[1]) blocks.push_back(ext_[1]);
  const double sigma = params_.sigma_px / rig_.fu0;
  // The accepted features' rows are accumulated into the normal equations over their own
  // blocks (no stacked rows x all-columns matrix, no tall QR; the information H^T H / sigma^2
  // is all the EKF update uses) and compressed by a pivoted Cholesky to at most one row per
  // column. Forming A = H^T H costs about 1e-16 * |A| of information; the factorisation stops
  // above that level (NormalAccumulator::compressed), so the kept rows are exact to rounding.
  filter::NormalAccumulator acc(blocks, sigma * sigma);
  const bool use_fej = f.params().use_fej;
  for (std::uint64_t id : ids) {
    auto it = tracks_.find(id);
    if (it == tracks_.end()) continue;
    std::vector<MsckfObservation>& obs = it->second;
    // Keep only observations whose clone is still in the window.
    obs.erase(
        std::remove_if(obs.begin(), obs.end(), [&](const MsckfObservation& o) { return !clone_index_.count(o.t_ns); }),
        obs.end());
    if (static_cast<int>(obs.size()) < params_.min_track_length) continue;
    ++stats_.measurements;
    std::vector<BearingView> views;
    views.reserve(2 * obs.size());
    const Pose T_IC0 = T_IC(0), T_IC1 = T_IC(1);
    for (const MsckfObservation& o : obs) {
      const Pose& T_WI = clone_index_.at(o.t_ns)->value;
      views.push_back({T_WI * T_IC0, o.xy_left});
      if (o.has_right) views.push_back({T_WI * T_IC1, o.xy_right});
    }
    Vec3 p_FinW;
    FeatureLinearization lin;
    bool no_parallax = false;
    if (!triangulate(views, params_.triangulation, &p_FinW, &no_parallax)) {
      ++(no_parallax ? stats_.no_parallax : stats_.failed);
      continue;
    }
    if (!linearize(f, obs, p_FinW, use_fej, &lin)) {
      ++stats_.failed;
      continue;
    }
    if (!filter::project_left_nullspace(lin.H_x, lin.H_f, lin.r)) {
      ++stats_.failed;
      continue;
    }
    LinearSystem one;
    one.blocks = lin.blocks;
    one.H = std::move(lin.H_x);
    one.r = std::move(lin.r);
    one.noise_var = sigma * sigma;
    // Chi-square gate. S = H P H^T + sigma^2 I >= sigma^2 I, so r^T S^-1 r <= |r|^2 / sigma^2: a
    // residual inside the gate at pixel noise alone passes without forming S (the same decision
    // as the full test, which costs rows x n^2 for the n columns of the feature's blocks).
    const double limit = params_.chi2_multiplier * chi2_(one.rows());
    if (!(one.r.squaredNorm() / one.noise_var < limit)) {
      ++gate_full_tests_;
      if (!(f.state().mahalanobis2(one) < limit)) {
        ++stats_.gated_out;
        continue;
      }
    }
    acc.add(one.blocks, one.H, one.r);
    last_p_FinW_.push_back(p_FinW);
  }
  *stacked = acc.compressed();
  stats_.rows += acc.rows_added();
}

filter::UpdateResult MsckfUpdater::process(filter::Filter& f, const FrameTracks& frame) {
  const auto t_start = std::chrono::steady_clock::now();
  const double cpu0_ms = thread_cpu_ms();
  filter::UpdateResult result;
  last_p_FinW_.clear();
  // Clone key: the camera stamp; when t_d is not estimated, the fixed offset shifts it.
  const TimeNs key = td_ ? frame.t_ns : frame.t_ns + static_cast<TimeNs>(std::llround(rig_.time_offset_s * 1e9));
  if (!f.augment_clone(key, "cam", td_)) {
    ++stats_.failed;
    return result;
  }
  std::unordered_set<std::uint64_t> seen;
  for (const FeatureObservation& o : frame.observations) {
    if (!o.xy_left.allFinite() || (o.has_right && !o.xy_right.allFinite())) continue;
    tracks_[o.id].push_back({key, o.xy_left, o.has_right, o.xy_right});
    seen.insert(o.id);
  }
  // Features to use: those that ended (lost, or silently not seen this frame), and when the
  // window is full, those observed in the oldest clone (before it is marginalised).
  std::vector<std::uint64_t> use;
  for (std::uint64_t id : frame.lost_ids)
    if (tracks_.count(id) && !seen.count(id)) use.push_back(id);
  for (const auto& kv : tracks_)
    if (!seen.count(kv.first) && std::find(use.begin(), use.end(), kv.first) == use.end()) use.push_back(kv.first);
  const std::vector<CloneBlock*> clones = f.clones("cam");
  clone_index_.clear();
  for (CloneBlock* c : clones) clone_index_[c->t_sensor_ns] = c;
  const bool full = static_cast<int>(clones.size()) > params_.max_clones;
  if (full) {
    const TimeNs t_old = clones.front()->t_sensor_ns;
    for (const auto& kv : tracks_)
      if (!kv.second.empty() && kv.second.front().t_ns == t_old && seen.count(kv.first)) use.push_back(kv.first);
  }
  // Longest tracks first, at most max_features_per_update; the rest wait (or are dropped when lost).
  std::sort(use.begin(), use.end(),
            [&](std::uint64_t a, std::uint64_t b) { return tracks_[a].size() > tracks_[b].size(); });
  std::vector<std::uint64_t> chosen(use.begin(),
                                    use.begin() + std::min<std::size_t>(use.size(), params_.max_features_per_update));
  LinearSystem ls;
  use_features(f, chosen, &ls);
  for (std::uint64_t id : use) {
    // Used features, and lost ones beyond the budget, end here; a feature still tracked starts
    // a new track with its next observation (its measurements are never used twice).
    tracks_.erase(id);
  }
  if (ls.rows() > 0) {
    result = f.update(ls);
    if (result.applied) ++stats_.updates;
  }
  if (full) {
    const TimeNs t_old = clones.front()->t_sensor_ns;
    f.marginalize(clones.front());
    for (auto it = tracks_.begin(); it != tracks_.end();) {
      auto& obs = it->second;
      obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const MsckfObservation& o) { return o.t_ns == t_old; }),
                obs.end());
      it = obs.empty() ? tracks_.erase(it) : std::next(it);
    }
  }
  last_update_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
  last_update_cpu_ms_ = thread_cpu_ms() - cpu0_ms;
  return result;
}

}  // namespace viso::vision

#include "viso/sonar/sonar_measurement.h"

#include <Eigen/Cholesky>

#include "viso/filter/chi2.h"
#include "viso/sonar/sonar_residual.h"

namespace viso::sonar {

filter::LinearSystem build_sonar_system(const filter::State& state, const filter::PoseBlock& clone_i,
                                        const std::vector<SurfaceFeature>& f_i,
                                        const std::vector<SonarPairObservation>& pairs,
                                        const filter::PoseBlock* ext, const Pose& T_ISo_fixed,
                                        const SonarSystemOptions& opt, SonarSystemStats* stats) {
  SonarSystemStats st;
  filter::LinearSystem ls;
  // Column layout: one 6-block per keyframe clone, then the current clone, then the extrinsic.
  for (const auto& pr : pairs) ls.blocks.push_back(pr.clone_k);
  ls.blocks.push_back(&clone_i);
  if (ext) ls.blocks.push_back(ext);
  const int n_cols = 6 * static_cast<int>(ls.blocks.size());
  const int col_i = 6 * static_cast<int>(pairs.size());
  const int col_e = col_i + 6;
  const Eigen::MatrixXd P = state.marginal_covariance(ls.blocks);
  const Pose T_ISo = ext ? ext->value : T_ISo_fixed;
  const Pose& T_WIi = clone_i.value;
  const Pose T_ISo_lin = ext && opt.use_fej ? ext->fej : T_ISo;
  const Pose& T_WIi_lin = opt.use_fej ? clone_i.fej : clone_i.value;
  const int dim = opt.point_to_plane ? 1 : 3;
  const double gate = opt.chi2_probability > 0 ? filter::chi2_quantile(opt.chi2_probability, dim) : 0.0;
  const double floor2 = opt.min_sigma_m * opt.min_sigma_m;

  std::size_t total = 0;
  for (const auto& pr : pairs) total += pr.corrs.size();
  ls.H.setZero(static_cast<Eigen::Index>(total) * dim, n_cols);
  ls.r.setZero(static_cast<Eigen::Index>(total) * dim);
  ls.noise_var = 1.0;  // whitened
  int row = 0;
  Eigen::MatrixXd Hc(dim, n_cols);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const Pose& T_WIk = pairs[p].clone_k->value;
    const Pose& T_WIk_lin = opt.use_fej ? pairs[p].clone_k->fej : T_WIk;
    const int col_k = 6 * static_cast<int>(p);
    for (const Correspondence& c : pairs[p].corrs) {
      ++st.correspondences;
      const SurfaceFeature& fk = (*pairs[p].features_k)[c.key];
      const SurfaceFeature& fi = f_i[c.cur];
      Hc.setZero();
      Eigen::VectorXd r(dim);
      Eigen::MatrixXd R(dim, dim);
      if (opt.point_to_plane) {
        const PlaneResidual q = point_to_plane_residual(T_WIk_lin, T_WIi_lin, T_ISo_lin, fk, fi);
        Hc.block(0, col_k, 1, 6) = q.d_e_d_Tk;
        Hc.block(0, col_i, 1, 6) = q.d_e_d_Ti;
        if (ext) Hc.block(0, col_e, 1, 6) = q.d_e_d_TISo;
        r(0) = opt.use_fej ? -point_to_plane_residual(T_WIk, T_WIi, T_ISo, fk, fi).e : -q.e;
        R(0, 0) = q.var + floor2;
      } else {
        const PointResidual q = point_to_point_residual(T_WIk_lin, T_WIi_lin, T_ISo_lin, fk, fi);
        Hc.block(0, col_k, 3, 6) = q.d_E_d_Tk;
        Hc.block(0, col_i, 3, 6) = q.d_E_d_Ti;
        if (ext) Hc.block(0, col_e, 3, 6) = q.d_E_d_TISo;
        r = opt.use_fej ? Vec3(-point_to_point_residual(T_WIk, T_WIi, T_ISo, fk, fi).E) : Vec3(-q.E);
        R = q.cov + floor2 * Eigen::Matrix3d::Identity();
      }
      // Per-correspondence chi-square gate on S = H P H^T + R.
      const Eigen::MatrixXd S = Hc * P * Hc.transpose() + R;
      const Eigen::LLT<Eigen::MatrixXd> lltS(S);
      if (lltS.info() != Eigen::Success || (gate > 0 && r.dot(lltS.solve(r)) > gate)) {
        ++st.gated_out;
        continue;
      }
      // Whiten with R = L L^T: L^-1 r, L^-1 H have unit noise.
      const Eigen::LLT<Eigen::MatrixXd> lltR(R);
      if (lltR.info() != Eigen::Success) {
        ++st.gated_out;
        continue;
      }
      ls.H.middleRows(row, dim) = lltR.matrixL().solve(Hc);
      ls.r.segment(row, dim) = lltR.matrixL().solve(r);
      row += dim;
    }
  }
  ls.H.conservativeResize(row, n_cols);
  ls.r.conservativeResize(row);
  st.rows = row;
  if (stats) *stats = st;
  return ls;
}

}  // namespace viso::sonar

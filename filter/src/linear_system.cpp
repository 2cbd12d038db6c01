#include "viso/filter/linear_system.h"

#include <Eigen/QR>
#include <stdexcept>

namespace viso::filter {

int LinearSystem::cols() const {
  int c = 0;
  for (const StateBlock* b : blocks) c += b->size();
  return c;
}

void stack(LinearSystem& a, const LinearSystem& b) {
  if (a.rows() == 0) {
    a = b;
    return;
  }
  if (a.blocks != b.blocks) throw std::runtime_error("stack: linear systems over different blocks");
  if (a.R.size() != 0 || b.R.size() != 0 || a.noise_var != b.noise_var)
    throw std::runtime_error("stack: only isotropic systems with equal noise can be stacked");
  const int ra = a.rows(), rb = b.rows();
  a.H.conservativeResize(ra + rb, Eigen::NoChange);
  a.H.bottomRows(rb) = b.H;
  a.r.conservativeResize(ra + rb);
  a.r.tail(rb) = b.r;
}

void compress(LinearSystem& ls) {
  const int m = ls.rows(), n = static_cast<int>(ls.H.cols());
  if (m <= n) return;
  if (ls.R.size() != 0) throw std::runtime_error("compress: needs isotropic noise");
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(ls.H);
  ls.r.applyOnTheLeft(qr.householderQ().adjoint());
  ls.H = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  ls.r.conservativeResize(n);
}

bool project_left_nullspace(Eigen::MatrixXd& H_x, Eigen::MatrixXd& H_f, Eigen::VectorXd& r) {
  const int m = static_cast<int>(H_f.rows()), k = static_cast<int>(H_f.cols());
  if (m <= k) return false;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(H_f);
  const auto QT = qr.householderQ().adjoint();
  H_x.applyOnTheLeft(QT);
  r.applyOnTheLeft(QT);
  // Rows k.. of Q^T span the left nullspace of H_f.
  H_x = H_x.bottomRows(m - k).eval();
  r = r.tail(m - k).eval();
  H_f.resize(0, k);
  return true;
}

}  // namespace viso::filter

#pragma once
// Chi-square distribution: CDF through the regularised lower incomplete gamma function
// P(k/2, x/2) (series for x < a+1, continued fraction otherwise), and its quantile by
// safeguarded Newton / bisection. Used for gating (95% etc.) and for NEES bands.
#include <vector>

namespace viso::filter {

double chi2_cdf(double x, int dof);
// x such that chi2_cdf(x, dof) = p, p in (0, 1).
double chi2_quantile(double p, int dof);

// Table-backed chi2_quantile(p, dof) for dof 1..max_dof (gating in hot loops).
class Chi2Table {
 public:
  explicit Chi2Table(double p = 0.95, int max_dof = 500);
  double operator()(int dof) const;  // computes on the fly beyond max_dof
  double p() const { return p_; }

 private:
  double p_;
  std::vector<double> q_;
};

}  // namespace viso::filter

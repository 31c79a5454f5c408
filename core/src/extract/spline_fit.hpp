// Least-squares fit of a closed uniform B-spline to an ordered closed boundary, with
// curvature-adaptive initial parameters, foot-point re-parameterisation and a conservative push
// off occupied cells; optionally fused with a prior in information form (the tracker's).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

namespace pfs::extract_detail {

/// One boundary sample: a point on the crack between the free region and the cell outside it,
/// in cell units, with the outward unit normal and whether the outside cell is occupied.
struct FitSample {
  double x, y;
  double nx, ny;
  bool hard;
  double w = 1.0;  ///< weight (information) of the sample
};

/// An occupied-backed boundary edge between samples `sample` and `sample + 1` (at fraction
/// `frac` of the way): the curve must not pass beyond it. Violations push that sample inward.
struct HardCheck {
  double x, y;
  double nx, ny;
  int sample;
  double frac;
};

/// Uniform B-spline basis of degree p at local parameter u in [0, 1): w[j] weighs P_{k+j};
/// dw[j] = d w[j] / du. p <= 7.
void bspline_basis(int p, double u, double* w, double* dw);

class SplineFitter {
 public:
  void reserve(int control_points, int degree, int max_samples);

  /// Curvature-adaptive parameters: t in [0, n) grows along the samples from `anchor`; a share
  /// `curvature_share` of the range is spread by turning angle, the rest by arc length.
  void initial_parameters(const std::vector<FitSample>& samples, int anchor,
                          double curvature_share);

  /// Fits, `iterations` times: least squares (+ prior) -> foot points -> push; then, while a
  /// hard check is still violated, up to kVerifyRounds (spline_fit.cpp) push-and-solve rounds
  /// with the parameters kept. The prior is
  /// (Y, y) in information form, already weighted; pass nullptr for none. The result is in
  /// `control_points` (n x 2); `info_matrix()`/`info_vector()` hold the fused system of the
  /// last solve (the posterior in information form).
  void fit(const std::vector<FitSample>& samples, const std::vector<HardCheck>& checks,
           int iterations, const Eigen::MatrixXd* prior_Y,
           const Eigen::MatrixXd* prior_y, Eigen::MatrixXd& control_points);

  const Eigen::MatrixXd& info_matrix() const { return A_; }
  const Eigen::MatrixXd& info_vector() const { return rhs_; }
  const std::vector<double>& parameters() const { return t_; }

  /// Curve point and derivative at global parameter t in [0, n).
  void evaluate(const Eigen::MatrixXd& cps, double t, double& x, double& y, double* dx,
                double* dy) const {
    if (p_ == 2) {
      evaluate_quadratic(cps, t, x, y, dx, dy);
      return;
    }
    evaluate_general(cps, t, x, y, dx, dy);
  }

 private:
  // The default degree written out and inlined: the fit evaluates the curve at every sample
  // and every hard check in every round (tens of thousands of calls a frame), and the general
  // path's basis loop and modulo were a fifth of the extraction time. Same weights as
  // bspline_basis.
  void evaluate_quadratic(const Eigen::MatrixXd& cps, double t, double& x, double& y,
                          double* dx, double* dy) const {
    int k = static_cast<int>(t);
    if (t < 0) --k;
    const double u = t - k;
    while (k >= n_) k -= n_;
    while (k < 0) k += n_;
    const int k1 = k + 1 == n_ ? 0 : k + 1;
    const int k2 = k1 + 1 == n_ ? 0 : k1 + 1;
    const double w0 = 0.5 * (1 - u) * (1 - u), w1 = 0.5 * (-2 * u * u + 2 * u + 1),
                 w2 = 0.5 * u * u;
    const double* cx = cps.data();
    const double* cy = cps.data() + n_;
    x = w0 * cx[k] + w1 * cx[k1] + w2 * cx[k2];
    y = w0 * cy[k] + w1 * cy[k1] + w2 * cy[k2];
    if (dx) *dx = (u - 1) * cx[k] + (1 - 2 * u) * cx[k1] + u * cx[k2];
    if (dy) *dy = (u - 1) * cy[k] + (1 - 2 * u) * cy[k1] + u * cy[k2];
  }
  void evaluate_general(const Eigen::MatrixXd& cps, double t, double& x, double& y, double* dx,
                        double* dy) const;

  /// rhs_only: the parameters and weights are those of the previous solve (only the push
  /// offsets moved), so its factorisation is reused.
  void solve(const std::vector<FitSample>& samples, const Eigen::MatrixXd* prior_Y,
             const Eigen::MatrixXd* prior_y, Eigen::MatrixXd& cps, bool rhs_only);

  int n_ = 0, p_ = 2;
  std::vector<double> t_, offset_, cum_, push_;
  std::vector<double> band_;  // (p + 1) entries per control point: A(i, i + d)
  Eigen::MatrixXd A_, rhs_, reg_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace pfs::extract_detail

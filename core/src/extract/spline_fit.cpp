#include "spline_fit.hpp"

#include <algorithm>
#include <cmath>

namespace pfs::extract_detail {

// Extra inward push (cells) beyond the measured excess at a violated occupied-backed edge. Half a
// cell trades ~0.5 % IoU for keeping the occupied fraction under 0.2 % on the synthetic city
// (0.05 cell: IoU +0.005, occupied up to 0.27 %).
constexpr double kPushMarginCells = 0.5;
// Push-and-solve rounds after the last foot-point iteration while a hard check is still
// violated: the last plain solve is otherwise never checked. One round brings every test grid
// but one known-limit case under 0.2 % occupied for ~0.1 % IoU; more rounds (or a smaller
// margin) make the tracked curve jitter as much as the single-frame one (docs/extraction.md).
constexpr int kVerifyRounds = 1;
// Share of the measured excess a violated check adds to its sample's push offset (plus the
// margin) after a fit iteration. The fit moves the curve only part of the way towards a moved
// sample (its neighbours hold it), so over the iterations the offset grows anyway, and adding
// the whole excess every time overshoots. The verification round is the last solve, which must
// come out clean, so its push is larger than the excess. Measured (docs/extraction.md) against
// 1.0 / 1.0: 0.7 / 1.5 gave city mean IoU +0.43 %, Willow +0.43 %, and a lower worst occupied
// fraction (city 0.17 -> 0.15 %); 0.7 / 0.7 left the rotated known-limit case at 0.37 %.
constexpr double kPushGain = 0.7;
constexpr double kVerifyPushGain = 1.5;
// Half window (cells) over which a boundary tangent is measured for the turning-angle part of
// the parameterisation. It must hide cell staircases (>= 3) and, larger, also the small wiggles
// of a real boundary (laser fans, the pockets between parked cars) that cost control points
// without giving back much area: 3 -> 10 cells gave city mean IoU +0.25 %, Willow +0.33 %;
// 16 cells no more (docs/extraction.md).
constexpr double kTangentHalfWindowCells = 10.0;

void bspline_basis(int p, double u, double* w, double* dw) {
  if (p == 2) {  // the default, written out
    w[0] = 0.5 * (1 - u) * (1 - u);
    w[1] = 0.5 * (-2 * u * u + 2 * u + 1);
    w[2] = 0.5 * u * u;
    dw[0] = u - 1;
    dw[1] = 1 - 2 * u;
    dw[2] = u;
    return;
  }
  // Cardinal B-spline B_d(x) on [0, d+1] at x = u + m: b[d][m]. Weight of P_{k+j} is
  // B_p(u + p - j); its derivative is B_{p-1}(u + p - j) - B_{p-1}(u + p - j - 1).
  double b[8][9] = {};
  b[0][0] = 1.0;
  for (int d = 1; d <= p; ++d) {
    for (int m = 0; m <= d; ++m) {
      const double x = u + m;
      const double left = b[d - 1][m];
      const double right = m >= 1 ? b[d - 1][m - 1] : 0.0;
      b[d][m] = (x * left + (d + 1 - x) * right) / d;
    }
  }
  for (int j = 0; j <= p; ++j) {
    const int m = p - j;
    w[j] = b[p][m];
    const double a = m <= p - 1 ? b[p - 1][m] : 0.0;
    const double c = m >= 1 ? b[p - 1][m - 1] : 0.0;
    dw[j] = p >= 1 ? a - c : 0.0;
  }
}

void SplineFitter::reserve(int control_points, int degree, int max_samples) {
  n_ = control_points;
  p_ = degree;
  const auto m = static_cast<std::size_t>(max_samples);
  t_.reserve(m);
  offset_.reserve(m);
  cum_.reserve(m + 1);
  push_.reserve(m);
  band_.assign(static_cast<std::size_t>(n_) * static_cast<std::size_t>(degree + 1), 0.0);
  A_.setZero(n_, n_);
  rhs_.setZero(n_, 2);
  // Cyclic second differences: keeps spans without samples well defined and damps wiggles.
  reg_.setZero(n_, n_);
  for (int j = 0; j < n_; ++j) {
    const int idx[3] = {(j + n_ - 1) % n_, j, (j + 1) % n_};
    const double c[3] = {1.0, -2.0, 1.0};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) reg_(idx[a], idx[b]) += c[a] * c[b];
  }
  // Size the factorisation by factorising once (assigning a sized-but-empty LLT would copy its
  // uninitialised status field).
  A_.setIdentity(n_, n_);
  llt_.compute(A_);
  A_.setZero();
}

void SplineFitter::initial_parameters(const std::vector<FitSample>& s, int anchor,
                                      double curvature_share) {
  const int m = static_cast<int>(s.size());
  t_.resize(static_cast<std::size_t>(m));
  offset_.assign(static_cast<std::size_t>(m), 0.0);
  cum_.resize(static_cast<std::size_t>(m) + 1);
  // Tangent smoothed over +-k samples (kTangentHalfWindowCells) so crack staircases and small
  // wiggles do not count as turns.
  double mean_step = 0.0;
  for (int i = 0; i < m; ++i) {
    const FitSample& a = s[static_cast<std::size_t>(i)];
    const FitSample& b = s[static_cast<std::size_t>((i + 1) % m)];
    mean_step += std::hypot(b.x - a.x, b.y - a.y);
  }
  const double length = mean_step;
  mean_step /= std::max(1, m);
  const int k = std::max(
      1, static_cast<int>(std::lround(kTangentHalfWindowCells / std::max(mean_step, 1e-9))));
  auto tangent_angle = [&](int i) {
    const FitSample& a = s[static_cast<std::size_t>(((i - k) % m + m) % m)];
    const FitSample& b = s[static_cast<std::size_t>((i + k) % m)];
    return std::atan2(b.y - a.y, b.x - a.x);
  };
  double turn_total = 0.0;
  double prev = tangent_angle(anchor);
  // cum_ holds arc length in the first pass, then the turning in the second via offset_ (reused
  // as scratch; reset below).
  for (int q = 0; q < m; ++q) {
    const int i = (anchor + q) % m;
    const int i1 = (i + 1) % m;
    const double cur = tangent_angle(i1);
    double d = cur - prev;
    while (d > M_PI) d -= 2 * M_PI;
    while (d < -M_PI) d += 2 * M_PI;
    prev = cur;
    offset_[static_cast<std::size_t>(q)] = std::abs(d);
    turn_total += std::abs(d);
  }
  const double share = turn_total > 1e-9 ? curvature_share : 0.0;
  double acc = 0.0;
  for (int q = 0; q < m; ++q) {
    const int i = (anchor + q) % m;
    cum_[static_cast<std::size_t>(q)] = acc;
    const FitSample& a = s[static_cast<std::size_t>(i)];
    const FitSample& b = s[static_cast<std::size_t>((i + 1) % m)];
    const double ds = std::hypot(b.x - a.x, b.y - a.y);
    // The turn between sample q and q+1 is split evenly around the step.
    acc += (1.0 - share) * ds / std::max(length, 1e-9) +
           (share > 0 ? share * offset_[static_cast<std::size_t>(q)] / turn_total : 0.0);
  }
  const double total = std::max(acc, 1e-12);
  for (int q = 0; q < m; ++q) {
    const int i = (anchor + q) % m;
    t_[static_cast<std::size_t>(i)] = n_ * cum_[static_cast<std::size_t>(q)] / total;
  }
  std::fill(offset_.begin(), offset_.end(), 0.0);
}

void SplineFitter::evaluate_general(const Eigen::MatrixXd& cps, double t, double& x, double& y,
                                    double* dx, double* dy) const {
  int k = static_cast<int>(t);
  if (t < 0) --k;
  const double u = t - k;
  k %= n_;
  if (k < 0) k += n_;
  double w[8], dw[8];
  bspline_basis(p_, u, w, dw);
  const double* cx = cps.data();
  const double* cy = cps.data() + n_;
  x = y = 0.0;
  double gx = 0.0, gy = 0.0;
  int idx = k;
  for (int j = 0; j <= p_; ++j) {
    x += w[j] * cx[idx];
    y += w[j] * cy[idx];
    gx += dw[j] * cx[idx];
    gy += dw[j] * cy[idx];
    if (++idx == n_) idx = 0;
  }
  if (dx) *dx = gx;
  if (dy) *dy = gy;
}

void SplineFitter::solve(const std::vector<FitSample>& s, const Eigen::MatrixXd* prior_Y,
                         const Eigen::MatrixXd* prior_y, Eigen::MatrixXd& cps, bool rhs_only) {
  const int m = static_cast<int>(s.size());
  rhs_.setZero();
  if (!rhs_only) std::fill(band_.begin(), band_.end(), 0.0);
  const int bw = p_ + 1;
  double w[8], dw[8];
  double* rx = rhs_.data();
  double* ry = rhs_.data() + n_;
  for (int i = 0; i < m; ++i) {
    const double t = t_[static_cast<std::size_t>(i)];
    int k = static_cast<int>(t);
    const double u = t - k;
    if (k >= n_) k -= n_;
    bspline_basis(p_, u, w, dw);
    const FitSample& q = s[static_cast<std::size_t>(i)];
    const double o = offset_[static_cast<std::size_t>(i)];
    const double qx = q.x - o * q.nx, qy = q.y - o * q.ny;
    int ia = k;
    for (int a = 0; a <= p_; ++a) {
      const double wa = q.w * w[a];
      rx[ia] += wa * qx;
      ry[ia] += wa * qy;
      if (rhs_only) {
        if (++ia == n_) ia = 0;
        continue;
      }
      double* b = band_.data() + static_cast<std::ptrdiff_t>(ia) * bw;
      for (int d = 0; a + d <= p_; ++d) b[d] += wa * w[a + d];
      if (++ia == n_) ia = 0;
    }
  }
  if (rhs_only) {  // same parameters and weights: the factorised matrix still holds
    if (prior_y) rhs_ += *prior_y;
    cps = rhs_;
    llt_.solveInPlace(cps);
    return;
  }
  A_.setZero();
  for (int i = 0; i < n_; ++i) {
    const double* b = band_.data() + static_cast<std::ptrdiff_t>(i) * bw;
    A_(i, i) += b[0];
    for (int d = 1; d <= p_; ++d) {
      const int j = (i + d) % n_;
      A_(i, j) += b[d];
      A_(j, i) += b[d];
    }
  }
  const double lambda = 1e-3 * std::max(1, m) / n_;
  A_ += lambda * reg_;
  if (prior_Y) A_ += *prior_Y;
  if (prior_y) rhs_ += *prior_y;
  llt_.compute(A_);
  cps = rhs_;
  llt_.solveInPlace(cps);
}

void SplineFitter::fit(const std::vector<FitSample>& s, const std::vector<HardCheck>& checks,
                       int iterations, const Eigen::MatrixXd* prior_Y,
                       const Eigen::MatrixXd* prior_y, Eigen::MatrixXd& cps) {
  const int m = static_cast<int>(s.size());
  push_.assign(static_cast<std::size_t>(m), 0.0);
  for (int it = 0; it < iterations + kVerifyRounds; ++it) {
    // A verification round moves only the push offsets, i.e. the right-hand side.
    solve(s, prior_Y, prior_y, cps, it >= iterations);
    if (it + 1 == iterations + kVerifyRounds) break;
    // Foot points: one Gauss-Newton step per iteration on |C(t) - p|^2 (not in the
    // verification rounds, which only push).
    for (int i = 0; i < m && it + 1 < iterations; ++i) {
      const FitSample& q = s[static_cast<std::size_t>(i)];
      double& t = t_[static_cast<std::size_t>(i)];
      double x, y, dx, dy;
      evaluate(cps, t, x, y, &dx, &dy);
      const double g = dx * dx + dy * dy;
      if (g < 1e-12) continue;
      const double step = std::clamp(((x - q.x) * dx + (y - q.y) * dy) / g, -0.5, 0.5);
      t -= step;
      if (t < 0) t += n_;
      if (t >= n_) t -= n_;
    }
    // Conservative push: every occupied-backed edge the curve passes beyond pushes the
    // nearest sample inward by the excess (plus a small margin).
    std::fill(push_.begin(), push_.end(), 0.0);
    for (const HardCheck& c : checks) {
      const int i0 = c.sample, i1 = (c.sample + 1) % m;
      double t0 = t_[static_cast<std::size_t>(i0)], t1 = t_[static_cast<std::size_t>(i1)];
      if (t1 < t0 - 0.5 * n_) t1 += n_;
      if (t1 > t0 + 0.5 * n_) t1 -= n_;
      double t = t0 + c.frac * (t1 - t0);
      if (t < 0) t += n_;
      if (t >= n_) t -= n_;
      double x, y, dx, dy;
      evaluate(cps, t, x, y, &dx, &dy);
      const double g = dx * dx + dy * dy;
      if (g > 1e-12) {
        t -= std::clamp(((x - c.x) * dx + (y - c.y) * dy) / g, -0.5, 0.5);
        if (t < 0) t += n_;
        if (t >= n_) t -= n_;
        evaluate(cps, t, x, y, nullptr, nullptr);
      }
      const double e = (x - c.x) * c.nx + (y - c.y) * c.ny;  // > 0: beyond the crack
      if (e > 0.0) {
        const std::size_t near = static_cast<std::size_t>(c.frac < 0.5 ? i0 : i1);
        push_[near] = std::max(push_[near], e);
      }
    }
    bool violated = false;
    for (int i = 0; i < m; ++i) {
      if (push_[static_cast<std::size_t>(i)] > 0.0) {
        const double gain = it + 1 >= iterations ? kVerifyPushGain : kPushGain;
        offset_[static_cast<std::size_t>(i)] += gain * push_[static_cast<std::size_t>(i)] +
                                                kPushMarginCells;
        violated = true;
      }
    }
    if (!violated && it + 1 >= iterations) break;  // verified: the last solve stands
  }
}

}  // namespace pfs::extract_detail

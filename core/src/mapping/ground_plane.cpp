#include "pfs/mapping/ground_plane.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <span>

#include "mounting.hpp"

namespace pfs {

using mapping_detail::in_open_interval;
using mapping_detail::require;

void GroundPlaneOptions::validate() const {
  require(in_open_interval(max_pitch_deviation_rad, 0.0, 0.5), "max_pitch_deviation_rad",
          "must be in (0, 0.5)");
  require(in_open_interval(max_roll_deviation_rad, 0.0, 0.5), "max_roll_deviation_rad",
          "must be in (0, 0.5)");
  require(in_open_interval(max_height_deviation_m, 0.0, 5.0), "max_height_deviation_m",
          "must be in (0, 5)");
  require(std::isfinite(min_depth_m) && min_depth_m > 0.0, "min_depth_m", "must be > 0");
  require(std::isfinite(max_depth_m) && max_depth_m > min_depth_m, "max_depth_m",
          "must be > min_depth_m");
  require(in_open_interval(inlier_tolerance_px, 0.0, 100.0), "inlier_tolerance_px",
          "must be in (0, 100)");
  require(pixel_step >= 1 && pixel_step <= 64, "pixel_step", "must be in [1, 64]");
  require(min_inliers >= 3, "min_inliers", "must be >= 3");
  require(std::isfinite(smoothing_weight) && smoothing_weight > 0.0 && smoothing_weight <= 1.0,
          "smoothing_weight", "must be in (0, 1]");
}

namespace {

/// Road pixels are collected within twice the bounds around the mounting's plane, so a pose
/// just beyond the bounds is measured, and rejected as implausible, instead of half-seen.
constexpr double kBandOverBounds = 2.0;

/// SampleLimits bounds an image's width and height by this (max_image_width / height).
constexpr std::size_t kMaxImageSide = 16384;

/// Road pixels are sought within this far left and right of the camera: the lane and its
/// neighbour. Farther out, kerbs, pavements and the bottoms of parked cars (0.1-0.3 m above the
/// road) tilted the fit's roll by almost a degree on the real KITTI pair.
constexpr double kRoadHalfWidthM = 3.0;

/// Room fit() keeps behind the collected points for the rows' medians.
std::size_t row_room(int step) { return kMaxImageSide / static_cast<std::size_t>(step) + 1; }

/// The plane d = A x + B y + C a camera of this pose sees (x = u - cx, y = v - cy).
struct DisparityPlane {
  double a = 0.0, b = 0.0, c = 0.0;
  double at(double x, double y) const { return a * x + b * y + c; }
};

DisparityPlane plane_of(const GroundPlane& g, const DisparityImage& im) {
  // Up in the camera's body frame: the third row of Ry(pitch) Rx(roll).
  const double n0 = -std::sin(g.pitch_rad);
  const double n1 = std::cos(g.pitch_rad) * std::sin(g.roll_rad);
  const double n2 = std::cos(g.pitch_rad) * std::cos(g.roll_rad);
  const double k = im.baseline_m / g.height_m;
  return {k * n1, k * n2 * im.fx_px / im.fy_px, -k * n0 * im.fx_px};
}

std::optional<GroundPlane> pose_of(const DisparityPlane& p, const DisparityImage& im) {
  const Eigen::Vector3d m(-p.c / im.fx_px, p.a, p.b * im.fy_px / im.fx_px);  // n * b / h
  const double norm = m.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return std::nullopt;
  const Eigen::Vector3d n = m / norm;
  GroundPlane g;
  g.height_m = im.baseline_m / norm;
  g.pitch_rad = std::asin(std::clamp(-n[0], -1.0, 1.0));
  g.roll_rad = std::atan2(n[1], n[2]);
  return g;
}

}  // namespace

GroundPlaneEstimator::GroundPlaneEstimator(const GroundPlaneOptions& options,
                                           std::size_t max_pixels)
    : options_(options) {
  options_.validate();
  const auto step = static_cast<std::size_t>(options_.pixel_step);
  // Every step-th pixel of every step-th row, rounding up in both directions.
  // ... and behind them, room for one median per row (fit() appends them, then drops them).
  points_.reserve(max_pixels / (step * step) + 2 * (max_pixels / step) / step + 64 +
                  row_room(options_.pixel_step));
}

std::optional<GroundPlane> GroundPlaneEstimator::fit(const DisparityImage& im) {
  const int w = static_cast<int>(im.width), h = static_cast<int>(im.height);
  GroundPlane prior;
  prior.pitch_rad = im.mounting.pitch_rad;
  prior.roll_rad = im.mounting.roll_rad;
  prior.height_m = im.mounting.z_m;
  if (!(prior.height_m > 0.0) || !(im.fx_px > 0.0) || !(im.baseline_m > 0.0)) return std::nullopt;
  const DisparityPlane p0 = plane_of(prior, im);
  // The band the bounds allow around the predicted road disparity: a pitch change moves the
  // whole plane by about (b/h) fx dpitch, a roll change by (b/h) |x| droll, a height change
  // scales it by dh/h.
  const double k = im.baseline_m / prior.height_m;
  const double band_pitch =
      k * im.fx_px * std::sin(kBandOverBounds * options_.max_pitch_deviation_rad);
  const double band_roll = k * std::sin(kBandOverBounds * options_.max_roll_deviation_rad);
  const double band_height = kBandOverBounds * options_.max_height_deviation_m / prior.height_m;
  const double fb = im.fx_px * im.baseline_m;
  const double d_min = fb / options_.max_depth_m, d_max = fb / options_.min_depth_m;

  points_.clear();
  const int step = options_.pixel_step;
  for (int v = h - 1; v >= 0; v -= step) {
    const double y = v - im.cy_px;
    const std::uint16_t* row = im.data.data() + static_cast<std::ptrdiff_t>(v) * w;
    for (int u = 0; u < w; u += step) {
      const std::uint16_t raw = row[u];
      if (raw == im.invalid_value) continue;
      const double d = raw * im.disparity_scale;
      if (d < d_min || d > d_max) continue;
      const double x = u - im.cx_px;
      if (std::abs(x) * im.baseline_m > kRoadHalfWidthM * d) continue;  // lateral b |x| / d
      const double pred = p0.at(x, y);
      const double band = band_pitch + band_roll * std::abs(x) + band_height * std::abs(pred);
      if (std::abs(d - pred) > band) continue;
      // Never grow on the pipeline thread; the rows' medians go behind the points.
      if (points_.size() + row_room(step) >= points_.capacity()) break;
      points_.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(d)});
    }
  }

  // A robust start, v-disparity style: each row's median disparity among its collected points
  // (the road fills most of a row below the horizon; an obstacle's pixels a few columns), and a
  // line d = B y + C through the rows' medians.
  // Then least squares on the points within a band of the current plane, the band shrinking to
  // the inlier tolerance; the roll starts at the mounting's.
  const std::size_t collected = points_.size();
  for (std::size_t i = 0; i < collected;) {
    std::size_t j = i;
    while (j < collected && points_[j].y == points_[i].y) ++j;
    if (j - i >= 5) {
      // In place: the order of a row's points matters to nothing below.
      const auto first = points_.begin() + static_cast<std::ptrdiff_t>(i);
      const auto mid = first + static_cast<std::ptrdiff_t>((j - i) / 2);
      std::nth_element(first, mid, points_.begin() + static_cast<std::ptrdiff_t>(j),
                       [](const Point& a, const Point& b) { return a.d < b.d; });
      points_.push_back({0.0f, mid->y, mid->d});  // x unused: the line keeps the prior's roll
    }
    i = j;
  }
  const std::span<const Point> rows(points_.data() + collected, points_.size() - collected);
  DisparityPlane cur = p0;
  // Rows within the bounds' band of the prior's line, then of each fit's, the band halving
  // down to 1 px: rows above the road (trees, house fronts) never enter.
  const double row_tols[] = {std::max(band_pitch, 1.0), std::max(band_pitch / 2.0, 1.0),
                             std::max(band_pitch / 4.0, 1.0), 2.0, 1.0};
  for (const double row_tol : row_tols) {
    Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
    Eigen::Vector2d atb = Eigen::Vector2d::Zero();
    int n = 0;
    for (const Point& r : rows) {
      if (std::abs(r.d - (cur.b * r.y + cur.c)) > row_tol) continue;
      const Eigen::Vector2d a(r.y, 1.0);
      ata += a * a.transpose();
      atb += a * r.d;
      ++n;
    }
    if (n < 3) {
      points_.resize(collected);
      return std::nullopt;
    }
    const Eigen::Vector2d bc = ata.ldlt().solve(atb);
    if (!bc.allFinite()) {
      points_.resize(collected);
      return std::nullopt;
    }
    cur.b = bc[0];
    cur.c = bc[1];
  }
  points_.resize(collected);  // the medians are spent
  // Pitch and height from the road pixels with the roll held at the mounting's (what the
  // road's v-disparity profile measures), the band shrinking to the inlier tolerance; then the
  // roll from a full plane through the final road pixels. A lane's cross slope (camber, 1-2 %)
  // is a real roll of the road under the camera, but fitting all three at once pulled pitch and
  // height off on the real KITTI pair: 0.79 deg and 1.688 m, against 0.66 deg and 1.657 m with
  // the roll held (0.58 deg and 1.658 m measured from its v-disparity).
  double tol = 0.0;
  const double tols[] = {4.0, 2.0, 1.0, options_.inlier_tolerance_px};
  int inliers = 0;
  for (const double t : tols) {
    tol = t;
    Eigen::Matrix2d ata = Eigen::Matrix2d::Zero();
    Eigen::Vector2d atb = Eigen::Vector2d::Zero();
    int n = 0;
    for (const Point& pt : points_) {
      if (std::abs(pt.d - cur.at(pt.x, pt.y)) > tol) continue;
      const Eigen::Vector2d a(pt.y, 1.0);
      ata += a * a.transpose();
      atb += a * (pt.d - p0.a * pt.x);
      ++n;
    }
    if (n < options_.min_inliers) return std::nullopt;
    const Eigen::Vector2d bc = ata.ldlt().solve(atb);
    if (!bc.allFinite()) return std::nullopt;
    cur = {p0.a, bc[0], bc[1]};
    inliers = n;
  }
  double sum2 = 0.0;
  for (const Point& pt : points_) {
    const double r = pt.d - cur.at(pt.x, pt.y);
    if (std::abs(r) <= tol) sum2 += r * r;
  }
  // The roll: full planes from the roll-held one, the band shrinking again (a band as narrow
  // as the last would cut off the image's sides, where a roll shows most).
  DisparityPlane rolled = cur;
  bool rolled_ok = true;
  for (const double t : {2.0, 1.0, options_.inlier_tolerance_px}) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int n = 0;
    for (const Point& pt : points_) {
      if (std::abs(pt.d - rolled.at(pt.x, pt.y)) > t) continue;
      const Eigen::Vector3d a(pt.x, pt.y, 1.0);
      ata += a * a.transpose();
      atb += a * pt.d;
      ++n;
    }
    const Eigen::Vector3d sol = ata.ldlt().solve(atb);
    if (n < options_.min_inliers || !sol.allFinite()) {
      rolled_ok = false;
      break;
    }
    rolled = {sol[0], sol[1], sol[2]};
  }
  const Eigen::Vector3d full(rolled.a, rolled.b, rolled.c);
  if (!rolled_ok) return std::nullopt;
  std::optional<GroundPlane> g = pose_of(cur, im);
  const std::optional<GroundPlane> with_roll = pose_of({full[0], full[1], full[2]}, im);
  if (!g || !with_roll) return std::nullopt;
  g->roll_rad = with_roll->roll_rad;
  g->inliers = inliers;
  g->rms_px = std::sqrt(sum2 / inliers);
  return g;
}

MountingPose GroundPlaneEstimator::update(const DisparityImage& image,
                                          GroundPlaneOutcome* outcome) {
  MountingPose m = image.mounting;
  if (!options_.enabled) {
    if (outcome) *outcome = GroundPlaneOutcome::kTooFewPoints;
    return m;
  }
  const std::optional<GroundPlane> g = fit(image);
  GroundPlaneOutcome o = GroundPlaneOutcome::kAccepted;
  if (!g) {
    o = GroundPlaneOutcome::kTooFewPoints;
    ++too_few_;
  } else if (std::abs(g->pitch_rad - m.pitch_rad) > options_.max_pitch_deviation_rad ||
             std::abs(g->roll_rad - m.roll_rad) > options_.max_roll_deviation_rad ||
             std::abs(g->height_m - m.z_m) > options_.max_height_deviation_m) {
    o = GroundPlaneOutcome::kImplausible;
    ++rejected_;
  } else {
    ++accepted_;
    if (!smoothed_) {
      smoothed_ = g;
    } else {
      const double a = options_.smoothing_weight;
      smoothed_->pitch_rad += a * (g->pitch_rad - smoothed_->pitch_rad);
      smoothed_->roll_rad += a * (g->roll_rad - smoothed_->roll_rad);
      smoothed_->height_m += a * (g->height_m - smoothed_->height_m);
      smoothed_->inliers = g->inliers;
      smoothed_->rms_px = g->rms_px;
    }
  }
  if (outcome) *outcome = o;
  if (smoothed_) {
    m.pitch_rad = smoothed_->pitch_rad;
    m.roll_rad = smoothed_->roll_rad;
    m.z_m = smoothed_->height_m;
  }
  return m;
}

}  // namespace pfs

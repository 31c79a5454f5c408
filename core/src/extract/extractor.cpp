// The PFS extraction pipeline (docs/extraction.md explains every step and choice).
#include "pfs/extract/extractor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "bitgrid.hpp"
#include "hull.hpp"
#include "pfs/bspline.hpp"
#include "spline_fit.hpp"

namespace pfs {

using namespace extract_detail;

const char* ExtractionTiming::stage_name(int stage) {
  static const char* const kNames[kStageCount] = {
      "median",   "threshold", "erosion",    "components", "selection",
      "dilation", "tracing",   "primitives", "spline",     "attribution"};
  if (stage < 0 || stage >= kStageCount) return "unknown";
  return kNames[stage];
}

namespace {

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("ExtractorOptions: ") + what);
}

using Clock = std::chrono::steady_clock;
double us_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

// Directions of the crack tracer: E, N, W, S.
constexpr int kDx[4] = {1, 0, -1, 0};
constexpr int kDy[4] = {0, 1, 0, -1};

constexpr std::size_t kMaxCandidates = 24;  // holes considered for primitives
constexpr double kMergeGapM = 4.0;          // objects farther apart never share a primitive
// The primitive budget's costs are in metres, turned into cells per grid (Impl::prepare), so
// that the same world in finer cells gets the same objects folded, merged and split: they were
// 10, 10 and 150 cells, tuned at 0.16 m, and at 0.08 m folded buildings whose walls the curve
// then crossed (docs/extraction.md, "Grid resolution"). The split gain is 1.5 m^2 (59 cells at
// 0.16 m, the former 150 cells at Willow's 0.1 m): 3.84 m^2 cost Willow 0.2 %, and nothing else
// measured moves between 1 and 3.84 m^2. (The spline fit's tangent window and push margin stay
// in cells: spline_fit.cpp.)
constexpr double kFoldCostM = 1.6;        // estimated free width lost along an object's perimeter
constexpr double kKeyholeCostM = 1.6;     // same, for the detour into a keyhole
constexpr double kMinSplitGainM2 = 1.5;   // least gain for a second rectangle
// A split may take the slot of the object cheapest to fold when it gives back this many times
// that object's estimated fold cost. The estimate misses long keyholes (a post amid covered
// blocks, docs/extraction.md), so the factor is above 1. Before small objects were absorbed,
// posts were the cheapest to fold and 3 made one bad trade (city 20 / 12 / 0: -0.4 %); now the
// posts are absorbed, the candidates are cars and small sheds, and 2 is the best measured
// (scanned open ground +0.3 %, its worst grid +1.2 %, city 20 / 12 / 0 +0.4 %; 1.5 no better).
constexpr double kTradeGainFactor = 2.0;
constexpr int kMaxTrades = 2;  // split searches per frame when no slot is spare (~0.4 ms each)
// The merge loop's cost of leaving an absorbable object inside the curve, per cell of it: its
// cells are lost to the IoU, and its occupied cells spend the absorbing budget that another
// object would need to avoid a keyhole. 1 took that budget from trees in open ground for trees
// beside buildings (scanned open ground -0.1 %, worst grid -0.5 %); 4-8 keep the gain on the
// Willow rooms (+0.5 %) without that loss (docs/extraction.md, "Absorbing small objects").
constexpr double kAbsorbCostFactor = 8.0;
// An object whose best primitive gives away more than this many times its fold estimate is
// folded instead (a complex of overlapping buildings, whose courtyards its rectangle covers: the
// curve wraps it far more closely). Measured on buildings in open ground, 3 / 2.5 / 2 / 1.75 /
// 1.5: mean IoU 0.972 / 0.980 / 0.986 / 0.986 / 0.986; the city, varied and Willow sets never
// trigger it; on the scanned open ground 2 changes nothing, 1.75 and 1.5 fold ragged buildings
// whose walls the curve then crosses (highest occupied fraction 0.199 % and 0.28 %).
constexpr double kFoldInsteadFactor = 2.0;
// ... unless a split in its own frame fits it: it is folded only when the split still gives away
// more than this share of the estimate (an L, which two rectangles fit, gives away ~0.05 of it;
// the complexes of the open-ground grids 0.98-2.0, the cross of the pipeline test 2.5).
constexpr double kSplitStillBadShare = 0.5;

struct Group {
  bool alive = false, folded = false, circle_wins = false;
  double area = 0.0;       // cells of its holes
  double prim_area = 0.0;  // cells of its primitive
  double given = 0.0;      // relevant cells whose centre is in its primitive (counted exactly)
  bool split = false;      // covered by two rectangles ra, rb instead of one primitive
  bool split_tried = false;  // trade search: its split was already tried
  double split_gain = 0.0;  // relevant cells the split gives back
  Rect ra{}, rb{};
  Circle ca{}, cb{};                 // a part's circle, used when it gives away less
  bool a_circle = false, b_circle = false;
  int split_axis = -1, split_bin = -1;  // the rectangle-only split found (axis of rc, last bin)
  double perimeter = 0.0;  // of its hull, cells
  int x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  std::size_t hull_n = 0;
  Rect rc{};
  Circle ci{};
};

// Relevant cells of row y whose centre x + 0.5 lies in [xa, xb] (cell units).
long long count_row(const BitGrid& b, int y, double xa, double xb) {
  const int lo = std::max(0, static_cast<int>(std::ceil(xa - 0.5)));
  const int hi = std::min(b.width - 1, static_cast<int>(std::floor(xb - 0.5)));
  if (hi < lo) return 0;
  const std::uint64_t* r = b.row(y);
  const int w0 = lo >> 6, w1 = hi >> 6;
  long long n = 0;
  for (int wi = w0; wi <= w1; ++wi) {
    std::uint64_t m = ~std::uint64_t{0};
    if (wi == w0) m &= ~std::uint64_t{0} << (lo & 63);
    if (wi == w1 && (hi & 63) != 63) m &= (std::uint64_t{1} << ((hi & 63) + 1)) - 1;
    n += __builtin_popcountll(r[wi] & m);
  }
  return n;
}

// Free cells a primitive gives away: relevant cells whose centre it contains (the metric's rule).
long long given_away(const BitGrid& b, const Circle& c) {
  const int ya = std::max(0, static_cast<int>(std::floor(c.cy - c.r - 0.5)));
  const int yb = std::min(b.height - 1, static_cast<int>(std::ceil(c.cy + c.r)));
  long long n = 0;
  for (int y = ya; y <= yb; ++y) {
    const double dy = y + 0.5 - c.cy;
    if (std::abs(dy) > c.r) continue;
    const double h = std::sqrt(c.r * c.r - dy * dy);
    n += count_row(b, y, c.cx - h, c.cx + h);
  }
  return n;
}

long long given_away(const BitGrid& b, const Rect& rc) {
  const double ux = std::cos(rc.yaw), uy = std::sin(rc.yaw);
  const double hl = 0.5 * rc.length, hw = 0.5 * rc.width;
  const double reach = hl * std::abs(uy) + hw * std::abs(ux);  // half extent in y
  const int ya = std::max(0, static_cast<int>(std::floor(rc.cy - reach - 0.5)));
  const int yb = std::min(b.height - 1, static_cast<int>(std::ceil(rc.cy + reach)));
  // |(x - cx)·a + d| <= h narrows [lo, hi] (a point is inside when both slabs hold).
  auto slab = [](double a, double d, double h, double cx, double& lo, double& hi) {
    if (std::abs(a) < 1e-12) {
      if (std::abs(d) > h) hi = lo - 1.0;
      return;
    }
    const double t1 = (-h - d) / a + cx, t2 = (h - d) / a + cx;
    lo = std::max(lo, std::min(t1, t2));
    hi = std::min(hi, std::max(t1, t2));
  };
  long long n = 0;
  for (int y = ya; y <= yb; ++y) {
    const double dy = y + 0.5 - rc.cy;
    double lo = -1e300, hi = 1e300;
    slab(ux, dy * uy, hl, rc.cx, lo, hi);
    slab(-uy, dy * ux, hw, rc.cx, lo, hi);
    if (hi >= lo) n += count_row(b, y, lo, hi);
  }
  return n;
}

// Classification by fill ratio: roundness = area / circle area, rectangularity = area /
// rectangle area; the higher one wins, which is also the primitive that gives away less space.
void evaluate_hull(Group& g, const P2* hull, std::vector<P2>& scratch) {
  g.rc = min_area_rect(hull, g.hull_n);
  scratch.assign(hull, hull + g.hull_n);  // within capacity; the circle reorders its input
  g.ci = min_enclosing_circle(scratch);
  const double circle_area = M_PI * g.ci.r * g.ci.r;
  g.circle_wins = circle_area < g.rc.area;
  g.prim_area = std::min(circle_area, g.rc.area);
  g.perimeter = 0.0;
  for (std::size_t i = 0; i < g.hull_n; ++i) {
    const P2& a = hull[i];
    const P2& b = hull[(i + 1) % g.hull_n];
    g.perimeter += std::hypot(b.x - a.x, b.y - a.y);
  }
}

struct HoleInfo {
  int seed_x, seed_y;
  long long area;
  int x_min, x_max, y_min, y_max;
  int kind;  // 0 folded (keyhole), 1 primitive, 2 absorbed
  bool connected;
  bool absorb_first;  // left without a primitive because absorbing it was cheaper than a merge
};

}  // namespace

void validate(const ExtractorOptions& o) {
  require(o.median_kernel == 1 || o.median_kernel == 3 || o.median_kernel == 5,
          "median_kernel must be 1, 3 or 5");
  require(std::isfinite(o.free_threshold) && o.free_threshold > 0.0 && o.free_threshold <= 1.0,
          "free_threshold must be in (0, 1]");
  require(std::isfinite(o.occupied_threshold) && o.occupied_threshold >= 0.0 &&
              o.occupied_threshold < o.free_threshold,
          "occupied_threshold must be in [0, free_threshold)");
  require(std::isfinite(o.vehicle_radius_m) && o.vehicle_radius_m > 0.0 &&
              o.vehicle_radius_m <= 20.0,
          "vehicle_radius_m must be in (0, 20]");
  require(o.degree >= 1 && o.degree <= 7, "degree must be in [1, 7]");
  require(o.control_points >= std::max(4, o.degree + 1) && o.control_points <= 2000,
          "control_points must be in [max(4, degree + 1), 2000]");
  require(o.max_primitives >= 0 && o.max_primitives <= 1000, "max_primitives must be in [0, 1000]");
  require(std::isfinite(o.selection_ray_length_m) && o.selection_ray_length_m > 0.0 &&
              o.selection_ray_length_m <= 1000.0,
          "selection_ray_length_m must be in (0, 1000]");
  require(std::isfinite(o.selection_ray_spread_rad) && o.selection_ray_spread_rad >= 0.0 &&
              o.selection_ray_spread_rad <= 2.0 * M_PI,
          "selection_ray_spread_rad must be in [0, 2 pi]");
  require(o.selection_ray_count >= 1 && o.selection_ray_count <= 1000,
          "selection_ray_count must be in [1, 1000]");
  require(std::isfinite(o.attribution_ray_length_m) && o.attribution_ray_length_m >= 0.0 &&
              o.attribution_ray_length_m <= 100.0,
          "attribution_ray_length_m must be in [0, 100]");
  require(std::isfinite(o.min_segment_area_m2) && o.min_segment_area_m2 >= 0.0,
          "min_segment_area_m2 must be >= 0");
  require(std::isfinite(o.spline_curvature_share) && o.spline_curvature_share >= 0.0 &&
              o.spline_curvature_share <= 1.0,
          "spline_curvature_share must be in [0, 1]");
  require(o.spline_fit_iterations >= 1 && o.spline_fit_iterations <= 50,
          "spline_fit_iterations must be in [1, 50]");
  require(o.max_fit_samples >= 2 * o.control_points && o.max_fit_samples <= 1000000,
          "max_fit_samples must be in [2 * control_points, 1e6]");
  require(std::isfinite(o.tracking_forgetting) && o.tracking_forgetting > 0.0 &&
              o.tracking_forgetting <= 1.0,
          "tracking_forgetting must be in (0, 1]");
  require(std::isfinite(o.max_absorbed_hole_area_m2) && o.max_absorbed_hole_area_m2 >= 0.0,
          "max_absorbed_hole_area_m2 must be >= 0");
  require(std::isfinite(o.absorbed_occupied_fraction) && o.absorbed_occupied_fraction >= 0.0 &&
              o.absorbed_occupied_fraction <= 1.0,
          "absorbed_occupied_fraction must be in [0, 1]");
}

Pose2 ctrv_motion(double speed_mps, double yaw_rate_radps, double dt_s) {
  const double dyaw = yaw_rate_radps * dt_s;
  if (std::abs(yaw_rate_radps) < 1e-9) return {speed_mps * dt_s, 0.0, 0.0};
  const double r = speed_mps / yaw_rate_radps;
  return {r * std::sin(dyaw), r * (1.0 - std::cos(dyaw)), Pose2::wrap_angle(dyaw)};
}

struct Extractor::Impl {
  ExtractorOptions opt;
  ExtractionResult result;

  // Sized per grid geometry.
  int width = 0, height = 0;
  double resolution_m = 0.0;
  // kFoldCostM, kKeyholeCostM and kMinSplitGainM2 in this grid's cells.
  double fold_cost_cells = 0.0, keyhole_cost_cells = 0.0, min_split_gain_cells = 0.0;
  Disc disc;
  BitGrid free_raw, free_f, eroded, segment, rejected, relevant, comp, outside, holes, work;
  MorphScratch morph;
  std::vector<Seed> stack;
  std::vector<int> labels;  // hole label + 1 per cell (only hole cells are meaningful)
  std::vector<HoleInfo> hole_info;
  std::vector<int> row_min, row_max;
  std::vector<int> part_min, part_max;  // split parts: row extents of part b (part a: row_min/max)
  std::vector<P2> hull_in, hull_out, hull_pool, merge_tmp;
  std::size_t hull_slot = 0;
  std::vector<int> cand, group_of;
  std::vector<int> absorb_order;  // folded holes small enough to absorb, smallest first
  std::vector<Group> groups;
  std::vector<double> cost;
  std::vector<double> bins;  // split search: per bin along an axis, extents of cell centres
  std::vector<P2> circle_scratch;
  void evaluate_group(Group& gr, std::size_t offset) {
    evaluate_hull(gr, hull_pool.data() + offset, circle_scratch);
  }
  struct Edge {
    std::int16_t x, y;
    std::uint8_t dir, hard;
  };
  std::vector<Edge> edges;
  std::vector<FitSample> samples;
  std::vector<HardCheck> checks;
  SplineFitter fitter;
  Eigen::MatrixXd cps_cell, track_x_m, tmp_x;
  bool have_track = false;
  double track_weight = 1.0;  // information of the track relative to one frame
  std::vector<P2> pred_poly;
  double track_resolution_m = 0.0;
  mutable cv::Mat relevant_mask;
  mutable bool mask_valid = false;
  int rel_x0 = 0, rel_x1 = -1, rel_y0 = 0, rel_y1 = -1;
  int seed_cx = -1, seed_cy = -1;  // the cell where the rays found the segment

  explicit Impl(const ExtractorOptions& o) : opt(o) { validate(o); }

  void prepare(const GridView& g);
  void reserve_fit();  // the buffers sized by the number of control points
  void run(const GridView& g, const Pose2& ego, const Pose2* frame_motion);
  bool select_segment(const GridView& g, const Pose2& ego);
  void find_holes(const GridView& g, std::vector<Primitive>& prims);
  void trace(const GridView& g, int sx, int sy);
  void build_samples();
  void fuse_prediction(int anchor, double res);
  void attribute(const GridView& g);
};

void Extractor::Impl::prepare(const GridView& g) {
  if (g.width == width && g.height == height && g.resolution_m == resolution_m) return;
  width = g.width;
  height = g.height;
  resolution_m = g.resolution_m;
  fold_cost_cells = kFoldCostM / resolution_m;
  keyhole_cost_cells = kKeyholeCostM / resolution_m;
  min_split_gain_cells = kMinSplitGainM2 / (resolution_m * resolution_m);
  disc.build(opt.vehicle_radius_m / resolution_m);
  for (BitGrid* b : {&free_raw, &free_f, &eroded, &segment, &rejected, &relevant, &comp, &outside,
                     &holes, &work}) {
    b->resize(width, height);
    b->clear();
  }
  morph.reserve(free_raw.words, height, disc.radius(), opt.median_kernel);
  stack.reserve(flood_stack_capacity(width, height));
  labels.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
  // A hole has at least one cell and is separated from others by relevant cells.
  hole_info.reserve(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) / 2 + 1);
  row_min.assign(static_cast<std::size_t>(height), 0);
  row_max.assign(static_cast<std::size_t>(height), 0);
  part_min.assign(static_cast<std::size_t>(height), 0);
  part_max.assign(static_cast<std::size_t>(height), 0);
  // Hull vertices of a lattice set are far fewer than its rows; a slot of 4 per row is ample.
  hull_slot = 4 * static_cast<std::size_t>(height) + 8;
  hull_in.reserve(2 * hull_slot + 8);
  hull_out.reserve(4 * hull_slot + 16);
  hull_pool.assign(kMaxCandidates * hull_slot, P2{0, 0});
  merge_tmp.assign(hull_slot, P2{0, 0});
  circle_scratch.reserve(hull_slot);
  cand.reserve(kMaxCandidates);
  absorb_order.reserve(hole_info.capacity());
  group_of.assign(kMaxCandidates, 0);
  groups.assign(kMaxCandidates, Group{});
  cost.assign(kMaxCandidates * kMaxCandidates, 0.0);
  // 2 axes x 3 arrays (per bin, prefix, suffix) x 4 extents, bins along a rectangle side, which
  // is at most the grid's diagonal.
  bins.assign(24 * (static_cast<std::size_t>(width + height) + 8), 0.0);
  samples.reserve(static_cast<std::size_t>(opt.max_fit_samples) + 8);
  // A closed crack boundary uses each grid edge at most once.
  const std::size_t all_edges = 2 * static_cast<std::size_t>(width + 1) * static_cast<std::size_t>(height + 1);
  edges.reserve(all_edges);
  checks.reserve(all_edges);
  reserve_fit();
  relevant_mask.create(height, width, CV_8U);
  result.map.primitives.reserve(static_cast<std::size_t>(opt.max_primitives));
  result.message.reserve(128);
  have_track = false;
}

void Extractor::Impl::reserve_fit() {
  const int n = opt.control_points;
  fitter.reserve(n, opt.degree, opt.max_fit_samples + 8);
  cps_cell.setZero(n, 2);
  track_x_m.setZero(n, 2);
  tmp_x.setZero(n, 2);
  pred_poly.reserve(static_cast<std::size_t>(n) * 8);
  result.map.control_points.reserve(static_cast<std::size_t>(n));
  result.map.attributes.reserve(static_cast<std::size_t>(n));
}

// Threshold (exact, on floats) into bits. The median of the filtered free probabilities,
// thresholded, equals the majority vote of the thresholded cells (a median commutes with any
// monotone step function), so the median runs on bits after this.
static void threshold_bits(const GridView& g, float thr, BitGrid& out) {
#if defined(__SSE2__)
  const __m128 t4 = _mm_set1_ps(thr);
#endif
  for (int y = 0; y < g.height; ++y) {
    const float* src = g.free_probability + static_cast<std::ptrdiff_t>(y) * g.stride;
    std::uint64_t* row = out.row(y);
    for (int wi = 0; wi < out.words; ++wi) {
      const int x0 = wi * 64;
      const int x1 = std::min(g.width, x0 + 64);
      std::uint64_t bits = 0;
      int x = x0;
#if defined(__SSE2__)
      // 4 comparisons per instruction; NaN compares false (not free).
      for (; x + 4 <= x1; x += 4) {
        const int m = _mm_movemask_ps(_mm_cmpge_ps(_mm_loadu_ps(src + x), t4));
        bits |= static_cast<std::uint64_t>(m) << (x - x0);
      }
#endif
      for (; x < x1; ++x) bits |= std::uint64_t{src[x] >= thr} << (x - x0);
      row[wi] = bits;
    }
  }
}

bool Extractor::Impl::select_segment(const GridView& g, const Pose2& ego) {
  const double res = g.resolution_m;
  const double ex = (ego.x_m - g.origin_m.x()) / res, ey = (ego.y_m - g.origin_m.y()) / res;
  const int nrays = opt.selection_ray_count;
  const float occ = static_cast<float>(opt.occupied_threshold);
  const long long min_area = static_cast<long long>(
      std::ceil(opt.min_segment_area_m2 / (res * res) - 1e-9));
  const double step = 0.5;
  const double len = opt.selection_ray_length_m / res;
  // Rays in order of their angle from the heading: straight ahead first.
  const int centre = (nrays - 1) / 2;
  for (int q = 0; q < nrays; ++q) {
    // centre, centre+1, centre-1, centre+2, ... (straight ahead first)
    const int i = centre + ((q % 2 == 1) ? (q + 1) / 2 : -(q / 2));
    if (i < 0 || i >= nrays) continue;
    const double off =
        nrays == 1 ? 0.0 : opt.selection_ray_spread_rad * (double(i) / (nrays - 1) - 0.5);
    const double a = ego.yaw_rad + off;
    const double dx = std::cos(a), dy = std::sin(a);
    for (double s = 0.0; s <= len; s += step) {
      const int cx = static_cast<int>(std::floor(ex + s * dx));
      const int cy = static_cast<int>(std::floor(ey + s * dy));
      if (!g.contains_cell(cx, cy)) break;
      if (g.at(cx, cy) <= occ) break;  // check 1: nothing occupied between the vehicle and it
      if (!eroded.get(cx, cy) || rejected.get(cx, cy)) continue;
      const FillStats st = flood_fill(eroded, cx, cy, true, segment, stack, [](int, int, int) {});
      if (st.area >= min_area) {  // check 2: large enough to hold the vehicle for a while
        seed_cx = cx;
        seed_cy = cy;
        rel_x0 = st.x_min;
        rel_x1 = st.x_max;
        rel_y0 = st.y_min;
        rel_y1 = st.y_max;
        return true;
      }
      for (int y = st.y_min; y <= st.y_max; ++y) {
        std::uint64_t* r = rejected.row(y);
        std::uint64_t* sg = segment.row(y);
        for (int wi = 0; wi < segment.words; ++wi) {
          r[wi] |= sg[wi];
          sg[wi] = 0;
        }
      }
    }
  }
  return false;
}

// Crack tracing of the outer boundary of `work` (8-connected inside, kept on the left: counter-
// clockwise in the grid frame), from the bottom edge of cell (sx, sy), into `edges`.
void Extractor::Impl::trace(const GridView& g, int sx, int sy) {
  const float occ = static_cast<float>(opt.occupied_threshold);
  auto in = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < width && y < height && work.get(x, y);
  };
  edges.clear();
  int vx = sx, vy = sy, d = 0;
  do {
    int ox, oy;  // the outside cell of the edge from (vx, vy) along d
    switch (d) {
      case 0: ox = vx; oy = vy - 1; break;
      case 1: ox = vx; oy = vy; break;
      case 2: ox = vx - 1; oy = vy; break;
      default: ox = vx - 1; oy = vy - 1; break;
    }
    // Cells beyond the grid edge are unobserved and must not be read as free: the edge is as
    // hard a limit for the curve as an occupied cell (pushed off like one, then clamped below).
    const bool hard = !g.contains_cell(ox, oy) || g.at(ox, oy) <= occ ||
                      (opt.keep_out_of_unknown && !free_f.get(ox, oy));
    if (edges.size() == edges.capacity()) break;  // cannot happen: capacity = all grid edges
    edges.push_back({static_cast<std::int16_t>(vx), static_cast<std::int16_t>(vy),
                     static_cast<std::uint8_t>(d), static_cast<std::uint8_t>(hard)});
    vx += kDx[d];
    vy += kDy[d];
    int alx, aly, arx, ary;
    switch (d) {
      case 0: alx = vx; aly = vy; arx = vx; ary = vy - 1; break;
      case 1: alx = vx - 1; aly = vy; arx = vx; ary = vy; break;
      case 2: alx = vx - 1; aly = vy - 1; arx = vx - 1; ary = vy; break;
      default: alx = vx; aly = vy - 1; arx = vx - 1; ary = vy - 1; break;
    }
    if (in(arx, ary)) {
      d = (d + 3) % 4;
    } else if (!in(alx, aly)) {
      d = (d + 1) % 4;
    }
  } while (!(vx == sx && vy == sy && d == 0));
}

// Fit samples (every stride-th edge) and hard checks (every occupied-backed edge).
void Extractor::Impl::build_samples() {
  const long long ne = static_cast<long long>(edges.size());
  const int stride = static_cast<int>(std::max(1LL, (ne + opt.max_fit_samples - 1) / opt.max_fit_samples));
  samples.clear();
  checks.clear();
  for (long long e = 0; e < ne; ++e) {
    const Edge& ed = edges[static_cast<std::size_t>(e)];
    const double mx = ed.x + 0.5 * kDx[ed.dir], my = ed.y + 0.5 * kDy[ed.dir];
    const int nd = (ed.dir + 3) % 4;  // right of the direction = outward
    if (e % stride == 0) {
      samples.push_back({mx, my, double(kDx[nd]), double(kDy[nd]), ed.hard != 0});
    }
    if (ed.hard) {
      checks.push_back({mx, my, double(kDx[nd]), double(kDy[nd]),
                        static_cast<int>(e / stride), double(e % stride) / stride});
    }
  }
  const int m = static_cast<int>(samples.size());
  for (HardCheck& c : checks) {
    if (c.sample >= m) c.sample = m - 1;
  }
}

void Extractor::Impl::find_holes(const GridView& g, std::vector<Primitive>& prims) {
  // Window: the relevant bounding box grown by one cell (clipped to the grid).
  const int x0 = std::max(0, rel_x0 - 1), x1 = std::min(width - 1, rel_x1 + 1);
  const int y0 = std::max(0, rel_y0 - 1), y1 = std::min(height - 1, rel_y1 + 1);
  const int w0 = x0 >> 6, w1 = x1 >> 6;
  auto window_mask = [&](int wi) {
    std::uint64_t m = ~std::uint64_t{0};
    if (wi == w0) m &= ~std::uint64_t{0} << (x0 & 63);
    if (wi == w1 && (x1 & 63) != 63) m &= (std::uint64_t{1} << ((x1 & 63) + 1)) - 1;
    return m;
  };
  comp.clear();
  outside.clear();
  holes.clear();
  work.clear();
  for (int y = y0; y <= y1; ++y) {
    const std::uint64_t* r = relevant.row(y);
    std::uint64_t* c = comp.row(y);
    std::uint64_t* o = outside.row(y);
    std::uint64_t* h = holes.row(y);
    std::uint64_t* wk = work.row(y);
    for (int wi = w0; wi <= w1; ++wi) {
      c[wi] = ~r[wi] & window_mask(wi);
      o[wi] = 0;
      h[wi] = 0;
      wk[wi] = r[wi];
    }
  }
  // Outside: the complement reachable (4-connected) from the window's border.
  auto seed_outside = [&](int x, int y) {
    if (comp.get(x, y) && !outside.get(x, y)) {
      flood_fill(comp, x, y, false, outside, stack, [](int, int, int) {});
    }
  };
  for (int x = x0; x <= x1; ++x) {
    seed_outside(x, y0);
    seed_outside(x, y1);
  }
  for (int y = y0; y <= y1; ++y) {
    seed_outside(x0, y);
    seed_outside(x1, y);
  }
  for (int y = y0; y <= y1; ++y) {
    const std::uint64_t* c = comp.row(y);
    const std::uint64_t* o = outside.row(y);
    std::uint64_t* h = holes.row(y);
    for (int wi = w0; wi <= w1; ++wi) h[wi] = c[wi] & ~o[wi];
  }
  // Enumerate holes (raster order of their first cell) with a label per cell.
  hole_info.clear();
  for (int y = y0; y <= y1; ++y) {
    for (int wi = w0; wi <= w1; ++wi) {
      std::uint64_t v;
      while ((v = holes.row(y)[wi] & comp.row(y)[wi]) != 0) {
        const int x = wi * 64 + __builtin_ctzll(v);
        const int label = static_cast<int>(hole_info.size()) + 1;
        // Visited cells go into `outside` for the moment (undone below) and leave `comp`.
        HoleInfo hi{x, y, 0, 0, 0, 0, 0, 0, false, false};
        (void)label;
        const FillStats st = flood_fill(holes, x, y, false, outside, stack,
                                        [&](int ry, int rx0, int rx1) {
                                          std::uint64_t* cr = comp.row(ry);
                                          for (int q = rx0; q <= rx1; ++q)
                                            cr[q >> 6] &= ~(std::uint64_t{1} << (q & 63));
                                        });
        hi.area = st.area;
        hi.x_min = st.x_min;
        hi.x_max = st.x_max;
        hi.y_min = st.y_min;
        hi.y_max = st.y_max;
        hole_info.push_back(hi);
      }
    }
  }
  // Clears the hole cells from `grid` in rows ya..yb, words of columns xa..xb: undoes a
  // temporary flood fill of holes into it (a fill never leaves the hole's bounding box).
  auto clear_holes = [&](BitGrid& grid, int ya, int yb, int xa, int xb) {
    for (int y = ya; y <= yb; ++y) {
      std::uint64_t* r = grid.row(y);
      const std::uint64_t* h = holes.row(y);
      for (int wi = xa >> 6; wi <= xb >> 6; ++wi) r[wi] &= ~h[wi];
    }
  };
  clear_holes(outside, y0, y1, x0, x1);  // the temporary marking of holes in `outside`
  const double res = g.resolution_m;
  long long relevant_cells = 0;  // counted before the merge loop when absorbing is on
  const long long absorb_cells =
      static_cast<long long>(std::floor(opt.max_absorbed_hole_area_m2 / (res * res) + 1e-9));
  // Which objects get primitives. Candidates are the largest holes; each starts as a group of its
  // own with the smaller of its bounding circle and rectangle. While there are more groups than
  // primitives, the cheaper of two moves is made: merge the two nearby groups whose joint
  // primitive gives away the least extra free space, or fold the group whose keyhole costs the
  // least (an estimate: kFoldCostM of free width along the hull's perimeter, for the curve's
  // detour). A group is never merged with one farther than kMergeGap away. Holes that are no
  // candidate are folded (or absorbed when tiny and allowed).
  const int kmax = opt.max_primitives;
  const int ncand = static_cast<int>(std::min<std::size_t>(hole_info.size(), kMaxCandidates));
  cand.clear();
  for (std::size_t i = 0; i < hole_info.size(); ++i) {
    if (static_cast<int>(cand.size()) < ncand) {
      cand.push_back(static_cast<int>(i));
      continue;
    }
    // keep the ncand largest (replace the smallest if larger)
    std::size_t smallest = 0;
    for (std::size_t c = 1; c < cand.size(); ++c)
      if (hole_info[static_cast<std::size_t>(cand[c])].area <
          hole_info[static_cast<std::size_t>(cand[smallest])].area)
        smallest = c;
    if (hole_info[i].area > hole_info[static_cast<std::size_t>(cand[smallest])].area)
      cand[smallest] = static_cast<int>(i);
  }
  // The corners of each row's cell extent [mn, mx] over rows ya..yb into hull_in: their convex
  // hull is the hull of the cells' corners, which a primitive must cover.
  auto row_extent_corners = [&](const std::vector<int>& mnv, const std::vector<int>& mxv, int ya,
                                int yb) {
    hull_in.clear();
    for (int y = ya; y <= yb; ++y) {
      const int mn = mnv[static_cast<std::size_t>(y)], mx = mxv[static_cast<std::size_t>(y)];
      if (mx < mn) continue;
      hull_in.push_back({double(mn), double(y)});
      hull_in.push_back({double(mn), double(y + 1)});
      hull_in.push_back({double(mx + 1), double(y)});
      hull_in.push_back({double(mx + 1), double(y + 1)});
    }
  };
  const std::size_t slot = hull_slot;
  for (std::size_t c = 0; c < cand.size(); ++c) {
    const HoleInfo& hi = hole_info[static_cast<std::size_t>(cand[c])];
    for (int y = hi.y_min; y <= hi.y_max; ++y) {
      row_min[static_cast<std::size_t>(y)] = width;
      row_max[static_cast<std::size_t>(y)] = -1;
    }
    // collect row extents (the fill goes into `comp`, free of hole cells; undone below)
    flood_fill(holes, hi.seed_x, hi.seed_y, false, comp, stack, [&](int ry, int rx0, int rx1) {
      int& mn = row_min[static_cast<std::size_t>(ry)];
      int& mx = row_max[static_cast<std::size_t>(ry)];
      mn = std::min(mn, rx0);
      mx = std::max(mx, rx1);
    });
    row_extent_corners(row_min, row_max, hi.y_min, hi.y_max);
    convex_hull(hull_in, hull_out);
    Group& gr = groups[c];
    gr.alive = true;
    gr.folded = false;
    gr.area = static_cast<double>(hi.area);
    gr.x_min = hi.x_min;
    gr.x_max = hi.x_max;
    gr.y_min = hi.y_min;
    gr.y_max = hi.y_max;
    gr.hull_n = std::min(hull_out.size(), slot);
    std::copy(hull_out.begin(), hull_out.begin() + static_cast<std::ptrdiff_t>(gr.hull_n),
              hull_pool.begin() + static_cast<std::ptrdiff_t>(c * slot));
    evaluate_group(gr, c * slot);
    group_of[c] = static_cast<int>(c);
  }
  clear_holes(comp, y0, y1, x0, x1);  // undo the fills into comp
  const double gap = kMergeGapM / res;
  auto near_enough = [&](const Group& a, const Group& b) {
    const double dx = std::max({0, a.x_min - b.x_max, b.x_min - a.x_max});
    const double dy = std::max({0, a.y_min - b.y_max, b.y_min - a.y_max});
    return dx <= gap && dy <= gap;
  };
  const std::size_t nc = cand.size();
  auto merge_cost = [&](std::size_t a, std::size_t b, Group* out) {
    hull_in.clear();
    for (std::size_t i = 0; i < groups[a].hull_n; ++i) hull_in.push_back(hull_pool[a * slot + i]);
    for (std::size_t i = 0; i < groups[b].hull_n; ++i) hull_in.push_back(hull_pool[b * slot + i]);
    convex_hull(hull_in, hull_out);
    Group m = groups[a];
    m.area = groups[a].area + groups[b].area;
    m.x_min = std::min(groups[a].x_min, groups[b].x_min);
    m.x_max = std::max(groups[a].x_max, groups[b].x_max);
    m.y_min = std::min(groups[a].y_min, groups[b].y_min);
    m.y_max = std::max(groups[a].y_max, groups[b].y_max);
    m.hull_n = std::min(hull_out.size(), slot);
    std::copy(hull_out.begin(), hull_out.begin() + static_cast<std::ptrdiff_t>(m.hull_n),
              merge_tmp.begin());
    evaluate_hull(m, merge_tmp.data(), circle_scratch);
    if (out) *out = m;
    return m.prim_area - groups[a].prim_area - groups[b].prim_area;
  };
  for (std::size_t a = 0; a < nc; ++a)
    for (std::size_t b = a + 1; b < nc; ++b)
      cost[a * kMaxCandidates + b] =
          near_enough(groups[a], groups[b]) ? merge_cost(a, b, nullptr) : 1e300;
  // An object small enough to be absorbed (below) costs kAbsorbCostFactor times its own cells
  // when it gets no primitive, not a keyhole: a tree or a cupboard next to a building or a wall
  // is left inside the curve rather than merged into that object's primitive when the merge
  // gives away much more, while the absorbing budget lasts (counted here by area, which bounds
  // the occupied cells the budget counts).
  long long absorb_left = 0;
  if (absorb_cells > 0 && opt.absorbed_occupied_fraction > 0.0) {
    for (int y = y0; y <= y1; ++y) {
      const std::uint64_t* r = relevant.row(y);
      for (int wi = w0; wi <= w1; ++wi) relevant_cells += __builtin_popcountll(r[wi]);
    }
    absorb_left = static_cast<long long>(
        std::floor(opt.absorbed_occupied_fraction * static_cast<double>(relevant_cells)));
  }
  auto fold_cost = [&](const Group& gr) {
    const double keyhole = fold_cost_cells * gr.perimeter;
    const long long a = static_cast<long long>(gr.area);
    return a <= absorb_cells && a <= absorb_left ? std::min(keyhole, kAbsorbCostFactor * gr.area)
                                                 : keyhole;
  };
  int alive = static_cast<int>(nc);
  while (alive > kmax) {
    double best_merge = 1e300;
    std::size_t ba = 0, bb = 0;
    for (std::size_t a = 0; a < nc; ++a) {
      if (!groups[a].alive) continue;
      for (std::size_t b = a + 1; b < nc; ++b) {
        if (!groups[b].alive) continue;
        const double c = cost[a * kMaxCandidates + b];
        if (c < best_merge) best_merge = c, ba = a, bb = b;
      }
    }
    double best_fold = 1e300;
    std::size_t bf = 0;
    for (std::size_t a = 0; a < nc; ++a) {
      if (!groups[a].alive) continue;
      const double c = fold_cost(groups[a]);
      if (c < best_fold) best_fold = c, bf = a;
    }
    if (best_merge < best_fold) {
      Group m;
      merge_cost(ba, bb, &m);
      groups[ba] = m;
      std::copy(merge_tmp.begin(), merge_tmp.begin() + static_cast<std::ptrdiff_t>(m.hull_n),
                hull_pool.begin() + static_cast<std::ptrdiff_t>(ba * slot));
      groups[bb].alive = false;
      for (std::size_t c = 0; c < nc; ++c)
        if (group_of[c] == static_cast<int>(bb)) group_of[c] = static_cast<int>(ba);
      for (std::size_t c = 0; c < nc; ++c) {
        if (c == ba || !groups[c].alive) continue;
        const std::size_t lo = std::min(c, ba), hi = std::max(c, ba);
        cost[lo * kMaxCandidates + hi] =
            near_enough(groups[lo], groups[hi]) ? merge_cost(lo, hi, nullptr) : 1e300;
      }
    } else {
      if (best_fold < fold_cost_cells * groups[bf].perimeter) {
        absorb_left -= static_cast<long long>(groups[bf].area);
        for (std::size_t c = 0; c < nc; ++c)
          if (group_of[c] == static_cast<int>(bf))
            hole_info[static_cast<std::size_t>(cand[c])].absorb_first = true;
      }
      groups[bf].alive = false;
      groups[bf].folded = true;
    }
    --alive;
  }
  // Refines the split try_split found: each part keeps the best of its rectangle in the frame
  // of the whole object, its own minimum-area rectangle (a wing of a building complex is rarely
  // aligned with the complex) and its smallest enclosing circle (a part may be round: a
  // roundabout's island, with the unseen wedge behind it as the other part), each of its cells'
  // corners so that it covers them, by relevant cells given away.
  auto refine_split = [&](std::size_t gi) {
    Group& gr = groups[gi];
    const Rect base = gr.rc;
    const double cs = std::cos(base.yaw), sn = std::sin(base.yaw);
    const int nb[2] = {static_cast<int>(std::ceil(base.length)) + 3,
                       static_cast<int>(std::ceil(base.width)) + 3};
    const double off[2] = {0.5 * base.length + 1.0, 0.5 * base.width + 1.0};
    const int best_ax = gr.split_axis, best_k = gr.split_bin;
    for (int y = gr.y_min; y <= gr.y_max; ++y) {
      row_min[static_cast<std::size_t>(y)] = part_min[static_cast<std::size_t>(y)] = width;
      row_max[static_cast<std::size_t>(y)] = part_max[static_cast<std::size_t>(y)] = -1;
    }
    for (std::size_t c = 0; c < nc; ++c) {
      if (group_of[c] != static_cast<int>(gi)) continue;
      const HoleInfo& hi = hole_info[static_cast<std::size_t>(cand[c])];
      flood_fill(holes, hi.seed_x, hi.seed_y, false, comp, stack, [&](int ry, int rx0, int rx1) {
        const double yc = ry + 0.5 - base.cy;
        const std::size_t yi = static_cast<std::size_t>(ry);
        // Whether cell x is in part a (its bin at most best_k), as try_split's bins have it.
        auto in_a = [&](int x) {
          const double xc = x + 0.5 - base.cx;
          const double a = best_ax == 0 ? xc * cs + yc * sn : -xc * sn + yc * cs;
          return std::clamp(static_cast<int>(std::floor(a + off[best_ax])), 0, nb[best_ax] - 1) <=
                 best_k;
        };
        auto add = [&](bool part_a, int xa, int xb) {
          int& mn = part_a ? row_min[yi] : part_min[yi];
          int& mx = part_a ? row_max[yi] : part_max[yi];
          mn = std::min(mn, xa);
          mx = std::max(mx, xb);
        };
        // The bin coordinate is linear in x along a row, so each part is one end of the run:
        // find where membership changes by bisection instead of testing every cell.
        const bool first = in_a(rx0), last = in_a(rx1);
        if (first == last) {
          add(first, rx0, rx1);
          return;
        }
        int lo = rx0, hi_x = rx1;  // in_a(lo) == first, in_a(hi_x) != first
        while (hi_x - lo > 1) {
          const int mid = lo + (hi_x - lo) / 2;
          (in_a(mid) == first ? lo : hi_x) = mid;
        }
        add(first, rx0, lo);
        add(last, hi_x, rx1);
      });
    }
    clear_holes(comp, gr.y_min, gr.y_max, gr.x_min, gr.x_max);  // undo the fills into comp
    double given_parts = 0.0;
    for (int part = 0; part < 2; ++part) {
      const std::vector<int>& mnv = part == 0 ? row_min : part_min;
      const std::vector<int>& mxv = part == 0 ? row_max : part_max;
      row_extent_corners(mnv, mxv, gr.y_min, gr.y_max);
      Rect& r = part == 0 ? gr.ra : gr.rb;
      double rect_given = static_cast<double>(given_away(relevant, r));
      double part_given = rect_given;
      if (hull_in.size() >= 4) {
        convex_hull(hull_in, hull_out);
        // The part's own minimum-area rectangle: a wing of a building complex is rarely
        // aligned with the rectangle of the whole complex.
        const Rect own = min_area_rect(hull_out);
        const double own_given = static_cast<double>(given_away(relevant, own));
        if (own_given < rect_given) r = own, rect_given = part_given = own_given;
        circle_scratch.assign(hull_out.begin(), hull_out.end());
        const Circle ci = min_enclosing_circle(circle_scratch);
        const double circle_given = static_cast<double>(given_away(relevant, ci));
        if (circle_given < rect_given) {
          part_given = circle_given;
          (part == 0 ? gr.ca : gr.cb) = ci;
          (part == 0 ? gr.a_circle : gr.b_circle) = true;
        }
      }
      given_parts += part_given;
    }
    gr.split_gain = gr.given - given_parts;
  };
  // Two rectangles for one object: an object that is not convex (a block with a row of parked
  // cars, a C-shaped room) is split by a line parallel to a side of its rectangle into two
  // parts, each covered by its own rectangle in the same frame (the cells' corners bound them,
  // so every cell of the object stays covered). The split position minimises the two areas;
  // the gain is counted exactly (relevant cells given away by one primitive minus by two).
  // Splits are made, largest gain first, while a primitive is spare; with none spare, a split
  // may take the slot of the object cheapest to fold only when it gives back kTradeGainFactor
  // times that object's fold estimate (below): with the plain estimate, folding to free a slot
  // lost more than the split gained on the city.
  auto try_split = [&](std::size_t gi, bool round_parts) {
    Group& gr = groups[gi];
    const Rect base = gr.rc;
    const double cs = std::cos(base.yaw), sn = std::sin(base.yaw);
    const double h = 0.5 * (std::abs(cs) + std::abs(sn));
    const std::size_t stride = static_cast<std::size_t>(width + height) + 8;
    const int nb[2] = {static_cast<int>(std::ceil(base.length)) + 3,
                       static_cast<int>(std::ceil(base.width)) + 3};
    double* bin[2] = {bins.data(), bins.data() + 12 * stride};  // [axis]: 4 x stride per array
    for (int ax = 0; ax < 2; ++ax) {
      for (int k = 0; k < nb[ax]; ++k) {
        double* e = bin[ax] + 4 * k;
        e[0] = 1e300, e[1] = -1e300, e[2] = 1e300, e[3] = -1e300;  // along min/max, across
      }
    }
    const double off[2] = {0.5 * base.length + 1.0, 0.5 * base.width + 1.0};
    auto add = [&](int ax, double a, double q) {
      const int k = std::clamp(static_cast<int>(std::floor(a + off[ax])), 0, nb[ax] - 1);
      double* e = bin[ax] + 4 * k;
      e[0] = std::min(e[0], a), e[1] = std::max(e[1], a);
      e[2] = std::min(e[2], q), e[3] = std::max(e[3], q);
    };
    for (std::size_t c = 0; c < nc; ++c) {
      if (group_of[c] != static_cast<int>(gi)) continue;
      const HoleInfo& hi = hole_info[static_cast<std::size_t>(cand[c])];
      flood_fill(holes, hi.seed_x, hi.seed_y, false, comp, stack, [&](int ry, int rx0, int rx1) {
        const double yc = ry + 0.5 - base.cy;
        for (int x = rx0; x <= rx1; ++x) {
          const double xc = x + 0.5 - base.cx;
          const double u = xc * cs + yc * sn, v = -xc * sn + yc * cs;
          add(0, u, v);
          add(1, v, u);
        }
      });
    }
    clear_holes(comp, gr.y_min, gr.y_max, gr.x_min, gr.x_max);  // undo the fills into comp
    auto combine = [](double* d, const double* a, const double* b) {
      d[0] = std::min(a[0], b[0]), d[1] = std::max(a[1], b[1]);
      d[2] = std::min(a[2], b[2]), d[3] = std::max(a[3], b[3]);
    };
    auto rect_of = [&](int ax, const double* e) {
      // along in [e0 - h, e1 + h], across in [e2 - h, e3 + h], in the frame of `base`
      const double ac = 0.5 * (e[0] + e[1]), qc = 0.5 * (e[2] + e[3]);
      const double la = e[1] - e[0] + 2.0 * h, lq = e[3] - e[2] + 2.0 * h;
      const double uc = ax == 0 ? ac : qc, vc = ax == 0 ? qc : ac;
      Rect r{base.cx + uc * cs - vc * sn, base.cy + uc * sn + vc * cs, ax == 0 ? la : lq,
             ax == 0 ? lq : la, base.yaw, la * lq};
      return r;
    };
    gr.split_gain = 0.0;
    gr.a_circle = gr.b_circle = false;
    int best_ax = -1, best_k = -1;
    for (int ax = 0; ax < 2; ++ax) {
      double* e = bin[ax];
      double* pre = e + 4 * stride;
      double* suf = e + 8 * stride;
      const int n = nb[ax];
      std::copy(e, e + 4, pre);
      for (int k = 1; k < n; ++k) combine(pre + 4 * k, pre + 4 * (k - 1), e + 4 * k);
      std::copy(e + 4 * (n - 1), e + 4 * n, suf + 4 * (n - 1));
      for (int k = n - 2; k >= 0; --k) combine(suf + 4 * k, suf + 4 * (k + 1), e + 4 * k);
      double best = 1e300;
      int bk = -1;
      for (int k = 0; k + 1 < n; ++k) {
        const double* a = pre + 4 * k;
        const double* b = suf + 4 * (k + 1);
        if (a[1] < a[0] || b[1] < b[0]) continue;  // one side empty
        const double area = (a[1] - a[0] + 2 * h) * (a[3] - a[2] + 2 * h) +
                            (b[1] - b[0] + 2 * h) * (b[3] - b[2] + 2 * h);
        if (area < best) best = area, bk = k;
      }
      if (bk < 0) continue;
      const Rect ra = rect_of(ax, pre + 4 * bk), rb = rect_of(ax, suf + 4 * (bk + 1));
      const double gain = gr.given - static_cast<double>(given_away(relevant, ra)) -
                          static_cast<double>(given_away(relevant, rb));
      if (gain > gr.split_gain) gr.split_gain = gain, gr.ra = ra, gr.rb = rb, best_ax = ax, best_k = bk;
    }
    gr.split_axis = best_ax;
    gr.split_bin = best_k;
    if (best_ax >= 0 && round_parts) refine_split(gi);
  };
  auto own_given = [&](const Group& gr) {
    return static_cast<double>(gr.circle_wins ? given_away(relevant, gr.ci)
                                              : given_away(relevant, gr.rc));
  };
  int used = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    Group& gr = groups[c];
    gr.split = false;
    gr.split_tried = false;
    gr.split_gain = 0.0;
    if (!gr.alive) continue;
    gr.given = own_given(gr);
    // An object that its primitive fits badly, giving away more than kFoldInsteadFactor times
    // its fold estimate, is folded instead when two rectangles would not fit it either (they
    // would still give away half its estimate): a complex of overlapping buildings, whose
    // courtyards its rectangles cover, but not an L-shaped building, which two fit.
    const double estimate = fold_cost_cells * gr.perimeter;
    if (gr.given > kFoldInsteadFactor * estimate) {
      try_split(c, false);
      if (gr.given - gr.split_gain > kSplitStillBadShare * estimate) {
        gr.alive = false;
        gr.folded = true;
        continue;
      }
    }
    ++used;
  }
  if (used < kmax || used > 1) {  // a slot spare, or two objects to trade a slot between
    for (std::size_t c = 0; c < nc; ++c) {
      const Group& gr = groups[c];
      if (gr.alive && used < kmax && gr.given > min_split_gain_cells) try_split(c, true);
    }
    // No primitive spare: trade one. The object that gives away the most (a split gives back at
    // most that) is tried split, and the object cheapest to fold by the merge loop's estimate
    // (in practice a post) is folded when the split gives back kTradeGainFactor times that
    // estimate: a complex of buildings, or a block with its parked cars, against a post. At most
    // kMaxTrades objects are tried: a split search over a block's cells costs ~0.4 ms.
    for (int trade = 0; used == kmax && trade < kMaxTrades; ++trade) {
      std::size_t bs = nc, bf = nc;
      for (std::size_t c = 0; c < nc; ++c)
        if (groups[c].alive && !groups[c].split && !groups[c].split_tried &&
            (bs == nc || groups[c].given > groups[bs].given))
          bs = c;
      for (std::size_t c = 0; c < nc; ++c)
        if (c != bs && groups[c].alive && !groups[c].split &&
            (bf == nc || groups[c].perimeter < groups[bf].perimeter))
          bf = c;
      if (bs == nc || bf == nc) break;
      const double needed =
          std::max(min_split_gain_cells, kTradeGainFactor * fold_cost_cells * groups[bf].perimeter);
      if (groups[bs].given <= needed) break;
      // The search in the object's frame first (the refinement would double the cost of every
      // trade search): the objects worth a trade are building complexes and blocks with cars.
      try_split(bs, false);
      groups[bs].split_tried = true;
      // The parts' own rectangles and circles (refine_split) can give back more than the frame
      // of the whole object; worth a second pass over the object only when close to paying.
      if (groups[bs].split_axis >= 0 && groups[bs].split_gain > 0.5 * needed) refine_split(bs);
      if (groups[bs].split_gain <= needed) continue;
      groups[bf].alive = false;
      groups[bf].folded = true;
      groups[bs].split = true;
    }
    // A spare slot goes to the larger of two gains: a split's (counted exactly), or a folded
    // object's primitive back (its fold estimate minus what the primitive gives away; objects
    // counted on to be absorbed and objects a primitive fits badly, above, are not taken back).
    while (used < kmax) {
      std::size_t bs = nc, bu = nc;
      double back_gain = 0.0;
      for (std::size_t c = 0; c < nc; ++c)
        if (groups[c].alive && !groups[c].split && groups[c].split_gain > min_split_gain_cells &&
            (bs == nc || groups[c].split_gain > groups[bs].split_gain))
          bs = c;
      for (std::size_t c = 0; c < nc; ++c) {
        const Group& gr = groups[c];
        if (gr.alive || !gr.folded) continue;
        bool absorbable = false;
        for (std::size_t d = 0; d < nc; ++d)
          absorbable = absorbable || (group_of[d] == static_cast<int>(c) &&
                                      hole_info[static_cast<std::size_t>(cand[d])].absorb_first);
        if (absorbable) continue;
        const double given = own_given(gr);
        const double keyhole = fold_cost_cells * gr.perimeter;
        if (given > kFoldInsteadFactor * keyhole || keyhole - given <= back_gain) continue;
        back_gain = keyhole - given, bu = c;
      }
      if (bs == nc && bu == nc) break;
      if (bu != nc && (bs == nc || back_gain > groups[bs].split_gain)) {
        groups[bu].alive = true;
        groups[bu].folded = false;
        groups[bu].given = own_given(groups[bu]);
      } else {
        groups[bs].split = true;
      }
      ++used;
    }
  }
  for (HoleInfo& hi : hole_info) hi.kind = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    const Group& gr = groups[static_cast<std::size_t>(group_of[c])];
    if (gr.alive) hole_info[static_cast<std::size_t>(cand[c])].kind = 1;
  }
  for (std::size_t c = 0; c < nc; ++c) {
    const Group& gr = groups[c];
    if (!gr.alive) continue;
    if (gr.split) {
      for (int part = 0; part < 2; ++part) {
        if (part == 0 ? gr.a_circle : gr.b_circle) {
          const Circle& ci = part == 0 ? gr.ca : gr.cb;
          prims.push_back(Primitive::circle(g.origin_m + Vec2(ci.cx * res, ci.cy * res), ci.r * res));
        } else {
          const Rect& r = part == 0 ? gr.ra : gr.rb;
          prims.push_back(Primitive::rectangle(g.origin_m + Vec2(r.cx * res, r.cy * res),
                                               r.length * res, r.width * res, r.yaw));
        }
      }
    } else if (gr.circle_wins) {
      prims.push_back(Primitive::circle(g.origin_m + Vec2(gr.ci.cx * res, gr.ci.cy * res),
                                        gr.ci.r * res));
    } else {
      prims.push_back(Primitive::rectangle(g.origin_m + Vec2(gr.rc.cx * res, gr.rc.cy * res),
                                           gr.rc.length * res, gr.rc.width * res, gr.rc.yaw));
    }
  }
  // Absorbing: an object that gets no primitive and is small (a tree, a post, a bollard, an
  // unobserved patch) is left inside the curve rather than folded, smallest first, while the
  // occupied cells of the absorbed objects stay within absorbed_occupied_fraction of the
  // relevant free space. A keyhole to a tree in open ground costs the curve a detour of tens of
  // square metres; the tree itself is a few cells (docs/extraction.md, "Absorbing small
  // objects"). Unobserved cells cost no budget: the map only has to keep occupied ones out.
  if (absorb_cells > 0 && opt.absorbed_occupied_fraction > 0.0) {
    const long long budget = static_cast<long long>(
        std::floor(opt.absorbed_occupied_fraction * static_cast<double>(relevant_cells)));
    absorb_order.clear();
    for (std::size_t i = 0; i < hole_info.size(); ++i)
      if (hole_info[i].kind == 0 && hole_info[i].area <= absorb_cells)
        absorb_order.push_back(static_cast<int>(i));
    // The objects the merge loop counted on being absorbed first (their area, which bounds
    // their occupied cells, was taken from the budget there), then the smallest.
    std::sort(absorb_order.begin(), absorb_order.end(), [&](int a, int b) {
      const HoleInfo& ha = hole_info[static_cast<std::size_t>(a)];
      const HoleInfo& hb = hole_info[static_cast<std::size_t>(b)];
      if (ha.absorb_first != hb.absorb_first) return ha.absorb_first;
      return ha.area < hb.area;
    });
    const float occ = static_cast<float>(opt.occupied_threshold);
    long long spent = 0;
    for (int i : absorb_order) {
      HoleInfo& hi = hole_info[static_cast<std::size_t>(i)];
      long long occupied = 0;  // the hole's occupied cells, counted in the grid as the metric does
      flood_fill(holes, hi.seed_x, hi.seed_y, false, comp, stack, [&](int ry, int rx0, int rx1) {
        for (int q = rx0; q <= rx1; ++q) occupied += g.at(q, ry) <= occ;
      });
      clear_holes(comp, hi.y_min, hi.y_max, hi.x_min, hi.x_max);  // undo the fill into comp
      if (spent + occupied > budget) continue;  // one with fewer occupied cells may still fit
      spent += occupied;
      hi.kind = 2;
    }
  }
  for (HoleInfo& hi : hole_info) {
    if (hi.kind == 0) continue;
    // Primitive or absorbed: fill the hole into work (the curve need not go around it).
    flood_fill(holes, hi.seed_x, hi.seed_y, false, work, stack, [](int, int, int) {});
  }
  // Labels per cell, needed only by the keyhole cuts below.
  bool any_folded = false;
  for (const HoleInfo& hi : hole_info) any_folded = any_folded || hi.kind == 0;
  if (!any_folded) return;
  for (std::size_t i = 0; i < hole_info.size(); ++i) {
    const HoleInfo& hi = hole_info[i];
    const int label = static_cast<int>(i) + 1;
    // `comp` no longer holds hole cells (cleared above), so it can record this fill.
    flood_fill(holes, hi.seed_x, hi.seed_y, false, comp, stack, [&](int ry, int rx0, int rx1) {
      int* l = labels.data() + static_cast<std::ptrdiff_t>(ry) * width;
      for (int q = rx0; q <= rx1; ++q) l[q] = label;
    });
  }
  // Folding: every folded hole is joined to the outside by clearing cells of `work` along one
  // of the four axis directions until an already connected cell (outside, an earlier cut or a
  // hole joined by one). Two shapes of cut are weighed: a keyhole (one line of cells, cheap in
  // area, but the curve must follow a narrow detour, estimated at kKeyholeCostM of width along
  // the hole's box perimeter) and a shadow (the hole's whole width swept to the boundary, which
  // the curve follows easily). Cuts are 4-connected, so the 8-connected region cannot leak
  // across them; they form a forest rooted outside, so the region stays one piece and its outer
  // boundary runs around every folded hole. No cut may clear the cell the segment was found at.
  auto connected_cell = [&](int x, int y) {
    if (x < x0 || x > x1 || y < y0 || y > y1) return true;
    if (outside.get(x, y)) return true;
    if (holes.get(x, y)) {
      const int l = labels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                           static_cast<std::size_t>(x)];
      const HoleInfo& h = hole_info[static_cast<std::size_t>(l - 1)];
      return h.kind == 0 && h.connected;
    }
    return false;  // a relevant cell, or a filled primitive hole
  };
  auto label_at = [&](int x, int y) {
    return labels[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                  static_cast<std::size_t>(x)];
  };
  // March from (x, y) (exclusive) along d; returns the length, -1 if the seed is in the way, or
  // limit + 1 once the length exceeds `limit` (the cut can no longer be the cheapest).
  auto march = [&](int x, int y, int d, bool apply, bool& crosses_primitive,
                   long long limit = std::numeric_limits<long long>::max()) {
    int len = 0;
    x += kDx[d];
    y += kDy[d];
    while (!connected_cell(x, y)) {
      if (x == seed_cx && y == seed_cy) return -1LL;
      if (len > limit) return limit + 1;
      if (holes.get(x, y)) {
        HoleInfo& other = hole_info[static_cast<std::size_t>(label_at(x, y) - 1)];
        if (other.kind == 1) crosses_primitive = true;
        if (apply && other.kind == 0) other.connected = true;  // joined through this cut
      }
      if (apply) {
        work.reset(x, y);
        outside.set(x, y);  // the cut itself is connected from now on
      }
      ++len;
      x += kDx[d];
      y += kDy[d];
    }
    return static_cast<long long>(len);
  };
  // The extreme cell of hole `label` on line `line` facing direction d (false if none).
  auto extreme = [&](const HoleInfo& hi, int label, int d, int line, int& ex, int& ey) {
    if (d == 1 || d == 3) {
      for (int q = 0; q <= hi.y_max - hi.y_min; ++q) {
        const int y = d == 3 ? hi.y_min + q : hi.y_max - q;
        if (holes.get(line, y) && label_at(line, y) == label) return ex = line, ey = y, true;
      }
    } else {
      for (int q = 0; q <= hi.x_max - hi.x_min; ++q) {
        const int x = d == 2 ? hi.x_min + q : hi.x_max - q;
        if (holes.get(x, line) && label_at(x, line) == label) return ex = x, ey = line, true;
      }
    }
    return false;
  };
  for (std::size_t hidx = 0; hidx < hole_info.size(); ++hidx) {
    HoleInfo& hi = hole_info[hidx];
    if (hi.kind != 0 || hi.connected) continue;
    const int label = static_cast<int>(hidx) + 1;
    double best_cost = 1e300;
    int best_d = -1;
    bool best_shadow = false;
    const double keyhole_extra =
        keyhole_cost_cells * 2.0 * ((hi.x_max - hi.x_min + 1) + (hi.y_max - hi.y_min + 1));
    // The keyholes first: one line each (the first with a cell of the hole from the middle on).
    long long mid_len[4];
    bool mid_prim[4];
    double cheapest_keyhole = 1e300;
    for (int d = 0; d < 4; ++d) {
      const bool vertical = d == 1 || d == 3;
      const int l0 = vertical ? hi.x_min : hi.y_min, l1 = vertical ? hi.x_max : hi.y_max;
      mid_len[d] = -1;
      mid_prim[d] = false;
      for (int line = (l0 + l1) / 2; line <= l1 && mid_len[d] < 0; ++line) {
        int ex, ey;
        if (!extreme(hi, label, d, line, ex, ey)) continue;
        mid_len[d] = march(ex, ey, d, false, mid_prim[d]);
        if (mid_len[d] < 0) break;  // the seed is in the way: neither cut in this direction
      }
      if (mid_len[d] >= 0)
        cheapest_keyhole = std::min(cheapest_keyhole, static_cast<double>(mid_len[d]) +
                                                          keyhole_extra +
                                                          (mid_prim[d] ? 1e12 : 0.0));
    }
    // Then the shadows, each abandoned once it costs more than the cheapest keyhole (a march
    // across a large unobserved area was most of this stage's time on cluttered grids).
    const long long bound = cheapest_keyhole >= 1e12
                                ? std::numeric_limits<long long>::max() / 4
                                : static_cast<long long>(std::ceil(cheapest_keyhole)) + 1;
    for (int d = 0; d < 4; ++d) {
      if (mid_len[d] < 0) continue;
      const bool vertical = d == 1 || d == 3;
      const int l0 = vertical ? hi.x_min : hi.y_min, l1 = vertical ? hi.x_max : hi.y_max;
      long long shadow = 0, prev_len = -1;
      bool ok = true, prim = mid_prim[d], even = true;
      for (int line = l0; line <= l1 && ok && shadow < bound; ++line) {
        int ex, ey;
        if (!extreme(hi, label, d, line, ex, ey)) continue;
        const long long len = march(ex, ey, d, false, prim, bound - shadow);
        if (len < 0) ok = false;
        // A shadow whose lines end far apart would reach the connected set at two places and
        // could enclose free cells: only even shadows (ends adjacent) are allowed.
        if (prev_len >= 0 && std::abs(len - prev_len) > 1) even = false;
        prev_len = len;
        shadow += len;
      }
      if (!ok) continue;
      if (even && shadow < bound) {
        const double c = static_cast<double>(shadow) + (prim ? 1e12 : 0.0);
        if (c < best_cost) best_cost = c, best_d = d, best_shadow = true;
      }
      const double k = static_cast<double>(mid_len[d]) + keyhole_extra + (mid_prim[d] ? 1e12 : 0.0);
      if (k < best_cost) best_cost = k, best_d = d, best_shadow = false;
    }
    if (best_d < 0) continue;  // every way out crosses the segment's seed: leave it (rare)
    const bool vertical = best_d == 1 || best_d == 3;
    const int l0 = vertical ? hi.x_min : hi.y_min, l1 = vertical ? hi.x_max : hi.y_max;
    bool prim = false;
    bool done_mid = false;
    for (int line = l0; line <= l1; ++line) {
      int ex, ey;
      if (!extreme(hi, label, best_d, line, ex, ey)) continue;
      if (!best_shadow && (done_mid || line < (l0 + l1) / 2)) continue;
      march(ex, ey, best_d, true, prim);
      done_mid = true;
    }
    hi.connected = true;
  }
}

// Information filter update in the boundary's own terms: the predicted curve (tmp_x, cells)
// is a prior measurement of where the boundary is. Each sample is matched to its foot point on
// the predicted curve (matches are searched monotonically along both curves, starting at the
// anchor) and, when that point is close (a gate), the sample becomes the information-weighted
// mean of the new boundary point (weight 1) and the predicted one (weight forgetting * track
// information). Samples with no close prediction (newly seen boundary) keep their own position,
// so the track does not lag behind new observations.
void Extractor::Impl::fuse_prediction(int anchor, double res) {
  const int n = opt.control_points;
  constexpr int kPer = 8;
  pred_poly.clear();
  double x, y;
  for (int i = 0; i < n * kPer; ++i) {
    fitter.evaluate(tmp_x, static_cast<double>(i) / kPer, x, y, nullptr, nullptr);
    pred_poly.push_back({x, y});
  }
  const int np = static_cast<int>(pred_poly.size());
  const int m = static_cast<int>(samples.size());
  const double alpha = opt.tracking_forgetting * track_weight;
  const double gate = std::max(2.0, 0.6 / res);
  auto d2 = [&](int j, const FitSample& s) {
    if (j < 0) j += np;  // |j| stays within one turn of the window
    if (j >= np) j -= np;
    const P2& q = pred_poly[static_cast<std::size_t>(j)];
    return (q.x - s.x) * (q.x - s.x) + (q.y - s.y) * (q.y - s.y);
  };
  int j = 0;
  {
    double best = 1e300;
    for (int k = 0; k < np; ++k) {
      const double v = d2(k, samples[static_cast<std::size_t>(anchor)]);
      if (v < best) best = v, j = k;
    }
  }
  constexpr int kWindow = 32;
  for (int q = 0; q < m; ++q) {
    FitSample& s = samples[static_cast<std::size_t>((anchor + q) % m)];
    int best_j = j;
    double best = d2(j, s);
    for (int k = j - kWindow / 4; k <= j + kWindow; ++k) {
      const double v = d2(k, s);
      if (v < best) best = v, best_j = k;
    }
    j = ((best_j % np) + np) % np;
    // refine on the curve
    double t = static_cast<double>(j) / kPer, dx, dy;
    for (int it = 0; it < 2; ++it) {
      fitter.evaluate(tmp_x, t, x, y, &dx, &dy);
      const double gg = dx * dx + dy * dy;
      if (gg < 1e-12) break;
      t -= std::clamp(((x - s.x) * dx + (y - s.y) * dy) / gg, -0.5, 0.5);
      if (t < 0) t += n;
      if (t >= n) t -= n;
    }
    fitter.evaluate(tmp_x, t, x, y, nullptr, nullptr);
    const double dist = std::hypot(x - s.x, y - s.y);
    if (dist > gate) continue;
    s.x = (s.x + alpha * x) / (1.0 + alpha);
    s.y = (s.y + alpha * y) / (1.0 + alpha);
    s.w = 1.0 + alpha;
  }
}

void Extractor::Impl::attribute(const GridView& g) {
  const int n = opt.control_points, p = opt.degree;
  const double res = g.resolution_m;
  const double len = opt.attribution_ray_length_m / res;
  const float occ = static_cast<float>(opt.occupied_threshold);
  auto& attr = result.map.attributes;
  attr.assign(static_cast<std::size_t>(n), BoundaryAttribute::kUnknown);
  constexpr int kPerSegment = 4;
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < kPerSegment; ++i) {
      const double t = (i + 0.5) / kPerSegment;
      const int owner = (k + dominant_basis_offset(p, t)) % n;
      auto& a = attr[static_cast<std::size_t>(owner)];
      if (a == BoundaryAttribute::kObstacle) continue;
      double x, y, dx, dy;
      fitter.evaluate(cps_cell, k + t, x, y, &dx, &dy);
      const double gn = std::hypot(dx, dy);
      if (gn < 1e-12) continue;
      const double nx = dy / gn, ny = -dx / gn;  // right of a counter-clockwise curve: outward
      for (double s = 0.0; s <= len + 1e-9; s += 0.5) {
        const int cx = static_cast<int>(std::floor(x + s * nx));
        const int cy = static_cast<int>(std::floor(y + s * ny));
        if (!g.contains_cell(cx, cy)) break;
        if (g.at(cx, cy) <= occ) {
          a = BoundaryAttribute::kObstacle;
          break;
        }
      }
    }
  }
}

void Extractor::Impl::run(const GridView& g, const Pose2& ego, const Pose2* frame_motion) {
  if (g.free_probability == nullptr || g.width <= 0 || g.height <= 0 || g.stride < g.width ||
      !std::isfinite(g.resolution_m) || g.resolution_m <= 0.0 || !std::isfinite(g.origin_m.x()) ||
      !std::isfinite(g.origin_m.y())) {
    throw std::invalid_argument("extract: invalid grid view (null data, size, stride or resolution)");
  }
  if (g.width > 32767 || g.height > 32767) {
    throw std::invalid_argument("extract: grid larger than 32767 cells on a side");
  }
  if (!is_finite(ego)) throw std::invalid_argument("extract: ego pose is not finite");
  const int ecx = static_cast<int>(std::floor((ego.x_m - g.origin_m.x()) / g.resolution_m));
  const int ecy = static_cast<int>(std::floor((ego.y_m - g.origin_m.y()) / g.resolution_m));
  if (!g.contains_cell(ecx, ecy)) throw std::invalid_argument("extract: ego pose outside the grid");
  if (g.resolution_m != track_resolution_m) have_track = false;

  const auto t_total = Clock::now();
  prepare(g);
  mask_valid = false;
  ExtractionResult& r = result;
  r.timing = ExtractionTiming{};
  r.map.control_points.clear();
  r.map.attributes.clear();
  r.map.primitives.clear();
  r.map.degree = opt.degree;
  r.segment_found = false;
  r.message.clear();
  auto& st = r.timing.stage_us;

  auto t0 = Clock::now();
  threshold_bits(g, static_cast<float>(opt.free_threshold), free_raw);
  st[ExtractionTiming::kThreshold] = us_since(t0);
  t0 = Clock::now();
  majority_filter(free_raw, opt.median_kernel, free_f, morph);
  st[ExtractionTiming::kMedian] = us_since(t0);
  t0 = Clock::now();
  erode(free_f, disc, eroded, morph);
  st[ExtractionTiming::kErosion] = us_since(t0);

  // Components: only the segment(s) the rays hit are labelled (flood fill from the hit), which
  // is the connected component containing the hit cell; the time is booked under selection.
  t0 = Clock::now();
  segment.clear();
  rejected.clear();
  const bool found = select_segment(g, ego);
  st[ExtractionTiming::kSelection] = us_since(t0);
  if (!found) {
    r.message = "no free segment ahead of the vehicle";
    have_track = false;
    r.timing.total_us = us_since(t_total);
    return;
  }
  t0 = Clock::now();
  const int rad = disc.radius();
  dilate(segment, disc, rel_y0 - rad, rel_y1 + rad + 1, relevant, morph);
  for (int y = 0; y < height; ++y) {
    std::uint64_t* rr = relevant.row(y);
    const std::uint64_t* f = free_f.row(y);
    for (int i = 0; i < relevant.words; ++i) rr[i] &= f[i];
  }
  rel_x0 = std::max(0, rel_x0 - rad);
  rel_x1 = std::min(width - 1, rel_x1 + rad);
  rel_y0 = std::max(0, rel_y0 - rad);
  rel_y1 = std::min(height - 1, rel_y1 + rad);
  st[ExtractionTiming::kDilation] = us_since(t0);

  t0 = Clock::now();
  find_holes(g, r.map.primitives);
  st[ExtractionTiming::kPrimitives] = us_since(t0);

  // Outer boundary: start below the segment's first cell (no holes are left in `work`, so the
  // first boundary met going down is the outer one).
  t0 = Clock::now();
  // Start below the seed cell: with no holes left in `work`, the first boundary met going
  // down is the outer boundary of the seed's piece.
  int sx = seed_cx, sy = seed_cy;
  while (sy > 0 && work.get(sx, sy - 1)) --sy;
  trace(g, sx, sy);
  build_samples();
  st[ExtractionTiming::kTracing] = us_since(t0);

  // Spline: curvature-adaptive parameters from an anchor, LS fit with foot points and push,
  // fused with the predicted track (information filter).
  t0 = Clock::now();
  const double res = g.resolution_m;
  const int n = opt.control_points;
  const bool use_track = opt.tracking && have_track;
  int anchor = 0;
  if (use_track) {
    // Predict: move the estimate with the frame, express it in this frame's cells.
    const Pose2 m = frame_motion ? *frame_motion : Pose2{};
    for (int j = 0; j < n; ++j) {
      const Vec2 pm = m.transform(Vec2(track_x_m(j, 0), track_x_m(j, 1)));
      tmp_x(j, 0) = (pm.x() - g.origin_m.x()) / res;
      tmp_x(j, 1) = (pm.y() - g.origin_m.y()) / res;
    }
    double cx, cy;
    fitter.evaluate(tmp_x, 0.0, cx, cy, nullptr, nullptr);
    double best = 1e300;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double d2 = (samples[i].x - cx) * (samples[i].x - cx) +
                        (samples[i].y - cy) * (samples[i].y - cy);
      if (d2 < best) best = d2, anchor = static_cast<int>(i);
    }
  } else {
    // Anchor index 0 where the boundary lies straight ahead of the vehicle.
    const double ex = (ego.x_m - g.origin_m.x()) / res, ey = (ego.y_m - g.origin_m.y()) / res;
    const double hx = std::cos(ego.yaw_rad), hy = std::sin(ego.yaw_rad);
    double best = -2.0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const double vx = samples[i].x - ex, vy = samples[i].y - ey;
      const double c = (vx * hx + vy * hy) / std::max(std::hypot(vx, vy), 1e-9);
      if (c > best) best = c, anchor = static_cast<int>(i);
    }
  }
  fitter.initial_parameters(samples, anchor, opt.spline_curvature_share);
  if (use_track) fuse_prediction(anchor, res);
  fitter.fit(samples, checks, opt.spline_fit_iterations, nullptr, nullptr, cps_cell);
  // Hard grid-edge limit: every curve point is a convex combination of control points, so
  // control points clamped into the grid's box keep the whole curve inside the grid. The push
  // above has already kept the fit off the edge, so the clamp moves little.
  for (int j = 0; j < n; ++j) {
    cps_cell(j, 0) = std::clamp(cps_cell(j, 0), 0.0, static_cast<double>(width));
    cps_cell(j, 1) = std::clamp(cps_cell(j, 1), 0.0, static_cast<double>(height));
  }
  if (opt.tracking) {
    track_weight = use_track ? 1.0 + opt.tracking_forgetting * track_weight : 1.0;
    for (int j = 0; j < n; ++j) {
      track_x_m(j, 0) = g.origin_m.x() + cps_cell(j, 0) * res;
      track_x_m(j, 1) = g.origin_m.y() + cps_cell(j, 1) * res;
    }
    have_track = true;
    track_resolution_m = res;
  }
  for (int j = 0; j < n; ++j) {
    r.map.control_points.emplace_back(g.origin_m.x() + cps_cell(j, 0) * res,
                                      g.origin_m.y() + cps_cell(j, 1) * res);
  }
  st[ExtractionTiming::kSpline] = us_since(t0);

  t0 = Clock::now();
  attribute(g);
  st[ExtractionTiming::kAttribution] = us_since(t0);
  r.segment_found = true;
  r.timing.total_us = us_since(t_total);
}

Extractor::Extractor(const ExtractorOptions& options) : impl_(std::make_unique<Impl>(options)) {}
Extractor::~Extractor() = default;

const ExtractionResult& Extractor::extract(const GridView& grid, const Pose2& ego_in_grid) {
  impl_->run(grid, ego_in_grid, nullptr);
  return impl_->result;
}

const ExtractionResult& Extractor::extract(const GridView& grid, const Pose2& ego_in_grid,
                                           const Pose2& previous_frame_in_current) {
  impl_->run(grid, ego_in_grid, &previous_frame_in_current);
  return impl_->result;
}

void Extractor::reset() { impl_->have_track = false; }

const ExtractorOptions& Extractor::options() const { return impl_->opt; }

void Extractor::set_options(const ExtractorOptions& options) {
  validate(options);
  impl_->opt = options;
  impl_->width = impl_->height = 0;  // re-size buffers for the new options on the next frame
  impl_->resolution_m = 0.0;
  impl_->have_track = false;
}

void Extractor::set_control_points(int control_points) {
  Impl& m = *impl_;
  if (control_points == m.opt.control_points) return;
  ExtractorOptions o = m.opt;
  o.control_points = control_points;
  validate(o);
  m.opt.control_points = control_points;
  m.have_track = false;
  if (m.width == 0) return;  // not prepared yet: the first frame sizes everything
  m.reserve_fit();
}

const cv::Mat& Extractor::relevant_free_mask() const {
  Impl& m = *impl_;
  if (!m.mask_valid && m.width > 0) {
    for (int y = 0; y < m.height; ++y) {
      std::uint8_t* dst = m.relevant_mask.ptr<std::uint8_t>(y);
      for (int x = 0; x < m.width; ++x) dst[x] = (m.result.segment_found && m.relevant.get(x, y)) ? 255 : 0;
    }
    m.mask_valid = true;
  }
  return m.relevant_mask;
}

}  // namespace pfs

#include "pfs/sim/scene_geometry.hpp"

#include <cmath>
#include <stdexcept>

namespace pfs::sim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

double intersect_segment(const Vec2& origin, const Vec2& dir, const Vec2& a, const Vec2& b) {
  const Vec2 e = b - a;
  const double denom = cross(dir, e);
  if (denom == 0.0) return kInf;  // parallel: grazing rays do not produce echoes
  const Vec2 ao = a - origin;
  const double t = cross(ao, e) / denom;
  const double s = cross(ao, dir) / denom;
  if (t < 0.0 || s < 0.0 || s > 1.0) return kInf;
  return t;
}

double intersect_circle(const Vec2& origin, const Vec2& dir, const Vec2& center, double radius) {
  const Vec2 oc = origin - center;
  const double a = dir.squaredNorm();
  const double half_b = dir.dot(oc);
  const double c = oc.squaredNorm() - radius * radius;
  const double disc = half_b * half_b - a * c;
  if (a == 0.0 || disc < 0.0) return kInf;
  const double sq = std::sqrt(disc);
  const double t0 = (-half_b - sq) / a;
  if (t0 >= 0.0) return t0;
  const double t1 = (-half_b + sq) / a;
  return t1 >= 0.0 ? t1 : kInf;
}

double exit_circle(const Vec2& origin, const Vec2& dir, const Vec2& center, double radius) {
  const Vec2 oc = origin - center;
  const double a = dir.squaredNorm();
  const double half_b = dir.dot(oc);
  const double disc = half_b * half_b - a * (oc.squaredNorm() - radius * radius);
  if (a == 0.0 || disc < 0.0) return kInf;
  return (-half_b + std::sqrt(disc)) / a;
}

SceneGeometry::SceneGeometry(const World& world, std::vector<VehicleBody> vehicles)
    : world_(world), vehicles_(std::move(vehicles)) {
  for (const auto& v : vehicles_)
    if (!v.trajectory) throw std::invalid_argument("SceneGeometry: a vehicle body without a trajectory");
  for (const auto& p : world.polylines) {
    const std::size_t n = p.points_m.size();
    const std::size_t count = p.closed ? n : (n == 0 ? 0 : n - 1);
    for (std::size_t i = 0; i < count; ++i)
      segments_.push_back({p.points_m[i], p.points_m[(i + 1) % n], p.height_m, p.rcs_dbsm, -1});
  }
  for (const auto& p : world.polygons) {
    const std::size_t n = p.vertices_m.size();
    for (std::size_t i = 0; i < n; ++i)
      segments_.push_back({p.vertices_m[i], p.vertices_m[(i + 1) % n], p.height_m, p.rcs_dbsm, -1});
  }
  for (const auto& b : world.boxes) {
    Vec2 c[4];
    box_corners(b.center_m, b.length_m, b.width_m, b.yaw_rad, c);
    for (int i = 0; i < 4; ++i) segments_.push_back({c[i], c[(i + 1) % 4], b.height_m, b.rcs_dbsm, -1});
  }
  for (const auto& c : world.circles)
    circles_.push_back({c.center_m, c.radius_m, c.height_m, c.rcs_dbsm, -1});
  first_mover_segment_ = segments_.size();
  for (std::size_t m = 0; m < world.movers.size(); ++m)
    for (int i = 0; i < 4; ++i)
      segments_.push_back({Vec2::Zero(), Vec2::Zero(), world.movers[m].height_m,
                           world.movers[m].rcs_dbsm, static_cast<int>(m)});
  for (std::size_t v = 0; v < vehicles_.size(); ++v)
    for (int i = 0; i < 4; ++i)
      segments_.push_back({Vec2::Zero(), Vec2::Zero(), vehicles_[v].height_m, vehicles_[v].rcs_dbsm,
                           vehicle_mover(v)});
  mover_states_.resize(world.movers.size() + vehicles_.size());
  set_time(0.0);
}

void SceneGeometry::set_time(double t_s) {
  time_s_ = t_s;
  for (std::size_t m = 0; m < world_.movers.size(); ++m) {
    const MovingObject& o = world_.movers[m];
    mover_states_[m] = moving_state_at(o, t_s);
    const Pose2& p = mover_states_[m].pose;
    Vec2 c[4];
    box_corners(p.position(), o.length_m, o.width_m, p.yaw_rad, c);
    for (std::size_t i = 0; i < 4; ++i) {
      WallSegment& s = segments_[first_mover_segment_ + 4 * m + i];
      s.a_m = c[i];
      s.b_m = c[(i + 1) % 4];
    }
  }
  const std::size_t n_movers = world_.movers.size();
  for (std::size_t v = 0; v < vehicles_.size(); ++v) {
    const VehicleBody& body = vehicles_[v];
    const EgoState st = body.trajectory->state_at(t_s);
    const Pose2& rear = st.pose_in_world;
    const Vec2 center = rear.transform(Vec2(0.5 * body.footprint.length_m - body.footprint.rear_overhang_m, 0.0));
    // Velocity of the box centre: the rear axle's plus the turn's, omega x r.
    const Vec2 r = center - rear.position();
    MovingState& ms = mover_states_[n_movers + v];
    ms.pose = Pose2{center.x(), center.y(), rear.yaw_rad};
    ms.velocity_mps = Vec2(st.speed_mps * std::cos(rear.yaw_rad), st.speed_mps * std::sin(rear.yaw_rad)) +
                      st.yaw_rate_radps * Vec2(-r.y(), r.x());
    Vec2 c[4];
    box_corners(center, body.footprint.length_m, body.footprint.width_m, rear.yaw_rad, c);
    for (std::size_t i = 0; i < 4; ++i) {
      WallSegment& s = segments_[first_mover_segment_ + 4 * (n_movers + v) + i];
      s.a_m = c[i];
      s.b_m = c[(i + 1) % 4];
    }
  }
}

RayHit SceneGeometry::cast(const Vec2& origin_m, const Vec2& unit_dir, double max_range_m,
                           double min_height_m) const {
  RayHit best;
  best.range_m = kInf;
  for (const auto& s : segments_) {
    if (s.height_m < min_height_m) continue;
    const double t = intersect_segment(origin_m, unit_dir, s.a_m, s.b_m);
    if (t > 0.0 && t <= max_range_m && t < best.range_m)
      best = {t, s.rcs_dbsm, s.mover, s.height_m, t};
  }
  for (const auto& c : circles_) {
    if (c.height_m < min_height_m) continue;
    const double t = intersect_circle(origin_m, unit_dir, c.center_m, c.radius_m);
    if (t > 0.0 && t <= max_range_m && t < best.range_m)
      best = {t, c.rcs_dbsm, c.mover, c.height_m,
              exit_circle(origin_m, unit_dir, c.center_m, c.radius_m)};
  }
  return best;
}

}  // namespace pfs::sim

#include "pfs/sim/world.hpp"

#include <cmath>
#include <stdexcept>

namespace pfs::sim {

namespace {

// Walks the path without storing cumulative lengths: called per mover per measurement, it must
// not allocate, and paths are short.
std::size_t segment_count(const MovingObject& o) {
  return o.loop ? o.path_m.size() : o.path_m.size() - 1;
}
const Vec2& seg_end(const MovingObject& o, std::size_t i) {
  return o.path_m[(i + 1) % o.path_m.size()];
}

}  // namespace

MovingState moving_state_at(const MovingObject& object, double t_s) {
  if (object.path_m.size() < 2) throw std::invalid_argument("moving object: path needs two points");
  double total_m = 0.0;
  const std::size_t n = segment_count(object);
  for (std::size_t i = 0; i < n; ++i) total_m += (seg_end(object, i) - object.path_m[i]).norm();
  if (!(total_m > 0.0)) throw std::invalid_argument("moving object: path has zero length");

  const double driven_m = object.speed_mps * std::max(0.0, t_s - object.start_time_s);
  double s = object.start_offset_m + driven_m;
  bool moving = t_s >= object.start_time_s && object.speed_mps > 0.0;
  if (object.loop) {
    s = std::fmod(s, total_m);
    if (s < 0.0) s += total_m;
  } else if (s >= total_m) {
    s = total_m;
    moving = false;  // arrived: it parks at the end of its path
  } else if (s < 0.0) {
    s = 0.0;
  }

  MovingState state;
  double remaining = s;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = object.path_m[i];
    const Vec2 d = seg_end(object, i) - a;
    const double len = d.norm();
    if (len <= 0.0) continue;
    if (remaining <= len || i + 1 == n) {
      const Vec2 u = d / len;
      const Vec2 p = a + u * std::min(remaining, len);
      state.pose = Pose2{p.x(), p.y(), std::atan2(u.y(), u.x())};
      state.velocity_mps = moving ? Vec2(u * object.speed_mps) : Vec2(Vec2::Zero());
      return state;
    }
    remaining -= len;
  }
  return state;  // unreachable: total_m > 0 means some segment has length
}

void box_corners(const Vec2& center_m, double length_m, double width_m, double yaw_rad,
                 Vec2 (&corners)[4]) {
  const Vec2 ax(std::cos(yaw_rad) * 0.5 * length_m, std::sin(yaw_rad) * 0.5 * length_m);
  const Vec2 ay(-std::sin(yaw_rad) * 0.5 * width_m, std::cos(yaw_rad) * 0.5 * width_m);
  corners[0] = center_m - ax - ay;
  corners[1] = center_m + ax - ay;
  corners[2] = center_m + ax + ay;
  corners[3] = center_m - ax + ay;
}

}  // namespace pfs::sim

// Ray casting against the world: the world's objects flattened into vertical wall segments and
// cylinders, with moving boxes re-posed at each instant. Shared by the radar, the stereo camera
// and the coverage bookkeeping.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "pfs/sim/trajectory.hpp"
#include "pfs/sim/world.hpp"
#include "pfs/types.hpp"

namespace pfs::sim {

/// Another vehicle of a multi-vehicle scene as the simulated vehicle's sensors see it: a box over
/// its footprint that follows its true trajectory, like a MovingObject.
struct VehicleBody {
  std::shared_ptr<const EgoTrajectory> trajectory;  ///< not null
  VehicleFootprint footprint;
  double height_m = 1.5;
  double rcs_dbsm = 10.0;
  std::size_t vehicle_index = 0;  ///< its index in Scenario::vehicles
};

/// A vertical wall piece from a to b, from the ground up to height_m.
struct WallSegment {
  Vec2 a_m = Vec2::Zero();
  Vec2 b_m = Vec2::Zero();
  double height_m = 0.0;
  double rcs_dbsm = 0.0;
  /// Index into World::movers, or World::movers.size() + i for vehicle body i; -1 for static
  /// objects.
  int mover = -1;
};

/// A vertical cylinder from the ground up to height_m.
struct WallCircle {
  Vec2 center_m = Vec2::Zero();
  double radius_m = 0.0;
  double height_m = 0.0;
  double rcs_dbsm = 0.0;
  int mover = -1;
};

/// The nearest hit of a horizontal ray.
struct RayHit {
  double range_m = std::numeric_limits<double>::infinity();  ///< infinity: no hit
  double rcs_dbsm = 0.0;
  int mover = -1;
  double height_m = 0.0;  ///< height of the object hit
  /// Where the ray leaves the object's footprint again (a cylinder's far side; a wall's = range_m).
  double exit_range_m = std::numeric_limits<double>::infinity();
  bool hit() const { return range_m < std::numeric_limits<double>::infinity(); }
};

/// Thread-compatible. After construction, set_time() allocates nothing.
class SceneGeometry {
 public:
  /// `vehicles`: the other vehicles of the scene, boxes after the world's movers.
  explicit SceneGeometry(const World& world, std::vector<VehicleBody> vehicles = {});

  /// Moves the moving boxes (and vehicle bodies) to scenario time t_s.
  void set_time(double t_s);
  double time_s() const { return time_s_; }

  /// Nearest hit along origin + t * unit_dir, t in (0, max_range_m], among objects at least
  /// min_height_m tall.
  RayHit cast(const Vec2& origin_m, const Vec2& unit_dir, double max_range_m,
              double min_height_m) const;

  /// Velocity of the object a hit belongs to (zero for static objects).
  Vec2 velocity_of(int mover) const {
    return mover < 0 ? Vec2(Vec2::Zero()) : mover_states_[static_cast<std::size_t>(mover)].velocity_mps;
  }

  const std::vector<WallSegment>& segments() const { return segments_; }
  const std::vector<WallCircle>& circles() const { return circles_; }
  const World& world() const { return world_; }
  /// World::movers first, then one per vehicle body (its box centre and velocity).
  const std::vector<MovingState>& mover_states() const { return mover_states_; }
  const std::vector<VehicleBody>& vehicles() const { return vehicles_; }
  /// The mover index of vehicle body `i` (as in RayHit::mover).
  int vehicle_mover(std::size_t i) const { return static_cast<int>(world_.movers.size() + i); }

 private:
  World world_;
  std::vector<VehicleBody> vehicles_;
  std::vector<WallSegment> segments_;  // static first, then 4 per mover, then 4 per vehicle
  std::vector<WallCircle> circles_;
  std::size_t first_mover_segment_ = 0;
  std::vector<MovingState> mover_states_;
  double time_s_ = 0.0;
};

/// Smallest t >= 0 with origin + t * dir on segment ab (dir need not be unit); infinity if none.
double intersect_segment(const Vec2& origin, const Vec2& dir, const Vec2& a, const Vec2& b);
/// Smallest t >= 0 with |origin + t * dir - center| = radius; infinity if none. A ray starting
/// inside the circle hits its boundary on the way out.
double intersect_circle(const Vec2& origin, const Vec2& dir, const Vec2& center, double radius);
/// Largest t with |origin + t * dir - center| = radius (where the ray leaves the circle);
/// infinity if the ray's line misses it.
double exit_circle(const Vec2& origin, const Vec2& dir, const Vec2& center, double radius);

}  // namespace pfs::sim

// The simulated world: static objects as vertical prisms standing on flat ground (z = 0), and
// moving boxes that follow a path. All coordinates are in the world frame (x, y in metres).
#pragma once

#include <vector>

#include "pfs/types.hpp"

namespace pfs::sim {

/// A thin vertical wall along a polyline: guardrail, wall, house front, fence.
struct SimPolyline {
  std::vector<Vec2> points_m;   ///< at least two points
  bool closed = false;          ///< also joins the last point to the first
  double height_m = 1.0;        ///< top edge above the ground
  double thickness_m = 0.2;     ///< footprint width, used for the ground-truth occupancy
  double rcs_dbsm = 10.0;       ///< radar cross-section of one detection on it
};

/// A solid vertical prism over a simple polygon: a building.
struct SimPolygon {
  std::vector<Vec2> vertices_m;  ///< at least three, either orientation, not self-intersecting
  double height_m = 8.0;
  double rcs_dbsm = 20.0;
};

/// A vertical cylinder: tree trunk, post, delineator, pole.
struct SimCircle {
  Vec2 center_m = Vec2::Zero();
  double radius_m = 0.1;
  double height_m = 1.0;
  double rcs_dbsm = 0.0;
};

/// An oriented box: parked car, container, barrier block.
struct SimBox {
  Vec2 center_m = Vec2::Zero();
  double length_m = 4.5;  ///< along the box's own x axis (yaw)
  double width_m = 1.8;
  double yaw_rad = 0.0;
  double height_m = 1.5;
  double rcs_dbsm = 10.0;
};

/// A box that drives along a polyline path at constant speed, heading along the path.
struct MovingObject {
  std::vector<Vec2> path_m;     ///< at least two points
  bool loop = false;            ///< closed path driven round and round; otherwise it stops at the end
  double speed_mps = 10.0;      ///< >= 0
  double start_offset_m = 0.0;  ///< arc length along the path at the start time
  double start_time_s = 0.0;    ///< stands still at start_offset_m before this time
  double length_m = 4.5;
  double width_m = 1.8;
  double height_m = 1.5;
  double rcs_dbsm = 10.0;
};

/// Pose and velocity of a moving object at one instant (world frame).
struct MovingState {
  Pose2 pose;                         ///< centre of the box, heading along the path
  Vec2 velocity_mps = Vec2::Zero();
};

/// Where `object` is at scenario time `t_s`. Throws std::invalid_argument for a path with fewer
/// than two distinct points.
MovingState moving_state_at(const MovingObject& object, double t_s);

struct World {
  std::vector<SimPolyline> polylines;
  std::vector<SimPolygon> polygons;
  std::vector<SimCircle> circles;
  std::vector<SimBox> boxes;
  std::vector<MovingObject> movers;
};

/// The four corners of a box (counter-clockwise), in the parent frame of its centre.
void box_corners(const Vec2& center_m, double length_m, double width_m, double yaw_rad,
                 Vec2 (&corners)[4]);

}  // namespace pfs::sim

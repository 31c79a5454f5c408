// WGS84 positions and the local ENU plane of the shared frame (docs/v2v.md, frames). A V2V
// sample carries its map frame's pose as WGS84 latitude, longitude and a heading; each vehicle
// works in an east-north-up tangent plane around an origin of its own configuration, so two
// vehicles need not agree on an origin to place each other's maps.
//
// Conversions go through earth-centred coordinates (ECEF) on the WGS84 ellipsoid. The plane is
// the tangent plane at the origin, and a plane point and a latitude/longitude correspond along
// the ellipsoid normal (the plane lies d^2 / 2R above the ellipsoid at distance d, 8 m at 10 km;
// V2V samples carry no altitude), so both directions are exact inverses (1e-6 m up to 10 km).
// Two vehicles with origins 3 km apart place the same latitude/longitude within 0.4 mm of each
// other's plane point. A heading differs from a yaw in the plane by the meridian convergence at
// the point (plus a second-order term below 1e-6 rad at 10 km, left out so that both directions
// are exact inverses).
#pragma once

#include "pfs/types.hpp"

namespace pfs::geo {

inline constexpr double kWgs84A_m = 6378137.0;            ///< semi-major axis
inline constexpr double kWgs84F = 1.0 / 298.257223563;    ///< flattening

struct Wgs84 {
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  double altitude_m = 0.0;  ///< above the ellipsoid
};

/// The local east-north-up plane at `origin`. Immutable; cheap to copy.
class EnuFrame {
 public:
  /// Throws std::invalid_argument for a non-finite origin, |latitude| > 90 deg, |longitude| > 180
  /// deg or |altitude| > 100 km.
  explicit EnuFrame(const Wgs84& origin);

  const Wgs84& origin() const { return origin_; }
  /// The plane point (east, north, in metres) on the ellipsoid normal through (lat, lon).
  Vec2 to_enu(double latitude_deg, double longitude_deg) const;
  /// The plane point at (east, north) as WGS84; its altitude is the plane's height there.
  Wgs84 to_wgs84(const Vec2& enu) const;
  /// The angle from the local east at (lat, lon) to the plane's east axis seen there, about
  /// (longitude - origin longitude) * sin(latitude).
  double convergence_rad(double latitude_deg, double longitude_deg) const;
  /// A heading at a point (direction of travel, counter-clockwise from the local east there) as
  /// a yaw in this plane (counter-clockwise from the plane's east): heading - convergence.
  double yaw_in_frame(double latitude_deg, double longitude_deg, double heading_rad) const;
  /// The inverse: the heading at the plane's point `enu` of the yaw `yaw_rad` in this plane.
  double heading_at(const Vec2& enu, double yaw_rad) const;

 private:
  Wgs84 origin_;
  Eigen::Vector3d origin_ecef_;
  Eigen::Matrix3d ecef_to_enu_;  ///< rows: east, north, up at the origin
};

/// Earth-centred, earth-fixed coordinates of a WGS84 point, and back (Bowring's iteration, to
/// 1e-12 rad).
Eigen::Vector3d to_ecef(const Wgs84& p);
Wgs84 from_ecef(const Eigen::Vector3d& ecef);

}  // namespace pfs::geo

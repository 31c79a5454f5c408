#include "pfs/geo.hpp"

#include <cmath>
#include <stdexcept>

namespace pfs::geo {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kE2 = kWgs84F * (2.0 - kWgs84F);  // first eccentricity squared

// Rows: the unit vectors east, north, up at (lat, lon), in ECEF.
Eigen::Matrix3d enu_basis(double lat_rad, double lon_rad) {
  const double sl = std::sin(lat_rad), cl = std::cos(lat_rad);
  const double so = std::sin(lon_rad), co = std::cos(lon_rad);
  Eigen::Matrix3d m;
  m << -so, co, 0.0,             //
      -sl * co, -sl * so, cl,    //
      cl * co, cl * so, sl;
  return m;
}

}  // namespace

Eigen::Vector3d to_ecef(const Wgs84& p) {
  const double lat = p.latitude_deg * kDeg, lon = p.longitude_deg * kDeg;
  const double sl = std::sin(lat), cl = std::cos(lat);
  const double n = kWgs84A_m / std::sqrt(1.0 - kE2 * sl * sl);
  return {(n + p.altitude_m) * cl * std::cos(lon), (n + p.altitude_m) * cl * std::sin(lon),
          (n * (1.0 - kE2) + p.altitude_m) * sl};
}

Wgs84 from_ecef(const Eigen::Vector3d& e) {
  const double p = std::hypot(e.x(), e.y());
  const double lon = std::atan2(e.y(), e.x());
  // Iterate latitude from the geocentric guess; converges to 1e-12 rad in a few steps near the
  // earth's surface.
  double lat = std::atan2(e.z(), p * (1.0 - kE2));
  double h = 0.0;
  for (int i = 0; i < 10; ++i) {
    const double sl = std::sin(lat);
    const double n = kWgs84A_m / std::sqrt(1.0 - kE2 * sl * sl);
    h = std::abs(std::cos(lat)) > 1e-9 ? p / std::cos(lat) - n : std::abs(e.z()) - n * (1.0 - kE2);
    const double next = std::atan2(e.z(), p * (1.0 - kE2 * n / (n + h)));
    const bool done = std::abs(next - lat) < 1e-13;
    lat = next;
    if (done) break;
  }
  return {lat / kDeg, lon / kDeg, h};
}

EnuFrame::EnuFrame(const Wgs84& origin) : origin_(origin) {
  if (!std::isfinite(origin.latitude_deg) || !std::isfinite(origin.longitude_deg) ||
      !std::isfinite(origin.altitude_m)) {
    throw std::invalid_argument("ENU origin: non-finite latitude, longitude or altitude");
  }
  if (std::abs(origin.latitude_deg) > 90.0)
    throw std::invalid_argument("ENU origin: latitude outside [-90, 90] deg");
  if (std::abs(origin.longitude_deg) > 180.0)
    throw std::invalid_argument("ENU origin: longitude outside [-180, 180] deg");
  if (std::abs(origin.altitude_m) > 100'000.0)
    throw std::invalid_argument("ENU origin: altitude outside [-100, 100] km");
  origin_ecef_ = to_ecef(origin);
  ecef_to_enu_ = enu_basis(origin.latitude_deg * kDeg, origin.longitude_deg * kDeg);
}

Vec2 EnuFrame::to_enu(double latitude_deg, double longitude_deg) const {
  // The ellipsoid normal through (lat, lon) is P0 + h * n; it meets the plane (up = 0) at
  // h = -up(P0) / (up . n): linear in h, so exact.
  const Eigen::Vector3d p0 = to_ecef({latitude_deg, longitude_deg, 0.0}) - origin_ecef_;
  const Eigen::Matrix3d local = enu_basis(latitude_deg * kDeg, longitude_deg * kDeg);
  const Eigen::Vector3d n = local.row(2).transpose();
  const Eigen::Vector3d up = ecef_to_enu_.row(2).transpose();
  const double h = -up.dot(p0) / up.dot(n);
  const Eigen::Vector3d enu = ecef_to_enu_ * (p0 + h * n);
  return {enu.x(), enu.y()};
}

Wgs84 EnuFrame::to_wgs84(const Vec2& enu) const {
  return from_ecef(origin_ecef_ + ecef_to_enu_.transpose() * Eigen::Vector3d(enu.x(), enu.y(), 0.0));
}

double EnuFrame::convergence_rad(double latitude_deg, double longitude_deg) const {
  // The plane's east axis, seen in the local east-north plane at the point.
  const Eigen::Matrix3d local = enu_basis(latitude_deg * kDeg, longitude_deg * kDeg);
  const Eigen::Vector3d d = local * ecef_to_enu_.row(0).transpose();
  return std::atan2(d.y(), d.x());
}

double EnuFrame::yaw_in_frame(double latitude_deg, double longitude_deg, double heading_rad) const {
  return Pose2::wrap_angle(heading_rad - convergence_rad(latitude_deg, longitude_deg));
}

double EnuFrame::heading_at(const Vec2& enu, double yaw_rad) const {
  const Wgs84 p = to_wgs84(enu);
  return Pose2::wrap_angle(yaw_rad + convergence_rad(p.latitude_deg, p.longitude_deg));
}

}  // namespace pfs::geo

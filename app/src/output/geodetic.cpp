#include "output/geodetic.hpp"

#include <cmath>
#include <numbers>

namespace stepcal::app {

namespace {

constexpr double kA = 6378137.0;                  // WGS-84 semi-major axis [m]
constexpr double kF = 1.0 / 298.257223563;        // flattening
constexpr double kE2 = kF * (2.0 - kF);           // first eccentricity squared
constexpr double kRadPerDeg = std::numbers::pi / 180.0;

double prime_vertical_radius(double sin_lat) { return kA / std::sqrt(1.0 - kE2 * sin_lat * sin_lat); }

}  // namespace

Eigen::Vector3d geodetic_to_ecef(const Geodetic& g) {
  const double lat = g.lat_deg * kRadPerDeg, lon = g.lon_deg * kRadPerDeg;
  const double n = prime_vertical_radius(std::sin(lat));
  return {(n + g.h_m) * std::cos(lat) * std::cos(lon), (n + g.h_m) * std::cos(lat) * std::sin(lon),
          (n * (1.0 - kE2) + g.h_m) * std::sin(lat)};
}

Geodetic ecef_to_geodetic(const Eigen::Vector3d& p_e) {
  const double p = std::hypot(p_e.x(), p_e.y());
  const double lon = std::atan2(p_e.y(), p_e.x());
  // Fixed point of lat = atan2(z + e²·N·sin(lat), p): the form without 1/cos(lat), so it
  // stays well conditioned at the poles.
  double lat = std::atan2(p_e.z(), p * (1.0 - kE2));
  for (int i = 0; i < 8; ++i) {
    const double n = prime_vertical_radius(std::sin(lat));
    lat = std::atan2(p_e.z() + kE2 * n * std::sin(lat), p);
  }
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = prime_vertical_radius(s);
  // Height along the normal, valid at every latitude: p·cos + z·sin − a²/N.
  const double h = p * c + p_e.z() * s - kA * kA / n;
  return {lat / kRadPerDeg, lon / kRadPerDeg, h};
}

Eigen::Vector3d enu_to_ecef(const Geodetic& origin, const Eigen::Vector3d& p_n) {
  const double lat = origin.lat_deg * kRadPerDeg, lon = origin.lon_deg * kRadPerDeg;
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  // Columns: the east, north and up unit vectors of the origin in ECEF.
  Eigen::Matrix3d R_en;
  R_en << -so, -sl * co, cl * co,  //
      co, -sl * so, cl * so,       //
      0.0, cl, sl;
  return geodetic_to_ecef(origin) + R_en * p_n;
}

Geodetic enu_to_geodetic(const Geodetic& origin, const Eigen::Vector3d& p_n) {
  return ecef_to_geodetic(enu_to_ecef(origin, p_n));
}

}  // namespace stepcal::app

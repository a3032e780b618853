#pragma once
// Local ENU positions → WGS-84 latitude, longitude and ellipsoidal height, through ECEF:
// the position is placed in the tangent plane at the origin (ENU → ECEF), then converted
// to geodetic coordinates exactly, so a track kilometres long keeps its shape on a map
// (a flat-earth scaling would not lift the far points onto the curved ellipsoid).
#include <Eigen/Core>

namespace stepcal::app {

struct Geodetic {
  double lat_deg = 0.0;  // WGS-84 latitude, north positive
  double lon_deg = 0.0;  // longitude, east positive, (−180, 180]
  double h_m = 0.0;      // height above the ellipsoid
};

[[nodiscard]] Eigen::Vector3d geodetic_to_ecef(const Geodetic& g);
// Iterative (converges to far below a millimetre in a few steps anywhere, poles included).
[[nodiscard]] Geodetic ecef_to_geodetic(const Eigen::Vector3d& p_e);
// p_n: east, north, up [m] relative to `origin`.
[[nodiscard]] Eigen::Vector3d enu_to_ecef(const Geodetic& origin, const Eigen::Vector3d& p_n);
[[nodiscard]] Geodetic enu_to_geodetic(const Geodetic& origin, const Eigen::Vector3d& p_n);

}  // namespace stepcal::app

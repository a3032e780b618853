#pragma once
// A pocket-INS trajectory as a file: CSV (t_s,x_m,y_m,z_m,heading_deg,distance_m in the
// local ENU frame), GeoJSON (a FeatureCollection with one LineString of lon, lat, h) or
// GPX 1.1 (trk/trkseg/trkpt with lat, lon, ele and UTC time). GeoJSON and GPX place the
// local frame at a WGS-84 origin (output/geodetic.hpp).
#include <cstdint>
#include <optional>
#include <string>

#include <tl/expected.hpp>

#include "output/geodetic.hpp"
#include "stepcal/nav/pocket/dead_reckoning.hpp"

namespace stepcal::app {

enum class TrackFormat { csv, geojson, gpx };

// By the file's extension (.csv, .geojson or .json, .gpx); error: one line with the choices.
[[nodiscard]] tl::expected<TrackFormat, std::string> track_format_of(const std::string& path);
[[nodiscard]] bool track_format_needs_origin(TrackFormat f) noexcept;

// "LAT,LON[,H]" in degrees and metres; error: one line saying what is wrong.
[[nodiscard]] tl::expected<Geodetic, std::string> parse_origin(const std::string& text);

struct TrackFileInfo {
  std::string name;            // e.g. "walk 12, hybrid"
  std::int64_t first_ns = 0;   // device time of the walk's first sample: t_s counts from it
  std::int64_t started_unix_ns = 0;  // wall-clock time of that sample (GPX times)
  std::optional<Geodetic> origin;    // required for GeoJSON and GPX
};

// The file's whole text. Heading [deg, ENU, counter-clockwise from east] and distance
// [m, horizontal, cumulative] are those of the track's consecutive points.
[[nodiscard]] std::string track_text(const nav::pocket::Track& track, TrackFormat format, const TrackFileInfo& info);

}  // namespace stepcal::app

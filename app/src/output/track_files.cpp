#include "output/track_files.hpp"

#include "output/xml_escape.hpp"

#include <cmath>
#include <ctime>
#include <numbers>
#include <sstream>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

namespace stepcal::app {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string lower_extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot);
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// ISO 8601 UTC with milliseconds, as GPX wants it.
std::string iso_utc(std::int64_t unix_ns) {
  const std::int64_t s = unix_ns >= 0 ? unix_ns / 1'000'000'000 : (unix_ns - 999'999'999) / 1'000'000'000;
  const std::int64_t ms = (unix_ns - s * 1'000'000'000) / 1'000'000;
  const std::time_t t = static_cast<std::time_t>(s);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                     tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
}

std::string csv_text(const nav::pocket::Track& track, const TrackFileInfo& info) {
  std::string out = "t_s,x_m,y_m,z_m,heading_deg,distance_m\n";
  const auto& pts = track.points();
  double distance_m = 0.0, heading_deg = std::nan("");
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i].p_n;
    if (i > 0) {
      const Eigen::Vector2d step = (p - pts[i - 1].p_n).head<2>();
      distance_m += step.norm();
      if (step.norm() > 0.0) heading_deg = std::atan2(step.y(), step.x()) * kDegPerRad;
    }
    out += fmt::format("{:.3f},{:.4f},{:.4f},{:.4f},{},{:.4f}\n", static_cast<double>(pts[i].t_ns - info.first_ns) * 1e-9,
                       p.x(), p.y(), p.z(), std::isfinite(heading_deg) ? fmt::format("{:.2f}", heading_deg) : "",
                       distance_m);
  }
  return out;
}

std::string geojson_text(const nav::pocket::Track& track, const TrackFileInfo& info) {
  auto coords = nlohmann::json::array();
  for (const auto& pt : track.points()) {
    const Geodetic g = enu_to_geodetic(*info.origin, pt.p_n);
    // RFC 7946: longitude, latitude, height; 1e-8° is about a millimetre.
    coords.push_back({std::round(g.lon_deg * 1e8) / 1e8, std::round(g.lat_deg * 1e8) / 1e8, std::round(g.h_m * 1e3) / 1e3});
  }
  nlohmann::json feature = {{"type", "Feature"},
                            {"properties", {{"name", info.name}, {"points", track.points().size()}}},
                            {"geometry", {{"type", "LineString"}, {"coordinates", std::move(coords)}}}};
  nlohmann::json fc = {{"type", "FeatureCollection"}, {"features", nlohmann::json::array({std::move(feature)})}};
  return fc.dump(1) + "\n";
}

std::string gpx_text(const nav::pocket::Track& track, const TrackFileInfo& info) {
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<gpx version=\"1.1\" creator=\"stepcal\" xmlns=\"http://www.topografix.com/GPX/1/1\">\n";
  out += fmt::format("  <trk>\n    <name>{}</name>\n    <trkseg>\n", xml_escape(info.name));
  for (const auto& pt : track.points()) {
    const Geodetic g = enu_to_geodetic(*info.origin, pt.p_n);
    out += fmt::format("      <trkpt lat=\"{:.8f}\" lon=\"{:.8f}\"><ele>{:.3f}</ele><time>{}</time></trkpt>\n", g.lat_deg,
                       g.lon_deg, g.h_m, iso_utc(info.started_unix_ns + (pt.t_ns - info.first_ns)));
  }
  out += "    </trkseg>\n  </trk>\n</gpx>\n";
  return out;
}

}  // namespace

tl::expected<TrackFormat, std::string> track_format_of(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".csv") return TrackFormat::csv;
  if (ext == ".geojson" || ext == ".json") return TrackFormat::geojson;
  if (ext == ".gpx") return TrackFormat::gpx;
  return tl::unexpected(fmt::format("--out {}: the extension says the format: .csv, .geojson or .gpx", path));
}

bool track_format_needs_origin(TrackFormat f) noexcept { return f != TrackFormat::csv; }

tl::expected<Geodetic, std::string> parse_origin(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string field; std::getline(ss, field, ',');) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(field, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < field.size() && field[used] == ' ') ++used;
    if (field.empty() || used != field.size() || !std::isfinite(x)) {
      return tl::unexpected(fmt::format("--origin '{}': '{}' is not a number; give LAT,LON[,H] in degrees and metres, "
                                        "e.g. --origin 52.2297,21.0122,110",
                                        text, field));
    }
    v.push_back(x);
  }
  if (v.size() < 2 || v.size() > 3 || (!text.empty() && text.back() == ',')) {
    return tl::unexpected(fmt::format("--origin '{}': give LAT,LON[,H] in degrees and metres, e.g. --origin "
                                      "52.2297,21.0122,110",
                                      text));
  }
  if (std::abs(v[0]) > 90.0) return tl::unexpected(fmt::format("--origin: latitude {} is outside -90..90 degrees", v[0]));
  if (std::abs(v[1]) > 180.0) {
    return tl::unexpected(fmt::format("--origin: longitude {} is outside -180..180 degrees", v[1]));
  }
  return Geodetic{v[0], v[1], v.size() == 3 ? v[2] : 0.0};
}

std::string track_text(const nav::pocket::Track& track, TrackFormat format, const TrackFileInfo& info) {
  switch (format) {
    case TrackFormat::csv: return csv_text(track, info);
    case TrackFormat::geojson: return geojson_text(track, info);
    case TrackFormat::gpx: return gpx_text(track, info);
  }
  return {};
}

}  // namespace stepcal::app

#include "plot/evaluation_plots.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <system_error>
#include <variant>

#include <Eigen/Geometry>
#include <fmt/core.h>

namespace stepcal::app::plot {

namespace {

namespace cal = nav::calibration;

// One colour per mode in every figure, so that the legends read alike.
std::string mode_colour(cal::Mode m) {
  switch (m) {
    case cal::Mode::universal: return "#999999";
    case cal::Mode::manual: return "#E69F00";
    case cal::Mode::offset: return "#009E73";
    case cal::Mode::full: return "#0072B2";
    case cal::Mode::hybrid: return "#D55E00";
  }
  return "#000000";
}

std::string name(cal::Mode m) { return std::string(cal::mode_name(m)); }

std::string prefixed(const std::string& prefix, const std::string& title) {
  return prefix.empty() ? title : prefix + ": " + title;
}

double seconds_since(std::int64_t t_ns, std::int64_t t0_ns) { return 1e-9 * static_cast<double>(t_ns - t0_ns); }

std::optional<Figure> trajectory(const PocketRun& run, const std::string& prefix) {
  Chart c;
  c.title = prefixed(prefix, "trajectory, top view");
  c.x.label = "east [m]";
  c.y.label = "north [m]";
  c.equal_scale = true;
  const bool aligned = run.match && !run.match->matches.empty() && !run.points.empty();
  for (const ModeReport& m : run.modes) {
    if (!m.run || m.run->track.points().empty()) continue;
    // The metrics compare directions after turning the estimate by the heading
    // alignment; the plot does the same and starts the track at the first point.
    double angle = 0.0;
    Eigen::Vector2d from = Eigen::Vector2d::Zero(), to = Eigen::Vector2d::Zero();
    if (aligned) {
      const auto& first = run.match->matches.front();
      from = m.run->track.at(first.t_ns).head<2>();
      to = run.points[first.point].p_n.head<2>();
      if (m.metrics) angle = m.metrics->heading_alignment_deg * std::numbers::pi / 180.0;
    }
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(angle).toRotationMatrix();
    Series s;
    s.label = name(m.mode);
    s.color = mode_colour(m.mode);
    for (const auto& p : m.run->track.points()) {
      const Eigen::Vector2d q = R * (p.p_n.head<2>() - from) + to;
      s.x.push_back(q.x());
      s.y.push_back(q.y());
    }
    c.series.push_back(std::move(s));
  }
  if (c.series.empty()) return std::nullopt;
  if (!run.points.empty()) {
    Series gt;
    gt.label = "ground-truth points";
    gt.kind = SeriesKind::markers;
    gt.color = "#000000";
    gt.marker_radius_px = 4.0;
    // Points above each other (the same spot on several floors) share one label, or the
    // names would be printed on top of each other.
    constexpr double kSameSpotM = 1.0;
    std::vector<int> cluster(run.points.size(), -1);
    for (std::size_t i = 0; i < run.points.size(); ++i) {
      const auto& p = run.points[i];
      gt.x.push_back(p.p_n.x());
      gt.y.push_back(p.p_n.y());
      std::size_t first = i;
      for (std::size_t j = 0; j < i; ++j) {
        if ((run.points[j].p_n - p.p_n).head<2>().norm() < kSameSpotM) {
          first = static_cast<std::size_t>(cluster[j]);
          break;
        }
      }
      cluster[i] = static_cast<int>(first);
      gt.point_labels.push_back(first == i ? p.id : std::string());
    }
    for (std::size_t i = 0; i < run.points.size(); ++i) {
      std::size_t n = 0;
      for (std::size_t j = i; j < run.points.size(); ++j) {
        if (cluster[j] == static_cast<int>(i)) ++n;
      }
      if (n > 1) gt.point_labels[i] = fmt::format("{} +{}", run.points[i].id, n - 1);
    }
    c.series.push_back(std::move(gt));
  }
  c.note = aligned ? "Each track is turned by its heading alignment and starts at the first ground-truth point, as in "
                     "the metrics."
                   : "The pocket INS's own frame (no ground truth given).";
  return Figure{"trajectory.svg", std::move(c)};
}

std::optional<Figure> height(const PocketRun& run, const std::string& prefix) {
  Chart c;
  c.title = prefixed(prefix, "height over time");
  c.x.label = "time since the start [s]";
  c.y.label = "up [m]";
  c.legend = Chart::LegendAt::top_left;
  const std::int64_t t0 = run.pocket_summary.first_ns;
  const bool aligned = run.match && !run.match->matches.empty() && !run.points.empty();
  for (const ModeReport& m : run.modes) {
    if (!m.run || m.run->track.points().empty()) continue;
    // Heights relative to the first point, as e_h takes them.
    double shift = 0.0;
    if (aligned) {
      const auto& first = run.match->matches.front();
      shift = run.points[first.point].p_n.z() - m.run->track.at(first.t_ns).z();
    }
    Series s;
    s.label = name(m.mode);
    s.kind = SeriesKind::step;
    s.color = mode_colour(m.mode);
    for (const auto& p : m.run->track.points()) {
      s.x.push_back(seconds_since(p.t_ns, t0));
      s.y.push_back(p.p_n.z() + shift);
    }
    c.series.push_back(std::move(s));
  }
  if (c.series.empty()) return std::nullopt;
  if (aligned) {
    Series gt;
    gt.label = "ground-truth points";
    gt.kind = SeriesKind::markers;
    gt.color = "#000000";
    gt.marker_radius_px = 4.0;
    for (const auto& mt : run.match->matches) {
      gt.x.push_back(seconds_since(mt.t_ns, t0));
      gt.y.push_back(run.points[mt.point].p_n.z());
    }
    c.series.push_back(std::move(gt));
  }
  return Figure{"height.svg", std::move(c)};
}

std::optional<Figure> step_length_fit(const PocketRun& run, const std::string& prefix) {
  // Every mode pairs the same strides; take the full mode's samples (its outliers are
  // the fit's), else the first mode with any.
  const cal::ModeRun* source = nullptr;
  for (const ModeReport& m : run.modes) {
    if (!m.run || m.run->samples.empty()) continue;
    if (source == nullptr || m.mode == cal::Mode::full) source = &*m.run;
  }
  if (source == nullptr) return std::nullopt;
  Chart c;
  c.title = prefixed(prefix, "step-length model: thigh amplitude against foot stride");
  c.x.label = "thigh pitch amplitude \xCE\x94\xCE\xB8 [deg]";
  c.y.label = "stride length from the foot INS [m]";
  c.legend = Chart::LegendAt::top_left;
  Series used, excluded;
  used.label = "strides used";
  used.kind = SeriesKind::markers;
  used.color = "#333333";
  used.marker_radius_px = 2.2;
  used.opacity = 0.6;
  excluded.label = "strides excluded (stairs, turns, outliers, ...)";
  excluded.kind = SeriesKind::markers;
  excluded.color = "#bbbbbb";
  excluded.marker_radius_px = 2.2;
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  for (const auto& s : source->samples) {
    Series& into = s.excluded == cal::Exclusion::none ? used : excluded;
    into.x.push_back(s.amplitude_deg);
    into.y.push_back(s.length_m);
    if (s.excluded == cal::Exclusion::none) {
      lo = std::min(lo, s.amplitude_deg);
      hi = std::max(hi, s.amplitude_deg);
    }
  }
  if (!(lo < hi)) {
    for (const auto& s : source->samples) {
      lo = std::min(lo, s.amplitude_deg);
      hi = std::max(hi, s.amplitude_deg);
    }
  }
  if (!excluded.x.empty()) c.series.push_back(std::move(excluded));
  c.series.push_back(std::move(used));
  for (const ModeReport& m : run.modes) {
    if (!m.run) continue;
    const auto& model = m.run->result.model;
    Series line;
    line.label = fmt::format("{}: s = {:.4f}\xC2\xB7\xCE\x94\xCE\xB8 {} {:.3f}", name(m.mode), model.slope_m_per_deg,
                             model.offset_m < 0 ? "\xE2\x88\x92" : "+", std::fabs(model.offset_m));
    line.color = mode_colour(m.mode);
    line.width_px = 2.0;
    line.dashed = m.mode == cal::Mode::universal;
    line.x = {lo, hi};
    line.y = {model.stride_m(lo), model.stride_m(hi)};
    c.series.push_back(std::move(line));
  }
  c.note = "Lines: the model each mode ended the walk with.";
  return Figure{"step_length_fit.svg", std::move(c)};
}

std::optional<Figure> offset_convergence(const PocketRun& run, const std::string& prefix) {
  Chart c;
  c.title = prefixed(prefix, "offset calibration over time");
  c.x.label = "time since the start [s]";
  c.y.label = "offset b in use [m]";
  c.legend = Chart::LegendAt::bottom_right;
  const std::int64_t t0 = run.pocket_summary.first_ns;
  std::int64_t t_end = run.pocket_summary.last_ns;
  Series converged;
  converged.label = "converged";
  converged.kind = SeriesKind::markers;
  converged.color = "#000000";
  converged.marker_radius_px = 4.5;
  for (const ModeReport& m : run.modes) {
    if (!m.run || (m.mode != cal::Mode::offset && m.mode != cal::Mode::hybrid)) continue;
    Series s;
    s.label = name(m.mode);
    s.kind = SeriesKind::step;
    s.color = mode_colour(m.mode);
    s.width_px = 2.0;
    s.x.push_back(0.0);
    s.y.push_back(m.run->initial_model.offset_m);
    for (const auto& e : m.run->events) {
      if (const auto* change = std::get_if<cal::ModelChange>(&e)) {
        s.x.push_back(seconds_since(change->t_ns, t0));
        s.y.push_back(change->model.offset_m);
      } else if (const auto* done = std::get_if<cal::OffsetConverged>(&e)) {
        converged.x.push_back(seconds_since(done->t_ns, t0));
        converged.y.push_back(done->offset_m);
      }
    }
    s.x.push_back(seconds_since(std::max(t_end, t0), t0));
    s.y.push_back(s.y.back());
    c.series.push_back(std::move(s));
  }
  if (c.series.empty()) return std::nullopt;
  if (!converged.x.empty()) c.series.push_back(std::move(converged));
  // The full calibration's offset, for reference.
  for (const ModeReport& m : run.modes) {
    if (!m.run || m.mode != cal::Mode::full) continue;
    Series ref;
    ref.label = fmt::format("full calibration b = {:.3f} m", m.run->result.model.offset_m);
    ref.color = mode_colour(m.mode);
    ref.dashed = true;
    ref.x = {0.0, seconds_since(std::max(t_end, t0), t0)};
    ref.y = {m.run->result.model.offset_m, m.run->result.model.offset_m};
    c.series.push_back(std::move(ref));
  }
  return Figure{"offset_convergence.svg", std::move(c)};
}

std::optional<Figure> cdf_e_d(const PocketRun& run, const std::string& prefix) {
  Chart c;
  c.title = prefixed(prefix, "distance error between ground-truth points");
  c.x.label = "e_d [m]";
  c.y.label = "cumulative fraction of point pairs";
  c.y.min = 0.0;
  c.y.max = 1.0;
  c.x.min = 0.0;
  c.legend = Chart::LegendAt::bottom_right;
  for (const ModeReport& m : run.modes) {
    if (!m.metrics || m.metrics->e_d_m.cdf.empty()) continue;
    Series s;
    s.label = fmt::format("{} (Q3 {:.2f} m)", name(m.mode), m.metrics->e_d_m.q3);
    s.kind = SeriesKind::step;
    s.color = mode_colour(m.mode);
    s.width_px = 2.0;
    s.x.push_back(0.0);
    s.y.push_back(0.0);
    for (const auto& p : m.metrics->e_d_m.cdf) {
      s.x.push_back(p.value);
      s.y.push_back(p.fraction);
    }
    c.series.push_back(std::move(s));
  }
  if (c.series.empty()) return std::nullopt;
  return Figure{"cdf_e_d.svg", std::move(c)};
}

}  // namespace

std::vector<Figure> evaluation_figures(const PocketRun& run, const std::string& title_prefix) {
  std::vector<Figure> out;
  for (auto f : {trajectory(run, title_prefix), height(run, title_prefix), step_length_fit(run, title_prefix),
                 offset_convergence(run, title_prefix), cdf_e_d(run, title_prefix)}) {
    if (f) out.push_back(std::move(*f));
  }
  return out;
}

tl::expected<std::vector<std::string>, std::string> write_evaluation_plots(const PocketRun& run, const std::string& dir,
                                                                           const std::string& title_prefix) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return tl::unexpected(fmt::format("{}: cannot create the folder ({}); choose another --plot folder", dir, ec.message()));
  std::vector<std::string> written;
  for (const Figure& f : evaluation_figures(run, title_prefix)) {
    const fs::path path = fs::path(dir) / f.file;
    const fs::path tmp = fs::path(dir) / ("." + f.file + ".tmp");
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out << render_svg(f.chart);
      out.close();
      if (!out) {
        fs::remove(tmp, ec);
        return tl::unexpected(fmt::format("{}: cannot write (disk full or no permission?)", path.string()));
      }
    }
    fs::rename(tmp, path, ec);
    if (ec) return tl::unexpected(fmt::format("{}: cannot replace the file ({})", path.string(), ec.message()));
    written.push_back(path.string());
  }
  return written;
}

}  // namespace stepcal::app::plot

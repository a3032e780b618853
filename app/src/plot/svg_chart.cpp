#include "plot/svg_chart.hpp"

#include "output/xml_escape.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

namespace stepcal::app::plot {

namespace {

// Colour-blind-safe palette (Okabe–Ito order), black last.
const char* const kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"};

double step_for(double span, int target) {
  const double raw = span / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * mag;
}

std::string tick_text(double v, double step) {
  // As many decimals as the step needs, never "-0".
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  if (std::fabs(v) < step * 1e-6) v = 0.0;
  return fmt::format("{:.{}f}", v, std::clamp(decimals, 0, 6));
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  [[nodiscard]] bool empty() const { return !(lo <= hi); }
};

// The range of an axis: fixed ends where given, otherwise the data padded out to ticks.
Range axis_range(const Axis& a, Range data) {
  if (data.empty()) data = {0.0, 1.0};
  if (a.min) data.lo = *a.min;
  if (a.max) data.hi = *a.max;
  if (data.hi - data.lo < 1e-12) {
    const double pad = std::max(1e-3, std::fabs(data.lo) * 0.1);
    data.lo -= pad;
    data.hi += pad;
  }
  const double step = step_for(data.hi - data.lo, 6);
  if (!a.min) data.lo = std::floor(data.lo / step + 1e-9) * step;
  if (!a.max) data.hi = std::ceil(data.hi / step - 1e-9) * step;
  return data;
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return ticks;
  const double step = step_for(hi - lo, target);
  // Multiples of the step, not a running sum (which would drift off the round values).
  const double first = std::ceil(lo / step - 1e-9);
  for (double k = first; k * step <= hi + step * 1e-9; k += 1.0) ticks.push_back(k * step);
  return ticks;
}

std::string render_svg(const Chart& c) {
  // Plot area inside margins for the tick labels, axis labels, title and note.
  const double left = 72, right = 20, top = c.title.empty() ? 20 : 44, bottom = c.note.empty() ? 56 : 74;
  const double pw = c.width_px - left - right, ph = c.height_px - top - bottom;

  Range xr, yr;
  for (const auto& s : c.series) {
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xr.add(s.x[i]);
      yr.add(s.y[i]);
    }
  }
  xr = axis_range(c.x, xr);
  yr = axis_range(c.y, yr);
  if (c.equal_scale) {
    // Widen the axis with fewer pixels per unit's counterpart so that both scales match.
    const double sx = pw / (xr.hi - xr.lo), sy = ph / (yr.hi - yr.lo);
    if (sx > sy) {
      const double extra = (pw / sy - (xr.hi - xr.lo)) / 2;
      xr.lo -= extra;
      xr.hi += extra;
    } else {
      const double extra = (ph / sx - (yr.hi - yr.lo)) / 2;
      yr.lo -= extra;
      yr.hi += extra;
    }
  }
  const auto X = [&](double v) { return left + (v - xr.lo) / (xr.hi - xr.lo) * pw; };
  const auto Y = [&](double v) { return top + ph - (v - yr.lo) / (yr.hi - yr.lo) * ph; };

  std::string out;
  out += fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      c.width_px, c.height_px);
  if (!c.title.empty()) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"26\" text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\">{}</text>\n",
                       left + pw / 2, xml_escape(c.title));
  }

  // Grid, ticks and tick labels.
  out += "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  const auto xt = nice_ticks(xr.lo, xr.hi), yt = nice_ticks(yr.lo, yr.hi);
  for (double v : xt) out += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\"/>\n", X(v), top, top + ph);
  for (double v : yt) out += fmt::format("<line x1=\"{1:.1f}\" y1=\"{0:.1f}\" x2=\"{2:.1f}\" y2=\"{0:.1f}\"/>\n", Y(v), left, left + pw);
  out += "</g>\n";
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0, ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double v : xt) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", X(v), top + ph + 16,
                       tick_text(v, xstep));
  }
  for (double v : yt) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", left - 6, Y(v) + 4,
                       tick_text(v, ystep));
  }
  out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#333333\"/>\n",
                     left, top, pw, ph);
  out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", left + pw / 2, top + ph + 36,
                     xml_escape(c.x.label));
  out += fmt::format("<text transform=\"translate({:.1f},{:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n", 18.0,
                     top + ph / 2, xml_escape(c.y.label));
  if (!c.note.empty()) {
    out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"10\" fill=\"#555555\">{}</text>\n", left,
                       c.height_px - 10.0, xml_escape(c.note));
  }

  // The series, clipped to the plot area.
  out += fmt::format("<clipPath id=\"plot\"><rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\"/></clipPath>\n",
                     left, top, pw, ph);
  out += "<g clip-path=\"url(#plot)\">\n";
  std::size_t next_colour = 0;
  std::vector<std::string> colours;
  for (const auto& s : c.series) {
    const std::string colour = s.color.empty() ? kPalette[next_colour++ % std::size(kPalette)] : s.color;
    colours.push_back(colour);
    const std::size_t n = std::min(s.x.size(), s.y.size());
    if (s.kind == SeriesKind::markers) {
      out += fmt::format("<g fill=\"{}\" fill-opacity=\"{:.2f}\">\n", colour, s.opacity);
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        out += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.1f}\"/>\n", X(s.x[i]), Y(s.y[i]), s.marker_radius_px);
        if (i < s.point_labels.size() && !s.point_labels[i].empty()) {
          out += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" font-size=\"10\" fill=\"#222222\">{}</text>\n",
                             X(s.x[i]) + s.marker_radius_px + 2, Y(s.y[i]) - s.marker_radius_px - 1,
                             xml_escape(s.point_labels[i]));
        }
      }
      out += "</g>\n";
      continue;
    }
    std::string d;
    bool pen_down = false;
    double last_y = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        pen_down = false;  // a gap in the data is a gap in the line
        continue;
      }
      if (pen_down && s.kind == SeriesKind::step) d += fmt::format(" L{:.2f},{:.2f}", X(s.x[i]), Y(last_y));
      d += fmt::format("{}{:.2f},{:.2f}", pen_down ? " L" : " M", X(s.x[i]), Y(s.y[i]));
      pen_down = true;
      last_y = s.y[i];
    }
    if (d.empty()) continue;
    out += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.1f}\" stroke-opacity=\"{:.2f}\" "
                       "stroke-linejoin=\"round\"{}/>\n",
                       d.substr(1), colour, s.width_px, s.opacity, s.dashed ? " stroke-dasharray=\"6,4\"" : "");
  }
  out += "</g>\n";

  // The legend: a box with a sample of each labelled series.
  std::vector<std::size_t> shown;
  for (std::size_t i = 0; i < c.series.size(); ++i) {
    if (!c.series[i].label.empty()) shown.push_back(i);
  }
  if (!shown.empty()) {
    std::size_t longest = 0;
    for (std::size_t i : shown) longest = std::max(longest, c.series[i].label.size());
    const double lw = 40 + 7.0 * static_cast<double>(longest), lh = 8 + 18.0 * static_cast<double>(shown.size());
    const double lx = c.legend == Chart::LegendAt::top_left ? left + 10 : left + pw - lw - 10;
    const double ly = c.legend == Chart::LegendAt::bottom_right ? top + ph - lh - 10 : top + 10;
    out += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"white\" "
                       "fill-opacity=\"0.9\" stroke=\"#999999\"/>\n",
                       lx, ly, lw, lh);
    for (std::size_t k = 0; k < shown.size(); ++k) {
      const Series& s = c.series[shown[k]];
      const double y = ly + 16 + 18.0 * static_cast<double>(k);
      if (s.kind == SeriesKind::markers) {
        out += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\" fill=\"{}\"/>\n", lx + 18, y - 4,
                           s.marker_radius_px, colours[shown[k]]);
      } else {
        out += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"{}\" stroke-width=\"{:.1f}\"{}/>\n",
                           lx + 8, y - 4, lx + 28, y - 4, colours[shown[k]], std::max(2.0, s.width_px),
                           s.dashed ? " stroke-dasharray=\"6,4\"" : "");
      }
      out += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{}</text>\n", lx + 34, y, xml_escape(s.label));
    }
  }
  out += "</svg>\n";
  return out;
}

}  // namespace stepcal::app::plot

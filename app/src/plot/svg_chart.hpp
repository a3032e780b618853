#pragma once
// A small SVG chart writer for the evaluation figures: x/y axes with "nice" ticks
// (1, 2, 5 × 10^k), grid, axis labels with units, a title, a legend, and series drawn
// as lines, steps (an empirical CDF, a parameter over time) or markers with optional
// labels (ground-truth points). Equal scaling of x and y is available for maps. The
// output is plain SVG 1.1 that rsvg-convert and browsers render alike.

#include <optional>
#include <string>
#include <vector>

namespace stepcal::app::plot {

enum class SeriesKind {
  line,     // points joined in order
  step,     // horizontal then vertical (value holds until the next x)
  markers,  // a circle per point
};

struct Series {
  std::string label;  // in the legend; empty = not in the legend
  SeriesKind kind = SeriesKind::line;
  std::vector<double> x, y;
  std::vector<std::string> point_labels;  // markers: text beside each point (optional)
  std::string color;     // CSS colour; empty = the next of the palette
  double width_px = 1.6;
  bool dashed = false;
  double marker_radius_px = 3.0;
  double opacity = 1.0;
};

struct Axis {
  std::string label;  // with the unit, e.g. "east [m]"
  std::optional<double> min, max;  // fixed range; otherwise from the data (padded to ticks)
};

struct Chart {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  int width_px = 760, height_px = 520;
  bool equal_scale = false;  // one metre is as long in x as in y (maps)
  enum class LegendAt { top_left, top_right, bottom_right } legend = LegendAt::top_right;
  std::string note;  // one line of small text under the plot (e.g. the data's source)
};

// Ticks covering [lo, hi]: about `target` values on a 1-2-5 step.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 6);

// The SVG document. Non-finite points are left out; a chart with no data still gets
// its axes (range 0..1).
[[nodiscard]] std::string render_svg(const Chart& chart);

}  // namespace stepcal::app::plot

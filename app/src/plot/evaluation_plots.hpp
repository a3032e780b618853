#pragma once
// The evaluation figures of a processed walk, as SVG charts (cf. the paper's figures):
//   trajectory.svg          top view of each mode's track with the ground-truth points
//                           (Fig. 12); with points, each track is turned and shifted onto
//                           the first point the way the metrics align it
//   height.svg              each mode's height over time with the points' true heights
//   step_length_fit.svg     Δθ against the foot INS's stride length, with each mode's
//                           line s = a·Δθ + b (Fig. 5/6)
//   offset_convergence.svg  the offset b in use over time for offset and hybrid (Fig. 2)
//   cdf_e_d.svg             the empirical CDF of e_d per mode (Fig. 11); needs points
// A figure without data for it (no foot IMU, no ground truth) is not written.

#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "format/pocket_report.hpp"
#include "plot/svg_chart.hpp"

namespace stepcal::app::plot {

struct Figure {
  std::string file;  // e.g. "trajectory.svg"
  Chart chart;
};

// The charts for `run` (only those it has data for). `title_prefix` goes before each
// title, e.g. "walk 7".
[[nodiscard]] std::vector<Figure> evaluation_figures(const PocketRun& run, const std::string& title_prefix = "");

// Writes them into `dir` (created if missing; each file replaced atomically). Returns the
// paths written, or one line naming the file that could not be written.
tl::expected<std::vector<std::string>, std::string> write_evaluation_plots(const PocketRun& run, const std::string& dir,
                                                                           const std::string& title_prefix = "");

}  // namespace stepcal::app::plot

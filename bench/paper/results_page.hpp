#pragma once
// docs/results.md and its figure from one run of the paper experiment and the foot INS on
// the real recordings. Plain text in, so the page is the same for the same numbers.
#include <optional>
#include <string>
#include <vector>

#include "paper_experiment.hpp"
#include "real_foot_data.hpp"

namespace stepcal::bench {

inline constexpr const char* kCdfFigure = "figures/paper_cdf_e_d.svg";           // under docs/
inline constexpr const char* kCdfZoomFigure = "figures/paper_cdf_e_d_zoom.svg";  // e_d ≤ 1.5 m

// The whole page (Markdown).
[[nodiscard]] std::string results_markdown(const PaperRun& run, const std::vector<FootDatasetResult>& foot);

// The pooled CDF of e_d per mode (SVG); with x_max_m, that part of it enlarged.
[[nodiscard]] std::string cdf_svg(const PaperRun& run, std::optional<double> x_max_m = std::nullopt);

}  // namespace stepcal::bench

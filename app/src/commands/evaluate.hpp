#pragma once
// `stepcal evaluate --walk ID --gt points.csv [--mode all|...] [--json]`: the paper's
// Table 3 for a stored walk: e_d (mean ± std, Q3), e_psi and e_h per mode at the
// ground-truth points, where the walker stopped. The same evaluation as `stepcal pocket
// --gt`; the metrics are stored as results.
#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace stepcal::app {

struct EvaluateOptions {
  std::string db;
  std::int64_t walk_id = 0;
  std::string gt;  // ground-truth points CSV
  std::string mode = "all";
  std::optional<double> known_distance_m;
  bool json = false;
};

CLI::App* add_evaluate_command(CLI::App& parent, EvaluateOptions& options);
int run_evaluate(const EvaluateOptions& options);

}  // namespace stepcal::app

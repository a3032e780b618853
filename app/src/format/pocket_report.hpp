#pragma once
// What `stepcal pocket` found (analysis/pocket_run.hpp), and its two presentations: a text report (parameters
// with their quality, distances, and with ground truth the paper's Table 3 layout) and
// one JSON object.

#include <string>

#include <nlohmann/json.hpp>

#include "analysis/pocket_run.hpp"

namespace stepcal::app {

[[nodiscard]] std::string pocket_report_text(const PocketRun& run);
// single: the one mode's keys also at the top level.
[[nodiscard]] nlohmann::json pocket_report_json(const PocketRun& run, bool single);

}  // namespace stepcal::app

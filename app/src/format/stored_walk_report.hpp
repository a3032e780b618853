#pragma once
// The report of a stored walk's analysis (process, evaluate): that of `stepcal pocket`
// (format/pocket_report.hpp) with what the database added: which walk and user, the
// profile used, each mode's parameters and the ids of the stored result rows.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/stored_walk_analysis.hpp"

namespace stepcal::app {

// single: one mode, its keys also at the top level (as `stepcal pocket --json`).
[[nodiscard]] nlohmann::json stored_report_json(const StoredAnalysis& analysis, const StoredAnalysisRequest& request,
                                                const std::vector<std::int64_t>& result_ids, bool single);
// The walk and profile lines, the pocket report, the stored result ids.
[[nodiscard]] std::string stored_report_text(const StoredAnalysis& analysis, const std::vector<std::int64_t>& result_ids);

[[nodiscard]] nlohmann::json walk_summary_json(const storage::Walk& walk);
[[nodiscard]] nlohmann::json profile_json(const std::optional<storage::Profile>& profile);

}  // namespace stepcal::app

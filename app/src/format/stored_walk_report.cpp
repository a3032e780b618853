#include "format/stored_walk_report.hpp"

#include <fmt/core.h>

#include "format/pocket_report.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

nlohmann::json walk_summary_json(const storage::Walk& w) {
  return {{"id", w.id},
          {"user", w.user_name},
          {"status", storage::walk_status_name(w.status)},
          {"source", storage::walk_source_name(w.source)},
          {"started_utc", format_utc(w.started_unix_ns)},
          {"duration_s", static_cast<double>(w.duration_ns) * 1e-9}};
}

nlohmann::json profile_json(const std::optional<storage::Profile>& p) {
  if (!p) return nullptr;
  return {{"id", p->id},
          {"slope_m_per_deg", p->slope_m_per_deg},
          {"offset_m", p->offset_m},
          {"n_strides", p->n_strides},
          {"source_walk_id", json_or_null(p->source_walk_id)},
          {"created_utc", format_utc(p->created_unix_ns)}};
}

nlohmann::json stored_report_json(const StoredAnalysis& a, const StoredAnalysisRequest& rq,
                                  const std::vector<std::int64_t>& ids, bool single) {
  nlohmann::json j = pocket_report_json(a.run, single);
  j["walk"] = walk_summary_json(a.walk);
  j["profile"] = profile_json(a.profile);
  for (std::size_t i = 0; i < a.run.modes.size(); ++i) {
    auto& m = j["modes"][i];
    m["parameters"] = mode_parameters(a.run.modes[i], a, rq);
    m["result_id"] = i < ids.size() && ids[i] != 0 ? nlohmann::json(ids[i]) : nlohmann::json(nullptr);
  }
  if (single && a.run.modes.size() == 1) {
    j["parameters"] = j["modes"][0]["parameters"];
    j["result_id"] = j["modes"][0]["result_id"];
  }
  return j;
}

std::string stored_report_text(const StoredAnalysis& a, const std::vector<std::int64_t>& ids) {
  const auto& w = a.walk;
  std::string out = fmt::format("walk {} of {} ({}, {}, started {}, {})\n", w.id, w.user_name,
                                storage::walk_status_name(w.status), storage::walk_source_name(w.source),
                                format_utc(w.started_unix_ns), format_duration(w.duration_ns));
  if (a.profile) {
    out += fmt::format("profile {}: a = {:.5f} m/deg, b = {:.4f} m (full calibration of {}, {} strides)\n", a.profile->id,
                       a.profile->slope_m_per_deg, a.profile->offset_m,
                       a.profile->source_walk_id ? fmt::format("walk {}", *a.profile->source_walk_id) : "a removed walk",
                       a.profile->n_strides);
  } else {
    out += fmt::format("profile: none for {} yet\n", w.user_name);
  }
  out += pocket_report_text(a.run);
  std::string stored;
  for (std::size_t i = 0; i < a.run.modes.size() && i < ids.size(); ++i) {
    if (ids[i] == 0) continue;
    stored += fmt::format("{}{} #{}", stored.empty() ? "" : ", ", nav::calibration::mode_name(a.run.modes[i].mode), ids[i]);
  }
  if (!stored.empty()) out += fmt::format("\nresults stored: {} (see stepcal walks show {})\n", stored, w.id);
  return out;
}

}  // namespace stepcal::app

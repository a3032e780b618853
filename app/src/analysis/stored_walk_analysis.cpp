#include "analysis/stored_walk_analysis.hpp"

#include <algorithm>

#include <fmt/core.h>

#include "analysis/stored_walk_samples.hpp"
#include "exit_codes.hpp"
#include "format/pocket_report.hpp"
#include "stepcal/storage/results.hpp"

namespace stepcal::app {

namespace cal = nav::calibration;

namespace {

bool needs_foot(cal::Mode m, bool fixed_full) {
  switch (m) {
    case cal::Mode::universal:
    case cal::Mode::manual: return false;
    case cal::Mode::full: return !fixed_full;
    case cal::Mode::offset:
    case cal::Mode::hybrid: return true;
  }
  return true;
}

}  // namespace

tl::expected<StoredAnalysis, AnalysisError> analyse_stored_walk(storage::Database& db, std::int64_t walk_id,
                                                                const StoredAnalysisRequest& rq) {
  auto walk = walk_to_analyse(db, walk_id);
  if (!walk) return tl::unexpected(walk.error());
  auto has_pocket = walk_has_role(db, walk_id, storage::Role::pocket);
  if (!has_pocket) return tl::unexpected(has_pocket.error());
  if (!*has_pocket) {
    return tl::unexpected(AnalysisError{
        kExitFailure, fmt::format("walk {} has no pocket (thigh) IMU data; the pocket INS needs it: record or import "
                                  "the walk with --pocket",
                                  walk_id)});
  }
  auto has_foot = walk_has_role(db, walk_id, storage::Role::foot);
  if (!has_foot) return tl::unexpected(has_foot.error());

  StoredAnalysis out;
  out.walk = *walk;
  if (rq.use_profile) {
    auto p = storage::current_profile(db, walk->user_id);
    if (!p) return tl::unexpected(storage_failure(p.error()));
    out.profile = *p;
  }

  AnalysisOptions ao;
  ao.modes = rq.modes;
  ao.known_distance_m = rq.known_distance_m;
  ao.points = rq.points;
  ao.gt_name = rq.gt_name;
  if (out.profile) {
    ao.slope_m_per_deg = out.profile->slope_m_per_deg;
    ao.offset_m = out.profile->offset_m;
    ao.hybrid_note = fmt::format("slope and start offset from {}'s calibration profile {}", walk->user_name,
                                 out.profile->id);
  } else {
    ao.skip[cal::Mode::hybrid] = fmt::format("{} has no trustworthy calibration yet: run stepcal calibrate --walk ID on "
                                             "a walk with speed changes",
                                             walk->user_name);
  }
  if (!*has_foot) {
    for (cal::Mode m : rq.modes) {
      if (needs_foot(m, out.profile.has_value()) && !ao.skip.count(m)) {
        ao.skip[m] = fmt::format("walk {} has no foot IMU data, which {} calibrates from", walk_id, cal::mode_name(m));
      }
    }
  }
  if (std::find(rq.modes.begin(), rq.modes.end(), cal::Mode::manual) != rq.modes.end() && !rq.known_distance_m) {
    ao.skip[cal::Mode::manual] = "needs the distance walked: --known-distance D [m]";
  }
  if (!rq.tolerate_skips) {
    for (cal::Mode m : rq.modes) {
      if (auto it = ao.skip.find(m); it != ao.skip.end()) {
        return tl::unexpected(AnalysisError{kExitFailure, fmt::format("--mode {}: {}", cal::mode_name(m), it->second)});
      }
    }
  }
  if (rq.on_progress) {
    const auto total = static_cast<std::uint64_t>(std::max<std::int64_t>(walk->samples, 0));
    ao.on_progress = [&rq, total](std::uint64_t done) { rq.on_progress(std::min(done, total), total); };
  }
  auto run = analyse_walk(stored_walk_samples(db, walk_id, storage::Role::pocket),
                          *has_foot ? stored_walk_samples(db, walk_id, storage::Role::foot) : SampleSource{}, ao);
  if (!run) return tl::unexpected(run.error());
  out.run = std::move(*run);
  return out;
}

nlohmann::json mode_parameters(const ModeReport& m, const StoredAnalysis& a, const StoredAnalysisRequest& rq) {
  nlohmann::json p = nlohmann::json::object();
  if (!m.run) return p;
  const auto& model = m.run->result.model;
  p["slope_m_per_deg"] = model.slope_m_per_deg;
  p["offset_m"] = model.offset_m;
  p["initial_slope_m_per_deg"] = m.run->initial_model.slope_m_per_deg;
  p["initial_offset_m"] = m.run->initial_model.offset_m;
  const bool from_profile =
      a.profile && (m.mode == cal::Mode::hybrid || m.mode == cal::Mode::full || m.mode == cal::Mode::manual);
  if (from_profile) {
    p["profile_id"] = a.profile->id;
    p["profile_slope_m_per_deg"] = a.profile->slope_m_per_deg;
    p["profile_offset_m"] = a.profile->offset_m;
  }
  p["slope_source"] = m.mode == cal::Mode::universal || m.mode == cal::Mode::offset ? "universal"
                      : from_profile                                                   ? "profile"
                      : m.mode == cal::Mode::full                                      ? "this walk"
                                                                                       : "universal";
  if (m.mode == cal::Mode::manual && rq.known_distance_m) p["known_distance_m"] = *rq.known_distance_m;
  return p;
}

tl::expected<std::vector<std::int64_t>, AnalysisError> store_mode_results(storage::Database& db,
                                                                         const StoredAnalysis& a,
                                                                         const StoredAnalysisRequest& rq,
                                                                         const std::string& command) {
  const nlohmann::json report = pocket_report_json(a.run, false);
  std::vector<std::int64_t> ids;
  for (std::size_t i = 0; i < a.run.modes.size(); ++i) {
    const ModeReport& m = a.run.modes[i];
    if (!m.run) {
      ids.push_back(0);
      continue;
    }
    storage::WalkResult r;
    r.walk_id = a.walk.id;
    r.mode = std::string(cal::mode_name(m.mode));
    r.parameters = mode_parameters(m, a, rq);
    r.distance_m = m.run->track.distance_m();
    r.metrics = report["modes"][i];
    r.metrics["command"] = command;
    if (!rq.gt_name.empty()) r.metrics["ground_truth"] = rq.gt_name;
    auto stored = storage::store_result(db, r);
    if (!stored) return tl::unexpected(storage_failure(stored.error()));
    ids.push_back(stored->id);
  }
  return ids;
}

}  // namespace stepcal::app

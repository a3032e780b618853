#pragma once
// A stored walk through analyse_walk with what the database knows about its user: the
// current profile (latest trustworthy full calibration) gives hybrid its slope and start
// offset and full its fixed model; without one, hybrid cannot run and full calibrates on
// the walk itself. Shared by `stepcal process` (one walk or all), `evaluate` and
// `calibrate`; store_mode_results() keeps what came out as result rows.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

#include "analysis/walk_analysis.hpp"
#include "stepcal/storage/database.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/walks.hpp"

namespace stepcal::app {

struct StoredAnalysisRequest {
  std::vector<nav::calibration::Mode> modes;
  // With several modes (--mode all) a mode that cannot run is reported as skipped; with
  // one, that is an error (exit 1, the reason and the fix).
  bool tolerate_skips = true;
  // Use the user's stored profile (false: calibrate full on this walk, as `calibrate` does).
  bool use_profile = true;
  std::optional<double> known_distance_m;  // manual
  std::vector<nav::eval::GtPoint> points;  // ground truth, for the metrics
  std::string gt_name;
  // Samples read so far, and how many the walk holds (both roles).
  std::function<void(std::uint64_t done, std::uint64_t total)> on_progress;
};

struct StoredAnalysis {
  storage::Walk walk;
  std::optional<storage::Profile> profile;  // the profile the modes used, if any
  PocketRun run;
};

[[nodiscard]] tl::expected<StoredAnalysis, AnalysisError> analyse_stored_walk(storage::Database& db,
                                                                              std::int64_t walk_id,
                                                                              const StoredAnalysisRequest& request);

// What one mode's run used, as stored in a result's `parameters` (and shown by --json):
// the model at the end and at the start, where the slope came from, the known distance.
[[nodiscard]] nlohmann::json mode_parameters(const ModeReport& mode, const StoredAnalysis& analysis,
                                             const StoredAnalysisRequest& request);

// One result row per mode that ran (storage::store_result): mode, mode_parameters(),
// the pocket track's distance and the mode's report (quality, and metrics with ground
// truth) as `metrics`, tagged with the command that computed it. Returns the row ids, in
// the order of analysis.run.modes (0 for a skipped mode).
[[nodiscard]] tl::expected<std::vector<std::int64_t>, AnalysisError> store_mode_results(
    storage::Database& db, const StoredAnalysis& analysis, const StoredAnalysisRequest& request,
    const std::string& command);

}  // namespace stepcal::app

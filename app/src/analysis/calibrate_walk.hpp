#pragma once
// The full calibration (s = a·Δθ + b, the paper's Eq. 4–5) of one stored walk, and the
// user's profile from it when the calibrator trusts the fit. `stepcal calibrate --walk`
// calls it directly; a live calibration records the walk first, then calls it.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <tl/expected.hpp>

#include "analysis/stored_walk_analysis.hpp"
#include "stepcal/nav/calibration/mode_runner.hpp"
#include "stepcal/storage/database.hpp"
#include "stepcal/storage/profiles.hpp"

namespace stepcal::app {

struct CalibrationOutcome {
  StoredAnalysis analysis;              // the walk and its full-mode run (analysis.run.modes[0])
  std::optional<double> slope_m_per_deg;  // the fit (also when not trustworthy); empty: no fit at all
  std::optional<double> offset_m;
  bool trustworthy = false;
  std::string verdict;                  // one or two plain sentences: why (not), and what to do
  std::optional<storage::Profile> stored;  // the profile written (trustworthy only)
};

// Errors: the walk cannot be analysed (not found, being recorded, no foot or pocket data).
// An untrustworthy fit is not an error: the outcome says so and nothing is stored.
// on_progress: samples read so far of how many (for a progress bar); may be empty.
[[nodiscard]] tl::expected<CalibrationOutcome, AnalysisError> calibrate_stored_walk(
    storage::Database& db, std::int64_t walk_id,
    const std::function<void(std::uint64_t done, std::uint64_t total)>& on_progress = {});

}  // namespace stepcal::app

#pragma once
// The paper's evaluation (§3, Tables 2 and 3) on simulated walks: for each of the four
// users of Table 2, one `calibration` walk (5, 6, 7 km/h) calibrated in full mode, then
// two `building` walks evaluated in every mode against their ground-truth points:
//   universal  a = 0.05 m/deg, b = −0.6 m
//   manual     a = 0.05 m/deg, b from the building walk's own true distance (Σ of the
//              simulator's true stride lengths, what a measuring wheel would give)
//   offset     a = 0.05 m/deg, b by Eq. 2 from the foot INS, all walk long
//   full       a, b of the user's calibration walk (Table 2 of this run)
//   hybrid     a of the calibration walk, b by Eq. 2 on the walk itself
// Each walk goes through the .mtb bytes of `stepcal sim --out` and the analysis of
// `stepcal pocket` (analysis/walk_analysis.hpp).
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "stepcal/nav/calibration/calibrator.hpp"
#include "stepcal/nav/calibration/modes.hpp"
#include "stepcal/nav/eval/statistics.hpp"

namespace stepcal::bench {

struct PaperSeeds {
  // Walk seeds of user u: calibration 100·u, building walks 100·u + 1 and 100·u + 2.
  [[nodiscard]] static std::uint64_t calibration(int user) { return 100U * static_cast<std::uint64_t>(user); }
  [[nodiscard]] static std::uint64_t building(int user, int walk) {
    return 100U * static_cast<std::uint64_t>(user) + static_cast<std::uint64_t>(walk);
  }
};

struct UserCalibration {
  int user = 0;
  std::uint64_t seed = 0;
  double true_slope_m_per_deg = 0.0, true_offset_m = 0.0;
  double duration_s = 0.0;
  nav::calibration::CalibrationResult result;  // full mode on the calibration walk
  bool trustworthy = false;
  double foot_distance_m = 0.0, true_distance_m = 0.0;
};

struct ModeOutcome {
  std::vector<double> e_d_m, e_psi_deg, e_h;  // this walk's errors
  double slope_m_per_deg = 0.0, offset_m = 0.0;  // in force at the end
  std::optional<double> converged_after_s;       // offset, hybrid: first convergence of Eq. 2
  double distance_m = 0.0;                       // the track's horizontal length
  double amplitude_mean_deg = 0.0;               // Δθ of the strides the calibrator counted
};

struct BuildingWalk {
  int user = 0, walk = 0;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  double true_distance_m = 0.0, foot_distance_m = 0.0;
  int points = 0, matched = 0;
  std::map<nav::calibration::Mode, ModeOutcome> modes;
};

struct PaperRun {
  std::vector<UserCalibration> calibrations;
  std::vector<BuildingWalk> walks;
  // Pooled over every building walk, per mode.
  std::map<nav::calibration::Mode, nav::eval::ErrorSummary> e_d_m, e_psi_deg, e_h;
  double simulated_s = 0.0;
};

// Runs the whole experiment; `progress` gets one line per walk.
tl::expected<PaperRun, std::string> run_paper_experiment(const std::function<void(const std::string&)>& progress);

}  // namespace stepcal::bench

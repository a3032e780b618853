#pragma once
// The paper's evaluation (§3, Tables 2 and 3) on simulated walks of one realism profile:
// for each of the four users of Table 2, one `calibration` walk (5, 6, 7 km/h) calibrated
// in full mode, then `building` walks evaluated in every mode against their ground-truth
// points:
//   universal  a = 0.05 m/deg, b = −0.6 m
//   manual     a = 0.05 m/deg, b from the building walk's own true distance (Σ of the
//              simulator's true stride lengths, what a measuring wheel would give)
//   offset     a = 0.05 m/deg, b by Eq. 2 from the foot INS, all walk long
//   full       a, b of the user's calibration walk
//   hybrid     a of the calibration walk, b by Eq. 2 on the walk itself
// Each walk goes through the .mtb bytes of `stepcal sim --realism R --out` and the
// analysis of `stepcal pocket` (analysis/walk_analysis.hpp). Beside the errors it keeps
// the walk's own truth: the least-squares line of its true strides (sim::fit_strides) and
// how many of them the two INS found (stride_detection.hpp).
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
#include "stepcal/sim/realism.hpp"
#include "stepcal/sim/truth_fit.hpp"
#include "stride_detection.hpp"

namespace stepcal::bench {

inline constexpr int kUsers = 4;

struct PaperSeeds {
  // Walk seeds of user u: calibration 100·u, building walks 100·u + 1 and 100·u + 2 (the
  // same on every profile, so profiles differ only by their effects).
  [[nodiscard]] static std::uint64_t calibration(int user) { return 100U * static_cast<std::uint64_t>(user); }
  [[nodiscard]] static std::uint64_t building(int user, int walk) {
    return 100U * static_cast<std::uint64_t>(user) + static_cast<std::uint64_t>(walk);
  }
};

struct ExperimentPlan {
  sim::Realism realism;
  int building_walks_per_user = 2;  // as the paper's users walked the building twice
};

struct UserCalibration {
  int user = 0;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  sim::StrideFit truth_fit;  // the calibration walk's own line of true length on true Δθ
  sim::StrideFit straight_fit;  // the same over its straight strides (sim::straight_strides), what a calibration keeps
  nav::calibration::CalibrationResult result;  // full mode on the calibration walk
  bool trustworthy = false;
  WalkDetection detection;
};

struct ModeOutcome {
  std::string skipped;                        // non-empty: the mode did not run, and why
  std::vector<double> e_d_m, e_psi_deg, e_h;  // this walk's errors
  double slope_m_per_deg = 0.0, offset_m = 0.0;  // in force at the end
  std::optional<double> converged_after_s;       // offset, hybrid: first convergence of Eq. 2
  double amplitude_mean_deg = 0.0;               // Δθ of the strides the calibrator counted
};

struct BuildingWalk {
  int user = 0, walk = 0;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  sim::StrideFit truth_fit;
  int points = 0, matched = 0;
  WalkDetection detection;
  std::map<nav::calibration::Mode, ModeOutcome> modes;
};

struct UserRun {
  UserCalibration calibration;
  std::vector<BuildingWalk> walks;
  double simulated_s = 0.0;
};

// One user's calibration walk and building walks (independent of the other users, so
// users can run side by side).
tl::expected<UserRun, std::string> run_user(const ExperimentPlan& plan, int user);

struct PaperRun {
  std::string profile;
  int building_walks_per_user = 0;
  std::vector<UserCalibration> calibrations;
  std::vector<BuildingWalk> walks;
  // Pooled over every building walk, per mode (over the walks where the mode ran).
  std::map<nav::calibration::Mode, nav::eval::ErrorSummary> e_d_m, e_psi_deg, e_h;
  DetectionTotals detection;  // calibration and building walks
  double simulated_s = 0.0;
};

// The users' runs (user 1 first) put together; with max_walk, only building walks
// 1..max_walk of each user are pooled and kept.
[[nodiscard]] PaperRun assemble(const std::string& profile, const std::vector<UserRun>& users,
                                std::optional<int> max_walk = std::nullopt);

}  // namespace stepcal::bench

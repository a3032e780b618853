#pragma once
// Realistic simulated walks (stepcal sim's default profile and its harsher sibling)
// through the app's own path: the devices' .mtb bytes in memory → Xbus decoder → pocket
// INS + foot INS → calibration modes (analysis/walk_analysis.hpp), and the detections
// matched against the walk's true strides (analysis/sim_truth_strides.hpp). Seeds follow one rule fixed before looking at
// any result: 3000 + 10·user + route number (corridor 1, calibration 2, building 3).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "analysis/sim_recording.hpp"
#include "analysis/sim_truth_strides.hpp"
#include "analysis/sim_walk_time.hpp"
#include "analysis/walk_analysis.hpp"
#include "stepcal/nav/eval/stride_match.hpp"
#include "stepcal/sim/realism.hpp"
#include "stepcal/sim/route.hpp"
#include "stepcal/sim/truth_fit.hpp"

namespace stepcal::test {

inline std::uint64_t realistic_seed(const std::string& route, int user) {
  const int r = route == "corridor" ? 1 : route == "calibration" ? 2 : 3;
  return 3000 + 10 * static_cast<std::uint64_t>(user) + static_cast<std::uint64_t>(r);
}

// An INS's attitude of its IMU on walk time, in time order (realistic_heading.hpp).
struct AttitudeTrace {
  std::vector<std::int64_t> t_ns;
  std::vector<Eigen::Quaterniond> q_nb;
  void add(std::int64_t t, const Eigen::Quaterniond& q) {
    if (!t_ns.empty() && t <= t_ns.back()) return;
    t_ns.push_back(t);
    q_nb.push_back(q);
  }
  // The last state at or before t (the first one before the trace begins); null if empty.
  [[nodiscard]] const Eigen::Quaterniond* at(std::int64_t t) const {
    if (t_ns.empty()) return nullptr;
    auto it = std::upper_bound(t_ns.begin(), t_ns.end(), t);
    const std::size_t i = it == t_ns.begin() ? 0 : static_cast<std::size_t>(it - t_ns.begin()) - 1;
    return &q_nb[i];
  }
};

struct RealisticRun {
  app::SimRecording rec;
  app::PocketRun run;
  nav::eval::StrideMatch pocket_match;  // gait cycles against the true strides (thigh peaks)
  nav::eval::StrideMatch foot_match;    // foot INS strides against the true strides (arriving stances)
  AttitudeTrace pocket_attitude, foot_attitude;  // each INS's attitude after every sample
};

inline RealisticRun run_realistic(const sim::Route& route, int user, const std::string& profile, std::uint64_t seed,
                                  const app::AnalysisOptions& base = {});

inline RealisticRun run_realistic(const std::string& route, int user, const std::string& profile,
                                  std::uint64_t seed, const app::AnalysisOptions& base = {}) {
  auto r = sim::builtin_route(route);
  if (!r) throw std::runtime_error(r.error().message);
  return run_realistic(*r, user, profile, seed, base);
}

// with_ground_truth: the walk's points (timed as gt_points.csv times them) are evaluated.
inline RealisticRun run_realistic(const sim::Route& route, int user, const sim::Realism& realism, std::uint64_t seed,
                                  const app::AnalysisOptions& base = {}, bool with_ground_truth = false);

inline RealisticRun run_realistic(const sim::Route& route, int user, const std::string& profile, std::uint64_t seed,
                                  const app::AnalysisOptions& base) {
  // A built-in profile, or a realism file (one that overrides single knobs of a base).
  auto realism = profile.ends_with(".json") ? sim::load_realism(profile) : sim::realism_profile(profile);
  if (!realism) throw std::runtime_error(realism.error().message);
  return run_realistic(route, user, *realism, seed, base);
}

// A profile with some knobs changed (e.g. the device clocks turned off).
inline RealisticRun run_realistic(const sim::Route& route, int user, const sim::Realism& realism, std::uint64_t seed,
                                  const app::AnalysisOptions& base, bool with_ground_truth) {
#ifdef NDEBUG
  constexpr double kInternalRateHz = 0.0;  // the sensor model's own 1 kHz
#else
  constexpr double kInternalRateHz = 200.0;  // sanitizer builds: the same errors, 5× fewer steps
#endif
  auto rec = app::simulate_recording(route, user, seed, realism, kInternalRateHz);
  if (!rec) throw std::runtime_error(rec.error());
  RealisticRun out;
  out.rec = std::move(*rec);
  app::AnalysisOptions o = base;
  if (o.modes.empty()) o.modes = {nav::calibration::Mode::full};
  if (with_ground_truth) {
    o.points = out.rec.points;
    o.gt_name = out.rec.name + " (ground truth)";
  }
  const app::SimRecording& rec_ref = out.rec;
  o.on_pocket_state = [&](const nav::pocket::PocketState& st) {
    out.pocket_attitude.add(app::walk_time_ns(st.t_ns, rec_ref.pocket_clock_offset_ns, rec_ref.pocket_clock_drift_ppm), st.q_nb);
  };
  o.on_foot_state = [&](const nav::foot::FootState& st) {
    out.foot_attitude.add(app::walk_time_ns(st.t_ns, rec_ref.foot_clock_offset_ns, rec_ref.foot_clock_drift_ppm), st.q_nb);
  };
  auto run = app::analyse_walk(app::mtb_source("pocket", out.rec.pocket_mtb), app::mtb_source("foot", out.rec.foot_mtb), o);
  if (!run) throw std::runtime_error(run.error().message);
  out.run = std::move(*run);

  app::SimStrideMatches matches = app::match_true_strides(out.rec, out.run);
  out.pocket_match = std::move(matches.pocket);
  out.foot_match = std::move(matches.foot);
  return out;
}

// What a good stored calibration holds for a user: the slope of the straight strides'
// true line on the user's typical calibration walk (sim::straight_strides; the strides a
// calibration keeps). The slope hybrid is given. Simulated once per user and process.
inline double user_slope_m_per_deg(int user) {
  static std::map<int, double> known;
  if (const auto it = known.find(user); it != known.end()) return it->second;
  auto realism = sim::realism_profile("typical");
  if (!realism) throw std::runtime_error(realism.error().message);
  auto route = sim::builtin_route("calibration");
  if (!route) throw std::runtime_error(route.error().message);
  const auto rec = app::simulate_recording(*route, user, realistic_seed("calibration", user), *realism);
  if (!rec) throw std::runtime_error(rec.error());
  return known[user] = sim::fit_strides(sim::straight_strides(rec->strides), "straight").slope_m_per_deg;
}

}  // namespace stepcal::test

#include "paper_experiment.hpp"

#include <algorithm>
#include <variant>

#include <fmt/core.h>

#include "analysis/sim_recording.hpp"
#include "analysis/walk_analysis.hpp"

namespace stepcal::bench {

namespace cal = nav::calibration;

namespace {

tl::expected<app::PocketRun, std::string> analyse(const app::SimRecording& rec, app::AnalysisOptions options) {
  options.points = rec.points;  // walk time = from the start of the recordings, as gt_points.csv
  options.gt_name = rec.name + " (ground truth)";
  auto run = app::analyse_walk(app::mtb_source(rec.name + " (pocket)", rec.pocket_mtb),
                               app::mtb_source(rec.name + " (foot)", rec.foot_mtb), options);
  if (!run) return tl::unexpected(run.error().message);
  return std::move(*run);
}

std::optional<double> first_convergence_s(const cal::ModeRun& run) {
  for (const auto& e : run.events) {
    if (const auto* c = std::get_if<cal::OffsetConverged>(&e)) return c->after_s;
  }
  return std::nullopt;
}

void collect(const app::PocketRun& run, BuildingWalk& walk) {
  for (const auto& rep : run.modes) {
    ModeOutcome out;
    if (!rep.run || !rep.metrics) {
      // Kept, not fatal: on a realistic walk a mode may have nothing to run on, and the
      // page says so rather than losing the whole profile.
      out.skipped = rep.skipped.empty() ? std::string("no metrics") : rep.skipped;
      walk.modes[rep.mode] = std::move(out);
      continue;
    }
    for (const auto& p : rep.metrics->pairs) {
      out.e_d_m.push_back(p.e_d_m);
      if (!p.alignment_pair) out.e_psi_deg.push_back(p.e_psi_deg);
    }
    for (const auto& h : rep.metrics->heights) out.e_h.push_back(h.e_h);
    out.slope_m_per_deg = rep.run->result.model.slope_m_per_deg;
    out.offset_m = rep.run->result.model.offset_m;
    out.converged_after_s = first_convergence_s(*rep.run);
    out.amplitude_mean_deg = rep.run->result.quality.amplitude_mean_deg;
    walk.modes[rep.mode] = std::move(out);
  }
  if (run.match) walk.matched = static_cast<int>(run.match->matches.size());
}

tl::expected<UserCalibration, std::string> calibrate_user(const ExperimentPlan& plan, int user) {
  UserCalibration c;
  c.user = user;
  c.seed = PaperSeeds::calibration(user);
  auto rec = app::simulate_recording("calibration", user, c.seed, plan.realism);
  if (!rec) return tl::unexpected(rec.error());
  c.duration_s = rec->duration_s;
  c.truth_fit = sim::fit_strides(rec->strides);
  c.straight_fit = sim::fit_strides(sim::straight_strides(rec->strides), "straight");
  app::AnalysisOptions o;
  o.modes = {cal::Mode::full};
  auto run = analyse(*rec, o);
  if (!run) return tl::unexpected(run.error());
  const auto& full = run->modes.front();
  if (!full.run) return tl::unexpected(fmt::format("user {}: the full calibration did not run: {}", user, full.skipped));
  c.result = full.run->result;
  c.trustworthy = c.result.trust && c.result.trust->trustworthy;
  c.detection = detect_strides(*rec, *run);
  return c;
}

tl::expected<BuildingWalk, std::string> evaluate_walk(const ExperimentPlan& plan, const UserCalibration& user,
                                                      int walk_number) {
  BuildingWalk w;
  w.user = user.user;
  w.walk = walk_number;
  w.seed = PaperSeeds::building(user.user, walk_number);
  auto rec = app::simulate_recording("building", user.user, w.seed, plan.realism);
  if (!rec) return tl::unexpected(rec.error());
  w.duration_s = rec->duration_s;
  w.truth_fit = sim::fit_strides(rec->strides);
  w.points = static_cast<int>(rec->points.size());

  // The modes that need nothing of the user (manual: the universal slope).
  app::AnalysisOptions plain;
  plain.modes = {cal::Mode::universal, cal::Mode::manual, cal::Mode::offset};
  plain.known_distance_m = rec->true_distance_m;
  // Full: the calibration walk's slope and offset, applied as a stored calibration.
  app::AnalysisOptions full;
  full.modes = {cal::Mode::full};
  full.slope_m_per_deg = user.result.model.slope_m_per_deg;
  full.offset_m = user.result.model.offset_m;
  // Hybrid: only the calibration walk's slope; the offset comes from Eq. 2 on this walk.
  app::AnalysisOptions hybrid;
  hybrid.modes = {cal::Mode::hybrid};
  hybrid.slope_m_per_deg = user.result.model.slope_m_per_deg;

  for (const auto* o : {&plain, &full, &hybrid}) {
    auto run = analyse(*rec, *o);
    if (!run) return tl::unexpected(fmt::format("user {} building walk {}: {}", w.user, walk_number, run.error()));
    collect(*run, w);
    // The pocket and foot INS are the same in every mode: detection from the first run.
    if (o == &plain) w.detection = detect_strides(*rec, *run);
  }
  return w;
}

}  // namespace

tl::expected<UserRun, std::string> run_user(const ExperimentPlan& plan, int user) {
  UserRun out;
  auto c = calibrate_user(plan, user);
  if (!c) return tl::unexpected(c.error());
  out.simulated_s += c->duration_s;
  for (int k = 1; k <= plan.building_walks_per_user; ++k) {
    auto w = evaluate_walk(plan, *c, k);
    if (!w) return tl::unexpected(w.error());
    out.simulated_s += w->duration_s;
    out.walks.push_back(std::move(*w));
  }
  out.calibration = std::move(*c);
  return out;
}

PaperRun assemble(const std::string& profile, const std::vector<UserRun>& users, std::optional<int> max_walk) {
  PaperRun out;
  out.profile = profile;
  for (const auto& u : users) {
    out.calibrations.push_back(u.calibration);
    out.detection.add(u.calibration.detection);
    out.simulated_s += u.calibration.duration_s;
    for (const auto& w : u.walks) {
      if (max_walk && w.walk > *max_walk) continue;
      out.building_walks_per_user = std::max(out.building_walks_per_user, w.walk);
      out.walks.push_back(w);
      out.detection.add(w.detection);
      out.simulated_s += w.duration_s;
    }
  }
  for (cal::Mode m : cal::kAllModes) {
    std::vector<double> d, psi, h;
    for (const auto& w : out.walks) {
      const auto& o = w.modes.at(m);
      d.insert(d.end(), o.e_d_m.begin(), o.e_d_m.end());
      psi.insert(psi.end(), o.e_psi_deg.begin(), o.e_psi_deg.end());
      h.insert(h.end(), o.e_h.begin(), o.e_h.end());
    }
    out.e_d_m[m] = nav::eval::summarize(d);
    out.e_psi_deg[m] = nav::eval::summarize(psi);
    out.e_h[m] = nav::eval::summarize(h);
  }
  return out;
}

}  // namespace stepcal::bench

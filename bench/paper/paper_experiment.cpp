#include "paper_experiment.hpp"

#include <variant>

#include <fmt/core.h>

#include "analysis/walk_analysis.hpp"
#include "analysis/sim_recording.hpp"
#include "stepcal/sim/user_model.hpp"

namespace stepcal::bench {

namespace cal = nav::calibration;

namespace {

constexpr int kUsers = 4;
constexpr int kBuildingWalksPerUser = 2;  // as the paper's users walked the building twice

tl::expected<app::PocketRun, std::string> analyse(const app::SimRecording& rec, app::AnalysisOptions options) {
  options.points = rec.points;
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

tl::expected<void, std::string> collect(const app::PocketRun& run, BuildingWalk& walk) {
  for (const auto& rep : run.modes) {
    if (!rep.run || !rep.metrics) {
      return tl::unexpected(fmt::format("user {} walk {}: mode {} did not run: {}", walk.user, walk.walk,
                                        cal::mode_name(rep.mode), rep.skipped));
    }
    ModeOutcome out;
    for (const auto& p : rep.metrics->pairs) {
      out.e_d_m.push_back(p.e_d_m);
      if (!p.alignment_pair) out.e_psi_deg.push_back(p.e_psi_deg);
    }
    for (const auto& h : rep.metrics->heights) out.e_h.push_back(h.e_h);
    out.slope_m_per_deg = rep.run->result.model.slope_m_per_deg;
    out.offset_m = rep.run->result.model.offset_m;
    out.converged_after_s = first_convergence_s(*rep.run);
    out.distance_m = rep.run->track.distance_m();
    out.amplitude_mean_deg = rep.run->result.quality.amplitude_mean_deg;
    walk.modes[rep.mode] = std::move(out);
  }
  if (run.match) walk.matched = static_cast<int>(run.match->matches.size());
  return {};
}

tl::expected<UserCalibration, std::string> calibrate_user(int user) {
  UserCalibration c;
  c.user = user;
  c.seed = PaperSeeds::calibration(user);
  auto rec = app::simulate_recording("calibration", user, c.seed);
  if (!rec) return tl::unexpected(rec.error());
  const auto preset = sim::user_preset(user);
  c.true_slope_m_per_deg = preset->slope_m_per_deg;
  c.true_offset_m = preset->offset_m;
  c.duration_s = rec->duration_s;
  c.true_distance_m = rec->true_distance_m;
  app::AnalysisOptions o;
  o.modes = {cal::Mode::full};
  auto run = analyse(*rec, o);
  if (!run) return tl::unexpected(run.error());
  const auto& full = run->modes.front();
  if (!full.run) return tl::unexpected(fmt::format("user {}: the full calibration did not run: {}", user, full.skipped));
  c.result = full.run->result;
  c.trustworthy = c.result.trust && c.result.trust->trustworthy;
  c.foot_distance_m = run->foot_distance_m.value_or(0.0);
  return c;
}

tl::expected<BuildingWalk, std::string> evaluate_walk(const UserCalibration& user, int walk_number) {
  BuildingWalk w;
  w.user = user.user;
  w.walk = walk_number;
  w.seed = PaperSeeds::building(user.user, walk_number);
  auto rec = app::simulate_recording("building", user.user, w.seed);
  if (!rec) return tl::unexpected(rec.error());
  w.duration_s = rec->duration_s;
  w.true_distance_m = rec->true_distance_m;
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
    if (!run) return tl::unexpected(run.error());
    if (auto c = collect(*run, w); !c) return tl::unexpected(c.error());
    w.foot_distance_m = run->foot_distance_m.value_or(0.0);
  }
  return w;
}

}  // namespace

tl::expected<PaperRun, std::string> run_paper_experiment(const std::function<void(const std::string&)>& progress) {
  PaperRun out;
  for (int u = 1; u <= kUsers; ++u) {
    auto c = calibrate_user(u);
    if (!c) return tl::unexpected(c.error());
    out.simulated_s += c->duration_s;
    progress(fmt::format("user {}: calibration walk (seed {}, {:.0f} s): a = {:.4f} m/deg, b = {:.3f} m{}", u, c->seed,
                         c->duration_s, c->result.model.slope_m_per_deg, c->result.model.offset_m,
                         c->trustworthy ? "" : " (NOT trustworthy)"));
    for (int k = 1; k <= kBuildingWalksPerUser; ++k) {
      auto w = evaluate_walk(*c, k);
      if (!w) return tl::unexpected(w.error());
      out.simulated_s += w->duration_s;
      progress(fmt::format("user {}: building walk {} (seed {}, {:.0f} s): {} of {} points matched", u, k, w->seed,
                           w->duration_s, w->matched, w->points));
      out.walks.push_back(std::move(*w));
    }
    out.calibrations.push_back(std::move(*c));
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

#include "results_differences.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <fmt/core.h>

#include "results_budget.hpp"
#include "results_format.hpp"
#include "stepcal/sim/user_model.hpp"

namespace stepcal::bench {

namespace cal = nav::calibration;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Range {
  double lo = kInf, hi = -kInf;
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

// "a … b", or one value when the range holds one.
std::string span(const Range& r, const char* spec, double scale = 1.0) {
  const std::string lo = fmt::format(fmt::runtime(spec), scale * r.lo);
  const std::string hi = fmt::format(fmt::runtime(spec), scale * r.hi);
  return lo == hi ? lo : lo + " … " + hi;
}

// "hybrid 0.52 < manual 0.63 < ..." : the modes by mean e_d.
std::string ranking(const PaperRun& run) {
  std::vector<cal::Mode> modes(std::begin(cal::kAllModes), std::end(cal::kAllModes));
  std::stable_sort(modes.begin(), modes.end(),
                   [&](cal::Mode a, cal::Mode b) { return run.e_d_m.at(a).mean < run.e_d_m.at(b).mean; });
  std::string out;
  for (cal::Mode m : modes) {
    out += fmt::format("{}{} {:.2f}", out.empty() ? "" : " < ", cal::mode_name(m), run.e_d_m.at(m).mean);
  }
  return out;
}

std::string paper_ranking() {
  std::vector<paper::Table3Row> rows(std::begin(paper::kTable3), std::end(paper::kTable3));
  std::stable_sort(rows.begin(), rows.end(),
                   [](const auto& a, const auto& b) { return a.e_d_mean_m < b.e_d_mean_m; });
  std::string out;
  for (const auto& row : rows) {
    out += fmt::format("{}{} {:.1f}", out.empty() ? "" : " < ", cal::mode_name(row.mode), row.e_d_mean_m);
  }
  return out;
}

int heavy_tailed_modes(const PaperRun& run) {
  int n = 0;
  for (cal::Mode m : cal::kAllModes) n += run.e_d_m.at(m).std > run.e_d_m.at(m).mean ? 1 : 0;
  return n;
}

// The stride a line gives at Δθ.
double line_at(double slope, double offset, double deg) { return slope * deg + offset; }

// The slope of a rigid leg of thigh + shank length swinging about the hip: one stride is
// two steps of L·Δθ [m/deg].
double rigid_leg_slope(int user) {
  const auto u = sim::user_preset(user);
  return 2.0 * (u->thigh_length() + u->shank_length()) * std::numbers::pi / 180.0;
}

void magnitudes(std::string& md, const Results& r, const PaperRun& main) {
  auto ratios = [](const PaperRun& p) {
    Range ratio;
    for (const auto& row : paper::kTable3) ratio.add(row.e_d_mean_m / p.e_d_m.at(row.mode).mean);
    return ratio;
  };
  md += fmt::format("- **Ranking by mean e_d [m].** Paper: {}.", paper_ranking());
  for (const auto& p : r.profiles) md += fmt::format(" {}: {}.", p.profile, ranking(p));
  md += " The paper's mean e_d per mode are";
  for (const auto& p : r.profiles) {
    const Range q = ratios(p);
    md += fmt::format(" {:.1f}–{:.1f} times ours on {},", q.lo, q.hi, p.profile);
  }
  md += fmt::format(" so {} closes part of the gap to the paper's real walks, not all of it. ", main.profile);
  md += "The paper's standard deviations exceed its means in 4 of 5 modes (a heavy tail of bad pairs);";
  for (const auto& p : r.profiles) md += fmt::format(" {} {} of 5,", p.profile, heavy_tailed_modes(p));
  md += " so the realistic profiles begin to show such a tail.\n";
}

void slopes(std::string& md, const Results& r) {
  const PaperRun* typ = r.profile("typical");
  if (typ == nullptr) return;
  Range chain, leg, paper_over_leg, chain_over_leg;
  for (const auto& c : typ->calibrations) {
    if (c.user == 1) continue;
    chain.add(c.truth_fit.slope_m_per_deg);
    leg.add(rigid_leg_slope(c.user));
    paper_over_leg.add(paper::kTable2[c.user - 1].slope_m_per_deg / rigid_leg_slope(c.user));
    chain_over_leg.add(c.truth_fit.slope_m_per_deg / rigid_leg_slope(c.user));
  }
  const auto& u2 = typ->calibrations[1];
  const double deg = u2.result.quality.amplitude_mean_deg;
  const auto& p2 = paper::kTable2[1];
  md += fmt::format(
      "- **Table 2: the chain's users are flatter than the paper's.** On the chain profiles nothing imposes the "
      "paper's line; the truth is what the simulated leg does. On typical the calibration walks' own lines of users "
      "2–4 have slopes {:.4f}–{:.4f} m/deg against the paper's 0.0437–0.0523, user 1 {:.4f} against 0.0288. "
      "A rigid leg of the users' thigh + shank length (0.491 × height) gives 2·L·π/180 = {:.4f}–{:.4f} m/deg: the "
      "chain's slopes are {:.2f}–{:.2f} times that geometry, raised only by the stance knee that flexes more with "
      "speed (20 °/(m/s) for users 2–4; docs/sim.md shows the slope saturating near 0.040 m/deg as that term "
      "grows). The "
      "paper's users 2–4 lengthen their stride 4.4–5.2 cm per degree of thigh swing, {:.2f}–{:.2f} times what the "
      "rigid geometry of their height allows, so their strides grow by more than the thigh's swing explains: pelvic rotation, ankle "
      "push-off and a pocket sensor that lags the femur are not in the chain (docs/sim.md, open points). At user "
      "2's mean Δθ on the calibration walk ({:.1f}°) the paper's line gives {:.2f} m and the walk's own {:.2f} m: "
      "for the strides this user takes, the chain swings the thigh {} than the paper's line implies. The offsets "
      "follow: b is where a line crosses Δθ = 0, far below the walked Δθ, so the flatter line crosses higher "
      "({:+.2f} m against the paper's {:+.2f} m).\n",
      chain.lo, chain.hi, typ->calibrations[0].truth_fit.slope_m_per_deg, leg.lo, leg.hi, chain_over_leg.lo,
      chain_over_leg.hi, paper_over_leg.lo,
      paper_over_leg.hi, deg,
      line_at(p2.slope_m_per_deg, p2.offset_m, deg), line_at(u2.truth_fit.slope_m_per_deg, u2.truth_fit.offset_m, deg),
      line_at(p2.slope_m_per_deg, p2.offset_m, deg) > line_at(u2.truth_fit.slope_m_per_deg, u2.truth_fit.offset_m, deg)
          ? "more"
          : "less",
      u2.truth_fit.offset_m, p2.offset_m);
}

void calibration_error(std::string& md, const Results& r) {
  for (const auto& p : r.profiles) {
    if (p.profile == "ideal") continue;
    Range slope_err, straight_err, factor, r2_cal, r2_truth;
    int trusted = 0;
    for (const auto& c : p.calibrations) {
      if (!c.trustworthy) continue;
      ++trusted;
      slope_err.add(percent(c.result.model.slope_m_per_deg, c.truth_fit.slope_m_per_deg));
      straight_err.add(percent(c.result.model.slope_m_per_deg, c.straight_fit.slope_m_per_deg));
      factor.add(c.detection.amplitude_line.slope_factor());
      r2_cal.add(c.result.quality.r2);
      r2_truth.add(c.truth_fit.r2);
    }
    const auto& d = p.detection;
    md += fmt::format("- **{}: the full calibration against the walk's own line.** Trusted on {} of {} calibration "
                      "walks.",
                      p.profile, trusted, p.calibrations.size());
    if (trusted > 0) {
      Range effect = factor;
      effect.lo = 100.0 * (factor.lo - 1.0);
      effect.hi = 100.0 * (factor.hi - 1.0);
      md += fmt::format(
          " Trusted slopes are {} % off the truth fit over all model-valid strides and {} % off the fit over the "
          "straight strides, the ones a calibration keeps. The calibrator regresses the foot INS's stride lengths (level "
          "strides {:+.1f} ± {:.1f} cm off the true ones, all walks of the profile) on the pocket INS's Δθ ({:+.2f} ± "
          "{:.2f}° off the true Δθ); the gain and scatter of that Δθ give a slope factor of {} (Table 2), i.e. they "
          "would account for {} % of the slope.",
          span(slope_err, "{:+.1f}"), span(straight_err, "{:+.1f}"), 100.0 * d.foot_length_m.mean(), 100.0 * d.foot_length_m.sd(),
          d.amplitude_deg.mean(), d.amplitude_deg.sd(), span(factor, "{:.3f}"), span(effect, "{:+.1f}"));
      if (effect.lo < slope_err.lo) {
        // The dilution over all paired strides overshoots what the fit shows.
        md += " That is more than observed: the factor is taken over all paired level strides, and the calibrator's "
              "own selection of strides must keep much of that scatter out of its fit.";
      } else {
        md += fmt::format(
            " The rest comes from which strides are fitted: the calibrator keeps the steady level strides it could "
            "pair (R² {} on them against {} for the truth fit over all the walk's model-valid strides), and on a "
            "line that bends with speed a subset of the strides has a slope of its own. We have not split this "
            "part further.",
            span(r2_cal, "{:.2f}"), span(r2_truth, "{:.2f}"));
      }
    }
    if (trusted < static_cast<int>(p.calibrations.size())) {
      md += " Where the calibration is not trusted, full and hybrid run on the universal line (0.05 m/deg, −0.6 m; "
            "the reasons are listed under Table 2).";
    }
    md += "\n";
  }
}

void full_against_hybrid(std::string& md, const Results& r) {
  const PaperRun* typ = r.profile("typical");
  if (typ == nullptr) return;
  Range bslope, boff, miss;
  for (const auto& c : typ->calibrations) {
    for (const auto& w : typ->walks) {
      if (w.user != c.user) continue;
      bslope.add(w.truth_fit.slope_m_per_deg);
      boff.add(w.truth_fit.offset_m);
      const double deg = w.modes.at(cal::Mode::hybrid).amplitude_mean_deg;
      const double own = line_at(w.truth_fit.slope_m_per_deg, w.truth_fit.offset_m, deg);
      miss.add(percent(line_at(c.result.model.slope_m_per_deg, c.result.model.offset_m, deg), own));
    }
  }
  md += fmt::format(
      "- **Full against hybrid on typical: {:.2f} m against {:.2f} m (paper: full 4.0 m, hybrid 4.7 m).** The "
      "chain's line bends with speed: the building walks (4.5 km/h) have lines of their own, a = "
      "{:.4f}–{:.4f} m/deg, b = {:+.2f} … {:+.2f} m (Table 2, last column), far from the calibration walks' "
      "(5–7 km/h). At the building walks' mean Δθ the calibration line makes the strides {:+.1f} … {:+.1f} % off "
      "the building walk's own line, and over a corridor of tens of metres that is the e_d of full. Hybrid keeps "
      "the calibration slope but refits b on the walk itself, at its own Δθ, and so absorbs most of the bend; manual "
      "and offset refit b too, with the universal slope. In the paper full beat hybrid and offset; its users' lines "
      "may bend less with speed than the chain's, which we cannot tell from its tables.\n",
      typ->e_d_m.at(cal::Mode::full).mean, typ->e_d_m.at(cal::Mode::hybrid).mean, bslope.lo, bslope.hi, boff.lo,
      boff.hi, miss.lo, miss.hi);
}

void universal(std::string& md, const Results& r) {
  const PaperRun* typ = r.profile("typical");
  if (typ == nullptr) return;
  md += fmt::format("- **Universal stays the worst mode, as in the paper** (typical {:.2f} m, paper 12.6 m). Per "
                    "user on typical:",
                    typ->e_d_m.at(cal::Mode::universal).mean);
  for (int u = 1; u <= kUsers; ++u) {
    const double deg = user_walk_mean(*typ, u, [](const BuildingWalk& w) {
      return w.modes.at(cal::Mode::hybrid).amplitude_mean_deg;
    });
    const double own = user_walk_mean(*typ, u, [&](const BuildingWalk& w) {
      return line_at(w.truth_fit.slope_m_per_deg, w.truth_fit.offset_m, deg);
    });
    md += fmt::format(" user {} {:.2f} m (the universal line {:+.0f} % at its Δθ of {:.1f}°){}", u,
                      mode_mean(*typ, cal::Mode::universal, u), percent(line_at(0.05, -0.6, deg), own), deg,
                      u < kUsers ? ";" : ".");
  }
  md += " On the chain every user's line is far from a = 0.05, so the universal mode errs for all four, not mainly "
        "for users 1 and 4 as on the ideal walker.\n";
}

// The effects that move e_ψ or e_h most, alone.
std::string top_effects(const Results& r, bool heading) {
  auto lines = budget_lines(r);
  const PaperRun* base = r.budget_reference("ideal");
  if (base == nullptr) return {};
  auto metric = [&](const PaperRun& p) {
    return heading ? p.e_psi_deg.at(cal::Mode::full).mean : p.e_h.at(cal::Mode::full).mean;
  };
  std::vector<std::pair<double, std::string>> rows;
  for (const auto& l : lines) {
    if (l.base.empty() || r.budget_reference(l.label) != nullptr) continue;
    rows.emplace_back(metric(*l.run) - metric(*base), l.label);
  }
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string out;
  for (std::size_t i = 0; i < std::min<std::size_t>(3, rows.size()); ++i) {
    out += fmt::format("{}{} {:+.{}f}{}", i > 0 ? ", " : "", rows[i].second, rows[i].first, heading ? 1 : 3,
                       heading ? "°" : " m/m");
  }
  return out;
}

void heading_and_height(std::string& md, const Results& r) {
  md += "- **e_ψ:**";
  for (const auto& p : r.profiles) md += fmt::format(" {} {:.1f}°,", p.profile, p.e_psi_deg.at(cal::Mode::full).mean);
  md += " paper 57–61°.";
  if (const auto top = top_effects(r, true); !top.empty()) md += " Alone, the effects that cost most heading: " + top + ".";
  md += " The pocket INS re-estimates its gyro bias at every stop (a point every ~40 s), which bounds the drift "
        "between points; typical's effects stay far below the paper's tens of degrees, harsh's go past them (below). The "
        "paper's pocket INS and its bias handling are not published.\n";
  md += "- **e_h:**";
  for (const auto& p : r.profiles) {
    md += fmt::format(" {} {:.3f} m/m (stair strides in the right direction {:.1f} %, level strides called stairs "
                      "{:.2f} %),",
                      p.profile, p.e_h.at(cal::Mode::full).mean, p.detection.stairs_right_pct(),
                      p.detection.level_as_stairs_pct());
  }
  md += " paper 0.6 ± 1.4 m/m.";
  if (const auto top = top_effects(r, false); !top.empty()) md += " Alone, the largest height costs: " + top + ".";
  if (const PaperRun* ideal = r.budget_reference("ideal")) {
    for (const auto& b : r.budget) {
      if (b.effect.label != "chain thigh") continue;
      md += fmt::format(" The ideal walker's e_h is {:.3f} m/m; with the chain thigh alone it is {:.3f} m/m, its stair "
                        "strides {:.1f} % in the right direction against ideal's {:.1f} %: the leg chain changes "
                        "how a flight's first and last strides look (docs/pocket-ins.md).",
                        ideal->e_h.at(cal::Mode::full).mean, b.run.e_h.at(cal::Mode::full).mean,
                        b.run.detection.stairs_right_pct(), ideal->detection.stairs_right_pct());
    }
  }
  md += " Per stair cycle found the pocket INS climbs two risers: the options' (universal, manual: no foot sensor) "
        "or the foot INS's measured ones (offset, full, hybrid: `stairs_from_foot`), hence the two e_h values per "
        "profile; a missed or mislabelled stair stride costs a riser or two. The paper's e_h says its stair detection "
        "failed far more often than ours does on ideal and typical.\n";
}

// A profile whose walks the INS can no longer follow: say what broke, from the detection.
void broken_profiles(std::string& md, const Results& r) {
  const PaperRun* ideal = r.profile("ideal");
  for (const auto& p : r.profiles) {
    int matched = 0, points = 0;
    for (const auto& w : p.walks) {
      matched += w.matched;
      points += w.points;
    }
    const auto& d = p.detection;
    // Broken: a tenth of the points without a stop, or level walking taken for stairs often.
    if (matched >= 0.9 * points && d.level_as_stairs_pct() < 5.0) continue;
    md += fmt::format(
        "- **{}: the walks are no longer followed, and the step model stops mattering.** {} of {} ground-truth "
        "points were matched to a stop; {:.1f} % of the true strides have a gait cycle, {:.1f} % of the level "
        "strides were called stairs and {:.1f} % of the stair strides were found in their direction ({} cycles "
        "matched no stride); the foot INS is {:+.2f} % off the true distance (worst walk {:.1f} %). With e_ψ at "
        "{:.0f}° every mode's e_d is {:.1f}–{:.1f} m: the track's shape, not its scale, is wrong. The budget is made "
        "of typical's magnitudes, so it does not say which of harsh's larger ones breaks it.",
        p.profile, matched, points, d.found_pct(), d.level_as_stairs_pct(), d.stairs_right_pct(), d.extra_cycles,
        d.foot_distance_error_pct(), d.foot_worst_error_pct, p.e_psi_deg.at(cal::Mode::full).mean,
        std::min({p.e_d_m.at(cal::Mode::universal).mean, p.e_d_m.at(cal::Mode::manual).mean,
                  p.e_d_m.at(cal::Mode::offset).mean, p.e_d_m.at(cal::Mode::full).mean,
                  p.e_d_m.at(cal::Mode::hybrid).mean}),
        std::max({p.e_d_m.at(cal::Mode::universal).mean, p.e_d_m.at(cal::Mode::manual).mean,
                  p.e_d_m.at(cal::Mode::offset).mean, p.e_d_m.at(cal::Mode::full).mean,
                  p.e_d_m.at(cal::Mode::hybrid).mean}));
    if (ideal != nullptr) {
      md += fmt::format(" (ideal: {:.1f} % found, {:.2f} % level as stairs.)", ideal->detection.found_pct(),
                        ideal->detection.level_as_stairs_pct());
    }
    md += "\n";
  }
}

void foot(std::string& md, const Results& r) {
  md += "- **The foot INS that calibrates offset, full and hybrid:**";
  for (const auto& p : r.profiles) {
    md += fmt::format(" {} {:+.2f} % of the true distance over all walks (worst walk {:.2f} %, stride count exact on "
                      "{} of {} walks),",
                      p.profile, p.detection.foot_distance_error_pct(), p.detection.foot_worst_error_pct,
                      p.detection.foot_exact_walks, p.detection.walks);
  }
  md.back() = '.';  // the list of profiles above ends in a comma
  const BudgetRun* widest = nullptr;
  for (const auto& b : r.budget) {
    if (widest == nullptr || b.run.detection.foot_length_m.sd() > widest->run.detection.foot_length_m.sd()) widest = &b;
  }
  if (widest != nullptr) {
    md += fmt::format(" Per level stride the foot INS is within ± {:.1f} cm (sd) of the truth on typical; alone, {} "
                      "spreads it most (± {:.1f} cm, ideal ± {:.1f} cm){}.",
                      100.0 * (r.profile("typical") ? r.profile("typical")->detection.foot_length_m.sd() : 0.0),
                      widest->effect.label, 100.0 * widest->run.detection.foot_length_m.sd(),
                      100.0 * (r.budget_reference("ideal") ? r.budget_reference("ideal")->detection.foot_length_m.sd()
                                                          : 0.0),
                      widest->effect.label == "packet loss" ? " (the only effect that leaves gaps in the samples)"
                                                           : "");
  }
  md += " Against that, the paper allows its foot INS ≤ 20 cm per stride (§2.1.2). The paper's explanation of "
        "why manual won — the automatic modes inherit the foot INS's errors — has little weight on ideal and typical; "
        "on harsh everything downstream of the two INS is wrong at once.\n\n";
}

}  // namespace

void append_differences(std::string& md, const Results& r) {
  md += "### Where and why this differs from the paper\n\n";
  const PaperRun* main = r.profile(r.main_profile);
  if (main == nullptr) return;
  magnitudes(md, r, *main);
  slopes(md, r);
  calibration_error(md, r);
  full_against_hybrid(md, r);
  universal(md, r);
  heading_and_height(md, r);
  broken_profiles(md, r);
  foot(md, r);
}

}  // namespace stepcal::bench

#include "results_sections.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/core.h>

#include "paper_tables.hpp"

namespace stepcal::bench {

namespace cal = nav::calibration;

constexpr double kInf = std::numeric_limits<double>::infinity();

namespace {

double mean_of(const PaperRun& run, cal::Mode m) { return run.e_d_m.at(m).mean; }

// Mean e_d of one mode over one user's building walks.
double user_mean(const PaperRun& run, int user, cal::Mode m) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const auto& w : run.walks) {
    if (w.user != user) continue;
    for (double e : w.modes.at(m).e_d_m) sum += e;
    n += w.modes.at(m).e_d_m.size();
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

// Mean over one user's building walks of a per-walk value.
template <class F>
double user_walk_mean(const PaperRun& run, int user, F f) {
  double sum = 0.0;
  int n = 0;
  for (const auto& w : run.walks) {
    if (w.user != user) continue;
    sum += f(w);
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

// Foot INS distance error over the building walks, [%]: min, max.
std::pair<double, double> foot_error_range(const PaperRun& run) {
  double lo = kInf, hi = -kInf;
  for (const auto& w : run.walks) {
    const double e = 100.0 * (w.foot_distance_m - w.true_distance_m) / w.true_distance_m;
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  }
  return {lo, hi};
}

// Δθ of the counted strides, mean per building walk: min, max.
std::pair<double, double> amplitude_range(const PaperRun& run) {
  double lo = kInf, hi = -kInf;
  for (const auto& w : run.walks) {
    lo = std::min(lo, w.modes.at(cal::Mode::hybrid).amplitude_mean_deg);
    hi = std::max(hi, w.modes.at(cal::Mode::hybrid).amplitude_mean_deg);
  }
  return {lo, hi};
}

// Users whose building walks' mean Δθ lies below their calibration walk's 10th percentile.
int users_below_p10(const PaperRun& run) {
  int n = 0;
  for (const auto& c : run.calibrations) {
    const double deg = user_walk_mean(
        run, c.user, [](const BuildingWalk& w) { return w.modes.at(cal::Mode::hybrid).amplitude_mean_deg; });
    if (deg < c.result.quality.amplitude_p10_deg) ++n;
  }
  return n;
}

std::pair<double, double> convergence_range(const PaperRun& run) {
  double lo = kInf, hi = -kInf;
  for (const auto& w : run.walks) {
    if (const auto& c = w.modes.at(cal::Mode::hybrid).converged_after_s) {
      lo = std::min(lo, *c);
      hi = std::max(hi, *c);
    }
  }
  return {lo, hi};
}

void magnitudes(std::string& md, const PaperRun& run) {
  const auto [foot_lo, foot_hi] = foot_error_range(run);
  double ratio_lo = kInf, ratio_hi = 0.0;
  int q3_above = 0;
  for (cal::Mode m : cal::kAllModes) {
    if (run.e_d_m.at(m).q3 > run.e_d_m.at(m).mean) ++q3_above;
  }
  for (const auto& row : paper::kTable3) {
    const double r = row.e_d_mean_m / mean_of(run, row.mode);
    ratio_lo = std::min(ratio_lo, r);
    ratio_hi = std::max(ratio_hi, r);
  }
  md += fmt::format(
      "- **Our mean e_d are {:.0f}–{:.0f} times smaller than the paper's (per mode).** The walks are simulated, and the simulator leaves "
      "out most of what makes a real pocket INS err: (1) each stride obeys s = a·Δθ + b + e exactly, with e white "
      "(σ = 3 cm) and 2 % stride-length variability — no slope that bends with speed, no gait that changes with "
      "fatigue, doors, corners or other people; (2) both IMUs are rigidly fixed to the thigh and the foot for the "
      "whole walk — no sensor moving in the pocket or slipping on the thigh, which moves b within and between "
      "walks (the paper's Fig. 2, and its reason for the hybrid mode); (3) the foot INS that calibrates the "
      "model is almost exact here (distance within {:+.2f} % … {:+.2f} % of the truth on the building walks, "
      "against the ≤ 20 cm per stride the paper allows for its foot INS, §2.1.2), so offset, full and hybrid "
      "learn nearly the true stride lengths; (4) the sensor model leaves out g-sensitivity, temperature and "
      "non-linearity (docs/sim-imu-model.md). The paper's standard deviations are larger than its means, i.e. "
      "a heavy tail of large errors (its Q3 is below its mean for manual, full and hybrid); it does not say which "
      "pairs those are, and the simulator has no cause for them: our Q3 is above the mean in {} of the 5 "
      "modes.\n",
      ratio_lo, ratio_hi, foot_lo, foot_hi, q3_above);
}

void heading_and_height(std::string& md, const PaperRun& run) {
  md += fmt::format(
      "- **e_ψ is {:.1f}° here against the paper's 57–61°.** e_ψ measures heading drift between consecutive "
      "points (after aligning the first pair). The simulated gyro has MTw-grade errors (in-run bias stability "
      "10 °/h, turn-on bias σ 0.1 °/s), and the pocket INS re-estimates the gyro bias at every stop — the "
      "building route stops at a point every ~40 s — so the heading drifts by a few degrees in a walk. The real "
      "walks of the paper drifted by tens of degrees: real gyro biases change with temperature and motion, "
      "the thigh IMU shifts in the pocket (its yaw about the vertical changes with it), and the paper's pocket "
      "INS is a different implementation, whose bias handling we do not know. As in the paper, e_ψ is the same "
      "for every mode (the step-length model does not touch the heading): {:.2f}–{:.2f}° over our five modes.\n",
      run.e_psi_deg.at(cal::Mode::full).mean, std::min({run.e_psi_deg.at(cal::Mode::universal).mean,
                                                         run.e_psi_deg.at(cal::Mode::manual).mean,
                                                         run.e_psi_deg.at(cal::Mode::offset).mean,
                                                         run.e_psi_deg.at(cal::Mode::full).mean,
                                                         run.e_psi_deg.at(cal::Mode::hybrid).mean}),
      std::max({run.e_psi_deg.at(cal::Mode::universal).mean, run.e_psi_deg.at(cal::Mode::manual).mean,
                run.e_psi_deg.at(cal::Mode::offset).mean, run.e_psi_deg.at(cal::Mode::full).mean,
                run.e_psi_deg.at(cal::Mode::hybrid).mean}));
  md += fmt::format(
      "- **e_h is {:.3f} m/m here against 0.6 ± 1.4 m/m**, the same for every mode as in the paper (height comes "
      "from stair cycles, not from the step-length model). The pocket INS climbs one riser per stair step; the "
      "simulator's stairs are exactly the pocket INS's default stairs (riser 0.175 m, the paper's 3.5 m per "
      "floor in 20 risers) and every flight has the same 10 steps, so height errors come only from a stair step "
      "counted as level or the reverse. Real stairs vary, people take two steps at once or pause on landings, "
      "and the paper's e_h of 0.6 m per metre of height change (with a std of 1.4) says its stair detection "
      "often failed.\n",
      run.e_h.at(cal::Mode::full).mean);
}

void ranks(std::string& md, const PaperRun& run) {
  const double u4_deg =
      user_walk_mean(run, 4, [](const BuildingWalk& w) { return w.modes.at(cal::Mode::hybrid).amplitude_mean_deg; });
  const auto& u4 = run.calibrations[3];
  const double universal_m = 0.05 * u4_deg - 0.6;
  const double true_m = u4.true_slope_m_per_deg * u4_deg + u4.true_offset_m;
  md += fmt::format(
      "- **Universal is the worst mode, as in the paper** ({:.2f} m; paper 12.6 m), and by user it is as large "
      "as the user's model is far from a = 0.05, b = −0.6 m at the Δθ walked: user 2 (0.0523, −0.7, almost "
      "universal) {:.2f} m, user 3 {:.2f} m, user 1 {:.2f} m, user 4 {:.2f} m (at user 4's Δθ of {:.1f}° the "
      "universal model makes the strides {:.0f} % too long). The paper's users are not published beyond Table 2, so its "
      "pairs' lengths and speeds, which scale this error, are not known to us.\n",
      mean_of(run, cal::Mode::universal), user_mean(run, 2, cal::Mode::universal),
      user_mean(run, 3, cal::Mode::universal), user_mean(run, 1, cal::Mode::universal),
      user_mean(run, 4, cal::Mode::universal), u4_deg, 100.0 * (universal_m / true_m - 1.0));
  md += fmt::format(
      "- **Manual is not the best mode here (paper: best, 3.4 m); it ranks behind offset ({:.2f} m against "
      "{:.2f} m).** Our manual mode keeps the universal slope (../shared/design.md; the paper does not say which "
      "slope its manual calibration used) and fits b once over every level cycle of the walk — bout starts, "
      "turns and the short strides into and out of each stop included — from the walk's exact true distance. "
      "With a slope that is not the user's, one b cannot fit strides of different Δθ: it is right on average "
      "over the whole walk and wrong on the straight corridors between points. The offset mode's Eq. 2 also "
      "keeps a = 0.05 but counts only steady level strides (no bout starts, no turns > 20°) and keeps "
      "running, so its b fits the strides that make up the point-to-point distances. Manual loses most for "
      "user 1, whose slope is farthest from 0.05 ({:.2f} m against offset's {:.2f} m). The paper's explanation "
      "of why manual won there — the automatic modes inherit the foot INS's errors — has little weight here "
      "because our foot INS is nearly exact.\n",
      mean_of(run, cal::Mode::manual), mean_of(run, cal::Mode::offset), user_mean(run, 1, cal::Mode::manual),
      user_mean(run, 1, cal::Mode::offset));
  const double b_gap_cm = 100.0 * user_walk_mean(run, 2, [&](const BuildingWalk& w) {
                            return std::abs(w.modes.at(cal::Mode::hybrid).offset_m -
                                            run.calibrations[1].result.model.offset_m);
                          });
  md += fmt::format(
      "- **Hybrid beats full here ({:.2f} m against {:.2f} m; paper: full 4.0 m, hybrid 4.7 m).** Full uses "
      "the calibration walk's a and b; the building walks are walked at 4.5 km/h, slower than any part of the "
      "calibration walk (5–7 km/h), so their Δθ ({:.0f}–{:.0f}°, per-walk table) is below the calibration walk's "
      "10th percentile for {} of the {} users and full extrapolates its line there, where the fit's slope error moves b by a "
      "centimetre or so (user 2: the building walks' own b differs from the calibration's by {:.1f} cm on "
      "average, about {:.1f} m over a 40 m corridor). Hybrid re-estimates b on each walk at the walk's own Δθ "
      "with the user's slope and so absorbs that. In the paper, full came first; with real data Eq. 2 at the "
      "start of a walk learns b from a foot INS with errors of its own over the first minutes only, and the "
      "paper's hybrid converged in about 2 min; ours converges in {:.0f}–{:.0f} s (SE(b) ≤ 1 cm after at least "
      "30 counted strides) because the simulated residuals are small and uncorrelated. Offset stays behind full "
      "and hybrid, as in the paper: its universal slope is not the users'.\n",
      mean_of(run, cal::Mode::hybrid), mean_of(run, cal::Mode::full), amplitude_range(run).first,
      amplitude_range(run).second, users_below_p10(run), run.calibrations.size(), b_gap_cm, b_gap_cm * 0.01 * 40.0 / 1.4,
      convergence_range(run).first, convergence_range(run).second);
  double slope_err = 0.0, offset_err = 0.0, r2_min = 1.0;
  for (const auto& c : run.calibrations) {
    slope_err = std::max(slope_err, std::abs(c.result.model.slope_m_per_deg / c.true_slope_m_per_deg - 1.0));
    offset_err = std::max(offset_err, std::abs(c.result.model.offset_m - c.true_offset_m));
    r2_min = std::min(r2_min, c.result.quality.r2);
  }
  md += fmt::format(
      "- **Full calibration finds the true parameters** (Table 2 above: slopes within {:.1f} %, offsets within "
      "{:.1f} cm, R² ≥ {:.3f}), as it should when the walker follows the model; the paper could not know its "
      "users' true parameters and reports only its estimates.\n",
      100.0 * slope_err, 100.0 * offset_err, r2_min);
  double walk_s = 0.0;
  int points = 0;
  for (const auto& w : run.walks) {
    walk_s += w.duration_s;
    points += w.points;
  }
  md += fmt::format(
      "- **Fewer point pairs.** The paper has 295 points over 3 h 20 min; we have {} walks with {} points in all "
      "({} pairs, {:.0f} min). Pairs across a staircase measure the track's shape through the stair turn as "
      "well as its scale, the same in both (Eq. 6 compares straight-line distances).\n\n",
      run.walks.size(), points, run.e_d_m.at(cal::Mode::full).n, walk_s / 60.0);
}

}  // namespace

void append_differences(std::string& md, const PaperRun& run) {
  md += "### Where and why this differs from the paper\n\n";
  magnitudes(md, run);
  heading_and_height(md, run);
  ranks(md, run);
}

void append_real_data(std::string& md, const std::vector<FootDatasetResult>& foot) {
  md += "## Foot INS on real recordings\n\n";
  md += "The foot INS with its default options on every dataset of `../shared/data/foot-ins`, read from the "
        "copies in `tests/data/foot-ins` (with their licences) through the app's CSV reader with the columns, units "
        "and rates their READMEs give — as `stepcal foot` reads them. Path: sum of the stride lengths; closure: "
        "distance from the end position to the start (all three walks end where they started).\n\n";
  md += "| dataset | rate [Hz] | duration [s] | strides | path [m] | horizontal closure [m] | 3-D closure [m] | "
        "closure / path | published with the dataset |\n|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& f : foot) {
    md += fmt::format("| {} (`{}`) | {:.1f} | {:.1f} | {} | {:.2f} | {:.3f} | {:.3f} | {:.2f} % | {} |\n", f.name, f.file,
                      f.rate_hz, f.duration_s, f.strides, f.path_m, f.closure_m, f.closure_3d_m,
                      f.path_m > 0 ? 100.0 * f.closure_m / f.path_m : 0.0, f.published);
  }
  double lo = kInf, hi = -kInf;
  for (const auto& f : foot) {
    lo = std::min(lo, 100.0 * f.closure_m / f.path_m);
    hi = std::max(hi, 100.0 * f.closure_m / f.path_m);
  }
  md += fmt::format(
      "\nThe published figures are the datasets' own: OpenShoe states the loop's length and that it closes; x-io "
      "states the final displacement its own simple method reaches (a different algorithm on the same data). The "
      "foot INS literature puts good foot INS at 0.3–1 % of the distance on level loops "
      "(`../shared/reference/navigation.md`); our horizontal closures are {:.2f}–{:.2f} % of the path. The 3-D "
      "closure adds the height error at the end of these level walks, for which the foot INS has no reference "
      "but the ZUPTs. x-io does not say whether its final displacement is horizontal or 3-D, so both of ours "
      "stand beside it:",
      lo, hi);
  std::string sep = " ";
  for (const auto& f : foot) {
    if (!f.published_closure_m) continue;
    md += fmt::format("{}{}: {:.3f} m horizontal, {:.3f} m 3-D against x-io's {:.3f} m", sep, f.name, f.closure_m,
                      f.closure_3d_m, *f.published_closure_m);
    sep = "; ";
  }
  md += ". Tests that assert bounds on these walks: `ctest --test-dir build/dev -R foot_datasets -V` "
        "(tests/nav_data/test_foot_datasets.cpp).\n\n";
}

void append_regression_guard(std::string& md) {
  md += "## Regression guard\n\n";
  md += "`tests/golden/` keeps the filter outputs of fixed replay inputs, compared by "
        "`ctest --test-dir build/dev -R golden --output-on-failure` (tests/nav_data/test_golden_outputs.cpp, "
        "label `data`): the foot INS strides with their end positions on the OpenShoe and both x-io recordings, "
        "and the pocket INS gait cycles (t, Δθ, heading, activity) with every calibration mode's final a, b and "
        "track end on a short simulated walk (generated in the test from a fixed seed). A change of the "
        "navigation output fails the test, prints the first differing lines and how to regenerate the files; "
        "after an intended change, `STEPCAL_UPDATE_GOLDEN=1 ctest --test-dir build/dev -R golden` rewrites them "
        "and the diff goes into review with the change. See tests/golden/README.md.\n\n";
  md += "Simulated-walk accuracy of the foot INS and the pocket INS per user is in docs/foot-ins.md and "
        "docs/pocket-ins.md (printed by the tests named there).\n";
}

}  // namespace stepcal::bench

#include "results_sections.hpp"

#include <cmath>

#include <fmt/core.h>

namespace stepcal::bench {

namespace cal = nav::calibration;

namespace {

double mean_of(const PaperRun& run, cal::Mode m) { return run.e_d_m.at(m).mean; }

// Foot INS distance error over the building walks, [%]: min, max.
std::pair<double, double> foot_error_range(const PaperRun& run) {
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& w : run.walks) {
    const double e = 100.0 * (w.foot_distance_m - w.true_distance_m) / w.true_distance_m;
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  }
  return {lo, hi};
}

}  // namespace

void append_differences(std::string& md, const PaperRun& run) {
  md += "### Where and why this differs from the paper\n\n";
  const auto [foot_lo, foot_hi] = foot_error_range(run);
  md += fmt::format(
      "- **The walks are simulated.** The simulator's walker follows s = a·Δθ + b + e exactly, with e white "
      "(σ = 3 cm) and 2 % stride-length variability; its sensors are fixed rigidly to the thigh and the foot "
      "for the whole walk. It does not model a sensor moving in the pocket or slipping on the thigh (which moves "
      "the offset b within and between walks, the paper's Fig. 2 and its reason for the hybrid mode), gait that "
      "changes with fatigue, corridors, doors or people, or a slope that changes with speed beyond the linear "
      "model. Every source of error the paper names beyond the step-length model is therefore smaller here, and "
      "so are all our e_d.\n");
  md += fmt::format(
      "- **The foot INS is nearly perfect on these walks** (distance within {:+.2f} % … {:+.2f} % of the truth on "
      "the building walks), far better than the ≤ 20 cm per stride the paper allows for its foot INS (§2.1.2). "
      "Calibration from the foot INS inherits its error, so offset, full and hybrid sit close to the truth.\n",
      foot_lo, foot_hi);
  md += fmt::format(
      "- **e_ψ is small** ({:.1f}° here against the paper's 57–61°). The paper's pocket INS had real gyro drift "
      "over 15–20 min and a magnetically disturbed building; the simulated MTw-grade gyro (bias stability of "
      "~10 °/h, turn-on bias re-estimated at every stop) drifts by a few degrees per walk. The paper's large e_ψ "
      "is mostly heading drift, which the calibration cannot change: its e_ψ is the same for every mode, and so "
      "is ours.\n",
      run.e_psi_deg.at(cal::Mode::full).mean);
  md += fmt::format(
      "- **e_h is small** ({:.3f} m/m against 0.6 ± 1.4 m/m). Our pocket INS counts stair cycles and climbs one "
      "riser per step (the simulator's stairs have exactly the stair model's riser, 0.175 m, and every flight "
      "the same 10 steps); the paper's real stairs, landings and misdetected stair steps give far larger height "
      "errors. e_h does not depend on the step-length model, here as in the paper.\n",
      run.e_h.at(cal::Mode::full).mean);
  md += fmt::format(
      "- **Universal is the worst mode, as in the paper** ({:.2f} m here, 12.6 m there): with a = 0.05 and "
      "b = −0.6 m the steps of user 1 (a = 0.0288, b = 0.1) and the offsets of the others are off by centimetres "
      "per stride, which adds up over the 40 m corridors. Our universal error is smaller because the simulated "
      "users' speeds stay within a narrow band (4.5 km/h on the building route) and no other error adds to it.\n",
      mean_of(run, cal::Mode::universal));
  md += fmt::format(
      "- **Manual against the automatic modes.** Our manual b is computed on the evaluated walk itself from its "
      "exact true distance, an in-sample calibration, so it is an upper bound of what a manual calibration can "
      "reach (the paper's manual calibration, [15], was also done for each user and came out best, 3.4 m). Here "
      "manual gives {:.2f} m, offset {:.2f} m, full {:.2f} m, hybrid {:.2f} m. With the universal slope, manual "
      "and offset differ only in how b is found (a known total distance against the foot INS's strides); the "
      "full and hybrid modes also have the user's slope, which matters for user 1, whose slope is far from the "
      "universal one, whenever the speed differs from the speed at which b was fitted.\n",
      mean_of(run, cal::Mode::manual), mean_of(run, cal::Mode::offset), mean_of(run, cal::Mode::full),
      mean_of(run, cal::Mode::hybrid));
  md += "- **Fewer, simpler point pairs.** The paper has 295 points over 3 h 20 min of four real users; we "
        "have 8 simulated walks of the same route plan. The building route's points are joined partly through "
        "turns and stairs; e_d compares straight-line distances between consecutive points, as the paper's "
        "Eq. 6 does, so a pair across a staircase measures the track's shape as well as its scale.\n\n";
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
  md += "\nThe published figures are the datasets' own: OpenShoe states the loop's length and that it closes; x-io "
        "states the final displacement its own simple method reaches (a different algorithm on the same data). The "
        "foot INS literature puts good foot INS at 0.3–1 % of the distance on level loops "
        "(`../shared/reference/navigation.md`). Height is not constrained by a ZUPT, which is why the 3-D closure "
        "is larger than the horizontal one. Tests that assert these bounds: "
        "`ctest --test-dir build/dev -R foot_datasets -V` (tests/nav_data/test_foot_datasets.cpp).\n\n";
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

#include "stride_detection.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "analysis/sim_truth_strides.hpp"

namespace stepcal::bench {

WalkDetection detect_strides(const app::SimRecording& rec, const app::PocketRun& run) {
  WalkDetection w;
  app::SimStrideMatches matches = app::match_true_strides(rec, run);
  w.pocket = std::move(matches.pocket);
  w.foot = std::move(matches.foot);
  for (std::size_t i = 0; i < rec.strides.size(); ++i) {
    const sim::TrueStride& t = rec.strides[i];
    if (t.kind != sim::StrideKind::level) continue;
    if (const int j = w.pocket.pair_of_truth[i]; j >= 0) {
      const double measured = run.walk.cycles[static_cast<std::size_t>(j)].amplitude_deg;
      w.amplitude_deg.add(measured - t.thigh_amplitude_deg);
      w.amplitude_line.add(t.thigh_amplitude_deg, measured);
    }
    if (const int j = w.foot.pair_of_truth[i]; j >= 0) {
      w.foot_length_m.add(run.walk.strides[static_cast<std::size_t>(j)].length_m - t.length_m);
    }
  }
  w.true_strides = rec.true_strides;
  w.foot_strides = static_cast<int>(run.walk.strides.size());
  w.true_distance_m = rec.true_distance_m;
  w.foot_distance_m = run.foot_distance_m.value_or(0.0);
  return w;
}

double ErrorSums::sd() const {
  if (n < 2) return 0.0;
  return std::sqrt(std::max(0.0, (sum_sq - sum * sum / n) / (n - 1)));
}

double LineSums::gain() const {
  const double sxx_c = sxx - sx * sx / n;
  return n > 1 && sxx_c > 0.0 ? (sxy - sx * sy / n) / sxx_c : 0.0;
}

double LineSums::residual_var() const {
  if (n < 3) return 0.0;
  const double g = gain();
  const double syy_c = syy - sy * sy / n, sxy_c = sxy - sx * sy / n;
  return std::max(0.0, (syy_c - g * sxy_c) / (n - 2));
}

double LineSums::slope_factor() const {
  const double g = gain(), vx = var_x();
  const double den = g * g * vx + residual_var();
  return den > 0.0 ? g * vx / den : 0.0;
}

void DetectionTotals::add(const WalkDetection& w) {
  ++walks;
  amplitude_deg.add(w.amplitude_deg);
  foot_length_m.add(w.foot_length_m);
  truth += w.pocket.all.truth;
  found += w.pocket.all.found;
  level_found += w.pocket.level.found;
  level_as_stairs += w.pocket.level_as_stairs;
  stairs_truth += w.pocket.stairs.truth;
  stairs_right += w.pocket.stairs_right_direction;
  extra_cycles += w.pocket.extra;
  if (w.foot_strides == w.true_strides) ++foot_exact_walks;
  foot_count_off += std::abs(w.foot_strides - w.true_strides);
  foot_truth += w.foot.all.truth;
  foot_found += w.foot.all.found;
  true_distance_m += w.true_distance_m;
  foot_distance_m += w.foot_distance_m;
  if (w.true_distance_m > 0.0) {
    foot_worst_error_pct =
        std::max(foot_worst_error_pct, std::abs(100.0 * (w.foot_distance_m - w.true_distance_m) / w.true_distance_m));
  }
}

}  // namespace stepcal::bench

#pragma once
// How well the pocket INS and the foot INS found a simulated walk's true strides: the
// gait cycles paired with the true strides at the thigh's flexion peak, the foot INS's
// strides at the stance they arrive in, both on walk time (the app's rule,
// analysis/sim_truth_strides.hpp, which the realistic tests use too), with the errors of
// the paired strides. Summed over walks into the detection figures of docs/results.md.
#include "analysis/pocket_run.hpp"
#include "analysis/sim_recording.hpp"
#include "stepcal/nav/eval/stride_match.hpp"

namespace stepcal::bench {

// Running sums of a difference (measured − true), for its mean and spread.
struct ErrorSums {
  int n = 0;
  double sum = 0.0, sum_sq = 0.0;
  void add(double e) {
    ++n;
    sum += e;
    sum_sq += e * e;
  }
  void add(const ErrorSums& o) {
    n += o.n;
    sum += o.sum;
    sum_sq += o.sum_sq;
  }
  [[nodiscard]] double mean() const { return n > 0 ? sum / n : 0.0; }
  [[nodiscard]] double sd() const;
};

// Least-squares sums of y on x: how a measured quantity follows the true one.
struct LineSums {
  int n = 0;
  double sx = 0.0, sy = 0.0, sxx = 0.0, sxy = 0.0, syy = 0.0;
  void add(double x, double y) {
    ++n;
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    syy += y * y;
  }
  [[nodiscard]] double var_x() const { return n > 1 ? (sxx - sx * sx / n) / (n - 1) : 0.0; }
  [[nodiscard]] double gain() const;          // slope of y on x
  [[nodiscard]] double residual_var() const;  // of y about that line
  // A line fitted on y instead of x has this factor times the slope it has on x: g·var(x) /
  // (g²·var(x) + var(e)), the regression dilution of a regressor y = g·x + e.
  [[nodiscard]] double slope_factor() const;
};

struct WalkDetection {
  nav::eval::StrideMatch pocket, foot;
  // On the paired level strides: the pocket INS's Δθ against the true thigh Δθ [deg], the
  // foot INS's stride length against the true length [m].
  ErrorSums amplitude_deg, foot_length_m;
  LineSums amplitude_line;  // pocket Δθ (y) on true Δθ (x), paired level strides
  int true_strides = 0, foot_strides = 0;
  double true_distance_m = 0.0, foot_distance_m = 0.0;
};

[[nodiscard]] WalkDetection detect_strides(const app::SimRecording& rec, const app::PocketRun& run);

// Counts of several walks added up.
struct DetectionTotals {
  int walks = 0;
  int truth = 0, found = 0;                       // pocket: true strides, those with a gait cycle
  int level_found = 0, level_as_stairs = 0;       // pocket: level strides found, labelled stairs
  int stairs_truth = 0, stairs_right = 0;         // pocket: stair strides, found in their direction
  int extra_cycles = 0;                           // pocket: cycles that paired with no true stride
  int foot_exact_walks = 0, foot_count_off = 0;   // walks with the true stride count; Σ|count − true|
  int foot_truth = 0, foot_found = 0;             // foot INS strides paired with true ones
  double true_distance_m = 0.0, foot_distance_m = 0.0;
  double foot_worst_error_pct = 0.0;              // largest |distance error| of one walk
  ErrorSums amplitude_deg, foot_length_m;

  void add(const WalkDetection& w);
  [[nodiscard]] double found_pct() const { return truth > 0 ? 100.0 * found / truth : 0.0; }
  [[nodiscard]] double level_as_stairs_pct() const { return level_found > 0 ? 100.0 * level_as_stairs / level_found : 0.0; }
  [[nodiscard]] double stairs_right_pct() const { return stairs_truth > 0 ? 100.0 * stairs_right / stairs_truth : 0.0; }
  [[nodiscard]] double foot_distance_error_pct() const {
    return true_distance_m > 0.0 ? 100.0 * (foot_distance_m - true_distance_m) / true_distance_m : 0.0;
  }
};

}  // namespace stepcal::bench

#pragma once
// The online calibrator: foot-INS strides and pocket-INS gait cycles in (any order, as
// they come), the step-length model to use out. No threads, no clocks, no files.
//
//   auto cal = nav::calibration::Calibrator::create(options);  // e.g. hybrid + stored slope
//   cal->push_cycle(cycle);  cal->push_stride(stride);         // as they arrive
//   pocket_ins.set_step_model(cal->model());                   // after each push
//   cal->finish();  auto r = cal->result();                    // parameters + quality
//
// Pipeline: clock alignment (clock_alignment.hpp; below) → pairing by time
// (stride_pairing.hpp) → class exclusions
// (calibration_sample.hpp) → outlier rule (outlier_rule.hpp) → the mode's estimator
// (offset: Eq. 2; full: Eq. 4–5) → model, convergence and drift (drift_monitor.hpp).
// Modes (modes.hpp):
//   universal, manual  fixed models (manual needs stored_offset = the manual b);
//                      pairs are still evaluated, for the quality report
//   offset             a = universal slope, b by Eq. 2 over the whole walk; a drift
//                      restarts Eq. 2 from the recent strides
//   full               stored_slope + stored_offset given: that fixed model (drift is
//                      reported); otherwise the walk is a calibration walk: universal
//                      until the fit is trustworthy, then the fit
//   hybrid             a = stored_slope (required); b by Eq. 2 until converged, then
//                      frozen (or kept running); on drift, re-calibrated automatically
//
// Two clocks: the foot and the pocket IMU each stamp samples with their own device
// clock. With align_clocks (default) the calibrator estimates the map between them
// from the walk itself and, when it departs from one clock, moves the strides onto the
// pocket clock before pairing; until it can tell, strides are paired as given — or not
// at all, when one clock is clearly wrong (ClockUse). When that decision changes, the
// walk so far is paired again and a ClocksRealigned event is queued: the events after
// it replace every event before it. Event and sample times are on the pocket clock.
//
// A sensor that moved in the pocket (pocket::SensorMoved, push_sensor_moved) sits
// differently on the thigh: the offset b learned before belongs to the old placement.
// Offset and hybrid mode learn it again by Eq. 2 from the counted strides after the move
// (the model in force stays until that estimate has converged, then it replaces it:
// OffsetRelearn relearned); if the walk ends first, OffsetRelearn says how many strides
// were missing. The other modes cannot learn it and say so (relearn_needed; a full
// calibration walk: fit_spans_move). Pairs of the cycles it ran through are excluded.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "stepcal/nav/calibration/calibration_quality.hpp"
#include "stepcal/nav/calibration/calibration_sample.hpp"
#include "stepcal/nav/calibration/clock_alignment.hpp"
#include "stepcal/nav/calibration/drift_monitor.hpp"
#include "stepcal/nav/calibration/full_fit.hpp"
#include "stepcal/nav/calibration/modes.hpp"
#include "stepcal/nav/calibration/offset_estimator.hpp"
#include "stepcal/nav/calibration/outlier_rule.hpp"
#include "stepcal/nav/calibration/stride_pairing.hpp"
#include "stepcal/nav/nav_error.hpp"
#include "stepcal/nav/pocket/step_model.hpp"

namespace stepcal::nav::calibration {

struct ConvergenceOptions {
  // The offset has converged with at least min_strides counted and SE(b) ≤ max_se_m.
  // Defaults 30 strides, 0.01 m.
  std::size_t min_strides = 30;
  double max_se_m = 0.01;
  // Hybrid: keep Eq. 2 running after convergence instead of freezing b. Default false.
  bool keep_running = false;
};

struct CalibratorOptions {
  Mode mode = Mode::hybrid;
  pocket::StepModel universal = pocket::StepModel::universal();
  // The user's stored calibration (from an earlier full calibration, or the manual b).
  std::optional<double> stored_slope_m_per_deg;
  std::optional<double> stored_offset_m;
  std::optional<double> stored_offset_se_m;
  PairingOptions pairing;
  ExclusionOptions exclusion;
  OutlierOptions outliers;
  ConvergenceOptions convergence;
  DriftOptions drift;
  bool drift_recalibration = true;  // re-calibrate the offset on drift (offset, hybrid). Default true
  TrustOptions trust;
  // Estimate the foot and pocket clocks' offset and drift from the walk and pair on the
  // aligned times (see above). Off: both are taken to be on one clock. Default true.
  bool align_clocks = true;
  ClockAlignmentOptions alignment;
};

[[nodiscard]] NavResult<void> validate(const CalibratorOptions& options);

// The model a mode starts with (before any stride): universal for universal, offset and
// a full calibration walk; the stored parameters for manual, full with a stored
// calibration and hybrid (hybrid without a stored offset: universal until Eq. 2 has
// its first estimate).
[[nodiscard]] pocket::StepModel initial_model(const CalibratorOptions& options);

// The model in force changed.
struct ModelChange {
  enum class Why { offset_update, converged, fit_trusted, fit_update, recalibrated };
  std::int64_t t_ns = 0;
  pocket::StepModel model;
  Why why = Why::offset_update;
  std::size_t n = 0;  // strides behind it
};
std::string_view model_change_name(ModelChange::Why why) noexcept;

struct OffsetConverged {
  std::int64_t t_ns = 0;
  double offset_m = 0.0;
  double se_m = 0.0;
  std::size_t n = 0;
  double after_s = 0.0;  // since the first counted stride of this (re-)calibration
};

struct DriftDetected {
  std::int64_t t_ns = 0;
  double offset_in_use_m = 0.0;
  double recent_offset_m = 0.0;
  double threshold_m = 0.0;
  std::string message;  // one line: what happened and what the calibrator does about it
};

// How the strides were timed for pairing (CalibratorOptions::align_clocks).
enum class ClockUse {
  one_clock,  // as given: alignment off, or the estimate agrees with one clock (or cannot refute it yet)
  paused,     // one clock is clearly wrong but no offset can be trusted yet: nothing paired
  aligned,    // moved onto the pocket clock by the estimated map
};
std::string_view clock_use_name(ClockUse use) noexcept;  // "one_clock", "paused", "aligned"

// The calibrator changed how it times the strides and has paired the walk so far
// again: the events after this one replace every calibration event before it.
struct ClocksRealigned {
  std::int64_t t_ns = 0;  // pocket clock
  ClockUse use = ClockUse::one_clock;
  ClockAlignment alignment;  // the estimate behind the change
  std::string message;       // one line: what was found and what the calibrator does
};

// What the calibration did about a sensor that moved in the pocket.
struct OffsetRelearn {
  enum class Outcome {
    relearning,          // offset, hybrid: learning b again from the strides after the move
    relearned,           // ... done: offset_m replaces previous_offset_m
    not_enough_strides,  // ... the walk ended first (n counted, strides_needed for convergence)
    relearn_needed,      // manual, full with a stored calibration: b is kept, but belongs to the old placement
    fit_spans_move,      // full on a calibration walk: the fit mixes both placements
  };
  std::int64_t t_ns = 0;      // when decided (pocket clock)
  std::int64_t moved_ns = 0;  // when the sensor moved (SensorMoved::t_ns)
  double angle_deg = 0.0;     // SensorMoved::angle_deg
  Outcome outcome = Outcome::relearning;
  double offset_m = 0.0;          // relearned: the new offset; else the one in use
  double previous_offset_m = 0.0; // the offset in use when it moved
  std::size_t n = 0;              // strides counted after the move (the outlier rule's warm-up included)
  bool moved_again = false;       // not_enough_strides: it moved again before the offset was learned
  double se_m = 0.0;              // their standard error of b (NaN below 2)
  std::size_t strides_needed = 0; // for convergence (ConvergenceOptions::min_strides)
  std::string message;            // one line, without times: what happened and what follows
};
std::string_view offset_relearn_outcome_name(OffsetRelearn::Outcome o) noexcept;  // "relearned", ...

using CalibrationEvent = std::variant<ModelChange, OffsetConverged, DriftDetected, ClocksRealigned, OffsetRelearn>;

struct CalibrationResult {
  Mode mode = Mode::universal;
  pocket::StepModel model;           // in force at the end
  FitQuality quality;
  std::optional<LineEstimate> fit;   // the full fit over this walk (every mode computes it)
  std::optional<Trust> trust;        // full mode calibrating on this walk
  OffsetStatus offset;               // offset, hybrid
  bool converged = false;            // offset, hybrid
  std::optional<std::int64_t> converged_ns;
  int drifts = 0;
  int recalibrations = 0;
  int sensor_moves = 0;              // SensorMoved events seen
  int offsets_relearned = 0;         // ... after which the offset was learned again
  ClockUse clock_use = ClockUse::one_clock;
  std::optional<ClockAlignment> clocks;  // the latest estimate (align_clocks, once checked)
};

class Calibrator {
 public:
  static NavResult<Calibrator> create(const CalibratorOptions& options);

  Calibrator(Calibrator&&) noexcept;
  Calibrator& operator=(Calibrator&&) noexcept;
  ~Calibrator();

  void push_cycle(const pocket::GaitCycle& cycle);
  void push_stride(const FootStride& stride);
  // After the cycle that confirmed it (the pocket INS emits it then).
  void push_sensor_moved(const pocket::SensorMoved& moved);
  void finish();

  [[nodiscard]] const pocket::StepModel& model() const;
  void take_events(std::vector<CalibrationEvent>& out);
  [[nodiscard]] CalibrationResult result() const;
  // Every paired stride with its exclusion (outliers of the mode's estimator marked).
  [[nodiscard]] const std::vector<CalibrationSample>& samples() const;
  [[nodiscard]] const PairingCounts& pairing() const;

  class Impl;

 private:
  explicit Calibrator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The model in force at time t from a list of model changes (the first one before it).
// With look_back, the times before the first change take the first change's model
// instead of the initial one: a recorded walk replayed after the fact, where the offset
// the first strides taught is a better guess for those strides than the prior was.
class ModelTimeline {
 public:
  explicit ModelTimeline(pocket::StepModel initial, bool look_back = false) : initial_(initial), look_back_(look_back) {}
  void add(const ModelChange& c) { changes_.push_back(c); }
  [[nodiscard]] pocket::StepModel at(std::int64_t t_ns) const;

 private:
  pocket::StepModel initial_;
  bool look_back_ = false;
  std::vector<ModelChange> changes_;  // in time order
};

}  // namespace stepcal::nav::calibration

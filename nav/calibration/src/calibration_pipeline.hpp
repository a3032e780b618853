#pragma once
// The calibration on one time base: pairing by time (stride_pairing.hpp) → class
// exclusions → outlier rule → the mode's estimator → model, convergence and drift, as
// calibrator.hpp describes them. The Calibrator owns one; when it changes how the foot
// strides are timed (clock alignment) it builds a fresh one and replays the walk so far.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "stepcal/nav/calibration/calibrator.hpp"

namespace stepcal::nav::calibration::detail {

class Pipeline {
 public:
  explicit Pipeline(const CalibratorOptions& o)
      : o_(o),
        pairer_(o.pairing),
        full_(o.outliers),
        offset_(slope_for_offset(o), prior_offset(o), o.outliers),
        drift_(o.drift) {
    model_ = initial_model(o);
    calibrating_full_ = o.mode == Mode::full && !(o.stored_slope_m_per_deg && o.stored_offset_m);
    if (o.mode == Mode::full && !calibrating_full_) {
      drift_.set_reference(*o.stored_offset_m, o.stored_offset_se_m.value_or(0.0));
    }
  }

  static double slope_for_offset(const CalibratorOptions& o) {
    if (o.mode == Mode::hybrid || o.mode == Mode::manual || o.mode == Mode::full) {
      return o.stored_slope_m_per_deg.value_or(o.universal.slope_m_per_deg);
    }
    return o.universal.slope_m_per_deg;
  }
  static double prior_offset(const CalibratorOptions& o) {
    if (o.mode == Mode::offset) return o.universal.offset_m;
    return o.stored_offset_m.value_or(o.universal.offset_m);
  }

  void push_cycle(const pocket::GaitCycle& cycle);
  void push_stride(const FootStride& stride);
  void push_sensor_moved(const pocket::SensorMoved& moved);
  void finish();
  [[nodiscard]] CalibrationResult result() const;
  // Moves the queued events into out (appended).
  void take_events(std::vector<CalibrationEvent>& out) {
    out.insert(out.end(), events_.begin(), events_.end());
    events_.clear();
  }

  void drain();
  void process(const StridePair& p);
  void offset_step(const CalibrationSample& s, int id);
  void full_step(const CalibrationSample& s);
  void fixed_drift_step(const CalibrationSample& s);
  // Where the offset in use came from: learned on this walk (offset, hybrid, once
  // converged) or a stored full calibration (full mode).
  enum class OffsetSource { learned, stored };
  // Feeds one residual to the drift monitor; on a drift, counts it and queues its event
  // (the message says what follows from it for that source). Returns the reading.
  DriftReading watch_drift(const CalibrationSample& s, double residual, OffsetSource source);
  void mark_rejected(const std::vector<int>& ids);
  void set_model(std::int64_t t, const pocket::StepModel& m, ModelChange::Why why, std::size_t n);
  void check_convergence(std::int64_t t);
  // Offset, hybrid: the offset converged again after the sensor moved.
  void relearned(std::int64_t t);
  void emit_relearn(std::int64_t t, OffsetRelearn::Outcome outcome, std::int64_t moved_ns, double angle_deg,
                    bool moved_again = false);

  CalibratorOptions o_;
  StridePairer pairer_;
  FullFit full_;
  OffsetEstimator offset_;
  DriftMonitor drift_;
  pocket::StepModel model_;
  std::vector<CalibrationSample> samples_;
  std::vector<CalibrationEvent> events_;
  std::vector<double> class_x_, class_y_;  // passed the class rule
  bool calibrating_full_ = false;
  bool fit_trusted_ = false;
  bool converged_ = false;       // this (re-)calibration of the offset has converged
  bool ever_converged_ = false;
  std::optional<std::int64_t> converged_ns_;
  std::optional<std::int64_t> calibration_start_ns_;
  double frozen_sd_ = 0.0;
  int drifts_ = 0;
  int recalibrations_ = 0;
  int sensor_moves_ = 0;
  int offsets_relearned_ = 0;
  // Learning the offset again after the sensor moved (offset, hybrid): Eq. 2 restarted,
  // until it converges.
  struct Relearn {
    std::int64_t moved_ns = 0;
    double angle_deg = 0.0;
    double previous_offset_m = 0.0;  // in use when it moved
    std::size_t strides = 0;         // added to Eq. 2 since (the warm-up included)
  };
  std::optional<Relearn> relearn_;
};

}  // namespace stepcal::nav::calibration::detail

#include "stepcal/nav/calibration/calibrator.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "calibration_pipeline.hpp"
#include "clock_tracker.hpp"

namespace stepcal::nav::calibration {

namespace {

NavResult<void> bad(const std::string& what) {
  return nav_error(NavErrc::bad_options, "calibration: " + what);
}

}  // namespace

std::string_view clock_use_name(ClockUse use) noexcept {
  switch (use) {
    case ClockUse::one_clock: return "one_clock";
    case ClockUse::paused: return "paused";
    case ClockUse::aligned: return "aligned";
  }
  return "unknown";
}

std::string_view offset_relearn_outcome_name(OffsetRelearn::Outcome o) noexcept {
  switch (o) {
    case OffsetRelearn::Outcome::relearning: return "relearning";
    case OffsetRelearn::Outcome::relearned: return "relearned";
    case OffsetRelearn::Outcome::not_enough_strides: return "not_enough_strides";
    case OffsetRelearn::Outcome::relearn_needed: return "relearn_needed";
    case OffsetRelearn::Outcome::fit_spans_move: return "fit_spans_move";
  }
  return "unknown";
}

std::string_view model_change_name(ModelChange::Why why) noexcept {
  switch (why) {
    case ModelChange::Why::offset_update: return "offset_update";
    case ModelChange::Why::converged: return "converged";
    case ModelChange::Why::fit_trusted: return "fit_trusted";
    case ModelChange::Why::fit_update: return "fit_update";
    case ModelChange::Why::recalibrated: return "recalibrated";
  }
  return "unknown";
}

NavResult<void> validate(const CalibratorOptions& o) {
  auto finite = [](const std::optional<double>& v) { return !v || std::isfinite(*v); };
  if (!finite(o.stored_slope_m_per_deg) || !finite(o.stored_offset_m) || !finite(o.stored_offset_se_m)) {
    return bad("a stored parameter is not a finite number");
  }
  if (o.mode == Mode::hybrid && !o.stored_slope_m_per_deg) {
    return bad("hybrid mode needs the user's slope from a full calibration (give --slope A, or run a full "
               "calibration walk first)");
  }
  if (o.mode == Mode::manual && !o.stored_offset_m) {
    return bad("manual mode needs the manual offset (walk a known distance and give it, e.g. --known-distance D)");
  }
  if (o.stored_slope_m_per_deg && !(*o.stored_slope_m_per_deg > 0.0 && *o.stored_slope_m_per_deg < 1.0)) {
    return bad("the stored slope must be between 0 and 1 m/deg (a typical value is 0.03–0.06)");
  }
  if (!(o.pairing.tolerance_s >= 0.0 && o.pairing.tolerance_s <= 1.0) ||
      !(o.pairing.horizon_s > 0.0 && o.pairing.horizon_s <= 600.0)) {
    return bad("pairing tolerance must be 0–1 s and the horizon 0–600 s");
  }
  if (o.outliers.warmup < 0 || o.outliers.warmup > 1000 || !(o.outliers.k > 0.0) || !(o.outliers.sigma_floor_m > 0.0)) {
    return bad("outlier rule: warmup 0–1000 strides, k > 0 and sigma_floor_m > 0 are required");
  }
  if (o.convergence.min_strides < 2 || !(o.convergence.max_se_m > 0.0)) {
    return bad("convergence needs min_strides ≥ 2 and max_se_m > 0");
  }
  if (o.drift.window < 5 || !(o.drift.k > 0.0) || !(o.drift.min_shift_m >= 0.0)) {
    return bad("drift monitor needs a window of at least 5 strides, k > 0 and min_shift_m ≥ 0");
  }
  const ClockAlignmentOptions& c = o.alignment;
  if (!(c.max_offset_s > 0.0 && c.max_offset_s <= 86400.0) || !(c.max_drift_ppm >= 0.0 && c.max_drift_ppm <= 10000.0) ||
      !(c.search_span_s >= 60.0) ||
      !(c.peak_phase >= 0.0 && c.peak_phase < 1.0) || !(c.match_window_s > 0.0 && c.match_window_s <= 0.5) ||
      !(c.min_separation_s > 2.0 * c.match_window_s) || c.min_matches < 2 || !(c.min_match_fraction >= 0.0 && c.min_match_fraction <= 1.0) ||
      c.min_margin < 1 || !(c.margin_fraction >= 0.0) || !(c.min_drift_span_s > 0.0) || !(c.min_correction_s >= 0.0)) {
    return bad("clock alignment needs max_offset_s 0–86400 s, max_drift_ppm 0–10000, search_span_s ≥ 60 s, "
               "peak_phase 0–1, match_window_s 0–0.5 s, min_separation_s > 2·match_window_s, min_matches ≥ 2, "
               "min_match_fraction 0–1, min_margin ≥ 1, min_drift_span_s > 0 and margin_fraction, min_correction_s ≥ 0");
  }
  return {};
}

pocket::StepModel initial_model(const CalibratorOptions& o) {
  switch (o.mode) {
    case Mode::universal:
    case Mode::offset: return o.universal;
    case Mode::full:
      if (!(o.stored_slope_m_per_deg && o.stored_offset_m)) return o.universal;
      return {*o.stored_slope_m_per_deg, *o.stored_offset_m};
    case Mode::manual:
      return {o.stored_slope_m_per_deg.value_or(o.universal.slope_m_per_deg), o.stored_offset_m.value_or(o.universal.offset_m)};
    case Mode::hybrid:
      // The stored slope pairs with the stored offset; without one, the universal model
      // is the better guess until Eq. 2 has its first estimate (the stored slope with
      // the universal offset would be far off for a user like the paper's user 1).
      if (!o.stored_offset_m || !o.stored_slope_m_per_deg) return o.universal;
      return {*o.stored_slope_m_per_deg, *o.stored_offset_m};
  }
  return o.universal;
}

pocket::StepModel ModelTimeline::at(std::int64_t t_ns) const {
  pocket::StepModel m = look_back_ && !changes_.empty() ? changes_.front().model : initial_;
  for (const ModelChange& c : changes_) {
    if (c.t_ns > t_ns) break;
    m = c.model;
  }
  return m;
}

// --- Calibrator: the pipeline, behind the clock alignment ----------------------------

class Calibrator::Impl {
 public:
  explicit Impl(const CalibratorOptions& o) : o_(o), pipe_(std::make_unique<detail::Pipeline>(o)) {
    if (o.align_clocks) clocks_.emplace(o.alignment);
  }

  [[nodiscard]] bool pairing() const { return !clocks_ || clocks_->use() != ClockUse::paused; }

  void push_cycle(const pocket::GaitCycle& c) {
    ++cycles_;
    if (clocks_) clocks_->add(c);
    if (pairing()) pipe_->push_cycle(c);
    forward();
  }

  void push_sensor_moved(const pocket::SensorMoved& m) {
    moves_.push_back({cycles_, m});
    if (pairing()) pipe_->push_sensor_moved(m);
    forward();
  }

  void push_stride(const FootStride& s) {
    if (!clocks_) {
      pipe_->push_stride(s);
      forward();
      return;
    }
    clocks_->add(s);
    if (pairing()) pipe_->push_stride(clocks_->to_pocket(s));
    forward();
    if (clocks_->update(false)) repair();
  }

  void finish() {
    if (clocks_ && clocks_->update(true)) repair();
    pipe_->finish();
    forward();
  }

  // A fresh pipeline fed the whole walk so far, timed the new way.
  void repair() {
    auto fresh = std::make_unique<detail::Pipeline>(o_);
    if (pairing()) {
      // Each move again after the cycle it came after.
      std::size_t cycles = 0, next_move = 0;
      auto moves_up_to = [&](std::size_t n) {
        while (next_move < moves_.size() && moves_[next_move].after_cycles <= n) fresh->push_sensor_moved(moves_[next_move++].moved);
      };
      moves_up_to(0);
      clocks_->replay(
          [&](const pocket::GaitCycle& c) {
            fresh->push_cycle(c);
            moves_up_to(++cycles);
          },
          [&](const FootStride& s) { fresh->push_stride(clocks_->to_pocket(s)); });
      moves_up_to(moves_.size() + cycles_);
    }
    ClocksRealigned ev;
    ev.t_ns = clocks_->latest_ns();
    ev.use = clocks_->use();
    ev.alignment = clocks_->estimate().value_or(ClockAlignment{});
    ev.message = realign_message(ev);
    events_.emplace_back(std::move(ev));
    pipe_ = std::move(fresh);
    forward();
  }

  static std::string realign_message(const ClocksRealigned& ev) {
    const ClockAlignment& a = ev.alignment;
    char buf[480];
    switch (ev.use) {
      case ClockUse::aligned: {
        char drift[48] = "drift not measurable yet";
        if (a.drift_estimated) std::snprintf(drift, sizeof drift, "drift %+.1f ppm", a.map.drift_ppm);
        std::snprintf(buf, sizeof buf,
                      "the foot clock is %+.3f s from the pocket clock (%s; %d strides matched, %.1f ms rms): strides "
                      "moved onto the pocket clock, the walk paired again",
                      1e-9 * static_cast<double>(a.map.offset_ns), drift, a.matched, 1e3 * a.residual_rms_s);
        break;
      }
      case ClockUse::paused:
        std::snprintf(buf, sizeof buf, "the foot and pocket clocks disagree and no offset can be trusted yet (%s): pairing "
                      "paused", a.reason.c_str());
        break;
      case ClockUse::one_clock:
        std::snprintf(buf, sizeof buf, "one clock fits the foot and pocket IMU after all: pairing as recorded again");
        break;
    }
    return buf;
  }

  void forward() {
    pipe_->take_events(events_);
  }

  CalibratorOptions o_;
  std::size_t cycles_ = 0;  // pushed so far
  struct Move {
    std::size_t after_cycles = 0;
    pocket::SensorMoved moved;
  };
  std::vector<Move> moves_;  // for a replay
  std::unique_ptr<detail::Pipeline> pipe_;
  std::optional<detail::ClockTracker> clocks_;
  std::vector<CalibrationEvent> events_;
};

NavResult<Calibrator> Calibrator::create(const CalibratorOptions& options) {
  if (auto ok = validate(options); !ok) return tl::unexpected(ok.error());
  return Calibrator(std::make_unique<Impl>(options));
}

Calibrator::Calibrator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Calibrator::Calibrator(Calibrator&&) noexcept = default;
Calibrator& Calibrator::operator=(Calibrator&&) noexcept = default;
Calibrator::~Calibrator() = default;

void Calibrator::push_cycle(const pocket::GaitCycle& cycle) { impl_->push_cycle(cycle); }
void Calibrator::push_stride(const FootStride& stride) { impl_->push_stride(stride); }
void Calibrator::push_sensor_moved(const pocket::SensorMoved& moved) { impl_->push_sensor_moved(moved); }
void Calibrator::finish() { impl_->finish(); }

const pocket::StepModel& Calibrator::model() const { return impl_->pipe_->model_; }

void Calibrator::take_events(std::vector<CalibrationEvent>& out) {
  out.insert(out.end(), impl_->events_.begin(), impl_->events_.end());
  impl_->events_.clear();
}

const std::vector<CalibrationSample>& Calibrator::samples() const { return impl_->pipe_->samples_; }
const PairingCounts& Calibrator::pairing() const { return impl_->pipe_->pairer_.counts(); }

CalibrationResult Calibrator::result() const {
  CalibrationResult r = impl_->pipe_->result();
  if (impl_->clocks_) {
    r.clock_use = impl_->clocks_->use();
    r.clocks = impl_->clocks_->estimate();
  }
  return r;
}

}  // namespace stepcal::nav::calibration

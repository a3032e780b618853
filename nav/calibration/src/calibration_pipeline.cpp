#include "calibration_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "not_a_number.hpp"

namespace stepcal::nav::calibration::detail {

namespace {
bool is_offset_mode(Mode m) { return m == Mode::offset || m == Mode::hybrid; }
}  // namespace

void Pipeline::set_model(std::int64_t t, const pocket::StepModel& m, ModelChange::Why why, std::size_t n) {
  const bool same = m.slope_m_per_deg == model_.slope_m_per_deg && m.offset_m == model_.offset_m;
  model_ = m;
  if (!same || why != ModelChange::Why::offset_update) events_.emplace_back(ModelChange{t, m, why, n});
}

void Pipeline::mark_rejected(const std::vector<int>& ids) {
  for (int id : ids) {
    if (id >= 0 && static_cast<std::size_t>(id) < samples_.size()) samples_[static_cast<std::size_t>(id)].excluded = Exclusion::outlier;
  }
}

void Pipeline::check_convergence(std::int64_t t) {
  const OffsetStatus st = offset_.status();
  if (converged_ || st.n < o_.convergence.min_strides || !(st.se_m <= o_.convergence.max_se_m)) return;
  converged_ = true;
  ever_converged_ = true;
  if (!converged_ns_) converged_ns_ = t;
  frozen_sd_ = st.residual_sd_m;
  OffsetConverged ev;
  ev.t_ns = t;
  ev.offset_m = st.offset_m;
  ev.se_m = st.se_m;
  ev.n = st.n;
  ev.after_s = calibration_start_ns_ ? 1e-9 * static_cast<double>(t - *calibration_start_ns_) : 0.0;
  events_.emplace_back(ev);
  drift_.set_reference(st.offset_m, st.se_m);
  drift_.reset();
  set_model(t, {offset_.slope(), st.offset_m}, ModelChange::Why::converged, st.n);
  if (relearn_) relearned(t);
}

void Pipeline::offset_step(const CalibrationSample& s, int id) {
  const double r = s.length_m - offset_.slope() * s.amplitude_deg;
  const bool frozen = converged_ && o_.mode == Mode::hybrid && !o_.convergence.keep_running;
  if (!frozen) {
    if (!calibration_start_ns_) calibration_start_ns_ = s.t_ns;
    if (relearn_) ++relearn_->strides;
    const AddResult res = offset_.add_residual(r, id);
    mark_rejected(offset_.take_rejected_ids());
    if (res != AddResult::rejected) {
      const OffsetStatus st = offset_.status();
      if (st.n > 0) set_model(s.t_ns, {offset_.slope(), st.offset_m}, ModelChange::Why::offset_update, st.n);
      check_convergence(s.t_ns);
      if (converged_) drift_.set_reference(st.offset_m, st.se_m);
    }
  } else {
    // Frozen: the estimator's gate around the frozen offset marks outliers; the drift
    // monitor (a median) sees every residual, so a shift larger than the gate is found.
    const double gate = o_.outliers.k * std::max(std::isfinite(frozen_sd_) ? frozen_sd_ : 0.0, o_.outliers.sigma_floor_m);
    if (std::abs(r - model_.offset_m) > gate) samples_[static_cast<std::size_t>(id)].excluded = Exclusion::outlier;
  }
  if (!converged_) return;
  const DriftReading d = watch_drift(s, r, OffsetSource::learned);
  if (!d.drift) return;
  if (!o_.drift_recalibration) {
    drift_.reset();
    return;
  }
  // Re-calibrate from the recent strides after the change: its most likely place in the
  // window is where the cumulative sum of the residuals' deviations from their mean
  // peaks (CUSUM change-point estimate); the strides before it still show the old offset.
  ++recalibrations_;
  const std::deque<double> recent = drift_.window();
  double mean = 0.0;
  for (double rr : recent) mean += rr / static_cast<double>(recent.size());
  std::size_t change = 0;
  double cusum = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < recent.size(); ++i) {
    cusum += recent[i] - mean;
    if (std::abs(cusum) > peak) {
      peak = std::abs(cusum);
      change = i + 1;
    }
  }
  if (change >= recent.size()) change = 0;
  offset_.restart(d.recent_offset_m);
  converged_ = false;
  calibration_start_ns_ = s.t_ns;
  for (std::size_t i = change; i < recent.size(); ++i) offset_.add_residual(recent[i], -1);
  offset_.take_rejected_ids();
  drift_.reset();
  const OffsetStatus st = offset_.status();
  set_model(s.t_ns, {offset_.slope(), st.n > 0 ? st.offset_m : d.recent_offset_m}, ModelChange::Why::recalibrated, st.n);
  check_convergence(s.t_ns);
}

// The offset converged again after the sensor moved: it was learned from the strides
// after the move.
void Pipeline::relearned(std::int64_t t) {
  const Relearn done = *relearn_;
  relearn_.reset();
  ++offsets_relearned_;
  const OffsetStatus st = offset_.status();
  OffsetRelearn ev;
  ev.t_ns = t;
  ev.moved_ns = done.moved_ns;
  ev.angle_deg = done.angle_deg;
  ev.outcome = OffsetRelearn::Outcome::relearned;
  ev.offset_m = st.offset_m;
  ev.previous_offset_m = done.previous_offset_m;
  ev.n = done.strides;
  ev.se_m = st.se_m;
  ev.strides_needed = o_.convergence.min_strides;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "the sensor moved in the pocket (swing axis turned %.1f deg); the offset was re-learned from the %zu "
                "strides after it: %.3f m (was %.3f m)",
                ev.angle_deg, ev.n, ev.offset_m, ev.previous_offset_m);
  ev.message = buf;
  events_.emplace_back(std::move(ev));
}

void Pipeline::emit_relearn(std::int64_t t, OffsetRelearn::Outcome outcome, std::int64_t moved_ns, double angle_deg,
                            bool moved_again) {
  OffsetRelearn ev;
  ev.t_ns = t;
  ev.moved_again = moved_again;
  ev.outcome = outcome;
  ev.moved_ns = moved_ns;
  ev.angle_deg = angle_deg;
  ev.strides_needed = o_.convergence.min_strides;
  ev.offset_m = ev.previous_offset_m = model_.offset_m;
  if (relearn_) {
    ev.previous_offset_m = relearn_->previous_offset_m;
    ev.n = relearn_->strides;
    ev.se_m = offset_.status().se_m;
  }
  char buf[400];
  switch (outcome) {
    case OffsetRelearn::Outcome::relearning:
      std::snprintf(buf, sizeof buf,
                    "the sensor moved in the pocket (swing axis turned %.1f deg): learning the step-length offset again "
                    "from the foot IMU's strides after it (at least %zu)",
                    ev.angle_deg, ev.strides_needed);
      break;
    case OffsetRelearn::Outcome::not_enough_strides:
      std::snprintf(buf, sizeof buf,
                    "the sensor moved in the pocket (swing axis turned %.1f deg) and only %zu foot strides were counted "
                    "after it%s: the offset %.3f m in use has not settled on the new placement; re-learn it (walk %zu "
                    "strides with the foot sensor)",
                    ev.angle_deg, ev.n, ev.moved_again ? " before it moved again" : "", ev.offset_m, ev.strides_needed);
      break;
    case OffsetRelearn::Outcome::relearn_needed:
      std::snprintf(buf, sizeof buf,
                    "the sensor moved in the pocket (swing axis turned %.1f deg): the offset %.3f m belongs to its old "
                    "placement; re-learn it (walk %zu strides with the foot sensor, hybrid mode)",
                    ev.angle_deg, ev.offset_m, ev.strides_needed);
      break;
    case OffsetRelearn::Outcome::fit_spans_move:
      std::snprintf(buf, sizeof buf,
                    "the sensor moved in the pocket (swing axis turned %.1f deg) during this calibration walk: the fitted "
                    "offset mixes both placements (hybrid mode learns it again on every walk)",
                    ev.angle_deg);
      break;
    case OffsetRelearn::Outcome::relearned: buf[0] = '\0'; break;  // relearned() has its own
  }
  ev.message = buf;
  events_.emplace_back(std::move(ev));
}

void Pipeline::push_sensor_moved(const pocket::SensorMoved& m) {
  ++sensor_moves_;
  // Pairs of the cycles it ran through that were formed before it was confirmed.
  for (CalibrationSample& smp : samples_) {
    for (const pocket::CycleCorrection& k : m.corrected) {
      if (smp.cycle_index == k.index && smp.excluded == Exclusion::none) smp.excluded = Exclusion::sensor_moved;
    }
  }
  if (is_offset_mode(o_.mode)) {
    // A move while an earlier one is still being learned: that one is given up, the offset
    // is learned from this one on.
    if (relearn_) {
      emit_relearn(m.detected_ns, OffsetRelearn::Outcome::not_enough_strides, relearn_->moved_ns, relearn_->angle_deg,
                   true);
    }
    relearn_ = Relearn{m.t_ns, m.angle_deg, model_.offset_m, 0};
    emit_relearn(m.detected_ns, OffsetRelearn::Outcome::relearning, m.t_ns, m.angle_deg);
    // Eq. 2 starts again, as at the start of a walk: the model in force stays until the
    // outlier rule's warm-up has passed, then follows the new estimate until it has
    // converged (hybrid: then frozen again).
    offset_.restart(model_.offset_m);
    converged_ = false;
    calibration_start_ns_.reset();
    drift_.reset();
    // The strides after the move that were paired before it was confirmed (the old
    // offset may have called some of them outliers: they are judged again).
    for (std::size_t i = 0; i < samples_.size(); ++i) {
      CalibrationSample& smp = samples_[i];
      if (smp.t_ns <= m.t_ns || (smp.excluded != Exclusion::none && smp.excluded != Exclusion::outlier)) continue;
      smp.excluded = Exclusion::none;
      // Their model changes happen now, not when they were paired (the timeline is causal).
      CalibrationSample now = smp;
      now.t_ns = std::max(now.t_ns, m.detected_ns);
      offset_step(now, static_cast<int>(i));
    }
    return;
  }
  // Universal mode has no offset of the user's to lose.
  if (o_.mode == Mode::manual || (o_.mode == Mode::full && !calibrating_full_)) {
    emit_relearn(m.detected_ns, OffsetRelearn::Outcome::relearn_needed, m.t_ns, m.angle_deg);
  } else if (calibrating_full_) {
    emit_relearn(m.detected_ns, OffsetRelearn::Outcome::fit_spans_move, m.t_ns, m.angle_deg);
  }
}

void Pipeline::full_step(const CalibrationSample& s) {
  if (!calibrating_full_) return;
  const auto e = full_.estimate();
  if (!e) return;
  const FitQuality q = quality_of(full_.amplitudes(), full_.lengths(), e->slope, e->offset, e->slope_se, e->offset_se);
  const Trust t = assess_full(q, e->slope, o_.trust);
  if (!t.trustworthy) return;
  set_model(s.t_ns, {e->slope, e->offset}, fit_trusted_ ? ModelChange::Why::fit_update : ModelChange::Why::fit_trusted,
            e->n);
  fit_trusted_ = true;
}

void Pipeline::fixed_drift_step(const CalibrationSample& s) {
  // A stored full calibration in use: say so when this walk's offset departs from it.
  if (o_.mode != Mode::full || calibrating_full_) return;
  const double r = s.length_m - model_.slope_m_per_deg * s.amplitude_deg;
  if (watch_drift(s, r, OffsetSource::stored).drift) drift_.reset();
}

DriftReading Pipeline::watch_drift(const CalibrationSample& s, double residual, OffsetSource source) {
  const DriftReading d = drift_.add(residual);
  if (!d.drift) return d;
  // The message says what follows: a learned offset is re-calibrated (when allowed), a
  // stored one only the user can replace.
  char buf[320];
  if (source == OffsetSource::learned) {
    std::snprintf(buf, sizeof buf,
                  "the step-length offset has drifted: the last %zu strides give %.3f m, %.3f m from the %.3f m in use "
                  "(threshold %.3f m); the sensor has probably moved on the thigh%s",
                  drift_.size(), d.recent_offset_m, d.recent_offset_m - model_.offset_m, model_.offset_m, d.threshold_m,
                  o_.drift_recalibration ? ", re-calibrating the offset from the foot IMU" : "");
  } else {
    std::snprintf(buf, sizeof buf,
                  "this walk's step-length offset (%.3f m over the last %zu strides) departs from the stored %.3f m by "
                  "more than %.3f m; the sensor has probably moved: use hybrid mode to re-calibrate the offset",
                  d.recent_offset_m, drift_.size(), model_.offset_m, d.threshold_m);
  }
  ++drifts_;
  DriftDetected ev;
  ev.t_ns = s.t_ns;
  ev.offset_in_use_m = model_.offset_m;
  ev.recent_offset_m = d.recent_offset_m;
  ev.threshold_m = d.threshold_m;
  ev.message = buf;
  events_.emplace_back(std::move(ev));
  return d;
}

void Pipeline::process(const StridePair& p) {
  CalibrationSample s = make_sample(p, o_.exclusion);
  const int id = static_cast<int>(samples_.size());
  samples_.push_back(s);
  if (s.excluded != Exclusion::none) return;
  class_x_.push_back(s.amplitude_deg);
  class_y_.push_back(s.length_m);
  full_.add(s.amplitude_deg, s.length_m, id);
  const std::vector<int> full_rejected = full_.take_rejected_ids();
  if (o_.mode == Mode::full) mark_rejected(full_rejected);
  if (is_offset_mode(o_.mode)) offset_step(samples_.back(), id);
  if (o_.mode == Mode::full) {
    full_step(s);
    fixed_drift_step(s);
  }
}

void Pipeline::drain() {
  std::vector<StridePair> pairs;
  pairer_.take(pairs);
  for (const auto& p : pairs) process(p);
}

void Pipeline::push_cycle(const pocket::GaitCycle& cycle) {
  pairer_.push_cycle(cycle);
  drain();
}

void Pipeline::push_stride(const FootStride& stride) {
  pairer_.push_stride(stride);
  drain();
}

void Pipeline::finish() {
  Pipeline& m = *this;
  m.pairer_.flush();
  m.drain();
  m.full_.flush();
  const std::vector<int> full_rejected = m.full_.take_rejected_ids();
  if (m.o_.mode == Mode::full) m.mark_rejected(full_rejected);
  const std::int64_t t_end = m.samples_.empty() ? 0 : m.samples_.back().t_ns;
  if (is_offset_mode(m.o_.mode) && m.offset_.warming_up()) {
    m.offset_.flush();
    m.mark_rejected(m.offset_.take_rejected_ids());
    const OffsetStatus st = m.offset_.status();
    if (st.n > 0) m.set_model(t_end, {m.offset_.slope(), st.offset_m}, ModelChange::Why::offset_update, st.n);
    m.check_convergence(t_end);
  }
  if (m.calibrating_full_ && !m.samples_.empty()) m.full_step(m.samples_.back());
  // A move whose offset did not converge again before the data ended.
  if (m.relearn_) {
    m.emit_relearn(t_end, OffsetRelearn::Outcome::not_enough_strides, m.relearn_->moved_ns, m.relearn_->angle_deg);
  }
}

CalibrationResult Pipeline::result() const {
  const Pipeline& m = *this;
  CalibrationResult r;
  r.mode = m.o_.mode;
  r.model = m.model_;
  r.fit = m.full_.estimate();
  r.offset = m.offset_.status();
  r.converged = m.ever_converged_;
  r.converged_ns = m.converged_ns_;
  r.drifts = m.drifts_;
  r.recalibrations = m.recalibrations_;
  r.sensor_moves = m.sensor_moves_;
  r.offsets_relearned = m.offsets_relearned_;
  // Quality of the model in force over the strides its estimator counted.
  if (m.o_.mode == Mode::full) {
    const double se_a = r.fit && m.calibrating_full_ ? r.fit->slope_se : kNaN;
    const double se_b = r.fit && m.calibrating_full_ ? r.fit->offset_se : kNaN;
    r.quality = quality_of(m.full_.amplitudes(), m.full_.lengths(), r.model.slope_m_per_deg, r.model.offset_m, se_a, se_b);
    if (m.calibrating_full_) {
      if (r.fit) {
        const FitQuality fq = quality_of(m.full_.amplitudes(), m.full_.lengths(), r.fit->slope, r.fit->offset,
                                         r.fit->slope_se, r.fit->offset_se);
        r.trust = assess_full(fq, r.fit->slope, m.o_.trust);
        r.quality = fq;
        if (!r.trust->trustworthy) r.model = m.model_;  // not applied: the universal model stays
      } else {
        Trust t;
        t.reasons.push_back(m.full_.amplitudes().size() < 2 ? "too few usable strides for a fit"
                                                            : "no spread of delta-theta at all: every stride had the same swing");
        t.advice = "walk slower, then faster: for example two minutes each at about 4, 5 and 6 km/h on level ground, "
                   "with both sensors on, then calibrate again";
        r.trust = t;
      }
    }
    r.quality.outliers = m.full_.rejected();
  } else {
    const double se_b = is_offset_mode(m.o_.mode) ? r.offset.se_m : kNaN;
    r.quality = quality_of(m.class_x_, m.class_y_, r.model.slope_m_per_deg, r.model.offset_m, kNaN, se_b);
    if (is_offset_mode(m.o_.mode)) {
      r.quality.n = r.offset.n;
      r.quality.outliers = m.offset_.rejected();
    } else {
      r.quality.outliers = 0;
    }
  }
  for (const CalibrationSample& s : m.samples_) r.quality.excluded.count(s.excluded);
  r.quality.pairing = m.pairer_.counts();
  return r;
}

}  // namespace stepcal::nav::calibration::detail

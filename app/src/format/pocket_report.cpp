#include "format/pocket_report.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/core.h>

#include "format/number_text.hpp"

namespace stepcal::app {

namespace cal = nav::calibration;

namespace {

// A time of the walk as the report gives it: seconds from the first sample of the pocket
// recording, the time base of --gt files too (its device clock may read anything there).
double walk_s(const PocketRun& run, std::int64_t t_ns) { return sec(t_ns - run.pocket_summary.first_ns); }

nlohmann::json num(double v, double scale = 1e6) {
  if (!std::isfinite(v)) return nullptr;
  return std::round(v * scale) / scale;
}

const char* table3_name(cal::Mode m) {
  switch (m) {
    case cal::Mode::universal: return "Universal parameters";
    case cal::Mode::manual: return "Manual calibration";
    case cal::Mode::offset: return "Offset calibration";
    case cal::Mode::full: return "Full calibration";
    case cal::Mode::hybrid: return "Hybrid calibration";
  }
  return "?";
}

// Trustworthy: a full calibration's assessment; offset and hybrid: converged; the
// fixed modes have nothing to trust (null).
std::optional<bool> trustworthy(const cal::ModeRun& r) {
  if (r.result.trust) return r.result.trust->trustworthy;
  if (r.mode == cal::Mode::offset || r.mode == cal::Mode::hybrid) return r.result.converged;
  return std::nullopt;
}

// The last word of the calibration on each sensor move (a move is re-learned, or says
// what is missing, once), in time order.
std::vector<cal::OffsetRelearn> relearn_outcomes(const cal::ModeRun& run) {
  std::vector<cal::OffsetRelearn> out;
  for (const auto& e : run.events) {
    const auto* r = std::get_if<cal::OffsetRelearn>(&e);
    if (r == nullptr) continue;
    auto same = std::find_if(out.begin(), out.end(), [&](const cal::OffsetRelearn& o) { return o.moved_ns == r->moved_ns; });
    if (same != out.end()) {
      *same = *r;
    } else {
      out.push_back(*r);
    }
  }
  return out;
}

// "the sensor moved in the pocket at t = 228.5 s (≈ 3.1°)" and what the mode did about it.
std::string relearn_text(const PocketRun& run, const cal::OffsetRelearn& r) {
  const std::string moved =
      fmt::format("the sensor moved in the pocket at t = {:.1f} s (≈ {:.1f}°)", walk_s(run, r.moved_ns), r.angle_deg);
  switch (r.outcome) {
    case cal::OffsetRelearn::Outcome::relearned:
      return fmt::format("{}; the offset was re-learned from the {} strides after it: b = {:.4f} m (was {:.4f} m)", moved,
                         r.n, r.offset_m, r.previous_offset_m);
    case cal::OffsetRelearn::Outcome::relearning:  // superseded by a later outcome unless the data ended
    case cal::OffsetRelearn::Outcome::not_enough_strides:
      return fmt::format("{}; only {} foot strides were counted after it{}, the offset b = {:.4f} m in use has not "
                         "settled on the new placement: re-learn the offset (walk {} strides with the foot sensor)",
                         moved, r.n, r.moved_again ? " before it moved again" : "", r.offset_m, r.strides_needed);
    case cal::OffsetRelearn::Outcome::relearn_needed:
      return fmt::format("{}; the offset b = {:.4f} m belongs to its old placement: re-learn the offset (walk {} strides "
                         "with the foot sensor, hybrid mode)",
                         moved, r.offset_m, r.strides_needed);
    case cal::OffsetRelearn::Outcome::fit_spans_move:
      return fmt::format("{} during this calibration walk: the fitted offset mixes both placements (hybrid mode re-learns "
                         "it on every walk)",
                         moved);
  }
  return moved;
}

nlohmann::json summary_json(const nav::eval::ErrorSummary& s, double scale) {
  nlohmann::json j = {{"n", s.n},         {"mean", num(s.mean, scale)}, {"std", num(s.std, scale)},
                      {"median", num(s.median, scale)}, {"q3", num(s.q3, scale)}, {"max", num(s.max, scale)}};
  auto cdf = nlohmann::json::array();
  for (const auto& p : s.cdf) cdf.push_back({num(p.value, scale), num(p.fraction, 1e6)});
  j["cdf"] = std::move(cdf);
  return j;
}

nlohmann::json mode_json(const ModeReport& m, const PocketRun& run) {
  nlohmann::json j;
  j["mode"] = std::string(cal::mode_name(m.mode));
  if (!m.run) {
    j["skipped"] = m.skipped;
    return j;
  }
  const cal::CalibrationResult& r = m.run->result;
  const cal::FitQuality& q = r.quality;
  j["slope_m_per_deg"] = num(r.model.slope_m_per_deg, 1e7);
  j["offset_m"] = num(r.model.offset_m);
  j["n_strides"] = q.n;
  j["r2"] = num(q.r2);
  j["slope_se"] = num(q.slope_se, 1e8);
  j["offset_se"] = num(q.offset_se);
  j["residual_rms_m"] = num(q.residual_rms_m);
  const auto t = trustworthy(*m.run);
  j["trustworthy"] = t ? nlohmann::json(*t) : nlohmann::json(nullptr);
  if (r.trust) {
    j["reasons"] = r.trust->reasons;
    j["advice"] = r.trust->advice;
  }
  j["amplitude_deg"] = {{"min", num(q.amplitude_min_deg)},   {"max", num(q.amplitude_max_deg)},
                        {"mean", num(q.amplitude_mean_deg)}, {"std", num(q.amplitude_std_deg)},
                        {"p10", num(q.amplitude_p10_deg)},   {"p90", num(q.amplitude_p90_deg)}};
  j["excluded"] = {{"foot_invalid", q.excluded.foot_invalid}, {"sensor_moved", q.excluded.sensor_moved},
                   {"not_level", q.excluded.not_level},
                   {"bout_start", q.excluded.bout_start},     {"bout_end", q.excluded.bout_end},
                   {"turn", q.excluded.turn},
                   {"implausible", q.excluded.implausible},   {"outlier", q.excluded.outlier}};
  j["pairing"] = {{"pairs", q.pairing.pairs},
                  {"unpaired_strides", q.pairing.unpaired_strides},
                  {"unpaired_cycles", q.pairing.unpaired_cycles},
                  {"ambiguous_strides", q.pairing.ambiguous_strides},
                  {"ambiguous_cycles", q.pairing.ambiguous_cycles}};
  j["clocks"] = {{"use", std::string(cal::clock_use_name(r.clock_use))}};
  if (r.clocks) {
    j["clocks"]["offset_s"] = num(1e-9 * static_cast<double>(r.clocks->map.offset_ns), 1e6);
    j["clocks"]["drift_ppm"] = num(r.clocks->map.drift_ppm, 1e3);
    j["clocks"]["matched"] = r.clocks->matched;
    j["clocks"]["confident"] = r.clocks->confident;
    j["clocks"]["reason"] = r.clocks->reason;
  }
  if (m.mode == cal::Mode::offset || m.mode == cal::Mode::hybrid) {
    j["converged"] = r.converged;
    j["converged_s"] = r.converged_ns ? num(walk_s(run, *r.converged_ns), 1e3) : nlohmann::json(nullptr);
    j["drifts"] = r.drifts;
    j["recalibrations"] = r.recalibrations;
  }
  if (m.run->manual) {
    j["manual"] = {{"strides", m.run->manual->strides},
                   {"amplitude_sum_deg", num(m.run->manual->amplitude_sum_deg)},
                   {"level_distance_m", num(m.run->manual->level_distance_m)}};
  }
  auto drifts = nlohmann::json::array();
  for (const auto& e : m.run->events) {
    if (const auto* d = std::get_if<cal::DriftDetected>(&e)) {
      drifts.push_back({{"t_s", num(walk_s(run, d->t_ns), 1e3)}, {"message", d->message}});
    }
  }
  if (!drifts.empty()) j["drift_events"] = std::move(drifts);
  auto moves = nlohmann::json::array();
  for (const auto& o : relearn_outcomes(*m.run)) {
    moves.push_back({{"t_s", num(walk_s(run, o.moved_ns), 1e3)},
                     {"angle_deg", num(o.angle_deg, 1e2)},
                     {"outcome", std::string(cal::offset_relearn_outcome_name(o.outcome))},
                     {"offset_m", num(o.offset_m)},
                     {"previous_offset_m", num(o.previous_offset_m)},
                     {"strides", o.n},
                     {"strides_needed", o.strides_needed},
                     {"message", relearn_text(run, o)}});
  }
  if (!moves.empty()) j["sensor_moves"] = std::move(moves);
  j["distance_m"] = num(m.run->track.distance_m(), 1e4);
  if (const auto& g = m.run->stairs_from_foot) {
    j["stairs_from_foot"] = {{"riser_m", num(g->stairs.riser_m, 1e4)}, {"tread_m", num(g->stairs.tread_m, 1e4)},
                             {"strides", g->strides}};
  }
  j["foot_distance_m"] = run.foot_distance_m ? num(*run.foot_distance_m, 1e4) : nlohmann::json(nullptr);
  if (!m.note.empty()) j["note"] = m.note;
  if (m.metrics) {
    const auto& mt = *m.metrics;
    auto pairs = nlohmann::json::array();
    for (const auto& p : mt.pairs) {
      pairs.push_back({{"from", run.points[run.match->matches[p.from].point].id},
                       {"to", run.points[run.match->matches[p.to].point].id},
                       {"d_true_m", num(p.d_true_m, 1e4)},
                       {"d_est_m", num(p.d_est_m, 1e4)},
                       {"e_d_m", num(p.e_d_m, 1e4)},
                       {"e_psi_deg", num(p.e_psi_deg, 1e3)},
                       {"alignment_pair", p.alignment_pair}});
    }
    j["metrics"] = {{"e_d_m", summary_json(mt.e_d_m, 1e4)},
                    {"e_psi_deg", summary_json(mt.e_psi_deg, 1e3)},
                    {"e_h", summary_json(mt.e_h, 1e4)},
                    {"heading_alignment_deg", num(mt.heading_alignment_deg, 1e3)},
                    {"pairs", std::move(pairs)}};
  }
  return j;
}

}  // namespace

nlohmann::json pocket_report_json(const PocketRun& run, bool single) {
  const auto& s = run.pocket_summary;
  nlohmann::json j;
  j["pocket"] = {{"file", run.pocket_file},
                 {"samples", s.samples_in},
                 {"rate_hz", num(s.nominal_rate_hz, 1e3)},
                 {"cycles", s.cycles},
                 {"cycles_rejected", s.cycles_rejected},
                 {"stair_cycles_up", s.stair_cycles_up},
                 {"stair_cycles_down", s.stair_cycles_down},
                 {"still_periods", s.still_periods},
                 {"gyro_bias_updates", s.bias_updates},
                 {"mounting_shifts", s.shifts},
                 {"sensor_moves", s.sensor_moves},
                 {"breaks", s.breaks},
                 // Every t_s of this report counts from the pocket recording's first sample;
                 // this is what its device clock read there.
                 {"start_device_s", num(sec(s.first_ns), 1e6)}};
  if (!run.mountings.empty()) {
    const auto& m = run.mountings.front();
    j["pocket"]["mounting"] = {{"t_s", num(walk_s(run, m.t_ns), 1e3)},
                               {"swing_axis_b", {num(m.swing_axis_b.x()), num(m.swing_axis_b.y()), num(m.swing_axis_b.z())}},
                               {"axis_ratio", num(m.axis_ratio, 1e2)},
                               {"skewness", num(m.skewness, 1e3)},
                               {"sign_ambiguous", m.sign_ambiguous}};
  }
  if (!run.walk.moves.empty()) {
    auto moves = nlohmann::json::array();
    for (const auto& mv : run.walk.moves) {
      auto cycles = nlohmann::json::array();
      int corrected = 0;
      for (const auto& k : mv.corrected) {
        cycles.push_back(k.index);
        if (k.amplitude_deg != k.original_amplitude_deg) ++corrected;
      }
      moves.push_back({{"t_s", num(walk_s(run, mv.t_ns), 1e3)},
                       {"detected_s", num(walk_s(run, mv.detected_ns), 1e3)},
                       {"kind", std::string(nav::pocket::sensor_moved_kind_name(mv.kind))},
                       {"angle_deg", num(mv.angle_deg, 1e2)},
                       {"cycles", std::move(cycles)},
                       {"amplitudes_corrected", corrected}});
    }
    j["pocket"]["sensor_moves"] = std::move(moves);
  }
  if (!run.foot_file.empty()) {
    j["foot"] = {{"file", run.foot_file}, {"strides", run.foot_strides}, {"distance_m", num(*run.foot_distance_m, 1e4)}};
  }
  j["foot_distance_m"] = run.foot_distance_m ? num(*run.foot_distance_m, 1e4) : nlohmann::json(nullptr);
  if (run.match) {
    j["ground_truth"] = {{"points", run.points.size()},
                         {"matched", run.match->matches.size()},
                         {"unmatched", run.match->unmatched_points}};
  }
  auto modes = nlohmann::json::array();
  for (const auto& m : run.modes) modes.push_back(mode_json(m, run));
  if (single && modes.size() == 1) {
    for (auto it = modes[0].begin(); it != modes[0].end(); ++it) j[it.key()] = it.value();
  }
  j["modes"] = std::move(modes);
  return j;
}

std::string pocket_report_text(const PocketRun& run) {
  std::string out;
  const auto& s = run.pocket_summary;
  out += fmt::format("pocket: {}: {} samples at {:.1f} Hz ({})\n", run.pocket_file, s.samples_in, s.nominal_rate_hz,
                     run.pocket_note);
  out += fmt::format("        times t in this report: seconds from its first sample (device clock {:.3f} s there)\n",
                     sec(s.first_ns));
  if (!run.mountings.empty()) {
    const auto& m = run.mountings.front();
    out += fmt::format("        mounting found at t = {:.1f} s: swing axis ({:.3f}, {:.3f}, {:.3f}) in the sensor frame, "
                       "dominance {:.0f}, skewness {:.2f}{}{}\n",
                       walk_s(run, m.t_ns), m.swing_axis_b.x(), m.swing_axis_b.y(), m.swing_axis_b.z(), m.axis_ratio, m.skewness,
                       m.sign_ambiguous ? " (sign uncertain)" : "",
                       s.shifts > 0 ? fmt::format("; the sensor shifted {} time(s)", s.shifts) : "");
  }
  out += fmt::format("        {} gait cycles ({} stairs up, {} down), {} still periods, gyro bias re-estimated {} times\n",
                     s.cycles, s.stair_cycles_up, s.stair_cycles_down, s.still_periods, s.bias_updates);
  for (const auto& mv : run.walk.moves) {
    int corrected = 0;
    for (const auto& k : mv.corrected) corrected += k.amplitude_deg != k.original_amplitude_deg ? 1 : 0;
    out += fmt::format("        the sensor moved in the pocket at t = {:.1f} s (≈ {:.1f}°, found {:.1f} s later): the "
                       "mounting was re-adopted; {} gait cycle(s) it may have run through left out of the calibration{}\n",
                       walk_s(run, mv.t_ns), mv.angle_deg, sec(mv.detected_ns - mv.t_ns), mv.corrected.size(),
                       corrected > 0 ? fmt::format(", {} with the neighbours' delta-theta", corrected) : std::string());
  }
  if (!run.foot_file.empty()) {
    out += fmt::format("foot:   {}: {} strides, {:.2f} m ({})\n", run.foot_file, run.foot_strides, *run.foot_distance_m,
                       run.foot_note);
    // A foot IMU's strides are at least ≈ 0.7 m even at 2 km/h; a mean far below that over
    // many strides means the "foot" recording came from a sensor that never stands still on
    // the ground (a thigh: swapped files or roles).
    constexpr int kRoleCheckMinStrides = 10;
    constexpr double kFootMinMeanStrideM = 0.4;
    const double mean_stride_m = run.foot_strides > 0 ? *run.foot_distance_m / run.foot_strides : 0.0;
    if (run.foot_strides >= kRoleCheckMinStrides && mean_stride_m < kFootMinMeanStrideM) {
      out += fmt::format("foot:   warning: its strides average {:.2f} m, far shorter than walking strides: this is "
                         "probably not a foot IMU's recording; check that --foot and --pocket are not swapped\n",
                         mean_stride_m);
    }
  }
  out += "\nstep (one gait cycle) length model s = a*dtheta + b\n";
  out += fmt::format("{:<10} {:>13} {:>10} {:>6} {:>7} {:>10} {:>10} {:>8} {:>12} {:>12}\n", "mode", "a [m/deg]", "b [m]",
                     "n", "R2", "SE(a)", "SE(b) [m]", "rms [m]", "trustworthy", "distance [m]");
  for (const auto& m : run.modes) {
    if (!m.run) {
      out += fmt::format("{:<10} skipped: {}\n", cal::mode_name(m.mode), m.skipped);
      continue;
    }
    const auto& r = m.run->result;
    const auto t = trustworthy(*m.run);
    out += fmt::format("{:<10} {:>13.5f} {:>10.4f} {:>6} {:>7} {:>10} {:>10} {:>8} {:>12} {:>12.2f}\n",
                       cal::mode_name(m.mode), r.model.slope_m_per_deg, r.model.offset_m, r.quality.n,
                       fnum(r.quality.r2, "{:.3f}"), fnum(r.quality.slope_se, "{:.5f}"), fnum(r.quality.offset_se, "{:.4f}"),
                       fnum(r.quality.residual_rms_m, "{:.4f}"), t ? (*t ? "yes" : "NO") : "-",
                       m.run->track.distance_m());
  }
  if (run.foot_distance_m) out += fmt::format("{:<10} {:>101.2f}\n", "foot INS", *run.foot_distance_m);
  for (const auto& m : run.modes) {
    if (!m.run) continue;
    const auto& r = m.run->result;
    if (!m.note.empty()) out += fmt::format("{}: {}\n", cal::mode_name(m.mode), m.note);
    if (const auto& g = m.run->stairs_from_foot) {
      out += fmt::format("{}: stairs climbed by what the foot INS measured on {} stair strides: riser {:.3f} m, "
                         "tread {:.3f} m\n",
                         cal::mode_name(m.mode), g->strides, g->stairs.riser_m, g->stairs.tread_m);
    }
    const bool calibrates = m.mode == cal::Mode::offset || m.mode == cal::Mode::hybrid || r.trust.has_value();
    // A foot recording of the same walk pairs nearly every stride one-to-one with a thigh
    // gait cycle (only starts, stops and merged strides do not); far fewer means the
    // recordings do not belong together.
    const auto& pq = r.quality.pairing;
    const int strides = pq.pairs + pq.unpaired_strides + pq.ambiguous_strides;
    // Two devices, two clocks: say when the strides were moved onto the pocket's clock,
    // and why nothing was paired when no offset could be trusted.
    if (calibrates && r.clock_use == cal::ClockUse::aligned && r.clocks) {
      out += fmt::format("{}: the devices' clocks differ: foot = pocket {:+.3f} s ({:+.1f} ppm), found from {} strides\n",
                         cal::mode_name(m.mode), 1e-9 * static_cast<double>(r.clocks->map.offset_ns), r.clocks->map.drift_ppm,
                         r.clocks->matched);
    } else if (calibrates && r.clock_use == cal::ClockUse::paused && r.clocks) {
      out += fmt::format("{}: the devices' clocks disagree and the offset could not be found ({}); no strides were paired\n",
                         cal::mode_name(m.mode), r.clocks->reason);
    }
    if (calibrates && !run.foot_file.empty() && (pq.pairs == 0 || pq.pairs < 0.9 * strides)) {
      out += fmt::format("{}: warning: only {} of {} foot-INS strides were paired one-to-one with a thigh gait cycle; "
                         "the two recordings must be of the same walk, the foot IMU on the foot and the pocket IMU on "
                         "the thigh of the same leg\n",
                         cal::mode_name(m.mode), pq.pairs, strides);
    }
    if (r.trust && !r.trust->trustworthy) {
      out += fmt::format("{}: the calibration is not trustworthy and was not applied (the universal model is used):\n",
                         cal::mode_name(m.mode));
      for (const auto& why : r.trust->reasons) out += fmt::format("  - {}\n", why);
      out += fmt::format("  what to do: {}\n", r.trust->advice);
    }
    if (m.mode == cal::Mode::offset || m.mode == cal::Mode::hybrid) {
      for (const auto& e : m.run->events) {
        if (const auto* c = std::get_if<cal::OffsetConverged>(&e)) {
          out += fmt::format("{}: the offset converged at t = {:.1f} s to {:.4f} m ({} strides, SE {:.4f} m); {} strides "
                             "counted in all\n",
                             cal::mode_name(m.mode), walk_s(run, c->t_ns), c->offset_m, c->n, c->se_m, r.offset.n);
          break;
        }
      }
    }
    for (const auto& e : m.run->events) {
      if (const auto* d = std::get_if<cal::DriftDetected>(&e)) {
        out += fmt::format("{}: t = {:.1f} s: {}\n", cal::mode_name(m.mode), walk_s(run, d->t_ns), d->message);
      }
    }
    for (const auto& o : relearn_outcomes(*m.run)) out += fmt::format("{}: {}\n", cal::mode_name(m.mode), relearn_text(run, o));
  }
  if (run.match) {
    out += fmt::format("\nground truth: {} of {} points matched to stops; e_d, e_psi between consecutive points "
                       "(e_psi with the first pair aligned), e_h per metre of height change\n",
                       run.match->matches.size(), run.points.size());
    out += fmt::format("{:<22} {:>16} {:>12} {:>16} {:>14}\n", "System description", "e_d [m]", "Q3(e_d) [m]",
                       "e_psi [deg]", "e_h [m/m]");
    for (const auto& m : run.modes) {
      if (!m.metrics) continue;
      const auto& mt = *m.metrics;
      out += fmt::format("{:<22} {:>16} {:>12.2f} {:>16} {:>14}\n", table3_name(m.mode),
                         fmt::format("{:.2f} ± {:.2f}", mt.e_d_m.mean, mt.e_d_m.std), mt.e_d_m.q3,
                         fmt::format("{:.1f} ± {:.1f}", mt.e_psi_deg.mean, mt.e_psi_deg.std),
                         mt.e_h.n > 0 ? fmt::format("{:.2f} ± {:.2f}", mt.e_h.mean, mt.e_h.std) : std::string("-"));
    }
  }
  return out;
}

}  // namespace stepcal::app

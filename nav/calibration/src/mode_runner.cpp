#include "stepcal/nav/calibration/mode_runner.hpp"

#include <algorithm>
#include <iterator>
#include <limits>
#include <unordered_map>
#include <variant>
#include <vector>

#include "stepcal/nav/calibration/robust.hpp"

namespace stepcal::nav::calibration {

namespace {

struct LeadOffFactor {
  double steps = 0.0;
  int n = 0;
};

// The foot INS's length of each lead-off stride it paired, over what the model gives the
// stride after it: their median (one lead-off per bout, so few, and a stumble among them
// must not decide).
template <typename ModelFor>
LeadOffFactor lead_off_factor(const std::vector<pocket::GaitCycle>& cycles, const std::vector<CalibrationSample>& samples,
                              const ModelFor& model_for, const pocket::StartStrideOptions& start, std::int64_t until_ns) {
  std::unordered_map<int, std::size_t> at;  // GaitCycle::index → position
  for (std::size_t i = 0; i < cycles.size(); ++i) at.emplace(cycles[i].index, i);
  std::vector<double> f;
  for (const CalibrationSample& s : samples) {
    if (s.t_ns > until_ns) break;
    if (s.excluded != Exclusion::bout_start && s.excluded != Exclusion::none) continue;
    const auto it = at.find(s.cycle_index);
    if (it == at.end() || !pocket::is_lead_off(cycles[it->second], start)) continue;
    const std::size_t ref = pocket::lead_off_reference(cycles, it->second, start);
    if (ref >= cycles.size()) continue;
    const double next_m = model_for(cycles[ref]).stride_m(cycles[ref].amplitude_deg);
    if (next_m > 0.3) f.push_back(s.length_m / next_m);
  }
  if (f.empty()) return {};
  // A lead-off covers between a short first step and a whole stride.
  return {std::clamp(median(f), 0.2, 1.0), static_cast<int>(f.size())};
}

}  // namespace

NavResult<ModeRun> run_mode(const RecordedWalk& walk, CalibratorOptions o, std::optional<double> known_distance_m) {
  ModeRun run;
  run.mode = o.mode;
  if (o.mode == Mode::manual && known_distance_m) {
    const double a = o.stored_slope_m_per_deg.value_or(o.universal.slope_m_per_deg);
    run.manual = manual_offset(*known_distance_m, a, walk.cycles, walk.stairs, run.start);
    if (!run.manual) {
      return nav_error(NavErrc::bad_options, "manual calibration: the walk has no level gait cycle to spread the known "
                                             "distance over");
    }
    o.stored_slope_m_per_deg = a;
    o.stored_offset_m = run.manual->offset_m;
  }
  auto cal = Calibrator::create(o);
  if (!cal) return tl::unexpected(cal.error());
  // Feed the streams in time order (cycles when confirmed, strides when they end, a
  // sensor move after the cycle that confirmed it). On two clocks the order is off by
  // their offset; the pairing waits for both sides.
  std::size_t i = 0, j = 0, k = 0;
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  while (i < walk.cycles.size() || j < walk.strides.size() || k < walk.moves.size()) {
    const std::int64_t tc = i < walk.cycles.size() ? walk.cycles[i].t_ns : kNever;
    const std::int64_t ts = j < walk.strides.size() ? walk.strides[j].end_ns : kNever;
    if (k < walk.moves.size() && walk.moves[k].detected_ns < std::min(tc, ts)) {
      cal->push_sensor_moved(walk.moves[k++]);
    } else if (tc != kNever && tc <= ts) {
      cal->push_cycle(walk.cycles[i++]);
    } else if (ts != kNever) {
      cal->push_stride(walk.strides[j++]);
    } else {
      cal->push_sensor_moved(walk.moves[k++]);
    }
  }
  cal->finish();
  cal->take_events(run.events);
  // A re-pairing after the clocks were aligned replaces what came before it.
  const auto last_realign = std::find_if(run.events.rbegin(), run.events.rend(), [](const CalibrationEvent& e) {
    return std::holds_alternative<ClocksRealigned>(e);
  });
  if (last_realign != run.events.rend()) run.events.erase(run.events.begin(), std::prev(last_realign.base()));
  run.result = cal->result();
  run.samples = cal->samples();
  run.initial_model = initial_model(o);

  pocket::StairsOptions stairs = walk.stairs;
  const bool uses_foot = o.mode == Mode::offset || o.mode == Mode::full || o.mode == Mode::hybrid;
  if (uses_foot && walk.stairs_from_foot) {
    run.stairs_from_foot = stairs_from_foot(walk.strides, walk.stairs);
    if (run.stairs_from_foot) stairs = run.stairs_from_foot->stairs;
  }

  // Offset and hybrid learn b from the walk's own strides: the cycles walked before the
  // first estimate take it too (the walk is replayed after the fact, as the pocket INS
  // replays the cycles before its mounting was known).
  ModelTimeline timeline(initial_model(o), /*look_back=*/o.mode == Mode::offset || o.mode == Mode::hybrid);
  for (const CalibrationEvent& e : run.events) {
    if (const auto* c = std::get_if<ModelChange>(&e)) timeline.add(*c);
  }
  const pocket::StepModel full_model = run.result.model;
  const auto model_for = [&](const pocket::GaitCycle& c) {
    return o.mode == Mode::full ? full_model : timeline.at(c.t_ns);
  };
  if (uses_foot) {
    // Hybrid uses the foot sensor only until its offset converged (then it may be taken
    // off): the lead-offs it measured until then.
    const bool frozen = o.mode == Mode::hybrid && !o.convergence.keep_running;
    const std::int64_t until_ns =
        frozen ? run.result.converged_ns.value_or(std::numeric_limits<std::int64_t>::max()) : std::numeric_limits<std::int64_t>::max();
    const LeadOffFactor f = lead_off_factor(walk.cycles, run.samples, model_for, run.start, until_ns);
    if (f.n > 0) run.start.steps = f.steps;
    run.lead_offs_measured = f.n;
  }
  run.track = pocket::retrack(walk.cycles, model_for, stairs, run.start);
  return run;
}

}  // namespace stepcal::nav::calibration

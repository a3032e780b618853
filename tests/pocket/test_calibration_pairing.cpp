// Pairing of foot strides with thigh cycles, the exclusion rule, the modes of the online
// Calibrator, offset drift with automatic re-calibration, the mode runner.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "stepcal/nav/calibration/calibrator.hpp"
#include "stepcal/nav/calibration/mode_runner.hpp"
#include "stepcal/nav/calibration/stride_pairing.hpp"

namespace cal = stepcal::nav::calibration;
namespace pk = stepcal::nav::pocket;

namespace {

constexpr std::int64_t kSec = 1'000'000'000;

// A synthetic walk: strides of 1.1 s, the thigh's minimum at 52 % and maximum at 91 % of
// each (as in level gait); s = a·Δθ + b (+ offset_shift from stride `shift_at` on).
struct Synthetic {
  std::vector<cal::FootStride> strides;
  std::vector<pk::GaitCycle> cycles;
};

Synthetic synthetic(int n, double a, double b, std::uint64_t seed, int shift_at = -1, double shift_m = 0.0,
                    double speed_spread_deg = 3.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> jitter(0.0, 0.6), e(0.0, 0.03);
  Synthetic s;
  std::int64_t t = 10 * kSec;
  const std::int64_t period = 1'100'000'000;
  for (int k = 0; k < n; ++k) {
    const double amp = 45.0 + speed_spread_deg * ((3 * k / n) - 1) + jitter(rng);
    cal::FootStride st;
    st.index = k;
    st.start_ns = t;
    st.end_ns = t + period;
    st.length_m = a * amp + b + e(rng) + (shift_at >= 0 && k >= shift_at ? shift_m : 0.0);
    pk::GaitCycle c;
    c.index = k;
    c.t_min_ns = t + period * 42 / 100;  // the stride starts at foot flat (≈ 10 % of the cycle)
    c.t_max_ns = t + period * 81 / 100;
    c.t_ns = c.t_max_ns + 150'000'000;
    c.amplitude_deg = amp;
    c.pitch_min_deg = -amp / 2;
    c.pitch_max_deg = amp / 2;
    c.first_of_bout = k == 0;
    s.strides.push_back(st);
    s.cycles.push_back(c);
    t += period;
  }
  return s;
}

void feed(cal::Calibrator& c, const Synthetic& s) {
  // As they come: a cycle is confirmed before its stride ends, the stride is reported
  // after the next stance has started.
  for (std::size_t i = 0; i < s.strides.size(); ++i) {
    c.push_cycle(s.cycles[i]);
    c.push_stride(s.strides[i]);
  }
  c.finish();
}

}  // namespace

TEST_CASE("pairing by time: one cycle per stride; missing, extra and merged ones are dropped and counted") {
  Synthetic s = synthetic(50, 0.05, -0.6, 1);
  // The thigh missed cycle 10; the foot INS merged strides 20 and 21 into one; an extra
  // cycle appears before the first stride (the foot INS was still aligning).
  s.cycles.erase(s.cycles.begin() + 10);
  cal::FootStride merged = s.strides[20];
  merged.end_ns = s.strides[21].end_ns;
  s.strides[20] = merged;
  s.strides.erase(s.strides.begin() + 21);
  pk::GaitCycle early = s.cycles.front();
  early.t_min_ns -= 3 * kSec;
  early.t_max_ns -= 3 * kSec;
  s.cycles.insert(s.cycles.begin(), early);

  cal::PairingCounts counts;
  const auto pairs = cal::pair_strides(s.strides, s.cycles, {}, &counts);
  CHECK(counts.pairs == 47);  // 49 strides after the merge, less the unpaired and the ambiguous one
  CHECK(counts.unpaired_strides == 1);   // stride 10 lost its cycle
  CHECK(counts.ambiguous_strides == 1);  // the merged stride holds two cycles
  CHECK(counts.ambiguous_cycles == 2);
  CHECK(counts.unpaired_cycles == 1);    // the early one
  for (const auto& p : pairs) CHECK(p.cycle.index == p.stride.index);

  // Streaming in arrival order gives the same pairs.
  cal::StridePairer live;
  std::size_t ci = 0;
  for (const auto& st : s.strides) {
    while (ci < s.cycles.size() && s.cycles[ci].t_ns < st.end_ns + 300'000'000) live.push_cycle(s.cycles[ci++]);
    live.push_stride(st);
  }
  while (ci < s.cycles.size()) live.push_cycle(s.cycles[ci++]);
  live.flush();
  std::vector<cal::StridePair> streamed;
  live.take(streamed);
  REQUIRE(streamed.size() == pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) CHECK(streamed[i].stride.index == pairs[i].stride.index);
  CHECK(live.counts().unpaired_cycles == 1);
}

TEST_CASE("the exclusion rule keeps stairs, turns, bout starts and foot-INS breaks out") {
  const Synthetic s = synthetic(8, 0.05, -0.6, 2);
  cal::ExclusionOptions o;
  auto pair = [&](int k) { return cal::StridePair{s.strides[static_cast<std::size_t>(k)], s.cycles[static_cast<std::size_t>(k)]}; };
  CHECK(cal::make_sample(pair(0), o).excluded == cal::Exclusion::bout_start);
  CHECK(cal::make_sample(pair(1), o).excluded == cal::Exclusion::none);
  auto p = pair(2);
  p.cycle.activity = pk::Activity::stairs_up;
  CHECK(cal::make_sample(p, o).excluded == cal::Exclusion::not_level);
  p = pair(3);
  p.stride.height_change_m = 0.35;
  CHECK(cal::make_sample(p, o).excluded == cal::Exclusion::not_level);
  p = pair(4);
  p.cycle.turn_deg = -45.0;
  CHECK(cal::make_sample(p, o).excluded == cal::Exclusion::turn);
  p = pair(5);
  p.stride.valid = false;
  CHECK(cal::make_sample(p, o).excluded == cal::Exclusion::foot_invalid);
  p = pair(6);
  p.stride.length_m = 7.0;
  CHECK(cal::make_sample(p, o).excluded == cal::Exclusion::implausible);
}

TEST_CASE("full mode on a calibration walk: the fit once trustworthy, online equal to the batch") {
  const Synthetic s = synthetic(300, 0.0288, 0.1, 3);
  cal::CalibratorOptions o;
  o.mode = cal::Mode::full;
  auto c = cal::Calibrator::create(o);
  REQUIRE(c);
  CHECK(c->model().slope_m_per_deg == pk::kUniversalSlopeMPerDeg);  // universal until trusted
  feed(*c, s);
  const auto r = c->result();
  REQUIRE(r.trust);
  CHECK(r.trust->trustworthy);
  CHECK(r.model.slope_m_per_deg == doctest::Approx(0.0288).epsilon(0.05).scale(0));
  CHECK(std::abs(r.model.offset_m - 0.1) < 0.05);
  CHECK(r.quality.n == 299);  // the bout start is excluded
  CHECK(r.quality.excluded.bout_start == 1);
  std::vector<double> x, y;
  for (const auto& smp : c->samples()) {
    if (smp.excluded == cal::Exclusion::none) {
      x.push_back(smp.amplitude_deg);
      y.push_back(smp.length_m);
    }
  }
  const auto batch = cal::full_fit_batch(x, y, o.outliers);
  REQUIRE(batch.fit);
  CHECK(r.model.slope_m_per_deg == doctest::Approx(batch.fit->slope).epsilon(1e-9).scale(0));
  CHECK(r.model.offset_m == doctest::Approx(batch.fit->offset).epsilon(1e-9).scale(0));
  std::vector<cal::CalibrationEvent> ev;
  c->take_events(ev);
  int trusted = 0;
  for (const auto& e : ev) {
    if (const auto* m = std::get_if<cal::ModelChange>(&e); m && m->why == cal::ModelChange::Why::fit_trusted) ++trusted;
  }
  CHECK(trusted == 1);
}

TEST_CASE("full mode at one speed is reported untrustworthy and not applied") {
  const Synthetic s = synthetic(300, 0.0288, 0.1, 4, -1, 0.0, 0.0);
  cal::CalibratorOptions o;
  o.mode = cal::Mode::full;
  auto c = cal::Calibrator::create(o);
  REQUIRE(c);
  feed(*c, s);
  const auto r = c->result();
  REQUIRE(r.trust);
  CHECK_FALSE(r.trust->trustworthy);
  CHECK(r.trust->advice.find("walk slower, then faster") != std::string::npos);
  CHECK(r.model.slope_m_per_deg == pk::kUniversalSlopeMPerDeg);
  CHECK(r.model.offset_m == pk::kUniversalOffsetM);
}

TEST_CASE("hybrid: Eq. 2 with the stored slope converges, freezes, and follows a sensor shift automatically") {
  // The user's slope 0.0288 (stored); the offset is 0.1 m, then the sensor shifts and it
  // becomes 0.18 m from stride 250 on.
  const Synthetic s = synthetic(500, 0.0288, 0.1, 5, 250, 0.08);
  cal::CalibratorOptions o;
  o.mode = cal::Mode::hybrid;
  o.stored_slope_m_per_deg = 0.0288;
  auto c = cal::Calibrator::create(o);
  REQUIRE(c);
  feed(*c, s);
  std::vector<cal::CalibrationEvent> ev;
  c->take_events(ev);
  std::vector<cal::OffsetConverged> conv;
  std::vector<cal::DriftDetected> drift;
  for (const auto& e : ev) {
    if (const auto* v = std::get_if<cal::OffsetConverged>(&e)) conv.push_back(*v);
    if (const auto* d = std::get_if<cal::DriftDetected>(&e)) drift.push_back(*d);
  }
  REQUIRE(conv.size() == 2);  // at the start, and again after the shift
  CHECK(conv[0].offset_m == doctest::Approx(0.1).epsilon(0.2).scale(0));
  CHECK(std::abs(conv[0].offset_m - 0.1) < 0.02);
  CHECK(conv[0].t_ns < s.strides[60].end_ns);
  REQUIRE(drift.size() == 1);
  CHECK(drift[0].t_ns > s.strides[250].end_ns);
  CHECK(drift[0].t_ns < s.strides[290].end_ns);  // within the drift window (30 strides)
  CHECK(drift[0].message.find("re-calibrating") != std::string::npos);
  CHECK(std::abs(conv[1].offset_m - 0.18) < 0.02);
  const auto r = c->result();
  CHECK(std::abs(r.model.offset_m - 0.18) < 0.02);
  CHECK(r.drifts == 1);
  CHECK(r.recalibrations == 1);
  // Frozen between convergence and the shift: one model in force.
  cal::ModelTimeline tl(cal::initial_model(o));
  for (const auto& e : ev) {
    if (const auto* m = std::get_if<cal::ModelChange>(&e)) tl.add(*m);
  }
  CHECK(tl.at(s.strides[100].end_ns).offset_m == tl.at(s.strides[240].end_ns).offset_m);
  CHECK(tl.at(0).offset_m == pk::kUniversalOffsetM);  // no stored offset: universal first
}

TEST_CASE("hybrid without a stored slope is refused with what to do; manual needs its offset") {
  cal::CalibratorOptions o;
  o.mode = cal::Mode::hybrid;
  auto c = cal::Calibrator::create(o);
  REQUIRE_FALSE(c);
  CHECK(c.error().message.find("full calibration") != std::string::npos);
  o.mode = cal::Mode::manual;
  CHECK_FALSE(cal::Calibrator::create(o));
}

TEST_CASE("offset mode runs Eq. 2 all walk long; universal and a stored full model stay fixed") {
  const Synthetic s = synthetic(300, 0.0288, 0.1, 6);
  cal::RecordedWalk w{s.cycles, s.strides, {}, {}};
  cal::CalibratorOptions o;
  o.mode = cal::Mode::offset;
  auto off = cal::run_mode(w, o);
  REQUIRE(off);
  // With the universal slope the offset absorbs the slope error at this walk's Δθ.
  double mean_amp = 0.0;
  for (const auto& c : s.cycles) mean_amp += c.amplitude_deg / static_cast<double>(s.cycles.size());
  CHECK(off->result.model.slope_m_per_deg == pk::kUniversalSlopeMPerDeg);
  // Within 10 cm: Eq. 2 averages the counted strides, mean_amp is over every cycle.
  CHECK(std::abs(off->result.model.offset_m - (0.1 + (0.0288 - 0.05) * mean_amp)) < 0.10);
  CHECK(off->result.converged);

  o.mode = cal::Mode::universal;
  auto uni = cal::run_mode(w, o);
  REQUIRE(uni);
  CHECK(uni->result.model.offset_m == pk::kUniversalOffsetM);
  double expect = 0.0;
  for (const auto& c : s.cycles) expect += pk::StepModel::universal().stride_m(c.amplitude_deg);
  CHECK(uni->track.distance_m() == doctest::Approx(expect));

  o.mode = cal::Mode::full;
  o.stored_slope_m_per_deg = 0.0288;
  o.stored_offset_m = 0.1;
  auto full = cal::run_mode(w, o);
  REQUIRE(full);
  CHECK(full->result.model.slope_m_per_deg == 0.0288);
  CHECK(full->result.model.offset_m == 0.1);
  CHECK_FALSE(full->result.trust);  // nothing was calibrated
  double truth = 0.0;
  for (const auto& st : s.strides) truth += st.length_m;
  CHECK(full->track.distance_m() == doctest::Approx(truth).epsilon(0.005).scale(0));
}

TEST_CASE("manual calibration: b = (D − a·ΣΔθ)/N over the level cycles") {
  std::vector<pk::GaitCycle> cycles(4);
  const double amps[] = {40, 42, 44, 46};
  for (int i = 0; i < 4; ++i) cycles[static_cast<std::size_t>(i)].amplitude_deg = amps[i];
  cycles[3].activity = pk::Activity::stairs_up;  // 2 treads of the default depth
  const auto m = cal::manual_offset(10.0, 0.05, cycles, pk::StairsOptions{});
  REQUIRE(m);
  CHECK(m->strides == 3);
  const double stair_m = 2 * pk::StairsOptions{}.tread_m;
  CHECK(m->level_distance_m == doctest::Approx(10.0 - stair_m));
  CHECK(m->offset_m == doctest::Approx((10.0 - stair_m - 0.05 * 126.0) / 3.0));
  cycles.resize(1);
  cycles[0].activity = pk::Activity::stairs_down;
  CHECK_FALSE(cal::manual_offset(10.0, 0.05, cycles, pk::StairsOptions{}));
}

namespace {
// A bout from standing: cycle 0 leads off (its minimum at upright) or trails (extended
// behind first), then steady cycles of 50°.
std::vector<pk::GaitCycle> bout_from_standing(double first_min_deg) {
  std::vector<pk::GaitCycle> cycles(4);
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    auto& c = cycles[i];
    c.index = static_cast<int>(i);
    c.t_ns = c.t_max_ns = static_cast<std::int64_t>(i + 1) * 1'000'000'000;
    c.pitch_min_deg = -15.0;
    c.pitch_max_deg = 35.0;
    c.amplitude_deg = 50.0;
  }
  cycles[0].first_of_bout = true;
  cycles[0].pitch_min_deg = first_min_deg;
  cycles[0].amplitude_deg = 35.0 - first_min_deg;
  return cycles;
}
}  // namespace

TEST_CASE("a bout's lead-off stride is one step of the stride after it; a trailing start is a stride") {
  const pk::StepModel m{0.03, 0.0};
  const auto model = [&](const pk::GaitCycle&) { return m; };
  const pk::StartStrideOptions start;
  const auto lead = bout_from_standing(-1.0);
  REQUIRE(pk::is_lead_off(lead[0], start));
  CHECK_FALSE(pk::is_lead_off(lead[1], start));  // not a bout's first
  CHECK(pk::lead_off_reference(lead, 0, start) == 1);
  const pk::Track t = pk::retrack(lead, model, pk::StairsOptions{}, start);
  CHECK(t.distance_m() == doctest::Approx(0.5 * 1.5 + 3 * 1.5));
  CHECK(t.points()[0].p_n.x() == doctest::Approx(0.75));

  const auto trail = bout_from_standing(-12.0);  // pushed off from behind: a whole stride
  CHECK_FALSE(pk::is_lead_off(trail[0], start));
  CHECK(pk::retrack(trail, model, pk::StairsOptions{}, start).distance_m() == doctest::Approx(0.03 * 47.0 + 3 * 1.5));

  auto relative = lead;  // no standing seen yet: the pitch's zero is not upright
  relative[0].flags |= pk::kRelativePitch;
  CHECK_FALSE(pk::is_lead_off(relative[0], start));
  auto alone = lead;  // a bout of one cycle: nothing to measure it against
  alone[1].bout = 1;
  CHECK(pk::lead_off_reference(alone, 0, start) == alone.size());
  CHECK(pk::retrack(alone, model, pk::StairsOptions{}, start).distance_m() == doctest::Approx(0.03 * 36.0 + 3 * 1.5));
  pk::StartStrideOptions off;
  off.enabled = false;
  CHECK(pk::retrack(lead, model, pk::StairsOptions{}, off).distance_m() == doctest::Approx(0.03 * 36.0 + 3 * 1.5));
}

TEST_CASE("manual calibration counts a lead-off as its share of the next stride: the track walks D") {
  const auto cycles = bout_from_standing(-1.0);
  const auto m = cal::manual_offset(6.0, 0.03, cycles, pk::StairsOptions{});
  REQUIRE(m);
  CHECK(m->strides == 4);
  CHECK(m->stride_weight == doctest::Approx(3.5));
  const pk::StepModel model{0.03, m->offset_m};
  CHECK(pk::retrack(cycles, [&](const pk::GaitCycle&) { return model; }, pk::StairsOptions{}).distance_m() ==
        doctest::Approx(6.0));
}

// The calibrator when the foot and the pocket IMU run on clocks of their own: the same
// pairs and the same fit as on one clock (synthetic walks and the simulated chain), the
// re-pairing event, and no pairing at all when the offset cannot be decided.
#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <variant>

#include "stepcal/nav/calibration/calibrator.hpp"
#include "stepcal/nav/calibration/mode_runner.hpp"
#include "two_clock_walk.hpp"
#include "walk_pipeline.hpp"

namespace cal = stepcal::nav::calibration;
namespace pk = stepcal::nav::pocket;
using stepcal::test::two_clock_walk;
using stepcal::test::TwoClockOptions;
using stepcal::test::TwoClockWalk;

namespace {

constexpr std::int64_t kSec = 1'000'000'000;

// As they come on the common time: a cycle when confirmed, a stride when it ends. The
// cycles are pushed as the pocket IMU stamped them (or on the foot clock).
void feed(cal::Calibrator& c, const TwoClockWalk& w, bool one_clock) {
  std::size_t i = 0, j = 0;
  while (i < w.cycles.size() || j < w.strides.size()) {
    const bool cycle = j >= w.strides.size() || (i < w.cycles.size() && w.cycles_one_clock[i].t_ns <= w.strides[j].end_ns);
    if (cycle) {
      c.push_cycle(one_clock ? w.cycles_one_clock[i] : w.cycles[i]);
      ++i;
    } else {
      c.push_stride(w.strides[j++]);
    }
  }
  c.finish();
}

struct Run {
  cal::CalibrationResult result;
  std::vector<cal::CalibrationSample> samples;
  std::vector<cal::CalibrationEvent> events;
  double ms = 0.0;
};

Run run(const TwoClockWalk& w, cal::CalibratorOptions o, bool one_clock) {
  auto c = cal::Calibrator::create(o);
  REQUIRE(c);
  const auto t0 = std::chrono::steady_clock::now();
  feed(*c, w, one_clock);
  Run r;
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.result = c->result();
  r.samples = c->samples();
  c->take_events(r.events);
  return r;
}

int realigned(const std::vector<cal::CalibrationEvent>& ev) {
  int n = 0;
  for (const auto& e : ev) n += std::holds_alternative<cal::ClocksRealigned>(e) ? 1 : 0;
  return n;
}

}  // namespace

TEST_CASE("two clocks: the full calibration pairs and fits as on one clock (0, +2 s, -37 s; 0 and 50 ppm)") {
  cal::CalibratorOptions o;
  o.mode = cal::Mode::full;
  for (const double offset_s : {0.0, 2.0, -37.0}) {
    for (const double drift_ppm : {0.0, 50.0}) {
      CAPTURE(offset_s);
      CAPTURE(drift_ppm);
      TwoClockOptions wo;
      wo.truth = {0, static_cast<std::int64_t>(offset_s * 1e9), drift_ppm};
      wo.seed = 21;
      const auto w = two_clock_walk(wo);
      cal::CalibratorOptions one = o;
      one.align_clocks = false;
      const Run ref = run(w, one, true);
      const Run two = run(w, o, false);
      std::printf("offset %+6.1f s drift %4.0f ppm: %s, %d pairs (one clock %d), slope %.6f (%.6f), %.0f ms (%.0f ms "
                  "without alignment)\n",
                  offset_s, drift_ppm, std::string(cal::clock_use_name(two.result.clock_use)).c_str(),
                  two.result.quality.pairing.pairs, ref.result.quality.pairing.pairs, two.result.model.slope_m_per_deg,
                  ref.result.model.slope_m_per_deg, two.ms, ref.ms);
      REQUIRE(two.result.clocks);
      CHECK_MESSAGE(two.result.clocks->confident, two.result.clocks->reason);
      const bool moved = offset_s != 0.0 || drift_ppm != 0.0;
      CHECK(two.result.clock_use == (moved ? cal::ClockUse::aligned : cal::ClockUse::one_clock));
      // Offsets of seconds: one clock is refuted after 30 strides (pairing paused), the
      // offset is trusted a few stops later and the walk re-paired.
      const cal::ClocksRealigned* last = nullptr;
      for (const auto& e : two.events) {
        if (const auto* r = std::get_if<cal::ClocksRealigned>(&e)) last = r;
      }
      CHECK(realigned(two.events) == (moved ? (offset_s != 0.0 ? 2 : 1) : 0));
      if (moved) {
        REQUIRE(last);
        CHECK(last->use == cal::ClockUse::aligned);
      }
      CHECK(two.result.quality.pairing.pairs == ref.result.quality.pairing.pairs);
      CHECK(two.result.quality.pairing.unpaired_strides == ref.result.quality.pairing.unpaired_strides);
      CHECK(two.result.quality.pairing.ambiguous_strides == 0);
      REQUIRE(two.samples.size() == ref.samples.size());
      for (std::size_t k = 0; k < two.samples.size(); ++k) {
        CHECK(two.samples[k].stride_index == ref.samples[k].stride_index);
        CHECK(two.samples[k].cycle_index == two.samples[k].stride_index);
      }
      REQUIRE(two.result.trust);
      CHECK(two.result.trust->trustworthy);
      CHECK(two.result.model.slope_m_per_deg == doctest::Approx(ref.result.model.slope_m_per_deg).epsilon(1e-12).scale(0));
      CHECK(two.result.model.offset_m == doctest::Approx(ref.result.model.offset_m).epsilon(1e-12).scale(0));
    }
  }
}

TEST_CASE("two clocks, online: hybrid re-pairs the walk once aligned and ends where one clock ends") {
  // The pocket clock 2 s behind (its cycles come before their strides in time order) and
  // 37 s ahead (they come 37 s after them).
  for (const std::int64_t offset_ns : {2 * kSec, -37 * kSec}) {
    CAPTURE(offset_ns);
    TwoClockOptions wo;
    wo.truth = {0, offset_ns, 50.0};
    wo.seed = 22;
    const auto w = two_clock_walk(wo);
    cal::CalibratorOptions o;
    o.mode = cal::Mode::hybrid;
    o.stored_slope_m_per_deg = wo.slope_m_per_deg;
    cal::CalibratorOptions one = o;
    one.align_clocks = false;
    const Run ref = run(w, one, true);
    const Run two = run(w, o, false);
    const cal::ClocksRealigned* last = nullptr;
    for (const auto& e : two.events) {
      if (const auto* r = std::get_if<cal::ClocksRealigned>(&e)) last = r;
    }
    REQUIRE(last);
    INFO(last->message);
    CHECK(last->use == cal::ClockUse::aligned);
    CHECK(last->message.find("strides moved onto the pocket clock") != std::string::npos);
    CHECK(two.result.clock_use == cal::ClockUse::aligned);
    CHECK(two.result.quality.pairing.pairs == ref.result.quality.pairing.pairs);
    CHECK(two.result.converged == ref.result.converged);
    CHECK(two.result.model.offset_m == doctest::Approx(ref.result.model.offset_m).epsilon(1e-12).scale(0));

    // The mode runner feeds both in time order of their own clocks, i.e. off by the
    // offset, and keeps the events from the re-pairing on: its model timeline (on the
    // pocket clock) re-tracks the walk exactly as on one clock.
    const cal::RecordedWalk one_walk{w.cycles_one_clock, w.strides, {}, {}};
    const cal::RecordedWalk two_walk{w.cycles, w.strides, {}, {}};
    const auto a = cal::run_mode(one_walk, one);
    const auto b = cal::run_mode(two_walk, o);
    REQUIRE(a);
    REQUIRE(b);
    REQUIRE_FALSE(b->events.empty());
    CHECK(std::holds_alternative<cal::ClocksRealigned>(b->events.front()));
    CHECK(realigned(b->events) == 1);
    CHECK(b->result.quality.pairing.pairs == a->result.quality.pairing.pairs);
    CHECK(b->track.distance_m() == doctest::Approx(a->track.distance_m()).epsilon(1e-12).scale(0));
  }
}

TEST_CASE("bad clock-alignment options are refused, naming them") {
  cal::CalibratorOptions o;
  o.mode = cal::Mode::offset;
  o.alignment.match_window_s = 0.0;
  auto c = cal::Calibrator::create(o);
  REQUIRE_FALSE(c);
  CHECK(c.error().message.find("clock alignment") != std::string::npos);
  o.alignment.match_window_s = 0.05;
  o.alignment.min_separation_s = 0.05;  // inside the window: the best offset would be its own rival
  CHECK_FALSE(cal::Calibrator::create(o));
  o.alignment.min_separation_s = 0.3;
  CHECK(cal::Calibrator::create(o));
}

TEST_CASE("two clocks on a walk too regular to align: nothing is paired, and the result says why") {
  TwoClockOptions wo;
  wo.truth = {0, 2 * kSec, 0.0};
  wo.regular = true;
  wo.stops = false;
  wo.duration_s = 300.0;
  const auto w = two_clock_walk(wo);
  cal::CalibratorOptions o;
  o.mode = cal::Mode::hybrid;
  o.stored_slope_m_per_deg = wo.slope_m_per_deg;
  const Run two = run(w, o, false);
  REQUIRE(two.result.clocks);
  INFO(two.result.clocks->reason);
  CHECK(two.result.clocks->ambiguous);
  // 2 s is 1.8 strides of 1.1 s: one clock puts the thigh peaks far from the stride
  // ends, so it is refuted; which whole number of cycles is right cannot be told.
  CHECK(two.result.clock_use == cal::ClockUse::paused);
  CHECK(two.result.quality.pairing.pairs == 0);
  CHECK(two.samples.empty());
  CHECK(two.result.model.offset_m == cal::initial_model(o).offset_m);
  CHECK(realigned(two.events) == 1);

  // Two devices that happen to be a whole cycle apart are indistinguishable from one
  // clock here: paired as recorded (the ambiguity is still reported).
  wo.truth = {0, 0, 0.0};
  const Run same = run(two_clock_walk(wo), o, false);
  REQUIRE(same.result.clocks);
  CHECK(same.result.clocks->ambiguous);
  CHECK(same.result.clock_use == cal::ClockUse::one_clock);
  CHECK(same.result.quality.pairing.pairs > 250);
  CHECK(realigned(same.events) == 0);
}

TEST_CASE("two clocks through the simulated chain: the pocket IMU 2 s off and 50 ppm fast calibrates as on one clock") {
  stepcal::test::SimulationSetup s;
  s.route = "calibration";
  s.user = 1;
  s.seed = 31;
  const auto one = stepcal::test::simulate(s);
  s.pocket_clock_offset_ns = 2 * kSec;
  s.pocket_clock_rate = 1.0 + 50e-6;
  const auto two = stepcal::test::simulate(s);
  cal::CalibratorOptions o;
  o.mode = cal::Mode::full;
  const auto a = cal::run_mode(one.walk, o);
  const auto b = cal::run_mode(two.walk, o);
  REQUIRE(a);
  REQUIRE(b);
  REQUIRE(b->result.clocks);
  const cal::ClockAlignment& c = *b->result.clocks;
  std::printf("simulated chain: one clock %s (offset %.1f ms); two clocks %s, offset %.4f s at %.1f s, drift %.1f ppm, "
              "%d/%d matched, rms %.1f ms; slope %.6f vs %.6f, offset %.4f vs %.4f m\n",
              std::string(cal::clock_use_name(a->result.clock_use)).c_str(),
              a->result.clocks ? 1e-6 * static_cast<double>(a->result.clocks->map.offset_ns) : 0.0,
              std::string(cal::clock_use_name(b->result.clock_use)).c_str(), 1e-9 * static_cast<double>(c.map.offset_ns),
              1e-9 * static_cast<double>(c.map.reference_ns), c.map.drift_ppm, c.matched, c.strides, 1e3 * c.residual_rms_s,
              b->result.model.slope_m_per_deg, a->result.model.slope_m_per_deg, b->result.model.offset_m,
              a->result.model.offset_m);
  CHECK(a->result.clock_use == cal::ClockUse::one_clock);
  REQUIRE(a->result.clocks);
  CHECK(std::llabs(a->result.clocks->map.offset_ns) < 10'000'000);  // the peak-phase model fits the chain
  CHECK_MESSAGE(c.confident, c.reason);
  CHECK(b->result.clock_use == cal::ClockUse::aligned);
  // t_foot = (t_pocket − 2 s)/(1 + 50 ppm): at the reference, t_foot − t_pocket.
  const double ref_s = 1e-9 * static_cast<double>(c.map.reference_ns);
  const double true_offset_s = (ref_s - 2.0) / (1.0 + 50e-6) - ref_s;
  CHECK(std::abs(1e-9 * static_cast<double>(c.map.offset_ns) - true_offset_s) < 0.010);
  // 6.5 minutes are too short to tell 50 ppm from the gait's own phase changes: no drift,
  // which leaves 50 ppm × 3 minutes at the walk's ends.
  CHECK_FALSE(c.drift_estimated);
  const auto true_map = [](std::int64_t t_pocket) { return (1e-9 * static_cast<double>(t_pocket) - 2.0) / (1.0 + 50e-6); };
  for (const auto& cy : {two.walk.cycles.front(), two.walk.cycles.back()}) {
    CHECK(std::abs(1e-9 * static_cast<double>(c.map.to_foot(cy.t_max_ns)) - true_map(cy.t_max_ns)) < 0.015);
  }
  CHECK(b->result.quality.pairing.pairs == a->result.quality.pairing.pairs);
  REQUIRE(b->result.trust);
  CHECK(b->result.trust->trustworthy == a->result.trust->trustworthy);
  CHECK(b->result.model.slope_m_per_deg == doctest::Approx(a->result.model.slope_m_per_deg).epsilon(1e-3).scale(0));
  CHECK(std::abs(b->result.model.offset_m - a->result.model.offset_m) < 0.002);
}

// VerticalMotion: the rise of a gait period from the vertical specific force, against the
// level cycles before it (or the rest), with a small accelerometer bias (what is left after
// the standing |g|): the reference, the last two level cycles' mean velocity, lags a bias's
// drift by 1.5 periods, 1.5·b·T² per period (4 mm at 0.002 m/s²).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "stepcal/nav/pocket/vertical_motion.hpp"

using stepcal::nav::pocket::VerticalMotion;

namespace {

constexpr double kRateHz = 100.0;
constexpr double kPeriodS = 1.1;

std::int64_t ns(double t_s) { return static_cast<std::int64_t>(std::llround(t_s * 1e9)); }

// A body that bobs by 6 cm per gait period from rest (z = A(1 − cos ωt)) and from
// t_climb_s on rises at climb_mps (a smooth start over one period), read by an
// accelerometer with a vertical bias.
struct Body {
  double t_climb_s = 1e9;
  double climb_mps = 0.0;
  double bias_mps2 = 0.0;
  [[nodiscard]] double a_up(double t) const {
    const double w = 2.0 * std::numbers::pi / kPeriodS;
    double a = 0.03 * w * w * std::cos(w * t) + bias_mps2;
    // The climb's start: velocity 0 → climb_mps as (1 − cos)/2 over one period.
    if (t > t_climb_s && t < t_climb_s + kPeriodS) {
      const double w_ramp = std::numbers::pi / kPeriodS;
      a += climb_mps * 0.5 * w_ramp * std::sin(w_ramp * (t - t_climb_s));
    }
    return a;
  }
};

}  // namespace

TEST_CASE("vertical motion: level cycles rise by nothing, a climb by its height per period") {
  Body body;
  body.t_climb_s = 6 * kPeriodS;  // walk time
  body.climb_mps = 0.3;
  body.bias_mps2 = 0.002;
  VerticalMotion vm;
  const double dt = 1.0 / kRateHz;
  double t = 0.0;
  // Standing for 2 s, then walking; every period until the climb is a level cycle.
  for (; t < 2.0; t += dt) vm.push(ns(t), body.bias_mps2, true);
  const double walk0 = t;
  int next = 1;
  int climbing_periods = 0;
  for (; t < walk0 + 12 * kPeriodS; t += dt) {
    vm.push(ns(t), body.a_up(t - walk0), false);
    const double t_end = walk0 + next * kPeriodS;
    if (t + 0.5 * dt >= t_end) {
      const std::int64_t t0 = ns(t_end - kPeriodS);
      const std::int64_t t1 = ns(t);
      const auto r = vm.rise_m(t0, t1);
      REQUIRE(r.has_value());
      CAPTURE(next);
      if (t_end - walk0 <= body.t_climb_s + 1e-9) {
        CHECK(std::abs(*r) < 0.01);
        vm.level_cycle(t0, t1);
      } else if (t_end - walk0 > body.t_climb_s + 1.5 * kPeriodS) {
        // Fully climbing: 0.3 m/s over a period is 0.33 m.
        ++climbing_periods;
        CHECK(*r == doctest::Approx(body.climb_mps * kPeriodS).epsilon(0.05).scale(0));
      }
      ++next;
    }
  }
  CHECK(climbing_periods >= 3);
}

TEST_CASE("vertical motion: nothing is known after a break until the thigh rests or walks level") {
  VerticalMotion vm;
  for (int i = 0; i < 200; ++i) vm.push(ns(i * 0.01), 0.0, i < 100);
  CHECK(vm.rise_m(ns(1.2), ns(1.9)).has_value());
  vm.reset();
  for (int i = 200; i < 400; ++i) vm.push(ns(i * 0.01), 0.0, false);
  CHECK_FALSE(vm.rise_m(ns(2.5), ns(3.5)).has_value());
  vm.level_cycle(ns(2.1), ns(3.0));
  const auto r = vm.rise_m(ns(3.0), ns(3.9));
  REQUIRE(r.has_value());
  CHECK(std::abs(*r) < 1e-9);
  // A span older than the history is not measured.
  CHECK_FALSE(vm.rise_m(ns(-1.0), ns(0.5)).has_value());
}

// The last swing into standing (nav/pocket/gait_cycle_detector): its peak may lie within
// the hysteresis of the standing posture, so the pitch never moves back far enough to
// confirm it; the stop does (flush_at_stop).
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "stepcal/nav/pocket/gait_cycle_detector.hpp"

namespace pk = stepcal::nav::pocket;

namespace {
constexpr std::int64_t kDtNs = 10'000'000;  // 100 Hz

// Pitch of a walk: `cycles` sinusoidal cycles of ±20° around +5° (1.1 s each), then a
// last half swing from −15° up to `last_peak_deg`, then standing at 0°.
struct Walk {
  pk::GaitCycleDetector det{pk::GaitOptions{}};
  int cycles_found = 0;
  std::optional<pk::RawCycle> last;
  std::int64_t t_ns = 0;
  void push(double y) {
    if (auto c = det.push(t_ns, y)) {
      ++cycles_found;
      last = c;
    }
    t_ns += kDtNs;
  }
};

void walk_then_stop(Walk& w, int cycles, double last_peak_deg) {
  const double two_pi = 2.0 * std::numbers::pi;
  for (int k = 0; k < cycles * 110; ++k) w.push(5.0 - 20.0 * std::cos(two_pi * k / 110.0));
  // From the minimum (−15°) up to the last peak in 0.45 s, then settle to 0° in 0.3 s.
  for (int k = 1; k <= 45; ++k) w.push(-15.0 + (last_peak_deg + 15.0) * 0.5 * (1.0 - std::cos(std::numbers::pi * k / 45.0)));
  for (int k = 1; k <= 30; ++k) w.push(last_peak_deg * (1.0 - k / 30.0));
}
}  // namespace

TEST_CASE("a last swing whose peak stays near the standing posture is confirmed by the stop") {
  Walk w;
  walk_then_stop(w, 6, 5.0);  // peak +5°: back to 0° is less than the 8° hysteresis
  const int walking = w.cycles_found;
  CHECK(walking >= 5);
  REQUIRE(w.last);
  const std::int64_t before = w.last->t_max_ns;
  const auto c = w.det.flush_at_stop(w.t_ns);
  REQUIRE(c);
  CHECK(c->t_max_ns > before);
  CHECK(c->pitch_max_deg == doctest::Approx(5.0).epsilon(0.02).scale(0));
  CHECK(c->pitch_min_deg == doctest::Approx(-15.0).epsilon(0.02).scale(0));
  CHECK_FALSE(w.det.flush_at_stop(w.t_ns));  // only once
}

TEST_CASE("a stop confirms nothing when the last peak was already confirmed, or there was no swing") {
  Walk w;
  walk_then_stop(w, 6, 15.0);  // peak +15°: the drop to 0° confirms it
  REQUIRE(w.last);
  CHECK(w.last->pitch_max_deg == doctest::Approx(15.0).epsilon(0.02).scale(0));
  CHECK_FALSE(w.det.flush_at_stop(w.t_ns));
  Walk standing;
  for (int k = 0; k < 300; ++k) standing.push(0.5 * std::sin(0.05 * k));  // sway only
  CHECK(standing.cycles_found == 0);
  CHECK_FALSE(standing.det.flush_at_stop(standing.t_ns));
}

// Stairs in the leg chain: on realistic (chain) walks the thigh's segment angle on stair
// strides moves as published for stair ascent and descent, not as on the level. The
// published numbers, their sources and the margins are in docs/sim.md, "Stairs in the chain".
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "stepcal/sim/realism.hpp"
#include "stepcal/sim/route.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal::sim;

namespace {

double median(std::vector<double> v) {
  REQUIRE(!v.empty());
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct ThighMedians {
  double min_deg = 0.0, max_deg = 0.0, range_deg = 0.0;
  std::size_t n = 0;
};

ThighMedians thigh_medians(const Walk& w, StrideKind kind) {
  std::vector<double> lo, hi, amp;
  for (const TrueStride& s : w.strides()) {
    if (s.kind != kind) continue;
    lo.push_back(s.thigh_min_deg);
    hi.push_back(s.thigh_max_deg);
    amp.push_back(s.thigh_amplitude_deg);
  }
  ThighMedians m;
  m.n = lo.size();
  if (m.n == 0) return m;
  m.min_deg = median(lo);
  m.max_deg = median(hi);
  m.range_deg = median(amp);
  return m;
}

// A staircase of 12 risers of `riser_m` up and down again, four times, with Blondel treads
// (2R + T = 0.63 m): the riser is what varies.
Route stair_loops(double riser_m) {
  const double tread = std::clamp(0.63 - 2.0 * riser_m, 0.25, 0.37);
  char json[1024];
  std::snprintf(json, sizeof json, R"({"name": "stair loops", "start": {"stand_s": 12}, "segments": [
      {"type": "repeat", "count": 4, "segments": [
        {"type": "straight", "length_m": 4},
        {"type": "stairs", "direction": "up", "steps": 12, "riser_m": %.3f, "tread_m": %.3f},
        {"type": "straight", "length_m": 2}, {"type": "turn", "turn_deg": 180, "radius_m": 0.6},
        {"type": "straight", "length_m": 2},
        {"type": "stairs", "direction": "down", "steps": 12, "riser_m": %.3f, "tread_m": %.3f},
        {"type": "straight", "length_m": 4}, {"type": "turn", "turn_deg": 180, "radius_m": 0.6}]}]})",
                riser_m, tread, riser_m, tread);
  auto r = parse_route(json);
  REQUIRE_MESSAGE(r.has_value(), (r ? "" : r.error().message));
  return *r;
}

}  // namespace

TEST_CASE("typical building walks: the thigh climbs and descends stairs as published, not as on the level") {
  auto route = builtin_route("building");
  REQUIRE(route.has_value());
  auto typical = realism_profile("typical");
  REQUIRE(typical.has_value());
  for (int user = 1; user <= 4; ++user) {
    CAPTURE(user);
    WalkOptions o;
    o.seed = 1;
    auto w = make_realistic_walk(*route, *user_preset(user), *typical, o);
    REQUIRE_MESSAGE(w.has_value(), (w ? "" : w.error().message));
    const ThighMedians level = thigh_medians(w->walk, StrideKind::level);
    const ThighMedians up = thigh_medians(w->walk, StrideKind::stairs_up);
    const ThighMedians down = thigh_medians(w->walk, StrideKind::stairs_down);
    INFO("level " << level.min_deg << " / " << level.max_deg << " / " << level.range_deg << ", up " << up.min_deg
                  << " / " << up.max_deg << " / " << up.range_deg << ", down " << down.min_deg << " / " << down.max_deg
                  << " / " << down.range_deg << " (min / max / range, deg)");
    REQUIRE(level.n > 100);
    REQUIRE(up.n > 30);
    REQUIRE(down.n > 30);
    // Level walking: thigh range 35–50° (Munoz Diaz 2015), Winter's −17°/+25°.
    CHECK(level.range_deg >= 35.0);
    CHECK(level.range_deg <= 55.0);
    CHECK(level.max_deg >= 20.0);
    CHECK(level.max_deg <= 38.0);
    CHECK(level.min_deg >= -22.0);
    CHECK(level.min_deg <= -12.0);
    // Ascent: peak thigh flexion ≈ 45–55° near contact on the step above, extension to
    // −9…0° late in stance, a range of 55–60°.
    CHECK(up.max_deg >= 44.0);
    CHECK(up.max_deg <= 58.0);
    CHECK(up.min_deg >= -13.0);
    // The chain keeps the ascent minimum a few degrees above the published −9…0° (its
    // geometry ties the minimum to the contact posture; docs/sim.md, "Stairs in the
    // chain"): the bound holds today's +1…+6° (the tall user 2 extends least on the same
    // risers) and fails if it drifts further.
    CHECK(up.min_deg <= 7.0);
    CHECK(up.range_deg >= 45.0);
    CHECK(up.range_deg <= 64.0);
    // Descent: peak flexion ≈ 24–35° in swing, a small range (22–38°); the knee does the work.
    CHECK(down.max_deg >= 22.0);
    CHECK(down.max_deg <= 38.0);
    CHECK(down.min_deg >= -10.0);
    CHECK(down.min_deg <= 10.0);
    CHECK(down.range_deg >= 20.0);
    CHECK(down.range_deg <= 40.0);
    // Against the level: ascent flexes the thigh much further, descent swings it less.
    CHECK(up.max_deg >= level.max_deg + 10.0);
    CHECK(down.range_deg < level.range_deg);
  }
}

TEST_CASE("stair ascent: the thigh's peak flexion grows with the riser (0.15 → 0.19 m)") {
  // The lead hip flexes ≈ 1.3° more per cm of step height (step-ups of 20 and 41 cm); over
  // 4 cm of riser that is ≈ 5°, taken as 2–8°. The chain's geometry alone (Blondel treads
  // shorten as risers grow) would lower the peak.
  GaitRealism g = GaitRealism::typical();
  auto peak = [&](double riser_m) {
    WalkOptions o;
    o.seed = 2;
    o.gait = g;
    auto w = make_walk(stair_loops(riser_m), *user_preset(3), o);
    REQUIRE_MESSAGE(w.has_value(), (w ? "" : w.error().message));
    const ThighMedians up = thigh_medians(*w, StrideKind::stairs_up);
    REQUIRE(up.n > 20);
    return up.max_deg;
  };
  const double low = peak(0.15);
  const double high = peak(0.19);
  INFO("peak flexion at 0.15 m " << low << "°, at 0.19 m " << high << "°");
  CHECK(high - low >= 2.0);
  CHECK(high - low <= 8.0);
}

TEST_CASE("ideal walks keep the ideal walker's stair thigh (no chain posture)") {
  // The ideal walker's stairs: Δθ = 58° ± 2° up, 34° ± 2° down (its keyframes), untouched.
  auto route = builtin_route("building");
  REQUIRE(route.has_value());
  WalkOptions o;
  o.seed = 1;
  auto w = make_walk(*route, *user_preset(1), o);
  REQUIRE(w.has_value());
  const ThighMedians up = thigh_medians(*w, StrideKind::stairs_up);
  const ThighMedians down = thigh_medians(*w, StrideKind::stairs_down);
  CHECK(up.range_deg == doctest::Approx(58.0).epsilon(0.05).scale(0));
  CHECK(down.range_deg == doctest::Approx(34.0).epsilon(0.08).scale(0));
}

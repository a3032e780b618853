// The slip detector on synthetic per-cycle swing axes: a step of a few degrees that
// persists is a move (found confirm_cycles steady cycles later, with the cycle it ran
// through); noise, a slow drift, a transient that falls back, turns and stairs are not.
// And the principal axis of a cycle's rate; the Δθ replacement rule.
#include <doctest/doctest.h>

#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "stepcal/nav/pocket/slip_detector.hpp"
#include "stepcal/nav/rotation.hpp"

namespace pk = stepcal::nav::pocket;
using stepcal::nav::kRadPerDeg;

namespace {

constexpr std::int64_t kPeriodNs = 1'000'000'000;

// The axis turned by `deg` about a fixed direction ⊥ to it (x), plus noise of sd_deg.
Eigen::Vector3d axis_at(double deg, double sd_deg, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, sd_deg * kRadPerDeg);
  const Eigen::Vector3d base = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d turned = Eigen::AngleAxisd(deg * kRadPerDeg, Eigen::Vector3d::UnitX()) * base;
  return (turned + Eigen::Vector3d(n(rng), 0.0, n(rng))).normalized();
}

pk::SlipObservation cycle(int k, const Eigen::Vector3d& axis) {
  pk::SlipObservation o;
  o.index = k;
  o.period_s = 1.0;
  o.t_start_ns = k * kPeriodNs;
  o.t_end_ns = (k + 1) * kPeriodNs;
  o.swing_axis_b = axis;
  return o;
}

// Runs n cycles whose axis (in degrees from the start) is angle(k); returns the detections.
template <class Angle, class Tweak>
std::vector<pk::SlipDetection> run(int n, Angle angle, Tweak tweak, double sd_deg = 0.2) {
  std::mt19937_64 rng(7);
  pk::SlipDetector d(pk::SlipOptions{});
  std::vector<pk::SlipDetection> out;
  for (int k = 0; k < n; ++k) {
    pk::SlipObservation o = cycle(k, axis_at(angle(k), sd_deg, rng));
    tweak(o);
    if (auto m = d.push(o)) out.push_back(*m);
  }
  return out;
}

const auto kNoTweak = [](pk::SlipObservation&) {};

}  // namespace

TEST_CASE("a persistent step of the swing axis is a move, found five steady cycles later") {
  const auto found = run(80, [](int k) { return k >= 40 ? 3.0 : 0.0; }, kNoTweak);
  REQUIRE(found.size() == 1);
  const pk::SlipDetection& m = found.front();
  CHECK(m.first_cycle_after == 40);
  CHECK(m.change_deg == doctest::Approx(3.0).epsilon(0.1).scale(0));
  CHECK(m.threshold_deg >= 1.0);
  // It ran through cycle 39 or 40 (the step is at their boundary); its time there.
  REQUIRE(!m.affected.empty());
  CHECK(m.affected.front() >= 39);
  CHECK(m.affected.back() <= 40);
  CHECK(m.t_ns >= 39 * kPeriodNs);
  CHECK(m.t_ns <= 41 * kPeriodNs);

  // A move in the middle of a cycle: that cycle's axis lies between; it is the affected one
  // and the time falls inside it.
  const auto half = run(80, [](int k) { return k > 40 ? 4.0 : (k == 40 ? 2.0 : 0.0); }, kNoTweak);
  REQUIRE(half.size() == 1);
  CHECK(half[0].affected == std::vector<int>{40});
  CHECK(half[0].t_ns > 40 * kPeriodNs);
  CHECK(half[0].t_ns < 41 * kPeriodNs);
}

TEST_CASE("noise, a slow drift and a transient that falls back are no move") {
  CHECK(run(400, [](int) { return 0.0; }, kNoTweak).empty());
  // 0.5°/min of walking (a pocket that creeps), at one cycle per second.
  CHECK(run(400, [](int k) { return 0.5 * k / 60.0; }, kNoTweak).empty());
  // Three cycles 4° off, then back (the attitude recovering after a gap in the data).
  CHECK(run(80, [](int k) { return k >= 40 && k < 43 ? 4.0 : 0.0; }, kNoTweak).empty());
  // Steps below 1°: the floor of the threshold.
  CHECK(run(80, [](int k) { return k >= 40 ? 0.6 : 0.0; }, kNoTweak).empty());
}

TEST_CASE("the threshold follows the noise of the reference cycles") {
  // 1° of noise per axis component and cycle (a harsh pocket; σ from the median angle is
  // then ≈ 1.7°, the threshold ≈ 7°): a 3° step is within it, a 10° step is not.
  CHECK(run(120, [](int k) { return k >= 60 ? 3.0 : 0.0; }, kNoTweak, 1.0).empty());
  CHECK(run(120, [](int k) { return k >= 60 ? 10.0 : 0.0; }, kNoTweak, 1.0).size() == 1);
}

TEST_CASE("only steady level cycles count: turns, stairs and bout starts are skipped") {
  // The axis is 5° off only on turns and stairs: no move.
  const auto odd = [](int k) { return k % 10 == 3 || k % 10 == 4; };
  CHECK(run(200, [&](int k) { return odd(k) ? 5.0 : 0.0; },
            [&](pk::SlipObservation& o) {
              if (o.index % 10 == 3) o.turn_deg = 90.0;
              if (o.index % 10 == 4) o.activity = pk::Activity::stairs_up;
            })
            .empty());
  // A move during a turn: found on the steady cycles after it; the turn and the cycle
  // after it (still turning) are between the old and the new reference: affected.
  const auto found = run(80, [](int k) { return k >= 40 ? 3.0 : 0.0; }, [](pk::SlipObservation& o) {
    if (o.index == 40) o.turn_deg = 90.0;
  });
  REQUIRE(found.size() == 1);
  CHECK(found[0].first_cycle_after == 42);
  CHECK(std::find(found[0].affected.begin(), found[0].affected.end(), 40) != found[0].affected.end());
  // Replayed cycles (no axis) and the first of a bout never count.
  CHECK(run(80, [](int k) { return k >= 40 ? 3.0 : 0.0; },
            [](pk::SlipObservation& o) {
              if (o.index >= 40) o.swing_axis_b.setZero();
            })
            .empty());
}

TEST_CASE("reset starts the reference again (a new mounting)") {
  std::mt19937_64 rng(3);
  pk::SlipDetector d(pk::SlipOptions{});
  for (int k = 0; k < 30; ++k) CHECK_FALSE(d.push(cycle(k, axis_at(0.0, 0.2, rng))));
  d.reset();
  for (int k = 30; k < 80; ++k) CHECK_FALSE(d.push(cycle(k, axis_at(20.0, 0.2, rng))));
}

TEST_CASE("a cycle's own swing axis: the principal axis of its rate, signed like the mounting") {
  pk::RateCovariance c;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.6, -0.48, 0.64).normalized();
  const Eigen::Vector3d other = axis.unitOrthogonal();
  for (int i = 0; i < 100; ++i) {
    const double t = 2.0 * M_PI * i / 100.0;
    // A swing of ±200 °/s about the axis, a little ±10 °/s about another, and a turn.
    c.add((200.0 * std::sin(t) * axis + 10.0 * std::cos(3.0 * t) * other + Eigen::Vector3d(0, 0, 20.0)) * kRadPerDeg);
  }
  const Eigen::Vector3d found = c.principal_axis(-axis);
  CHECK(found.dot(-axis) == doctest::Approx(1.0).epsilon(1e-6).scale(0));
  c.clear();
  CHECK(c.principal_axis(axis).isZero());  // too few samples
}

TEST_CASE("a cycle's Δθ is replaced by its neighbours' only when the move's pitch is evidently in it") {
  const pk::SlipOptions o;
  const std::vector<double> neighbours{44.0, 46.0, 45.0, 45.5, 44.5, 45.0};
  CHECK_FALSE(pk::replacement_amplitude(46.5, neighbours, o));  // natural spread: kept
  const auto r = pk::replacement_amplitude(52.0, neighbours, o);
  REQUIRE(r);
  CHECK(*r == doctest::Approx(45.0));
  CHECK_FALSE(pk::replacement_amplitude(52.0, {45.0}, o));  // too few neighbours
}

// Gait cycles, activities and stairs from the thigh pitch (nav/pocket): one cycle per
// true stride with its Δθ and timing; stairs up/down; stops, sitting and turning on the
// spot make no cycle.
#include <doctest/doctest.h>

#include <cmath>

#include "stepcal/nav/pocket/activity_classifier.hpp"
#include "stepcal/nav/pocket/gait_cycle_detector.hpp"
#include "stepcal/nav/rotation.hpp"
#include "walk_pipeline.hpp"

namespace pk = stepcal::nav::pocket;
namespace sim = stepcal::sim;
using stepcal::nav::kPi;
using stepcal::nav::kRadPerDeg;

namespace {

struct Result {
  std::vector<pk::GaitCycle> cycles;
  std::vector<pk::StillPeriod> stills;
  pk::PocketInsSummary summary;
};

Result run_pocket(const sim::ImuTrajectory& thigh, std::uint64_t seed) {
  sim::SimulatedImu imu(thigh, sim::ImuErrorModel::mtw(), seed, 2);
  auto ins = pk::PocketIns::create({});
  REQUIRE(ins);
  const std::int64_t dt = 10'000'000;
  for (std::int64_t t = dt; t <= thigh.duration_ns(); t += dt) {
    if (auto p = ins->push(stepcal::test::to_nav(imu.measure(t, dt))); !p) FAIL(p.error().message);
  }
  ins->finish();
  std::vector<pk::PocketEvent> ev;
  ins->take_events(ev);
  Result r;
  for (const auto& e : ev) {
    if (const auto* c = std::get_if<pk::GaitCycle>(&e)) r.cycles.push_back(*c);
    if (const auto* s = std::get_if<pk::StillPeriod>(&e)) r.stills.push_back(*s);
  }
  r.summary = ins->summary();
  return r;
}

const pk::GaitCycle* cycle_at(const Result& r, std::int64_t t_max_ns) {
  for (const auto& c : r.cycles) {
    if (std::llabs(c.t_max_ns - t_max_ns) < 60'000'000) return &c;
  }
  return nullptr;
}

// After the walk, the thigh (fixed hip position) sits down, sits, stands up, turns on
// the spot and stands: rotations about the leg's swing axis and about the vertical.
class AfterWalk final : public sim::ImuTrajectory {
 public:
  AfterWalk(const sim::Walk& walk) : walk_(walk) {
    end_ = walk.thigh().at(walk.duration_ns());
    // The leg's swing axis in n (+ rotation = flexion).
    axis_n_ = end_.q_nb * (walk.thigh_mounting().conjugate() * Eigen::Vector3d(0, -1, 0));
  }
  [[nodiscard]] std::int64_t duration_ns() const override { return walk_.duration_ns() + 60'000'000'000; }
  [[nodiscard]] sim::ImuTruth at(std::int64_t t_ns) const override {
    if (t_ns <= walk_.duration_ns()) return walk_.thigh().at(t_ns);
    const double s = 1e-9 * static_cast<double>(t_ns - walk_.duration_ns());
    // 5 s standing, 2 s sitting down to 85°, 20 s seated, 2 s standing up, 5 s
    // standing, a full turn on the spot in 6 s, standing.
    auto ramp = [](double x) { return x <= 0.0 ? 0.0 : x >= 1.0 ? 1.0 : 0.5 * (1.0 - std::cos(kPi * x)); };
    const double sit = 85.0 * kRadPerDeg * (ramp((s - 5.0) / 2.0) - ramp((s - 27.0) / 2.0));
    const double turn = 2.0 * kPi * ramp((s - 34.0) / 6.0);
    sim::ImuTruth tr = end_;
    tr.t_ns = t_ns;
    tr.v_n.setZero();
    tr.a_n.setZero();
    tr.q_nb = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(sit, axis_n_) * end_.q_nb;
    tr.w_b.setZero();  // not used by the sensor model (it differentiates the attitude)
    return tr;
  }

 private:
  const sim::Walk& walk_;
  sim::ImuTruth end_;
  Eigen::Vector3d axis_n_;
};

}  // namespace

TEST_CASE("one gait cycle per stride with its amplitude and timing; stairs up and down with their height") {
  auto route = sim::parse_route(R"({"start": {"stand_s": 12}, "speed_kmh": 4.5,
    "segments": [{"type": "straight", "length_m": 12},
                 {"type": "stairs", "direction": "up", "steps": 12},
                 {"type": "straight", "length_m": 1.0}, {"type": "turn", "turn_deg": 180, "radius_m": 0.6},
                 {"type": "straight", "length_m": 1.0},
                 {"type": "stairs", "direction": "down", "steps": 12},
                 {"type": "straight", "length_m": 12}, {"type": "stop", "gt_id": "A"},
                 {"type": "turn", "turn_deg": 90, "radius_m": 1.0}, {"type": "straight", "length_m": 15},
                 {"type": "stand", "duration_s": 3}]})");
  REQUIRE(route);
  sim::WalkOptions o;
  o.seed = 21;
  auto walk = sim::make_walk(*route, *sim::user_preset(4), o);
  REQUIRE(walk);
  const Result r = run_pocket(walk->thigh(), 21);

  int level = 0, level_ok = 0, up = 0, up_ok = 0, down = 0, down_ok = 0, missed = 0;
  double sum_err = 0.0, sum_err2 = 0.0;
  for (const auto& s : walk->strides()) {
    const pk::GaitCycle* c = cycle_at(r, s.thigh_max_ns);
    if (!c) {
      ++missed;
      continue;
    }
    // A start stride's minimum is the standing posture, flat to within a degree: the INS
    // takes the moment the pitch leaves it (docs/pocket-ins.md), later than the truth's extreme.
    const std::int64_t t_min_tol_ns = s.kind == sim::StrideKind::start ? 150'000'000 : 60'000'000;
    CHECK(std::llabs(c->t_min_ns - s.thigh_min_ns) < t_min_tol_ns);
    const double err = c->amplitude_deg - s.thigh_amplitude_deg;
    sum_err += err;
    sum_err2 += err * err;
    switch (s.kind) {
      case sim::StrideKind::stairs_up: ++up; up_ok += c->activity == pk::Activity::stairs_up; break;
      case sim::StrideKind::stairs_down: ++down; down_ok += c->activity == pk::Activity::stairs_down; break;
      default: ++level; level_ok += c->activity == pk::Activity::walking; break;
    }
  }
  const int n = static_cast<int>(walk->strides().size());
  INFO("strides " << n << ", missed " << missed << ", cycles " << r.cycles.size() << "; Δθ error mean "
                  << sum_err / (n - missed) << "°, rms " << std::sqrt(sum_err2 / (n - missed)) << "°; level " << level_ok
                  << "/" << level << ", up " << up_ok << "/" << up << ", down " << down_ok << "/" << down);
  CHECK(missed == 0);
  CHECK(r.cycles.size() == walk->strides().size());  // no extra cycle at the stop, the turns, the stairs
  CHECK(std::abs(sum_err / (n - missed)) < 0.3);
  CHECK(std::sqrt(sum_err2 / (n - missed)) < 0.5);
  CHECK(level_ok == level);
  CHECK(up >= 6);
  CHECK(down >= 6);
  CHECK(up_ok >= up - 1);
  // The ideal walker's first strides down keep nearly the level range (40° against 42°),
  // where people's descent shrinks it to ≈ 30° (the classifier follows the published
  // shape, see ActivityOptions): those two may pass for level.
  CHECK(down_ok >= down - 2);
  // Height: 12 risers of 0.175 m up and down again; a stride onto or off a flight climbs
  // one riser but counts as two.
  double peak = 0.0;
  for (const auto& c : r.cycles) peak = std::max(peak, c.p_n.z());
  CHECK(peak == doctest::Approx(12 * 0.175).epsilon(0.2).scale(0));
  CHECK(std::abs(r.summary.p_n.z()) < 2 * 0.175 + 1e-9);
  // Still periods: the initial standing, the stop at A, the final standing.
  REQUIRE(r.stills.size() == 3);
  for (std::size_t i = 1; i < r.stills.size(); ++i) {
    CHECK(r.stills[i].posture == pk::Activity::standing);
    CHECK(std::abs(r.stills[i].pitch_deg) < 1e-9);  // standing is the pitch reference
  }
}

TEST_CASE("sitting down, sitting, standing up and turning on the spot make no gait cycle") {
  auto route = sim::parse_route(R"({"start": {"stand_s": 12}, "speed_kmh": 5,
    "segments": [{"type": "straight", "length_m": 25}, {"type": "stand", "duration_s": 1}]})");
  REQUIRE(route);
  sim::WalkOptions o;
  o.seed = 23;
  auto walk = sim::make_walk(*route, *sim::user_preset(2), o);
  REQUIRE(walk);
  const AfterWalk thigh(*walk);
  const Result r = run_pocket(thigh, 23);
  REQUIRE(!r.cycles.empty());
  CHECK(r.cycles.back().t_max_ns < walk->duration_ns());  // nothing after the walk
  CHECK(r.cycles.size() == walk->strides().size());
  // The seated period is found as such, at the right angle.
  bool seated = false, stood_again = false;
  for (const auto& s : r.stills) {
    if (s.start_ns < walk->duration_ns() + 5'000'000'000) continue;
    if (s.posture == pk::Activity::sitting) {
      seated = true;
      CHECK(s.pitch_deg == doctest::Approx(85.0).epsilon(0.05).scale(0));
      CHECK(s.end_ns - s.start_ns > 15'000'000'000);
    }
    if (s.posture == pk::Activity::standing && seated) stood_again = true;
  }
  CHECK(seated);
  CHECK(stood_again);
  CHECK(r.summary.shifts == 0);  // a turn on the spot is not a sensor shift
}

TEST_CASE("the cycle detector's hysteresis: ripple is no cycle, implausible swings are rejected") {
  pk::GaitOptions o;
  pk::GaitCycleDetector d(o);
  int cycles = 0;
  std::int64_t t = 0;
  auto feed = [&](double seconds, auto f) {
    for (int i = 0; i < static_cast<int>(seconds * 100); ++i) {
      t += 10'000'000;
      if (auto c = d.push(t, f(1e-9 * static_cast<double>(t)))) {
        ++cycles;
        // The first swing rises from the ripple's posture (as a first stride rises from
        // standing): its minimum is the ripple's, the others span the whole ±20°.
        if (c->first_of_bout) {
          CHECK(c->amplitude_deg() > 20.0);
          CHECK(c->amplitude_deg() < 40.0);
        } else {
          CHECK(c->amplitude_deg() == doctest::Approx(40.0).epsilon(0.01).scale(0));
        }
        CHECK(c->t_max_ns > c->t_min_ns);
      }
    }
  };
  // 5 s of ±3° ripple: nothing.
  feed(5.0, [](double s) { return 3.0 * std::sin(2 * kPi * 2.0 * s); });
  CHECK(cycles == 0);
  // 10 s of ±20° at 1 Hz: 10 cycles (the first may lack its minimum).
  feed(10.0, [](double s) { return 4.0 + 20.0 * std::sin(2 * kPi * s); });
  CHECK(cycles >= 9);
  CHECK(cycles <= 10);
  const int walking = cycles;
  // A slow 90° swing over 4 s (sitting down) is rejected, not a cycle.
  d.reset();
  const double t0 = 1e-9 * static_cast<double>(t);
  feed(12.0, [t0](double s) {
    const double x = std::clamp((s - t0 - 1.0) / 4.0, 0.0, 1.0);
    return 90.0 * 0.5 * (1.0 - std::cos(kPi * x)) * (s - t0 < 8.0 ? 1.0 : 0.0);
  });
  CHECK(cycles == walking);
  CHECK(d.rejected() >= 1);
}

TEST_CASE("activity rules: stairs from a raised minimum and a high peak, postures from the still pitch") {
  pk::ActivityClassifier a(pk::ActivityOptions{});
  pk::RawCycle level{0, 0, 0, -17.0, 25.0, 1.1, false};
  CHECK(a.classify_cycle(level, true) == pk::Activity::walking);
  pk::RawCycle up{0, 0, 0, 1.0, 59.0, 1.2, false};
  pk::RawCycle down{0, 0, 0, 3.0, 37.0, 1.1, false};
  pk::RawCycle first_from_standing{0, 0, 0, -2.0, 11.0, 0.0, true};
  CHECK(a.classify_cycle(up, true) == pk::Activity::stairs_up);
  CHECK(a.classify_cycle(down, true) == pk::Activity::stairs_down);
  CHECK(a.classify_cycle(first_from_standing, true) == pk::Activity::walking);
  // Without a standing reference the level extremes learned so far decide.
  pk::ActivityClassifier rel(pk::ActivityOptions{});
  pk::RawCycle l2{0, 0, 0, -22.0, 20.0, 1.1, false};  // relative to the walking posture
  for (int i = 0; i < 5; ++i) CHECK(rel.classify_cycle(l2, false) == pk::Activity::walking);
  CHECK(rel.classify_cycle(pk::RawCycle{0, 0, 0, -4.0, 54.0, 1.2, false}, false) == pk::Activity::stairs_up);
  CHECK(rel.classify_cycle(pk::RawCycle{0, 0, 0, -2.0, 32.0, 1.1, false}, false) == pk::Activity::stairs_down);
  CHECK(a.classify_still(2.0) == pk::Activity::standing);
  CHECK(a.classify_still(88.0) == pk::Activity::sitting);
  CHECK(a.classify_still(-80.0) == pk::Activity::still_other);
  CHECK(a.classify_still(std::nan("")) == pk::Activity::still_other);
}

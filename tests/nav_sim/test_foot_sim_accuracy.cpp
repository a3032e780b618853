// Accuracy of the foot INS on simulated walks (drivers/sim walker + MTw-grade sensor
// model), default options: over 10 minutes of level walking (straights, turns, stops,
// speed changes) the distance error stays within 0.5 %, the stride-length RMS error
// within 2 cm, and every true stride is found once (none missed, none extra), for
// several seeds (users) and rates. Stairs are reported separately. An optimised build
// runs the full 10 minutes; an unoptimised (sanitizer) build the first 3 minutes.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "stepcal/nav/foot/foot_ins.hpp"
#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal;
using namespace stepcal::nav::foot;

namespace {

#ifdef NDEBUG
constexpr std::int64_t kWalkNs = 600'000'000'000;
#else
constexpr std::int64_t kWalkNs = 180'000'000'000;
#endif

// 15 s standing, then nine laps of a 30 m × 8 m loop with four 90° turns and a stop at
// each lap, at 5, 6 and 4 km/h: ≈ 10.3 min.
constexpr const char* kLevelRoute = R"({
  "name": "level-laps",
  "start": {"position_m": [0, 0, 0], "yaw_deg": 0, "stand_s": 15},
  "speed_blocks": [{"from_s": 0, "speed_kmh": 5.0}, {"from_s": 200, "speed_kmh": 6.0}, {"from_s": 400, "speed_kmh": 4.0}],
  "segments": [
    {"type": "repeat", "count": 9, "segments": [
      {"type": "straight", "length_m": 30},
      {"type": "turn", "turn_deg": 90, "radius_m": 1.0},
      {"type": "straight", "length_m": 8},
      {"type": "stop", "duration_s": 2.5, "gt_id": "A"},
      {"type": "turn", "turn_deg": 90, "radius_m": 1.0},
      {"type": "straight", "length_m": 30},
      {"type": "turn", "turn_deg": 90, "radius_m": 1.0},
      {"type": "straight", "length_m": 8},
      {"type": "turn", "turn_deg": 90, "radius_m": 1.0}
    ]},
    {"type": "stand", "duration_s": 5}
  ]
})";

// Two flights up, a landing turn, two flights down: 40 steps of 0.175 m.
constexpr const char* kStairsRoute = R"({
  "name": "stairs",
  "start": {"position_m": [0, 0, 0], "yaw_deg": 0, "stand_s": 15},
  "speed_kmh": 4.5,
  "segments": [
    {"type": "straight", "length_m": 8},
    {"type": "stairs", "direction": "up", "steps": 10},
    {"type": "turn", "turn_deg": 180, "strides": 1.5},
    {"type": "stairs", "direction": "up", "steps": 10},
    {"type": "straight", "length_m": 6},
    {"type": "turn", "turn_deg": 180, "radius_m": 0.8},
    {"type": "straight", "length_m": 6},
    {"type": "stairs", "direction": "down", "steps": 10},
    {"type": "turn", "turn_deg": 180, "strides": 1.5},
    {"type": "stairs", "direction": "down", "steps": 10},
    {"type": "straight", "length_m": 8},
    {"type": "stand", "duration_s": 3}
  ]
})";

struct Score {
  std::size_t truth = 0, estimated = 0, matched = 0, missed = 0, extra = 0;
  double true_m = 0, est_m = 0;
  double se = 0;  // squared stride-length errors of matched strides
  double se_stairs = 0, se_dz_stairs = 0;
  int n_stairs = 0;
  double climb_true = 0, climb_est = 0;
  [[nodiscard]] double distance_error() const { return (est_m - true_m) / true_m; }
  [[nodiscard]] double rms() const { return std::sqrt(se / static_cast<double>(matched)); }
};

Score evaluate(const std::string& route_json, int user, std::uint64_t seed, double rate_hz, std::int64_t limit_ns) {
  auto route = sim::parse_route(route_json, "test route");
  REQUIRE_MESSAGE(route.has_value(), (route ? "" : route.error().message));
  sim::WalkOptions wo;
  wo.seed = seed;
  auto walk = sim::make_walk(*route, *sim::user_preset(user), wo);
  REQUIRE(walk.has_value());
  const std::int64_t end = std::min(limit_ns, walk->duration_ns());
  sim::SimulatedImu imu(walk->foot(), sim::ImuErrorModel::mtw(), seed, 1);
  auto ins = FootIns::create();
  REQUIRE(ins.has_value());
  const std::int64_t dt = std::llround(1e9 / rate_hz);
  for (std::int64_t t = dt; t <= end; t += dt) {
    const auto m = imu.measure(t, dt);
    nav::ImuSample s;
    s.t_ns = t;
    s.acc_mps2 = m.acc_mps2;
    s.gyr_radps = m.gyr_radps;
    s.acc_clipped = m.acc_clipped;
    s.gyr_clipped = m.gyr_clipped;
    REQUIRE(ins->push(s).has_value());
  }
  REQUIRE(ins->finish().has_value());
  std::vector<FootEvent> events;
  ins->take_events(events);
  std::vector<Stride> est;
  for (const auto& e : events) {
    if (const auto* s = std::get_if<Stride>(&e)) est.push_back(*s);
  }
  // A true stride is found if an estimated stride arrives in its arrival stance (the
  // detector may flag the stance a little before the foot is exactly flat).
  Score sc;
  std::vector<int> used(est.size(), 0);
  const auto& stances = walk->stances();
  for (const auto& ts : walk->strides()) {
    const auto& arrival = stances[static_cast<std::size_t>(ts.index) + 1];
    if (arrival.end_ns > end) break;
    ++sc.truth;
    sc.true_m += ts.length_m;
    int found = -1;
    for (std::size_t i = 0; i < est.size(); ++i) {
      if (used[i] == 0 && est[i].end_ns >= arrival.start_ns - 150'000'000 && est[i].end_ns <= arrival.end_ns + 50'000'000) {
        found = static_cast<int>(i);
        break;
      }
    }
    if (found < 0) {
      ++sc.missed;
      std::printf("  missed: true stride %d (%s, %.3f m) arriving at %.2f s\n", ts.index,
                  std::string(sim::stride_kind_name(ts.kind)).c_str(), ts.length_m, static_cast<double>(arrival.start_ns) * 1e-9);
      continue;
    }
    used[static_cast<std::size_t>(found)] = 1;
    ++sc.matched;
    const Stride& e = est[static_cast<std::size_t>(found)];
    sc.est_m += e.length_m;
    const double err = e.length_m - ts.length_m;
    sc.se += err * err;
    if (ts.kind == sim::StrideKind::stairs_up || ts.kind == sim::StrideKind::stairs_down) {
      sc.se_stairs += err * err;
      sc.se_dz_stairs += std::pow(e.height_change_m - ts.height_change_m, 2);
      ++sc.n_stairs;
      sc.climb_true += std::abs(ts.height_change_m);
      sc.climb_est += std::abs(e.height_change_m);
    }
  }
  for (std::size_t i = 0; i < est.size(); ++i) {
    if (est[i].end_ns > end - 2'000'000'000) continue;  // the data's end cut it
    if (used[i] == 0) {
      ++sc.extra;
      sc.est_m += est[i].length_m;
      std::printf("  extra: estimated stride %d (%.3f m) arriving at %.2f s\n", est[i].index, est[i].length_m,
                  static_cast<double>(est[i].end_ns) * 1e-9);
    }
  }
  sc.estimated = est.size();
  return sc;
}

}  // namespace

TEST_CASE("10 minutes of level walking: distance within 0.5 %, stride RMS within 2 cm, no missed or extra strides") {
  struct Case {
    int user;
    std::uint64_t seed;
    double rate_hz;
  };
#ifdef NDEBUG
  const Case cases[] = {{1, 11, 100.0}, {2, 12, 100.0}, {3, 13, 60.0}, {4, 14, 200.0}};
#else
  const Case cases[] = {{2, 12, 100.0}, {3, 13, 60.0}};
#endif
  for (const Case& c : cases) {
    const Score s = evaluate(kLevelRoute, c.user, c.seed, c.rate_hz, kWalkNs);
    std::printf("level, user %d, seed %llu, %3.0f Hz: %zu true strides, %zu found, %zu missed, %zu extra; distance %.2f m "
                "vs %.2f m (%+.3f %%); stride RMS error %.2f cm\n",
                c.user, static_cast<unsigned long long>(c.seed), c.rate_hz, s.truth, s.matched, s.missed, s.extra, s.est_m,
                s.true_m, 100.0 * s.distance_error(), 100.0 * s.rms());
    CAPTURE(c.seed);
    CHECK(s.truth > 100);
    CHECK(s.missed == 0);
    CHECK(s.extra == 0);
    CHECK(std::abs(s.distance_error()) <= 0.005);
    CHECK(s.rms() <= 0.02);
  }
}

TEST_CASE("stairs, reported separately: strides found, lengths and height changes") {
  const Score s = evaluate(kStairsRoute, 3, 21, 100.0, kWalkNs);
  const double rms_len = std::sqrt(s.se_stairs / s.n_stairs), rms_dz = std::sqrt(s.se_dz_stairs / s.n_stairs);
  std::printf("stairs, user 3, seed 21, 100 Hz: %zu true strides (%d on stairs), %zu missed, %zu extra; stairs stride RMS "
              "error %.2f cm, height change RMS error %.2f cm, climb %.2f m vs %.2f m; all strides RMS %.2f cm\n",
              s.truth, s.n_stairs, s.missed, s.extra, 100.0 * rms_len, 100.0 * rms_dz, s.climb_est, s.climb_true,
              100.0 * s.rms());
  CHECK(s.n_stairs >= 15);
  CHECK(s.missed == 0);
  CHECK(s.extra == 0);
  CHECK(rms_len <= 0.05);
  CHECK(rms_dz <= 0.03);
  CHECK(s.climb_est == doctest::Approx(s.climb_true).epsilon(0.05).scale(0));
}

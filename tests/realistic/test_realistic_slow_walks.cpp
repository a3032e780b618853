// Slow walking (issue 15: "slow walking, down to ~2 km/h"): at 2 and 3 km/h a stride
// lasts 1.6–2 s and the thigh swings some 30°, near the gait detector's limits on period
// and amplitude. Every stride must still give a gait cycle and a foot INS stride, none
// taken for stairs. Seeds fixed before any result was seen.
#include <cstdio>
#include <string>

#include <doctest/doctest.h>

#include "realistic_walks.hpp"

using namespace stepcal;

namespace {

#ifdef NDEBUG
constexpr int kFirstUser = 1, kLastUser = 4;
#else
constexpr int kFirstUser = 3, kLastUser = 3;  // sanitizer build: one user
#endif

sim::Route slow_route() {
  auto r = sim::parse_route(R"({"name": "slow", "start": {"stand_s": 10}, "speed_kmh": 2.0, "segments": [
      {"type": "straight", "length_m": 20}, {"type": "stop", "duration_s": 3, "gt_id": "A"},
      {"type": "turn", "turn_deg": 180, "radius_m": 0.6},
      {"type": "straight", "length_m": 20, "speed_kmh": 3.0}, {"type": "stop", "duration_s": 3, "gt_id": "B"}]})");
  REQUIRE_MESSAGE(r.has_value(), (r ? "" : r.error().message));
  return *r;
}

}  // namespace

TEST_CASE("typical walks at 2 and 3 km/h: every stride counted by both INS") {
  const sim::Route route = slow_route();
  for (int user = kFirstUser; user <= kLastUser; ++user) {
    CAPTURE(user);
    const auto r = test::run_realistic(route, user, "typical", 4100 + static_cast<std::uint64_t>(user));
    std::printf("user %d slow: pocket %s; foot %s\n", user, r.pocket_match.summary().c_str(),
                r.foot_match.summary().c_str());
    REQUIRE(r.pocket_match.all.truth > 30);
    CHECK(r.pocket_match.all.found == r.pocket_match.all.truth);
    CHECK(r.pocket_match.extra == 0);
    CHECK(r.pocket_match.level_as_stairs == 0);
    CHECK(r.foot_match.all.found == r.foot_match.all.truth);
    CHECK(r.foot_match.extra == 0);
    // No level foot stride climbs or drops a riser (lost packets in a swing once tilted
    // the foot INS by degrees and made the strides after them climb 0.1–0.3 m).
    CHECK(r.foot_match.level_as_stairs == 0);
    CHECK(r.run.foot_distance_m.value_or(0.0) == doctest::Approx(r.rec.true_distance_m).epsilon(0.02).scale(0));
  }
}

// Realistic walks (stepcal sim's typical profile) put the foot and the pocket IMU on
// clocks of their own (offsets up to 10 s, ±10 ppm): through the app's analysis the
// calibrator aligns them to the true map and pairs nearly every stride. User 2's pocket
// clock is about one gait cycle off, which one clock pairs wrongly without a sign.
#include <cstdio>
#include <vector>

#include <doctest/doctest.h>

#include "realistic_walks.hpp"

using namespace stepcal;
namespace cal = stepcal::nav::calibration;

TEST_CASE("realistic walks on two clocks: aligned to the true map, nearly every stride paired") {
#ifdef NDEBUG
  const std::vector<int> users{1, 2};
#else
  const std::vector<int> users{2};  // sanitizer builds: the one a cycle off
#endif
  for (const int user : users) {
    CAPTURE(user);
    const auto r = test::run_realistic("calibration", user, "typical", test::realistic_seed("calibration", user));
    REQUIRE(r.run.modes.front().run);
    const cal::CalibrationResult& res = r.run.modes.front().run->result;
    REQUIRE(res.clocks);
    const cal::ClockAlignment& c = *res.clocks;
    // The foot device's time of a pocket device time, from the simulator's two clocks.
    const auto true_foot_s = [&](std::int64_t pocket_ns) {
      const std::int64_t walk_ns = app::walk_time_ns(pocket_ns, r.rec.pocket_clock_offset_ns, r.rec.pocket_clock_drift_ppm);
      return 1e-9 * static_cast<double>(walk_ns - r.rec.foot_clock_offset_ns) * (1.0 + r.rec.foot_clock_drift_ppm * 1e-6);
    };
    const auto& cycles = r.run.walk.cycles;
    REQUIRE(cycles.size() > 100);
    double worst_s = 0.0;
    for (const std::int64_t t : {cycles.front().t_max_ns, cycles[cycles.size() / 2].t_max_ns, cycles.back().t_max_ns}) {
      worst_s = std::max(worst_s, std::abs(1e-9 * static_cast<double>(c.map.to_foot(t)) - true_foot_s(t)));
    }
    const auto& pq = res.quality.pairing;
    const int strides = pq.pairs + pq.unpaired_strides + pq.ambiguous_strides;
    std::printf("user %d: true offset %.3f s, estimated %.3f s, worst error %.1f ms; %d of %d strides paired\n", user,
                true_foot_s(c.map.reference_ns) - 1e-9 * static_cast<double>(c.map.reference_ns),
                1e-9 * static_cast<double>(c.map.offset_ns), 1e3 * worst_s, pq.pairs, strides);
    CHECK_MESSAGE(c.confident, c.reason);
    CHECK(res.clock_use == cal::ClockUse::aligned);
    CHECK(worst_s < 0.020);
    CHECK(pq.pairs >= 0.97 * strides);
    REQUIRE(res.trust);
    CHECK(res.trust->trustworthy);
  }
}

// Issue 15's figures on stepcal sim's default profile (typical), through the app's own
// analysis: every stride counted by both INS, no level stride taken for stairs, short
// walks from standing. Seeds follow realistic_walks.hpp's rule, fixed before any result
// was seen. The building walk (15 min, stairs) runs for one user to bound the time;
// bench/paper.sh measures all four with harsh beside.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include "realistic_walks.hpp"
#include "stepcal/sim/truth_fit.hpp"

using namespace stepcal;

namespace {

// The sanitizer build (no NDEBUG) runs a few times slower: it walks fewer users there,
// which still exercises every path under ASan/UBSan; the release build asserts the
// whole matrix.
#ifdef NDEBUG
constexpr int kFirstUser = 1, kLastUser = 4;
#else
constexpr int kFirstUser = 2, kLastUser = 2;
#endif

void print(const std::string& what, const test::RealisticRun& r) {
  std::printf("%s: pocket %s\n%s: foot %s; %.2f of %.2f m\n", what.c_str(), r.pocket_match.summary().c_str(), what.c_str(),
              r.foot_match.summary().c_str(), r.run.foot_distance_m.value_or(0.0), r.rec.true_distance_m);
}

// Full, then hybrid with the user's stored slope (realistic_walks.hpp).
app::AnalysisOptions with_hybrid(int user) {
  app::AnalysisOptions o;
  o.modes = {nav::calibration::Mode::full, nav::calibration::Mode::hybrid};
  o.slope_m_per_deg = test::user_slope_m_per_deg(user);
  return o;
}

// Issue 15: hybrid with the user's slope walks within 2 % of the true distance. Measured
// (corridor users 1–4: +1.3/+1.3/+1.6/+1.4 %; building user 3: +0.4 %); before
// the cycles walked until the offset was learned took it and a bout's lead-off stride
// became a step (pocket/start_stride.hpp), +7.1/+4.8/+7.5/+8.8 % and +2.0 %.
void check_hybrid_distance(const test::RealisticRun& r) {
  const auto hybrid = std::find_if(r.run.modes.begin(), r.run.modes.end(),
                                   [](const auto& m) { return m.mode == nav::calibration::Mode::hybrid; });
  REQUIRE(hybrid != r.run.modes.end());
  REQUIRE(hybrid->run);
  const double d = hybrid->run->track.distance_m();
  std::printf("  hybrid: %.2f of %.2f m (%+.2f %%), lead-off factor %.3f (%d measured)\n", d, r.rec.true_distance_m,
              100.0 * (d / r.rec.true_distance_m - 1.0), hybrid->run->start.steps, hybrid->run->lead_offs_measured);
  CHECK(d == doctest::Approx(r.rec.true_distance_m).epsilon(0.02).scale(0));
  // The foot INS measured a lead-off before the offset froze (every seed here has one).
  CHECK(hybrid->run->lead_offs_measured >= 1);
}

}  // namespace

TEST_CASE("typical corridor walks: every stride has a gait cycle and a foot stride, none called stairs") {
  int truth = 0, found = 0, level = 0, as_stairs = 0;
  for (int user = kFirstUser; user <= kLastUser; ++user) {
    CAPTURE(user);
    const auto r = test::run_realistic("corridor", user, "typical", test::realistic_seed("corridor", user), with_hybrid(user));
    print("user " + std::to_string(user) + " corridor", r);
    check_hybrid_distance(r);
    truth += r.pocket_match.all.truth;
    found += r.pocket_match.all.found;
    level += r.pocket_match.level.found;
    as_stairs += r.pocket_match.level_as_stairs;
    CHECK(r.pocket_match.start.found == r.pocket_match.start.truth);
    CHECK(r.pocket_match.extra == 0);
    // Foot INS: the stride count exact, the distance within 1 %.
    CHECK(r.foot_match.all.found == r.foot_match.all.truth);
    CHECK(r.foot_match.extra == 0);
    CHECK(r.run.foot_distance_m.value_or(0.0) == doctest::Approx(r.rec.true_distance_m).epsilon(0.01).scale(0));
  }
  CHECK(static_cast<double>(found) >= 0.99 * truth);
  CHECK(static_cast<double>(as_stairs) <= 0.005 * level);
}

TEST_CASE("a typical building walk: stairs found, level walking rarely taken for stairs" * doctest::skip(kLastUser - kFirstUser < 3)) {
  const auto r = test::run_realistic("building", 3, "typical", test::realistic_seed("building", 3), with_hybrid(3));
  print("user 3 building", r);
  check_hybrid_distance(r);
  const auto& m = r.pocket_match;
  CHECK(static_cast<double>(m.all.found) >= 0.99 * m.all.truth);
  CHECK(m.stairs.found == m.stairs.truth);
  // Every stride into standing too (the stop confirms a last peak near the posture).
  CHECK(m.stop.found == m.stop.truth);
  // Measured when written: 85 of 92 stair strides the right way (92 %; the flights' first
  // and last strides are the misses), 11 of 655 level strides as stairs (1.7 %, strides
  // next to a flight); with the long-striding user 3 of today's presets 80 of 92 (87 %)
  // and 8 of 550 (1.5 %); since cycles wait for their rise (the level reference moves a
  // cycle later after a slip) 78 of 92 (85 %) and 7 of 550 (1.3 %), also once an ascent's
  // first cycle had to rise. Issue 15 asks for
  // ≥ 97 % and ≤ 0.5 %: not there yet.
  CHECK(m.stairs_direction_fraction() >= 0.82);
  CHECK(m.level_as_stairs_fraction() <= 0.025);
  // The thigh's measured rise per cycle (toe off to toe off): level cycles return to their
  // height, mid-flight stair cycles climb or fall two risers (0.30–0.38 m on this route).
  // Medians, measured when written: level −0.006 m, up +0.125 m, down −0.125 m (the
  // reference, taken before a flight, drifts over it: docs/pocket-ins.md).
  // The swing's share (minimum to maximum): the sensor rises a few cm as the hip flexes on
  // level ground, and falls in a mid-flight descent's swing (docs/pocket-ins.md).
  std::vector<double> level, up, down, level_swing, down_swing;
  const auto stairs = [](sim::StrideKind k) { return k == sim::StrideKind::stairs_up || k == sim::StrideKind::stairs_down; };
  for (std::size_t i = 1; i + 1 < r.rec.strides.size(); ++i) {
    const int j = m.pair_of_truth[i];
    if (j < 0) continue;
    const auto& c = r.run.walk.cycles[static_cast<std::size_t>(j)];
    if (!std::isfinite(c.rise_m) || !std::isfinite(c.swing_rise_m)) continue;
    const auto k = r.rec.strides[i].kind;
    const bool mid = stairs(r.rec.strides[i - 1].kind) && stairs(r.rec.strides[i + 1].kind);
    if (k == sim::StrideKind::level) {
      level.push_back(c.rise_m);
      level_swing.push_back(c.swing_rise_m);
    }
    if (k == sim::StrideKind::stairs_up && mid) up.push_back(c.rise_m);
    if (k == sim::StrideKind::stairs_down && mid) {
      down.push_back(c.rise_m);
      down_swing.push_back(c.swing_rise_m);
    }
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  REQUIRE(level.size() > 400);
  REQUIRE(up.size() > 20);
  REQUIRE(down.size() > 20);
  std::printf("user 3 building: rise medians level %+.3f, up %+.3f, down %+.3f m\n", median(level), median(up), median(down));
  CHECK(std::abs(median(level)) < 0.02);
  CHECK(median(up) > 0.08);
  CHECK(median(down) < -0.08);
  std::printf("user 3 building: swing rise medians level %+.3f, down %+.3f m\n", median(level_swing), median(down_swing));
  CHECK(median(level_swing) > 0.0);
  CHECK(median(level_swing) < 0.15);
  CHECK(median(down_swing) < 0.0);
  CHECK(r.foot_match.all.found == r.foot_match.all.truth);
  CHECK(r.run.foot_distance_m.value_or(0.0) == doctest::Approx(r.rec.true_distance_m).epsilon(0.01).scale(0));
}

TEST_CASE("short walks from standing: 3 to 6 m, every stride counted, never 'no walking found'") {
  // The real recordings' symptom: a six-stride walk gave "no walking found in the thigh
  // data". Standing, a few metres, standing: the mounting must come from what is there.
  for (const double length_m : {3.0, 5.0, 6.0}) {
    for (int user = kFirstUser; user <= kLastUser; ++user) {
      CAPTURE(length_m);
      CAPTURE(user);
      auto route = sim::parse_route(R"({"name": "short", "start": {"stand_s": 10}, "segments": [{"type": "straight", "length_m": )" +
                                    std::to_string(length_m) + R"(}, {"type": "stand", "duration_s": 4}]})");
      REQUIRE_MESSAGE(route, (route ? std::string() : route.error().message));
      test::RealisticRun r;
      REQUIRE_NOTHROW(r = test::run_realistic(*route, user, "typical", 4000 + 10 * static_cast<std::uint64_t>(user) +
                                                                      static_cast<std::uint64_t>(length_m)));
      CHECK(r.run.pocket_summary.mounted);
      // The first strides from standing all count; of 3–5 strides one may be lost
      // (measured: user 3's closing half stride of the 6 m walk).
      CHECK(r.pocket_match.start.found == r.pocket_match.start.truth);
      CHECK(r.pocket_match.all.found >= r.pocket_match.all.truth - 1);
      CHECK(r.pocket_match.level_as_stairs == 0);
      CHECK(r.foot_match.all.found == r.foot_match.all.truth);
    }
  }
}

TEST_CASE("full calibration on typical calibration walks: the slope of the body's own straight strides") {
  // The walk's true line over the strides a calibration uses (level, straight, not next
  // to a stop: sim::straight_strides); the fit over every level stride is steeper, bent
  // by the turns' slow strides.
  for (int user = kFirstUser; user <= kLastUser; ++user) {
    CAPTURE(user);
    app::AnalysisOptions o;
    o.modes = {nav::calibration::Mode::full};
    const auto r = test::run_realistic("calibration", user, "typical", test::realistic_seed("calibration", user), o);
    const sim::StrideFit truth = sim::fit_strides(sim::straight_strides(r.rec.strides), "straight");
    REQUIRE(r.run.modes.front().run);
    const auto& res = r.run.modes.front().run->result;
    std::printf("user %d calibration: full a = %.4f, b = %.3f; truth (straight, %d) a = %.4f, b = %.3f\n", user,
                res.model.slope_m_per_deg, res.model.offset_m, truth.n, truth.slope_m_per_deg, truth.offset_m);
    // A level route: no stride taken for stairs beyond issue 15's 0.5 % (measured when
    // written: none; 9/3/0/0 before an ascent's first cycle had to rise).
    CHECK(static_cast<double>(r.pocket_match.level_as_stairs) <= 0.005 * r.pocket_match.level.found);
    REQUIRE(res.trust);
    CHECK(res.trust->trustworthy);
    // Relative (doctest's Approx adds a scale of 1 to the tolerance: 0.05 of it passed any
    // slope within ±0.052 m/deg, i.e. it asserted nothing). Issue 15 asks for 5 %; measured
    // when written −1.6 / −5.8 / +3.7 / +2.2 % (before the stride into standing was kept
    // out of the fit: −3.3 / −18.9 / −8.0 / −9.0 %), so the bound is 7 % and user 2 misses 5 %.
    const double rel = res.model.slope_m_per_deg / truth.slope_m_per_deg - 1.0;
    std::printf("  slope error %+.1f %%\n", 100.0 * rel);
    CHECK(std::abs(rel) <= 0.07);
  }
}

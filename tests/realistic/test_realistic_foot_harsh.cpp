// The foot INS on harsh building walks (5 % packet loss in bursts of 10 packets, the
// upper end of every other effect): what lost packets cost its distance. (Its heading is
// not asserted: the rotation lost in bursts during turns is not recovered on these walks;
// docs/foot-ins.md.) Seeds by the fixed rule of
// realistic_walks.hpp (3000 + 10·user + 3). docs/foot-ins.md, "Lost samples", has the
// figures before and after.
#include <cmath>
#include <cstdio>

#include <doctest/doctest.h>

#include "realistic_heading.hpp"  // e_psi is printed, for the record
#include "realistic_walks.hpp"

using namespace stepcal;

namespace {

#ifdef NDEBUG
constexpr int kFirstUser = 1, kLastUser = 4;
#else
constexpr int kFirstUser = 1, kLastUser = 1;  // sanitizer build: one user
#endif

}  // namespace

TEST_CASE("harsh building walks: foot distance within 2 % despite lost packets") {
  for (int user = kFirstUser; user <= kLastUser; ++user) {
    CAPTURE(user);
    const auto r = test::run_realistic("building", user, "harsh", test::realistic_seed("building", user));
    const double d = r.run.foot_distance_m.value_or(0.0);
    const double err = d / r.rec.true_distance_m - 1.0;
    const test::HeadingReport h = test::heading_report(r);
    std::printf("harsh user %d building foot: %s; %.2f of %.2f m (%+.2f %%); e_psi end %+.1f, walk max %.1f deg\n", user,
                r.foot_match.summary().c_str(), d, r.rec.true_distance_m, 100.0 * err, h.foot.end_deg, h.foot.max_abs_deg);
    // Before (lost packets across a standing foot made a stride invalid, a bridged
    // gap's velocity error was read as heading): +0.95, +1.41, +2.21, +1.89 %.
    CHECK(std::abs(err) < 0.02);
    CHECK(r.foot_match.all.found >= r.foot_match.all.truth - 4);  // before: 4, 3, 1, 1 missed
    CHECK(r.foot_match.extra <= 2);
  }
}

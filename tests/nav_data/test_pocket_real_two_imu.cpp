// The pocket INS on real thigh recordings (tests/data/real-two-imu: UNSW NeuRA subject
// S02, Xsens MTx at 100 Hz on both thighs and both feet, MT Manager text exports), read as
// `stepcal pocket` reads them, beside the foot INS on the same leg. A short walk: standing,
// about 3.2 m out, a 180° turn, back, standing; six or seven strides per leg. Every
// stride the foot INS finds must have its gait cycle, none of them on stairs, and the
// pocket distance with the universal model must be near the Vicon toe marker's.
#include <cmath>
#include <string>

#include <doctest/doctest.h>

#include "analysis/file_source.hpp"
#include "analysis/walk_analysis.hpp"
#include "stepcal/nav/calibration/modes.hpp"
#include "stepcal/nav/pocket/start_stride.hpp"
#include "test_paths.hpp"

using namespace stepcal;

namespace {

struct Leg {
  std::string thigh, foot;
  int strides;  // what the foot INS finds (the right leg's equals the toe marker's 6)
};

const std::string kDir = "real-two-imu/neura-sparse-s02-walk/S02-Trial-Walk-1-000_";

app::PocketRun analyse(const Leg& leg) {
  app::AnalysisOptions o;
  o.modes = {nav::calibration::Mode::universal};
  const app::ImuFileOptions fo;
  auto run = app::analyse_walk(app::file_source(test::data_path(kDir + leg.thigh + ".txt"), fo),
                               app::file_source(test::data_path(kDir + leg.foot + ".txt"), fo), o);
  REQUIRE_MESSAGE(run, (run ? std::string() : run.error().message));
  return std::move(*run);
}

}  // namespace

TEST_CASE("every foot stride of a short real walk has its gait cycle, none on stairs") {
  for (const Leg& leg : {Leg{"00B40C3C", "00B40C48", 6}, Leg{"00B40C45", "00B40C55", 7}}) {
    CAPTURE(leg.thigh);
    const app::PocketRun run = analyse(leg);
    REQUIRE(run.walk.strides.size() == static_cast<std::size_t>(leg.strides));
    CHECK(run.walk.cycles.size() == run.walk.strides.size());
    CHECK(run.pocket_summary.stair_cycles_up == 0);
    CHECK(run.pocket_summary.stair_cycles_down == 0);
    // Each foot stride (stance to stance) holds the flexion peak of exactly one cycle.
    for (const auto& s : run.walk.strides) {
      int inside = 0;
      for (const auto& c : run.walk.cycles) {
        if (c.t_max_ns > s.start_ns && c.t_max_ns <= s.end_ns) {
          ++inside;
          // Where in the stride the thigh peaks (the two-clock alignment assumes ≈ 0.79).
          MESSAGE("peak phase " << static_cast<double>(c.t_max_ns - s.start_ns) / static_cast<double>(s.end_ns - s.start_ns)
                                << " (" << 1e-9 * static_cast<double>(s.end_ns - c.t_max_ns) << " s before the stance)");
        }
      }
      CHECK(inside == 1);
    }
  }
}

TEST_CASE("the pocket distance of a real walk with the universal model is near the toe marker's") {
  const app::PocketRun run = analyse({"00B40C3C", "00B40C48", 6});
  REQUIRE(run.modes.size() == 1);
  REQUIRE(run.modes[0].run);
  const double d = run.modes[0].run->track.distance_m();
  MESSAGE("pocket (universal) " << d << " m, foot INS " << run.foot_distance_m.value_or(0) << " m, toe marker 7.49 m");
  // The universal line is nobody's own: ±10 % of the marker's 7.49 m (today +3.5 %).
  CHECK(d == doctest::Approx(7.49).epsilon(0.10).scale(0));
}

TEST_CASE("a real walk from standing: the leg that leads off swings from upright, the one that trails from behind") {
  // S02's left leg leads: its first stride is 0.77 m on the foot INS, about half the next
  // (1.51 m), with the thigh's minimum at upright; the right leg trails and swings a
  // whole first stride (1.50 m) from 17° behind. pocket/start_stride.hpp rests on this.
  const nav::pocket::StartStrideOptions start;
  const app::PocketRun left = analyse({"00B40C45", "00B40C55", 7});
  REQUIRE(left.walk.cycles.size() >= 2);
  REQUIRE(left.walk.strides.size() >= 2);
  CHECK(nav::pocket::is_lead_off(left.walk.cycles[0], start));
  CHECK(nav::pocket::lead_off_reference(left.walk.cycles, 0, start) == 1);
  const double ratio = left.walk.strides[0].length_m / left.walk.strides[1].length_m;
  MESSAGE("left lead-off stride " << left.walk.strides[0].length_m << " m over the next " << left.walk.strides[1].length_m << " m");
  CHECK(ratio == doctest::Approx(start.steps).epsilon(0.15).scale(0));
  const app::PocketRun right = analyse({"00B40C3C", "00B40C48", 6});
  REQUIRE_FALSE(right.walk.cycles.empty());
  CHECK(right.walk.cycles[0].first_of_bout);
  CHECK_FALSE(nav::pocket::is_lead_off(right.walk.cycles[0], start));
}

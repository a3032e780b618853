// The stairs of a walk from the foot INS's stair strides (nav/calibration/stair_geometry):
// medians of the mid-flight strides, boundary and level strides left out, too few or
// implausible ones teach nothing; run_mode climbs by them unless the user gave the building's.
#include <doctest/doctest.h>

#include <vector>

#include "stepcal/nav/calibration/mode_runner.hpp"
#include "stepcal/nav/calibration/stair_geometry.hpp"

namespace cal = stepcal::nav::calibration;
namespace pk = stepcal::nav::pocket;

namespace {

cal::FootStride stride(double length_m, double height_m, bool valid = true) {
  cal::FootStride s;
  s.length_m = length_m;
  s.height_change_m = height_m;
  s.valid = valid;
  return s;
}

// A flight of `n` mid-flight strides of two risers, with the one-riser strides onto and
// off it and level strides around.
std::vector<cal::FootStride> flight(int n, double riser_m, double tread_m, double sign) {
  std::vector<cal::FootStride> v{stride(1.4, 0.0), stride(0.9, sign * riser_m)};
  for (int i = 0; i < n; ++i) v.push_back(stride(2 * tread_m + 0.004 * (i % 3 - 1), sign * (2 * riser_m + 0.003 * (i % 2))));
  v.push_back(stride(0.8, sign * riser_m));
  v.push_back(stride(1.4, 0.0));
  return v;
}

}  // namespace

TEST_CASE("stair geometry: the medians of the mid-flight strides, up and down alike") {
  std::vector<cal::FootStride> s = flight(5, 0.155, 0.31, +1.0);
  const auto down = flight(5, 0.155, 0.31, -1.0);
  s.insert(s.end(), down.begin(), down.end());
  const auto g = cal::stairs_from_foot(s, pk::StairsOptions{});
  REQUIRE(g);
  CHECK(g->strides == 10);
  CHECK(g->stairs.riser_m == doctest::Approx(0.155).epsilon(0.01).scale(0));
  CHECK(g->stairs.tread_m == doctest::Approx(0.31).epsilon(0.01).scale(0));
  CHECK(g->stairs.steps_per_cycle == 2);
}

TEST_CASE("stair geometry: too few, broken or implausible strides teach nothing") {
  CHECK_FALSE(cal::stairs_from_foot(flight(3, 0.17, 0.29, 1.0), pk::StairsOptions{}));  // one short flight
  std::vector<cal::FootStride> broken = flight(6, 0.17, 0.29, 1.0);
  for (auto& s : broken) s.valid = false;
  CHECK_FALSE(cal::stairs_from_foot(broken, pk::StairsOptions{}));
  CHECK_FALSE(cal::stairs_from_foot(flight(6, 0.30, 0.29, 1.0), pk::StairsOptions{}));  // 0.30 m risers: a ladder?
  CHECK_FALSE(cal::stairs_from_foot(flight(6, 0.17, 0.60, 1.0), pk::StairsOptions{}));  // treads of 0.6 m
  std::vector<cal::FootStride> level(20, stride(1.4, 0.02));
  CHECK_FALSE(cal::stairs_from_foot(level, pk::StairsOptions{}));
}

TEST_CASE("run_mode: modes with the foot climb by its stairs, unless the building's were given") {
  cal::RecordedWalk walk;
  walk.strides = flight(6, 0.19, 0.25, 1.0);
  std::int64_t t = 1'000'000'000;
  for (auto& s : walk.strides) {
    s.start_ns = t;
    s.end_ns = t += 1'100'000'000;
  }
  // Two stair cycles up.
  for (int i = 0; i < 2; ++i) {
    pk::GaitCycle c;
    c.t_ns = c.t_max_ns = 3'000'000'000 + i * 1'100'000'000;
    c.t_min_ns = c.t_ns - 500'000'000;
    c.activity = pk::Activity::stairs_up;
    c.amplitude_deg = 55.0;
    walk.cycles.push_back(c);
  }
  cal::CalibratorOptions o;
  o.mode = cal::Mode::offset;
  const auto learned = cal::run_mode(walk, o);
  REQUIRE(learned);
  REQUIRE(learned->stairs_from_foot);
  CHECK(learned->track.points().back().p_n.z() == doctest::Approx(2 * 2 * 0.19).epsilon(0.02).scale(0));
  walk.stairs_from_foot = false;  // the user gave the building's stairs
  const auto given = cal::run_mode(walk, o);
  REQUIRE(given);
  CHECK_FALSE(given->stairs_from_foot);
  CHECK(given->track.points().back().p_n.z() == doctest::Approx(2 * 2 * walk.stairs.riser_m));
  o.mode = cal::Mode::universal;  // no foot in this mode: the walk's stairs
  walk.stairs_from_foot = true;
  const auto universal = cal::run_mode(walk, o);
  REQUIRE(universal);
  CHECK_FALSE(universal->stairs_from_foot);
}

// Route realism: defaults change nothing, each effect alone has its documented magnitude,
// ground-truth stops and their positions are kept, the walker accepts every result.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "stepcal/sim/route.hpp"
#include "stepcal/sim/route_realism.hpp"
#include "stepcal/sim/user_model.hpp"
#include "stepcal/sim/walker.hpp"
#include "test_paths.hpp"

using namespace stepcal::sim;

namespace {

constexpr double kPi = 3.141592653589793;

Route builtin(const std::string& name) {
  auto r = builtin_route(name);
  REQUIRE(r.has_value());
  return *r;
}

Route parsed(const std::string& json) {
  auto r = parse_route(json, "test route");
  REQUIRE_MESSAGE(r.has_value(), (r ? "" : r.error().message));
  return *r;
}

RealizedRoute realize(const Route& r, const RouteRealism& k, std::uint64_t seed) {
  auto out = apply_route_realism(r, k, seed);
  REQUIRE_MESSAGE(out.has_value(), (out ? "" : out.error().message));
  return *out;
}

bool same_segment(const Segment& a, const Segment& b) {
  return a.type == b.type && a.where == b.where && a.length_m == b.length_m && a.turn_deg == b.turn_deg &&
         a.radius_m == b.radius_m && a.strides == b.strides && a.up == b.up && a.steps == b.steps &&
         a.riser_m == b.riser_m && a.tread_m == b.tread_m && a.duration_s == b.duration_s && a.gt_id == b.gt_id &&
         a.speed_kmh == b.speed_kmh;
}

bool same_route(const Route& a, const Route& b) {
  if (a.name != b.name || a.start_position_m != b.start_position_m || a.start_yaw_deg != b.start_yaw_deg ||
      a.start_stand_s != b.start_stand_s || a.speed_kmh != b.speed_kmh || a.speed_blocks.size() != b.speed_blocks.size() ||
      a.segments.size() != b.segments.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.speed_blocks.size(); ++i) {
    if (a.speed_blocks[i].from_s != b.speed_blocks[i].from_s || a.speed_blocks[i].speed_kmh != b.speed_blocks[i].speed_kmh) {
      return false;
    }
  }
  for (std::size_t i = 0; i < a.segments.size(); ++i) {
    if (!same_segment(a.segments[i], b.segments[i])) return false;
  }
  return route_to_json(a) == route_to_json(b);
}

struct StopAt {
  std::string id;
  Eigen::Vector3d p;
};

// Where each stop is, from the route's geometry (radius turns only, as in the built-ins).
std::vector<StopAt> stop_positions(const Route& r) {
  std::vector<StopAt> out;
  Eigen::Vector3d p = r.start_position_m;
  double h = r.start_yaw_deg * kPi / 180.0;
  for (const auto& s : r.segments) {
    switch (s.type) {
      case SegmentType::straight:
        p += s.length_m * Eigen::Vector3d(std::cos(h), std::sin(h), 0.0);
        break;
      case SegmentType::turn: {
        REQUIRE(s.radius_m > 0.0);
        const double d = s.turn_deg * kPi / 180.0;
        const double k = (d > 0 ? 1.0 : -1.0) / s.radius_m;
        p += Eigen::Vector3d((std::sin(h + d) - std::sin(h)) / k, (std::cos(h) - std::cos(h + d)) / k, 0.0);
        h += d;
        break;
      }
      case SegmentType::stairs:
        p += s.steps * s.tread_m * Eigen::Vector3d(std::cos(h), std::sin(h), 0.0);
        p.z() += (s.up ? 1.0 : -1.0) * s.steps * s.riser_m;
        break;
      case SegmentType::stop:
        out.push_back({s.gt_id, p});
        break;
      case SegmentType::stand:
        break;
    }
  }
  return out;
}

void check_stops_kept(const Route& a, const Route& b) {
  const auto sa = stop_positions(a);
  const auto sb = stop_positions(b);
  REQUIRE(sa.size() == sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    CHECK(sa[i].id == sb[i].id);
    CHECK((sa[i].p - sb[i].p).norm() < 1e-9);
  }
}

int count(const Route& r, SegmentType t) {
  return static_cast<int>(std::count_if(r.segments.begin(), r.segments.end(), [&](const Segment& s) { return s.type == t; }));
}

bool any_speed(const Route& r) {
  return std::any_of(r.segments.begin(), r.segments.end(), [](const Segment& s) { return s.speed_kmh.has_value(); });
}

double mean(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m += x;
  return m / static_cast<double>(v.size());
}

double stddev(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// nav/pocket's stair defaults, read from its header: varied stairs must never equal them.
double nav_default(const std::string& field) {
  const std::string text = stepcal::test::read_text(stepcal::test::source_dir() +
                                                    "/nav/pocket/include/stepcal/nav/pocket/options.hpp");
  std::smatch m;
  REQUIRE(std::regex_search(text, m, std::regex("double " + field + " = ([0-9.]+);")));
  return std::stod(m[1].str());
}

// A route with one long flight between two straights.
Route long_flight(double floor_height_m) {
  return parsed(R"({"name": "long", "speed_kmh": 5, "segments": [
    {"type": "straight", "length_m": 10},
    {"type": "stop", "gt_id": "A"},
    {"type": "straight", "length_m": 10},
    {"type": "stairs", "direction": "up", "floor_height_m": )" + std::to_string(floor_height_m) + R"(},
    {"type": "straight", "length_m": 10},
    {"type": "stop", "gt_id": "B"},
    {"type": "turn", "turn_deg": 180, "radius_m": 0.6},
    {"type": "straight", "length_m": 10},
    {"type": "stairs", "direction": "down", "floor_height_m": )" + std::to_string(floor_height_m) + R"(},
    {"type": "straight", "length_m": 10},
    {"type": "stop", "gt_id": "A"}
  ]})");
}

}  // namespace

TEST_CASE("route_to_json reads back as the same route") {
  for (const auto& name : builtin_route_names()) {
    const Route r = builtin(name);
    Route back = parsed(route_to_json(r));
    REQUIRE(back.segments.size() == r.segments.size());
    for (std::size_t i = 0; i < r.segments.size(); ++i) back.segments[i].where = r.segments[i].where;
    CHECK_MESSAGE(same_route(r, back), name);
  }
}

TEST_CASE("with the default knobs the route is unchanged, byte for byte") {
  const RouteRealism off;
  CHECK_FALSE(off.any_enabled());
  for (const auto& name : builtin_route_names()) {
    const Route r = builtin(name);
    for (std::uint64_t seed : {1u, 2u, 99u}) {
      const RealizedRoute out = realize(r, off, seed);
      CHECK_MESSAGE(same_route(r, out.route), name);
      CHECK(route_to_json(r) == route_to_json(out.route));
      CHECK(out.log.flights.empty());
      CHECK(out.log.pauses.empty());
      CHECK(out.log.speeds.empty());
      CHECK(out.log.lengths.empty());
    }
  }
}

TEST_CASE("the nav defaults the stairs avoid are still nav's") {
  CHECK(nav_default("riser_m") == 0.17);
  CHECK(nav_default("tread_m") == 0.29);
}

TEST_CASE("stairs alone: risers 0.15-0.19 m, 2R+T in DIN's band, spread, odd counts, floors kept") {
  const Route b = builtin("building");
  const double nav_riser = nav_default("riser_m");
  const double nav_tread = nav_default("tread_m");
  RouteRealism k;
  k.stairs.enabled = true;
  std::vector<double> risers, buildings;
  int odd = 0, flights = 0;
  double max_within = 0.0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const RealizedRoute out = realize(b, k, seed);
    // Only the stairs change (and straights next to them, to keep the positions).
    CHECK(out.route.segments.size() == b.segments.size());
    CHECK(count(out.route, SegmentType::stand) == count(b, SegmentType::stand));
    CHECK_FALSE(any_speed(out.route));
    CHECK(out.log.pauses.empty());
    check_stops_kept(b, out.route);
    std::vector<double> within;
    for (const auto& s : out.route.segments) {
      if (s.type != SegmentType::stairs) continue;
      ++flights;
      odd += s.steps % 2;
      risers.push_back(s.riser_m);
      within.push_back(s.riser_m);
      CHECK(s.riser_m >= 0.15 - 1e-12);
      CHECK(s.riser_m <= 0.19 + 1e-12);
      CHECK(2.0 * s.riser_m + s.tread_m >= 0.59);
      CHECK(2.0 * s.riser_m + s.tread_m <= 0.65);
      CHECK(s.tread_m >= 0.25);
      CHECK(std::abs(s.riser_m - nav_riser) >= 0.001);
      CHECK(std::abs(s.tread_m - nav_tread) >= 0.001);
    }
    REQUIRE(out.log.flights.size() == 16);
    CHECK(out.log.building_riser_m >= 0.15);
    CHECK(out.log.building_riser_m <= 0.19);
    buildings.push_back(out.log.building_riser_m);
    // Small per-flight variation inside one building.
    max_within = std::max(max_within, stddev(within));
    CHECK(stddev(within) <= 0.006);
  }
  CHECK(stddev(risers) >= 0.005);
  CHECK(stddev(buildings) >= 0.008);  // uniform on 0.15-0.19: 11.5 mm
  CHECK(max_within > 0.0005);
  CHECK(odd > flights / 5);
  CHECK(odd < flights);
}

TEST_CASE("landings alone: long flights split into nearly equal flights, positions kept") {
  RouteRealism k;
  k.landings.enabled = true;
  SUBCASE("20 risers, at most 16 → 10 + 10; 30 risers at most 12 → 10 + 10 + 10") {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      const Route r = long_flight(3.5);  // 20 risers of 0.175 m
      const RealizedRoute out = realize(r, k, seed);
      CHECK(count(out.route, SegmentType::stairs) == 4);
      CHECK(out.log.landings_inserted == 2);
      check_stops_kept(r, out.route);
      for (std::size_t i = 0; i + 2 < out.route.segments.size(); ++i) {
        const auto& a = out.route.segments[i];
        const auto& l = out.route.segments[i + 1];
        const auto& c = out.route.segments[i + 2];
        if (a.type == SegmentType::stairs && c.type == SegmentType::stairs) {
          CHECK(l.type == SegmentType::straight);
          CHECK(l.length_m >= 1.2);
          CHECK(l.length_m <= 1.5);
          CHECK(a.steps == 10);
          CHECK(c.steps == 10);
        }
      }
      RouteRealism h = k;
      h.landings.max_risers_per_flight = 12;
      const Route r30 = long_flight(5.25);
      const RealizedRoute o30 = realize(r30, h, seed);
      CHECK(count(o30.route, SegmentType::stairs) == 6);
      for (const auto& s : o30.route.segments) {
        if (s.type == SegmentType::stairs) CHECK(s.steps == 10);
      }
      check_stops_kept(r30, o30.route);
    }
  }
  SUBCASE("19 risers → 10 + 9 (which first is random)") {
    int first_ten = 0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const Route r = long_flight(19 * 0.175);
      RouteRealism h = k;
      h.landings.max_risers_per_flight = 12;
      const RealizedRoute out = realize(r, h, seed);
      std::vector<int> steps;
      for (const auto& s : out.route.segments) {
        if (s.type == SegmentType::stairs) steps.push_back(s.steps);
      }
      REQUIRE(steps.size() == 4);
      CHECK(steps[0] + steps[1] == 19);
      CHECK(std::abs(steps[0] - steps[1]) == 1);
      first_ten += steps[0] == 10 ? 1 : 0;
      check_stops_kept(r, out.route);
    }
    CHECK(first_ten > 2);
    CHECK(first_ten < 18);
  }
  SUBCASE("the building's flights of 10 need no landing") {
    const Route b = builtin("building");
    const RealizedRoute out = realize(b, k, 3);
    CHECK(same_route(b, out.route));
  }
}

TEST_CASE("landing pauses alone: on landings between two flights, at the documented rate") {
  const Route b = builtin("building");
  RouteRealism k;
  k.landing_pauses.enabled = true;
  k.landing_pauses.probability = 1.0;
  const RealizedRoute all = realize(b, k, 1);
  CHECK(all.log.pauses.size() == 8);  // one landing per storey
  for (const auto& p : all.log.pauses) {
    CHECK(p.kind == PauseKind::landing);
    CHECK(p.duration_s >= 1.0);
    CHECK(p.duration_s <= 3.0);
    const auto& s = all.route.segments[static_cast<std::size_t>(p.segment)];
    CHECK(s.type == SegmentType::stand);
    CHECK(s.duration_s == p.duration_s);
  }
  check_stops_kept(b, all.route);
  k.landing_pauses = LandingPauseRealism{};
  k.landing_pauses.enabled = true;  // probability 0.1
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const RealizedRoute out = realize(b, k, seed);
    n += static_cast<int>(out.log.pauses.size());
    CHECK(count(out.route, SegmentType::stand) == count(b, SegmentType::stand) + static_cast<int>(out.log.pauses.size()));
    CHECK_FALSE(any_speed(out.route));
  }
  // 400 landings × 0.1: 40 ± 6.
  CHECK(n >= 22);
  CHECK(n <= 58);
}

TEST_CASE("pauses alone: rate per 100 m of straight, durations, away from ground-truth points") {
  RouteRealism k;
  k.pauses.enabled = true;
  k.pauses.per_100m = 3.0;
  for (const std::string name : {"corridor", "building"}) {
    const Route r = builtin(name);
    int n = 0;
    double eligible = 0.0;  // metres where a pause may start
    for (std::size_t i = 0; i < r.segments.size(); ++i) {
      const auto& s = r.segments[i];
      if (s.type != SegmentType::straight) continue;
      double a = 2.0;
      double b = s.length_m - 2.0;
      if (i > 0 && r.segments[i - 1].type == SegmentType::stop) a = 5.0;
      if (i + 1 < r.segments.size() && r.segments[i + 1].type == SegmentType::stop) b = s.length_m - 5.0;
      eligible += std::max(0.0, b - a);
    }
    std::vector<double> dur;
    const int seeds = 30;
    for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
      const RealizedRoute out = realize(r, k, seed);
      check_stops_kept(r, out.route);
      CHECK_FALSE(any_speed(out.route));
      for (const auto& p : out.log.pauses) {
        CHECK(p.kind == PauseKind::pause);
        dur.push_back(p.duration_s);
        CHECK(p.at_m >= 2.0);
        // Never within 5 m of a stop: the segments around the pause are walking, not a stop.
        const auto& segs = out.route.segments;
        const auto i = static_cast<std::size_t>(p.segment);
        REQUIRE(i > 0);
        REQUIRE(i + 1 < segs.size());
        CHECK(segs[i - 1].type == SegmentType::straight);
        CHECK(segs[i + 1].type == SegmentType::straight);
        if (i >= 2 && segs[i - 2].type == SegmentType::stop) CHECK(segs[i - 1].length_m >= 5.0);
        if (i + 2 < segs.size() && segs[i + 2].type == SegmentType::stop) CHECK(segs[i + 1].length_m >= 5.0);
      }
      n += static_cast<int>(out.log.pauses.size());
    }
    // Poisson with 3 per 100 m, thinned a little by the 2 m spacing.
    const double expected = seeds * eligible * 3.0 / 100.0;
    CHECK_MESSAGE(n >= 0.8 * expected, name << ": " << n << " vs " << expected);
    CHECK_MESSAGE(n <= 1.1 * expected, name << ": " << n << " vs " << expected);
    CHECK(*std::min_element(dur.begin(), dur.end()) >= 1.0);
    CHECK(*std::max_element(dur.begin(), dur.end()) <= 5.0);
    CHECK(mean(dur) == doctest::Approx(3.0).epsilon(0.1).scale(0));
  }
}

TEST_CASE("doors alone: slower before each door, a share stopped to open") {
  const Route r = builtin("building");  // 4.5 km/h
  RouteRealism k;
  k.doors.enabled = true;
  k.doors.per_100m = 4.0;
  int zones = 0, opened = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const RealizedRoute out = realize(r, k, seed);
    check_stops_kept(r, out.route);
    for (const auto& s : out.log.speeds) {
      CHECK(s.cause == SpeedCause::door);
      CHECK(s.base_kmh == 4.5);
      CHECK(s.speed_kmh == doctest::Approx(4.5 * 0.9));
      CHECK(s.length_m <= 1.5 + 1e-9);
      ++zones;
    }
    for (const auto& p : out.log.pauses) {
      CHECK(p.kind == PauseKind::door);
      CHECK(p.duration_s >= 2.0);
      CHECK(p.duration_s <= 4.4);
      ++opened;
      // The zone right before the opened door is slow.
      const auto& before = out.route.segments[static_cast<std::size_t>(p.segment - 1)];
      CHECK(before.speed_kmh.has_value());
    }
  }
  CHECK(zones > 100);  // one slow zone per door
  const double share = static_cast<double>(opened) / zones;
  CHECK(share == doctest::Approx(0.3).epsilon(0.35).scale(0));
}

TEST_CASE("turn slowing alone: the approach and the turn at the factor") {
  const Route r = builtin("corridor");  // 5 km/h
  RouteRealism k;
  k.turn_slowing.enabled = true;
  const RealizedRoute out = realize(r, k, 1);
  check_stops_kept(r, out.route);
  const auto& segs = out.route.segments;
  int turns = 0;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (segs[i].type != SegmentType::turn) continue;
    ++turns;
    REQUIRE(segs[i].speed_kmh.has_value());
    CHECK(*segs[i].speed_kmh == doctest::Approx(4.5));
  }
  CHECK(turns == count(r, SegmentType::turn));
  // In corridor every turn follows a stop: no approach straight, the turn alone is slower.
  const Route b = builtin("building");
  const RealizedRoute ob = realize(b, k, 1);
  check_stops_kept(b, ob.route);
  int approaches = 0;
  for (std::size_t i = 1; i < ob.route.segments.size(); ++i) {
    const auto& s = ob.route.segments[i];
    const auto& p = ob.route.segments[i - 1];
    if (s.type != SegmentType::turn || p.type != SegmentType::straight) continue;
    REQUIRE(p.speed_kmh.has_value());
    CHECK(*p.speed_kmh == doctest::Approx(4.5 * 0.9));
    if (p.length_m == doctest::Approx(2.0)) ++approaches;
  }
  CHECK(approaches == 8);  // per loop, the turn after the 4 m straight (the others follow stops)
  CHECK(count(ob.route, SegmentType::stand) == count(b, SegmentType::stand));
}

TEST_CASE("speed variation alone: one speed per straight, spread cv, within the walker's range") {
  const Route b = builtin("building");
  RouteRealism k;
  k.speed_variation.enabled = true;
  std::vector<double> f;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const RealizedRoute out = realize(b, k, seed);
    CHECK(out.route.segments.size() == b.segments.size());
    for (std::size_t i = 0; i < b.segments.size(); ++i) {
      const auto& s = out.route.segments[i];
      if (s.type == SegmentType::straight) {
        REQUIRE(s.speed_kmh.has_value());
        const double x = *s.speed_kmh / 4.5;
        CHECK(std::abs(x - 1.0) <= 2.5 * 0.03 + 1e-12);
        CHECK(*s.speed_kmh >= 1.5);
        CHECK(*s.speed_kmh <= 8.0);
        f.push_back(x);
      } else {
        CHECK_FALSE(s.speed_kmh.has_value());
      }
    }
  }
  CHECK(stddev(f) == doctest::Approx(0.03).epsilon(0.15).scale(0));
  CHECK(mean(f) == doctest::Approx(1.0).epsilon(0.01).scale(0));
  // A timed schedule is left to itself.
  const Route cal = builtin("calibration");
  const RealizedRoute oc = realize(cal, k, 1);
  CHECK_FALSE(any_speed(oc.route));
  CHECK_FALSE(oc.log.notes.empty());
}

TEST_CASE("typical and harsh: same seed same route, another seed another, stops and positions kept") {
  for (const auto& name : builtin_route_names()) {
    const Route r = builtin(name);
    for (const RouteRealism& k : {RouteRealism::typical(), RouteRealism::harsh()}) {
      const RealizedRoute a = realize(r, k, 5);
      const RealizedRoute a2 = realize(r, k, 5);
      const RealizedRoute c = realize(r, k, 6);
      CHECK(same_route(a.route, a2.route));
      CHECK(route_realism_log_to_json(a.log) == route_realism_log_to_json(a2.log));
      CHECK_FALSE(route_to_json(a.route) == route_to_json(c.route));
      check_stops_kept(r, a.route);
      auto back = parse_route(route_to_json(a.route), "realized");
      CHECK(back.has_value());
      const auto log = nlohmann::json::parse(route_realism_log_to_json(a.log));
      CHECK(log.at("seed") == 5);
      CHECK(log.at("pauses").size() == a.log.pauses.size());
      CHECK(log.at("flights").size() == a.log.flights.size());
    }
  }
}

TEST_CASE("many seeds: every result valid, the log points at the segments it describes") {
  for (const auto& name : builtin_route_names()) {
    const Route r = builtin(name);
    for (const RouteRealism& k : {RouteRealism::typical(), RouteRealism::harsh()}) {
      for (std::uint64_t seed = 1; seed <= 60; ++seed) {
        const RealizedRoute out = realize(r, k, seed);
        const auto& segs = out.route.segments;
        auto at = [&](int i) -> const Segment& {
          REQUIRE(i >= 0);
          REQUIRE(static_cast<std::size_t>(i) < segs.size());
          return segs[static_cast<std::size_t>(i)];
        };
        for (const auto& f : out.log.flights) {
          CHECK(f.riser_m >= 0.15 - 1e-12);
          CHECK(f.riser_m <= 0.19 + 1e-12);
          CHECK(2.0 * f.riser_m + f.tread_m >= 0.59);
          CHECK(2.0 * f.riser_m + f.tread_m <= 0.65);
          CHECK(std::abs(f.riser_m - nav_default("riser_m")) >= 0.001);
          CHECK(std::abs(f.tread_m - nav_default("tread_m")) >= 0.001);
          CHECK(at(f.segment).type == SegmentType::stairs);
          CHECK(at(f.segment).steps == f.steps);
          CHECK(at(f.segment).riser_m == f.riser_m);
        }
        for (const auto& p : out.log.pauses) {
          CHECK(at(p.segment).type == SegmentType::stand);
          CHECK(at(p.segment).duration_s == p.duration_s);
        }
        for (const auto& s : out.log.speeds) CHECK(at(s.segment).speed_kmh == s.speed_kmh);
        for (const auto& l : out.log.lengths) CHECK(at(l.segment).type == SegmentType::straight);
        for (const auto& s : segs) {
          if (s.type == SegmentType::straight) CHECK(s.length_m >= 0.1);
        }
        CHECK(parse_route(route_to_json(out.route), "realized").has_value());
        check_stops_kept(r, out.route);
      }
    }
  }
}

TEST_CASE("the walker accepts every transformed built-in route, ground-truth points unmoved") {
  for (const auto& name : builtin_route_names()) {
    const Route r = builtin(name);
    for (int u = 1; u <= 4; ++u) {
      auto user = user_preset(u);
      REQUIRE(user.has_value());
      const RouteRealism k = u % 2 == 1 ? RouteRealism::typical() : RouteRealism::harsh();
      auto real = apply_route_realism(r, k, static_cast<std::uint64_t>(u), user->preferred_speed_kmh);
      REQUIRE(real.has_value());
      WalkOptions opt;
      opt.seed = static_cast<std::uint64_t>(u);
      auto walk = make_walk(real->route, *user, opt);
      REQUIRE_MESSAGE(walk.has_value(), name << " user " << u << ": " << (walk ? "" : walk.error().message));
      if (u != 1) continue;
      auto plain = make_walk(r, *user, opt);
      REQUIRE(plain.has_value());
      const auto& g0 = plain->gt_points();
      const auto& g1 = walk->gt_points();
      REQUIRE(g0.size() == g1.size());
      for (std::size_t i = 0; i < g0.size(); ++i) {
        CHECK(g0[i].id == g1[i].id);
        CHECK((g0[i].position_m - g1[i].position_m).norm() < 1e-6);
      }
      CHECK(walk->duration_ns() > plain->duration_ns());  // pauses, slower doors and turns
    }
  }
}

TEST_CASE("knobs as JSON: strict, round trip, one-line errors naming the key") {
  for (const RouteRealism& k : {RouteRealism{}, RouteRealism::typical(), RouteRealism::harsh()}) {
    auto back = parse_route_realism(route_realism_to_json(k));
    REQUIRE_MESSAGE(back.has_value(), (back ? "" : back.error().message));
    CHECK(route_realism_to_json(*back) == route_realism_to_json(k));
    CHECK(validate(k).has_value());
  }
  auto some = parse_route_realism(R"({"doors": {"enabled": true, "per_100m": 1.5}})");
  REQUIRE(some.has_value());
  CHECK(some->doors.enabled);
  CHECK(some->doors.per_100m == 1.5);
  CHECK(some->doors.open_max_s == 4.4);  // untouched keys keep their defaults
  CHECK_FALSE(some->stairs.enabled);

  auto err = [](const std::string& text) {
    auto r = parse_route_realism(text, "knobs.json");
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().message.find('\n') == std::string::npos);
    CHECK(r.error().message.rfind("knobs.json: ", 0) == 0);
    return r.error();
  };
  CHECK(err(R"({"doors": {"per_100": 1}})").message.find("unknown key 'doors.per_100'") != std::string::npos);
  CHECK(err(R"({"door": {}})").message.find("unknown section 'door'") != std::string::npos);
  CHECK(err(R"({"doors": {"per_100m": "many"}})").message.find("'doors.per_100m' must be a number") != std::string::npos);
  CHECK(err(R"({"doors": {"enabled": 1}})").message.find("'doors.enabled' must be true or false") != std::string::npos);
  CHECK(err(R"({"landings": {"max_risers_per_flight": 12.5}})").message.find("must be an integer") != std::string::npos);
  const auto range = err(R"({"stairs": {"riser_max_m": 0.3}})");
  CHECK(range.code == WalkErrc::bad_options);
  CHECK(range.message.find("'stairs.riser_max_m' = 0.3 is out of range [0.12, 0.21]") != std::string::npos);
  CHECK(err(R"({"pauses": {"duration_min_s": 9, "duration_max_s": 2}})").message.find("'pauses.duration_min_s'") !=
        std::string::npos);
  CHECK(err("{\"doors\": ").code == WalkErrc::bad_json);
  CHECK(err("[]").code == WalkErrc::bad_options);

  RouteRealism bad;
  bad.speed_variation.cv = -0.1;
  auto v = validate(bad);
  REQUIRE_FALSE(v.has_value());
  CHECK(v.error().message.find("'speed_variation.cv'") != std::string::npos);
  auto t = apply_route_realism(builtin("corridor"), bad, 1);
  REQUIRE_FALSE(t.has_value());
  CHECK(t.error().code == WalkErrc::bad_options);
}

TEST_CASE("describe lists every knob with its unit") {
  const std::string d = describe(RouteRealism::typical());
  const auto j = nlohmann::json::parse(route_realism_to_json(RouteRealism::typical()));
  int n = 0;
  for (auto s = j.begin(); s != j.end(); ++s) {
    for (auto kk = s.value().begin(); kk != s.value().end(); ++kk) {
      CHECK_MESSAGE(d.find(s.key() + "." + kk.key() + " = ") != std::string::npos, s.key() << "." << kk.key());
      ++n;
    }
  }
  CHECK(n == static_cast<int>(std::count(d.begin(), d.end(), '\n')));
  CHECK(d.find("doors.per_100m = 2.5 1/100 m") != std::string::npos);
  CHECK(d.find("stairs.riser_min_m = 0.15 m") != std::string::npos);
  CHECK(d.find("doors.open_max_s = 4.4 s") != std::string::npos);
}

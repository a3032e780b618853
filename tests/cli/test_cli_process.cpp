// `stepcal process` on stored walks: every mode with the results stored, hybrid with the
// user's stored profile, trajectory files (CSV, GeoJSON, GPX) and their checks, --all over
// worker threads (the same results whatever --jobs), and what live recording leaves
// behind: an interrupted walk, a device clock that restarted, a walk still being
// recorded. Also the units behind them: the device clock and ENU → WGS-84.
#include <doctest/doctest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <regex>

#include "input/device_clock.hpp"
#include "input/xbus_samples.hpp"
#include "output/geodetic.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/results.hpp"
#include "stored_walks.hpp"

using namespace stepcal;
using nlohmann::json;
using test::json_of;
using test::run_stepcal;

namespace {

// One database for the file: user "ada" (the simulator's user 1: a = 0.0288 m/deg,
// b = +0.1 m) with two corridor walks; "bob" (user 2) with one and no profile yet.
struct Fixture {
  test::TempDir dir;
  std::string db = dir / "w.db";
  std::string walk_a = dir / "a", walk_b = dir / "b", walk_c = dir / "c";
  std::int64_t a = 0, b = 0, c = 0;
  double a_true_m = 0.0;
  Fixture() {
    REQUIRE(run_stepcal("users add ada", db).exit_code == 0);
    REQUIRE(run_stepcal("users add bob", db).exit_code == 0);
    test::simulate("corridor", 1, 21, walk_a);
    test::simulate("corridor", 1, 22, walk_b);
    test::simulate("corridor", 2, 23, walk_c);
    a = test::import_walk(db, "ada", walk_a);
    b = test::import_walk(db, "ada", walk_b);
    c = test::import_walk(db, "bob", walk_c);
    a_true_m = test::true_distance_m(walk_a);
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Ada's profile as a trustworthy full calibration would store it (her true model).
std::int64_t ada_profile() {
  static const std::int64_t id = [] {
    auto db = storage::Database::open(fixture().db);
    REQUIRE(db);
    auto u = storage::find_user(*db, "ada");
    REQUIRE(u);
    storage::Profile p;
    p.user_id = u->id;
    p.slope_m_per_deg = 0.0288;
    p.offset_m = 0.1;
    p.n_strides = 300;
    p.trustworthy = true;
    auto stored = storage::add_profile(*db, p);
    REQUIRE(stored);
    return stored->id;
  }();
  return id;
}

std::size_t stored_results(std::int64_t walk_id) {
  auto db = storage::Database::open(fixture().db);
  REQUIRE(db);
  auto r = storage::list_results(*db, walk_id);
  REQUIRE(r);
  return r->size();
}

}  // namespace

TEST_CASE("device clock: a restart continues one gap after the last sample, never a 119-hour jump") {
  app::DeviceClock clock;
  CHECK(clock.map(5'000'000'000) == 5'000'000'000);
  CHECK(clock.map(5'010'000'000) == 5'010'000'000);
  // The device rebooted: its clock starts again near zero.
  CHECK(clock.map(5'000'000) == 5'010'000'000 + 1'000'000'000);
  CHECK(clock.map(15'000'000) == 6'020'000'000);
  CHECK(clock.restarts() == 1);
  // A duplicate stamp is dropped, not passed on as a zero interval.
  CHECK_FALSE(clock.map(15'000'000).has_value());
  CHECK(clock.duplicates() == 1);
  // A raw 32-bit wrap read as a forward leap (2^32 ticks = 119.3 h) is a restart too.
  const std::int64_t leap = 4'294'967'296LL * 100'000;
  CHECK(clock.map(15'000'000 + leap) == 7'020'000'000);
  CHECK(clock.restarts() == 2);
  CHECK(clock.map(25'000'000 + leap) == 7'030'000'000);
}

TEST_CASE("Xbus samples: SampleTimeFine stepping back mid-log gives increasing time with one bridged gap") {
  const auto& f = fixture();
  const auto frames = test::read_frames(f.walk_a + "/pocket.mtb", storage::Role::pocket, 10000);
  std::vector<std::uint8_t> bytes = frames.header;
  for (const auto& fr : frames.frames) bytes.insert(bytes.end(), fr.begin(), fr.end());
  std::vector<std::int64_t> t;
  app::XbusSampleDecoder decoder(0.0, [&](const nav::ImuSample& s) {
    t.push_back(s.t_ns);
    return true;
  });
  // In pieces of odd sizes, as chunks come: frames split across feeds must still decode.
  for (std::size_t at = 0; at < bytes.size(); at += 777) {
    decoder.feed(std::span(bytes).subspan(at, std::min<std::size_t>(777, bytes.size() - at)));
  }
  decoder.finish();
  REQUIRE(t.size() == frames.frames.size());
  CHECK(decoder.stats().clock_restarts == 1);
  std::int64_t max_step = 0;
  std::size_t not_increasing = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] <= t[i - 1]) ++not_increasing;
    max_step = std::max(max_step, t[i] - t[i - 1]);
  }
  CHECK(not_increasing == 0);
  CHECK(max_step == 1'000'000'000);
  CHECK(t[10000] - t[9999] == 1'000'000'000);
}

TEST_CASE("ENU to WGS-84: known points on the ellipsoid, and back") {
  using app::Geodetic;
  // The origin of ECEF's x axis: (a, 0, 0).
  const Eigen::Vector3d e0 = app::geodetic_to_ecef({0.0, 0.0, 0.0});
  CHECK(e0.x() == doctest::Approx(6378137.0));
  CHECK(std::abs(e0.y()) < 1e-6);
  CHECK(std::abs(e0.z()) < 1e-6);
  // The north pole: z = b = a(1 − f).
  CHECK(app::geodetic_to_ecef({90.0, 0.0, 0.0}).z() == doctest::Approx(6356752.314245).epsilon(1e-12).scale(0));
  // 1 km east of (0°, 0°) is ECEF (a, 1000, 0): longitude atan(1000/a), height √(a²+1000²) − a.
  const Geodetic east = app::enu_to_geodetic({0.0, 0.0, 0.0}, {1000.0, 0.0, 0.0});
  CHECK(east.lon_deg == doctest::Approx(std::atan2(1000.0, 6378137.0) * 180.0 / M_PI).epsilon(1e-12).scale(0));
  CHECK(std::abs(east.lat_deg) < 1e-12);
  CHECK(east.h_m == doctest::Approx(std::hypot(6378137.0, 1000.0) - 6378137.0).epsilon(1e-6).scale(0));
  // 100 m up is 100 m of height, anywhere.
  const Geodetic up = app::enu_to_geodetic({52.2297, 21.0122, 110.0}, {0.0, 0.0, 100.0});
  CHECK(up.lat_deg == doctest::Approx(52.2297).epsilon(1e-12).scale(0));
  CHECK(up.lon_deg == doctest::Approx(21.0122).epsilon(1e-12).scale(0));
  CHECK(up.h_m == doctest::Approx(210.0).epsilon(1e-9).scale(0));
  // 1 km north at 45°: the meridian radius M = a(1 − e²)/(1 − e² sin²φ)^1.5 = 6 367 381.8 m
  // gives Δφ ≈ 1000/M rad.
  const Geodetic north = app::enu_to_geodetic({45.0, 10.0, 0.0}, {0.0, 1000.0, 0.0});
  CHECK((north.lat_deg - 45.0) * M_PI / 180.0 * 6367381.8 == doctest::Approx(1000.0).epsilon(1e-4).scale(0));
  CHECK(north.lon_deg == doctest::Approx(10.0).epsilon(1e-12).scale(0));
  // Round trips, poles and the date line included.
  for (const Geodetic g : {Geodetic{89.9999, 120.0, 30.0}, Geodetic{-33.9, 179.9999, -20.0}, Geodetic{0.0, -180.0, 5.0}}) {
    const Geodetic back = app::ecef_to_geodetic(app::geodetic_to_ecef(g));
    CHECK(back.lat_deg == doctest::Approx(g.lat_deg).epsilon(1e-12));
    CHECK(std::abs(std::remainder(back.lon_deg - g.lon_deg, 360.0)) < 1e-9);
    CHECK(back.h_m == doctest::Approx(g.h_m).epsilon(1e-6).scale(0));
  }
}

TEST_CASE("process --mode all without a profile: hybrid skipped with the fix, the other results stored") {
  const auto& f = fixture();
  const auto before = stored_results(f.c);
  const auto j = json_of(run_stepcal("process --walk " + std::to_string(f.c) + " --mode all --json", f.db));
  REQUIRE(j["modes"].size() == 5);
  CHECK(j["profile"].is_null());
  int ran = 0;
  for (const auto& m : j["modes"]) {
    CAPTURE(m["mode"].get<std::string>());
    if (m["mode"] == "hybrid" || m["mode"] == "manual") {
      CHECK(m.contains("skipped"));
      CHECK(m["result_id"].is_null());
    } else {
      CHECK(m["result_id"].is_number());
      ++ran;
    }
  }
  CHECK(j["modes"][4]["skipped"].get<std::string>().find("stepcal calibrate --walk") != std::string::npos);
  CHECK(stored_results(f.c) == before + static_cast<std::size_t>(ran));
  // The text report: the table of `stepcal pocket` and where the results went.
  const auto r = run_stepcal("process --walk " + std::to_string(f.c), f.db);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("s = a*dtheta + b") != std::string::npos);
  CHECK(r.out.find("results stored:") != std::string::npos);
  // hybrid alone is refused, with the fix, and stores nothing.
  const auto before_refusal = stored_results(f.c);
  const auto h = run_stepcal("process --walk " + std::to_string(f.c) + " --mode hybrid", f.db);
  CHECK(h.exit_code == 1);
  CHECK(test::one_line(h.err));
  CHECK(h.err.find("stepcal calibrate --walk") != std::string::npos);
  CHECK(stored_results(f.c) == before_refusal);
}

TEST_CASE("process --mode hybrid takes the slope and start offset of the user's profile; the result row says so") {
  const auto& f = fixture();
  const auto profile = ada_profile();
  const auto j = json_of(run_stepcal("process --walk " + std::to_string(f.a) + " --mode hybrid --json", f.db));
  CHECK(j["mode"] == "hybrid");
  CHECK(j["profile"]["id"] == profile);
  CHECK(j["parameters"]["profile_id"] == profile);
  CHECK(j["parameters"]["slope_source"] == "profile");
  CHECK(j["parameters"]["slope_m_per_deg"].get<double>() == doctest::Approx(0.0288));
  CHECK(j["parameters"]["initial_offset_m"].get<double>() == doctest::Approx(0.1));
  CHECK(j["slope_m_per_deg"].get<double>() == doctest::Approx(0.0288));
  // The offset converges to the user's (+0.1 m) within 3 cm; the distance within 3 %.
  CHECK(j["converged"].get<bool>());
  CHECK(std::abs(j["offset_m"].get<double>() - 0.1) <= 0.03);
  CHECK(j["distance_m"].get<double>() == doctest::Approx(f.a_true_m).epsilon(0.03).scale(0));
  // The stored row: mode, parameters, distance.
  auto db = storage::Database::open(f.db);
  REQUIRE(db);
  auto rows = storage::list_results(*db, f.a);
  REQUIRE(rows);
  REQUIRE(!rows->empty());
  const auto& row = rows->back();
  CHECK(row.id == j["result_id"]);
  CHECK(row.mode == "hybrid");
  CHECK(row.parameters["profile_id"] == profile);
  CHECK(row.parameters["slope_m_per_deg"].get<double>() == doctest::Approx(0.0288));
  REQUIRE(row.distance_m);
  CHECK(*row.distance_m == doctest::Approx(j["distance_m"].get<double>()).epsilon(1e-6).scale(0));
  CHECK(row.metrics["command"] == "process");
}

TEST_CASE("process --out: CSV, GeoJSON and GPX of the track; GeoJSON and GPX need a valid --origin") {
  const auto& f = fixture();
  ada_profile();
  const std::string walk = " --walk " + std::to_string(f.a) + " --mode hybrid";
  const std::string csv = f.dir / "t.csv", geo = f.dir / "t.geojson", gpx = f.dir / "t.gpx";
  REQUIRE(run_stepcal("process" + walk + " --out " + csv, f.db).exit_code == 0);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  CHECK(header == "t_s,x_m,y_m,z_m,heading_deg,distance_m");
  std::size_t rows = 0;
  std::string last;
  for (std::string line; std::getline(in, line); ++rows) last = line;
  REQUIRE(rows > 100);
  // The last row's cumulative distance is the track's (horizontal, level corridor).
  const double csv_distance = std::stod(last.substr(last.rfind(',') + 1));
  CHECK(csv_distance == doctest::Approx(f.a_true_m).epsilon(0.03).scale(0));

  const std::string origin = " --origin 52.2297,21.0122,110";
  REQUIRE(run_stepcal("process" + walk + " --out " + geo + origin, f.db).exit_code == 0);
  std::ifstream gin(geo);
  const auto g = json::parse(gin);
  CHECK(g["type"] == "FeatureCollection");
  const auto& coords = g["features"][0]["geometry"]["coordinates"];
  CHECK(g["features"][0]["geometry"]["type"] == "LineString");
  CHECK(coords.size() == rows);
  for (const auto& c : coords) {
    // A corridor walk stays within a few hundred metres: well inside 0.01° of the origin.
    CHECK(std::abs(c[0].get<double>() - 21.0122) < 0.01);
    CHECK(std::abs(c[1].get<double>() - 52.2297) < 0.01);
    CHECK(std::abs(c[2].get<double>() - 110.0) < 5.0);
  }

  REQUIRE(run_stepcal("process" + walk + " --out " + gpx + origin, f.db).exit_code == 0);
  std::ifstream xin(gpx);
  const std::string text{std::istreambuf_iterator<char>(xin), std::istreambuf_iterator<char>()};
  CHECK(text.find("<gpx version=\"1.1\"") != std::string::npos);
  const std::regex trkpt(R"re(<trkpt lat="([-0-9.]+)" lon="([-0-9.]+)"><ele>[-0-9.]+</ele><time>(\d{4}-\d\d-\d\dT[0-9:.]+Z)</time></trkpt>)re");
  std::size_t points = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), trkpt); it != std::sregex_iterator(); ++it, ++points) {
    CHECK(std::abs(std::stod((*it)[1]) - 52.2297) < 0.01);
    CHECK(std::abs(std::stod((*it)[2]) - 21.0122) < 0.01);
  }
  CHECK(points == rows);

  // Without --origin, with a bad one, or an unknown extension: usage errors, no file written.
  const std::string none = f.dir / "none.gpx";
  for (const std::string& args : {" --out " + none, " --out " + none + " --origin 91,0", " --out " + none +
                                                                                           " --origin 10,181,0",
                                  " --out " + none + " --origin ten,20", " --out " + (f.dir / "t.kml") + origin}) {
    CAPTURE(args);
    const auto r = run_stepcal("process" + walk + args, f.db);
    CHECK(r.exit_code == 2);
    CHECK(test::one_line(r.err));
  }
  CHECK_FALSE(std::filesystem::exists(none));

  // A file that cannot be written: one line, exit 1, and no result rows either.
  const auto before = stored_results(f.a);
  const auto r = run_stepcal("process" + walk + " --out " + (f.dir / "no/such/dir/t.csv"), f.db);
  CHECK(r.exit_code == 1);
  CHECK(test::one_line(r.err));
  CHECK(r.err.find("cannot write") != std::string::npos);
  CHECK(stored_results(f.a) == before);
}

TEST_CASE("process --all: every walk, the same results with --jobs 1 and --jobs 2, a summary") {
  const auto& f = fixture();
  ada_profile();
  auto strip_ids = [](std::vector<json> lines) {
    for (auto& l : lines) {
      if (!l.contains("modes")) continue;
      for (auto& m : l["modes"]) m.erase("result_id");
    }
    return lines;
  };
  const auto one = run_stepcal("process --all --json --jobs 1", f.db);
  REQUIRE_MESSAGE(one.exit_code == 0, one.err);
  const auto two = run_stepcal("process --all --json --jobs 2", f.db);
  REQUIRE_MESSAGE(two.exit_code == 0, two.err);
  std::vector<json> a, b;
  for (const auto* r : {&one, &two}) {
    std::istringstream in(r->out);
    for (std::string line; std::getline(in, line);) (r == &one ? a : b).push_back(json::parse(line));
  }
  REQUIRE(a.size() >= 4);  // three walks at least, then the summary
  CHECK(a.back()["summary"]["failed"] == 0);
  CHECK(a.back()["summary"]["processed"] == a.size() - 1);
  CHECK(b.back()["summary"]["jobs"] == 2);
  a.pop_back();
  b.pop_back();
  CHECK(strip_ids(a) == strip_ids(b));
  // In walk-id order, each with its hybrid from ada's profile (bob has none).
  CHECK(a[0]["walk_id"] == f.a);
  for (const auto& l : a) {
    if (l["user"] == "ada") CHECK(l["modes"][4].contains("distance_m"));
    if (l["user"] == "bob") CHECK(l["modes"][4].contains("skipped"));
  }
  // One user only, as text.
  const auto bob = run_stepcal("process --all --user bob", f.db);
  REQUIRE(bob.exit_code == 0);
  CHECK(bob.out.find("walk " + std::to_string(f.c) + " (bob") != std::string::npos);
  CHECK(bob.out.find("(ada") == std::string::npos);
  CHECK(bob.out.find("1 walk(s): 1 processed, 0 failed") != std::string::npos);
}

TEST_CASE("process --all: a walk that cannot be processed fails alone; exit 1 with its reason") {
  const auto& f = fixture();
  test::TempDir dir;
  const std::string db = dir / "fail.db";
  REQUIRE(run_stepcal("users add dee", db).exit_code == 0);
  const auto good = test::import_walk(db, "dee", f.walk_c);
  // The foot IMU only: no pocket INS without the thigh sensor.
  const auto r = run_stepcal("import --user dee --foot " + f.walk_c + "/foot.mtb", db);
  REQUIRE(r.exit_code == 0);
  const auto bad = std::stoll(r.out.substr(r.out.find("imported walk ") + 14));
  const auto all = run_stepcal("process --all --jobs 2", db);
  CHECK(all.exit_code == 1);
  CHECK(all.out.find("walk " + std::to_string(good) + " (dee, complete): universal") != std::string::npos);
  CHECK(all.out.find("walk " + std::to_string(bad) + " (dee): failed: walk " + std::to_string(bad) +
                     " has no pocket (thigh) IMU data") != std::string::npos);
  CHECK(all.out.find("2 walk(s): 1 processed, 1 failed") != std::string::npos);
  CHECK(test::one_line(all.err));
  CHECK(all.err.find("has no pocket (thigh) IMU data") != std::string::npos);
}

TEST_CASE("an interrupted walk and one whose device clocks restarted are processed; a live recording is refused") {
  const auto& f = fixture();
  ada_profile();
  // Cut short, as a recorder killed half-way leaves it.
  const auto foot = test::read_frames(f.walk_b + "/foot.mtb", storage::Role::foot);
  const auto pocket = test::read_frames(f.walk_b + "/pocket.mtb", storage::Role::pocket);
  const auto cut = test::store_walk(f.db, "ada", {foot, pocket}, 0.6, false);
  const auto full_walk = json_of(run_stepcal("process --walk " + std::to_string(f.b) + " --mode offset --json", f.db));
  const auto part = json_of(run_stepcal("process --walk " + std::to_string(cut) + " --mode offset --json", f.db));
  CHECK(part["walk"]["status"] == "interrupted");
  CHECK(part["foot_distance_m"].get<double>() < 0.7 * full_walk["foot_distance_m"].get<double>());
  CHECK(part["foot_distance_m"].get<double>() > 0.4 * full_walk["foot_distance_m"].get<double>());

  // Both devices rebooted after a reconnect at 60 % of the walk: without the bridge the
  // INS would refuse time going back; with it the walk loses only the motion across the gap.
  // At a chunk boundary, as a reconnect starts a new chunk (a stored chunk's device times
  // never run backwards).
  const auto at = foot.frames.size() * 6 / 10 / 100 * 100;
  const auto restarted = test::store_walk(f.db, "ada",
                                          {test::read_frames(f.walk_b + "/foot.mtb", storage::Role::foot, at),
                                           test::read_frames(f.walk_b + "/pocket.mtb", storage::Role::pocket, at)});
  const auto r = json_of(run_stepcal("process --walk " + std::to_string(restarted) + " --mode hybrid --json", f.db));
  CHECK(r["pocket"]["samples"] == pocket.frames.size());
  CHECK(r["foot_distance_m"].get<double>() == doctest::Approx(full_walk["foot_distance_m"].get<double>()).epsilon(0.03).scale(0));
  CHECK(r["distance_m"].get<double>() == doctest::Approx(full_walk["foot_distance_m"].get<double>()).epsilon(0.05).scale(0));
  const auto text = run_stepcal("process --walk " + std::to_string(restarted) + " --mode hybrid", f.db);
  CHECK(text.out.find("the device clock restarted 1 time(s)") != std::string::npos);

  // A walk being recorded right now (this test holds its recorder): refused, and skipped by --all.
  auto db = storage::Database::open(f.db);
  REQUIRE(db);
  storage::NewWalk w;
  w.user_id = storage::find_user(*db, "ada")->id;
  w.roles.push_back({storage::Role::pocket, std::nullopt, pocket.header, "", ""});
  auto rec = storage::WalkRecorder::start(*db, w);
  REQUIRE(rec);
  const auto live = run_stepcal("process --walk " + std::to_string(rec->walk_id()), f.db);
  CHECK(live.exit_code == 1);
  CHECK(test::one_line(live.err));
  CHECK(live.err.find("being recorded right now") != std::string::npos);
  const auto all = run_stepcal("process --all --user ada", f.db);
  CHECK(all.exit_code == 0);
  CHECK(all.out.find("walk " + std::to_string(rec->walk_id()) + " (ada): skipped: being recorded") != std::string::npos);
}

TEST_CASE("a walk left `recording` by a recorder that died (SIGKILL) is marked interrupted and processed") {
  const auto& f = fixture();
  const auto foot = test::read_frames(f.walk_b + "/foot.mtb", storage::Role::foot);
  const auto pocket = test::read_frames(f.walk_b + "/pocket.mtb", storage::Role::pocket);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // The recorder stores half the walk, then the process dies without any clean-up.
    auto db = storage::Database::open(f.db);
    if (!db) ::_exit(1);
    storage::NewWalk w;
    w.user_id = storage::find_user(*db, "ada")->id;
    for (const auto* r : {&foot, &pocket}) w.roles.push_back({r->role, std::nullopt, r->header, "", ""});
    auto rec = storage::WalkRecorder::start(*db, w);
    if (!rec) ::_exit(2);
    for (std::size_t i = 0; i + 100 <= foot.frames.size() / 2; i += 100) {
      for (const auto* r : {&foot, &pocket}) {
        std::vector<std::uint8_t> bytes;
        for (std::size_t k = i; k < i + 100; ++k) bytes.insert(bytes.end(), r->frames[k].begin(), r->frames[k].end());
        if (!rec->append(r->role, {r->t_ns[i], r->t_ns[i + 99], 100, 0, bytes})) ::_exit(3);
      }
    }
    ::kill(::getpid(), SIGKILL);
  }
  int status = 0;
  REQUIRE(::waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFSIGNALED(status));
  // Seen read-only (which marks nothing): still `recording`, with no recorder alive.
  std::int64_t id = 0;
  {
    storage::OpenOptions ro;
    ro.read_only = true;
    auto db = storage::Database::open(f.db, ro);
    REQUIRE(db);
    auto walks = storage::list_walks(*db);
    REQUIRE(walks);
    id = walks->front().id;  // newest first
    CHECK(walks->front().status == storage::WalkStatus::recording);
    CHECK_FALSE(*storage::walk_is_being_recorded(*db, id));
  }
  const auto r = run_stepcal("process --walk " + std::to_string(id) + " --mode offset --json", f.db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(r.err.find("marked interrupted") != std::string::npos);
  const auto j = json::parse(r.out);
  CHECK(j["walk"]["status"] == "interrupted");
  CHECK(j["foot_distance_m"].get<double>() > 50.0);
}

TEST_CASE("process: bad input gives one line with the fix and the documented exit code") {
  const auto& f = fixture();
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"process --walk 999", 1, "stepcal walks list"},
      {"process", 2, "--walk ID"},
      {"process --walk 1 --mode manual", 2, "--known-distance"},
      {"process --all --out x.csv", 2, "--walk ID"},
      {"process --walk 1 --jobs 2", 2, "--all"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const auto r = run_stepcal(c.args, f.db);
    CHECK(r.exit_code == c.code);
    CHECK(test::one_line(r.err));
    CHECK(r.err.find(c.says) != std::string::npos);
  }
  // A database that does not exist is bad input (3), and is not created.
  const std::string missing = f.dir / "missing.db";
  const auto r = run_stepcal("process --walk 1", missing);
  CHECK(r.exit_code == 3);
  CHECK_FALSE(std::filesystem::exists(missing));
  // --help has examples.
  const auto help = test::run_command(test::exe() + " process --help");
  CHECK(help.out.find("Examples:") != std::string::npos);
}

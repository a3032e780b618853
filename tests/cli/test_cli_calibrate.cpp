// `stepcal calibrate --walk ID`: the full calibration of a stored walk. A calibration
// walk (slower and faster blocks) of the simulator's user 1 (a = 0.0288 m/deg, b = +0.1 m)
// gives a trustworthy profile close to the truth, stored and then used by process
// hybrid; a corridor walk at one speed is refused with what to do, and stores nothing.
#include <doctest/doctest.h>

#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/walks.hpp"
#include "stored_walks.hpp"

using namespace stepcal;
using nlohmann::json;
using test::json_of;
using test::run_stepcal;

namespace {

struct Fixture {
  test::TempDir dir;
  std::string db = dir / "c.db";
  std::int64_t calibration = 0, corridor = 0;
  Fixture() {
    REQUIRE(run_stepcal("users add ada", db).exit_code == 0);
    REQUIRE(run_stepcal("users add bob", db).exit_code == 0);
    test::simulate("calibration", 1, 1001, dir / "cal");
    test::simulate("corridor", 1, 31, dir / "cor");
    calibration = test::import_walk(db, "ada", dir / "cal");
    corridor = test::import_walk(db, "ada", dir / "cor");
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

std::size_t profiles_of(const std::string& db_path, const std::string& user) {
  auto db = storage::Database::open(db_path);
  REQUIRE(db);
  auto u = storage::find_user(*db, user);
  REQUIRE(u);
  auto h = storage::profile_history(*db, u->id);
  REQUIRE(h);
  return h->size();
}

}  // namespace

TEST_CASE("calibrate: a walk with too little speed variety is refused with what to do, and stores nothing") {
  const auto& f = fixture();
  const auto before = profiles_of(f.db, "ada");
  const auto r = run_stepcal("calibrate --walk " + std::to_string(f.corridor) + " --json", f.db);
  CHECK(r.exit_code == 1);
  const auto j = json::parse(r.out);
  CHECK_FALSE(j["trustworthy"].get<bool>());
  CHECK(j["profile"].is_null());
  CHECK_FALSE(j["reasons"].empty());
  CHECK(j["verdict"].get<std::string>().find("nothing was stored") != std::string::npos);
  CHECK(j["verdict"].get<std::string>().find("slower, then faster") != std::string::npos);
  CHECK(profiles_of(f.db, "ada") == before);
}

TEST_CASE("calibrate: a calibration walk gives the user's slope within 5 %, stored as the profile hybrid then uses") {
  const auto& f = fixture();
  const auto r = run_stepcal("calibrate --walk " + std::to_string(f.calibration) + " --user ada --json", f.db);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = json::parse(r.out);
  CHECK(j["trustworthy"].get<bool>());
  // docs/pocket-ins.md: 0.0289 m/deg (+0.5 %) and +0.089 m for this user and route.
  CHECK(j["slope_m_per_deg"].get<double>() == doctest::Approx(0.0288).epsilon(0.05).scale(0));
  CHECK(std::abs(j["offset_m"].get<double>() - 0.1) <= 0.03);
  CHECK(j["n_strides"].get<int>() >= 200);
  CHECK(j["r2"].get<double>() > 0.9);
  CHECK(j["slope_se"].get<double>() > 0.0);
  CHECK(j["dtheta_p90_deg"].get<double>() - j["dtheta_p10_deg"].get<double>() >= 4.0);
  REQUIRE(j["profile"].is_object());

  auto db = storage::Database::open(f.db);
  REQUIRE(db);
  auto current = storage::current_profile(*db, storage::find_user(*db, "ada")->id);
  REQUIRE(current);
  REQUIRE(current->has_value());
  const auto& p = **current;
  CHECK(p.id == j["profile"]["id"]);
  CHECK(p.method == storage::CalibrationMethod::full);
  CHECK(p.trustworthy);
  CHECK(p.source_walk_id == f.calibration);
  CHECK(p.pocket_device_id == storage::find_walk(*db, f.calibration)->pocket_device_id);
  CHECK(p.slope_m_per_deg == doctest::Approx(j["slope_m_per_deg"].get<double>()));
  REQUIRE(p.r_squared);
  CHECK(*p.r_squared > 0.9);

  // The other walk now runs hybrid on that slope without being told.
  const auto h = json_of(run_stepcal("process --walk " + std::to_string(f.corridor) + " --mode hybrid --json", f.db));
  CHECK(h["parameters"]["profile_id"] == p.id);
  CHECK(h["slope_m_per_deg"].get<double>() == doctest::Approx(p.slope_m_per_deg));

  // As text: the parameters with their quality and the verdict.
  const auto t = run_stepcal("calibrate --walk " + std::to_string(f.calibration), f.db);
  REQUIRE(t.exit_code == 0);
  CHECK(t.out.find("a = 0.02") != std::string::npos);
  CHECK(t.out.find("R2") != std::string::npos);
  CHECK(t.out.find("Trustworthy") != std::string::npos);
}

TEST_CASE("calibrate: bad input gives one line with the fix and the documented exit code") {
  const auto& f = fixture();
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"calibrate", 2, "--walk ID"},
      {"calibrate --walk 999", 1, "stepcal walks list"},
      {"calibrate --walk " + std::to_string(f.corridor) + " --user bob", 2, "ada's, not bob's"},
      {"calibrate --walk 1 --user nobody", 1, "nobody"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const auto r = run_stepcal(c.args, f.db);
    CHECK(r.exit_code == c.code);
    CHECK(test::one_line(r.err));
    CHECK(r.err.find(c.says) != std::string::npos);
  }
  // A walk with the pocket IMU only cannot be a calibration walk.
  const auto only = run_stepcal("import --user bob --pocket " + (f.dir / "cor/pocket.mtb"), f.db);
  REQUIRE(only.exit_code == 0);
  const auto id = only.out.substr(only.out.find("imported walk ") + 14);
  const auto r = run_stepcal("calibrate --walk " + std::to_string(std::stoll(id)), f.db);
  CHECK(r.exit_code == 1);
  CHECK(test::one_line(r.err));
  CHECK(r.err.find("no foot IMU data") != std::string::npos);
  CHECK(test::run_command(test::exe() + " calibrate --help").out.find("Examples:") != std::string::npos);
}

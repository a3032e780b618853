// `stepcal calibrate --user --foot --pocket`: the calibration walk recorded live from
// the simulated IMUs on pseudo-terminals, then calibrated like a stored walk; the profile
// is stored and is within a few per cent of the simulated walker's true slope.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "sim_process.hpp"

using namespace stepcal::test;

namespace {

std::string exe() { return STEPCAL_EXE; }

struct TempDb {
  std::filesystem::path dir;
  std::string env;
  TempDb() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "stepcal_cal_live_XXXXXX").string();
    REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
    dir = tmpl;
    env = "STEPCAL_DB=" + (dir / "db.sqlite").string() + " ";
  }
  ~TempDb() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

TEST_CASE("live calibration walk of user 2: trustworthy profile within 3 % of the true slope, stored") {
  TempDb db;
  REQUIRE(run_command(db.env + exe() + " users add zoe").exit_code == 0);
  SimProcess sim({"--route", "calibration", "--user", "2", "--seed", "4", "--pty"}, 2);
  const auto r = run_command(db.env + exe() + " calibrate --user zoe --foot " + sim.paths[0] + " --pocket " +
                             sim.paths[1] + " --duration 390 --json");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["trustworthy"].get<bool>());
  const double a = j["slope_m_per_deg"].get<double>();
  CHECK(a == doctest::Approx(0.0523).epsilon(0.03).scale(0));  // the paper's user 2
  const auto walk_id = j["walk"]["id"].get<std::int64_t>();
  const auto w = run_command(db.env + exe() + " walks show " + std::to_string(walk_id) + " --json");
  REQUIRE(w.exit_code == 0);
  CHECK(w.out.find("calibration walk") != std::string::npos);
  CHECK_FALSE(j["profile"].is_null());
  // The profile is the user's current one.
  const auto p = run_command(db.env + exe() + " profiles zoe --json");
  REQUIRE(p.exit_code == 0);
  CHECK(p.out.find("\"trustworthy\": true") != std::string::npos);
}

TEST_CASE("live calibration: usage errors") {
  TempDb db;
  REQUIRE(run_command(db.env + exe() + " users add zoe").exit_code == 0);
  CHECK(run_command(db.env + exe() + " calibrate --foot /dev/null --pocket /dev/null").exit_code == 2);
  CHECK(run_command(db.env + exe() + " calibrate --user zoe --walk 1 --foot /dev/null --pocket /dev/null").exit_code == 2);
  CHECK(run_command(db.env + exe() + " calibrate --user zoe --foot /dev/null").exit_code == 2);
  // A port that does not exist: the recording's one-line error and exit code, nothing stored.
  const auto r = run_command(db.env + exe() + " calibrate --user zoe --foot /dev/no-such-port --pocket /dev/no-such-port2");
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("no-such-port") != std::string::npos);
  CHECK(run_command(db.env + exe() + " profiles zoe --json").out.find("\"trustworthy\": true") == std::string::npos);
}

// `stepcal pocket` on the real MT Manager exports of the NeuRA walk (right thigh and right
// foot): both read and the analysis runs. The pocket INS's own results are not asserted
// here (they belong to the pocket INS's tests); the foot INS line is.
#include <doctest/doctest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "test_paths.hpp"

using namespace stepcal;

namespace {

std::string exe() { return STEPCAL_EXE; }

std::string neura(const std::string& device) {
  return test::data_path("real-two-imu/neura-sparse-s02-walk/S02-Trial-Walk-1-000_" + device + ".txt");
}

bool contains(const std::string& s, const std::string& what) { return s.find(what) != std::string::npos; }

}  // namespace

TEST_CASE("pocket on the NeuRA right thigh export: it reads every row and runs") {
  const auto r = test::run_command(exe() + " pocket --pocket " + neura("00B40C3C") + " --mode universal");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(contains(r.out, "2503 samples at 100.0 Hz (2503 MT Manager rows timed by PacketCounter at the export's 100 Hz"));
  CHECK(contains(r.out, "universal"));
}

TEST_CASE("pocket with the right thigh and the right foot exports, every mode: runs, the foot INS finds 6 strides") {
  const auto r = test::run_command(exe() + " pocket --pocket " + neura("00B40C3C") + " --foot " + neura("00B40C48") +
                                   " --mode all --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(j.contains("foot"));
  CHECK(j["foot"]["strides"].get<int>() == 6);
  CHECK(j["foot"]["distance_m"].get<double>() == doctest::Approx(7.49).epsilon(0.05).scale(0));
}

TEST_CASE("pocket with the OpenSense thigh export (no gyro): exit 3 and the missing columns named") {
  const std::string path = test::data_path("real-two-imu/opensense-example/MT_012005D6_009-001_00B4227C.txt");
  const auto r = test::run_command(exe() + " pocket --pocket " + path + " --mode universal");
  CHECK(r.exit_code == 3);
  CHECK(contains(r.err, path + ": line 6: this MT Manager export has no Gyr_X, Gyr_Y, Gyr_Z (rate of turn) columns"));
}

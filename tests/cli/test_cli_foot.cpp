// `stepcal foot`: an .mtb from `stepcal sim --out` against its ground truth, the real CSV
// recordings with their column maps and units, the JSON keys, the trajectory CSV, and
// one clear line (and the documented exit code) for each kind of bad input.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "test_paths.hpp"

using namespace stepcal;
namespace fs = std::filesystem;

namespace {

std::string exe() { return STEPCAL_EXE; }

std::string temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "stepcal-foot-XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  return tmpl;
}

std::string xio(const std::string& walk) { return test::data_path("foot-ins/xio-gait-tracking/" + walk + ".csv"); }
const char* kXioArgs = " --columns t,gx,gy,gz,ax,ay,az --acc-unit g --gyr-unit dps";

}  // namespace

TEST_CASE("foot on a simulated .mtb: the strides and distance of the ground truth, JSON keys") {
  const std::string dir = temp_dir();
  auto sim = test::run_command(exe() + " sim --realism ideal --route corridor --user 2 --seed 5 --out " + dir + " --truth " + dir);
  REQUIRE_MESSAGE(sim.exit_code == 0, sim.err);
  // The truth: strides.csv, length in column 8.
  std::ifstream truth(dir + "/strides.csv");
  std::string line;
  std::getline(truth, line);
  int n_true = 0;
  double d_true = 0.0;
  while (std::getline(truth, line)) {
    std::stringstream ss(line);
    std::string field;
    for (int i = 0; i < 8; ++i) std::getline(ss, field, ',');
    d_true += std::stod(field);
    ++n_true;
  }
  auto r = test::run_command(exe() + " foot " + dir + "/foot.mtb --json --out " + dir + "/traj.csv");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"distance_m", "strides", "mean_stride_m", "closure_m", "closure_3d_m", "stride_list", "rate_hz"}) {
    CAPTURE(key);
    CHECK(j.contains(key));
  }
  CHECK(j["rate_hz"].get<double>() == doctest::Approx(100.0));
  CHECK(j["strides"].get<int>() == n_true);
  CHECK(j["distance_m"].get<double>() == doctest::Approx(d_true).epsilon(0.005).scale(0));
  CHECK(j["stride_list"].size() == static_cast<std::size_t>(n_true));
  CHECK(j["mean_stride_m"].get<double>() == doctest::Approx(d_true / n_true).epsilon(0.005).scale(0));
  const auto& s0 = j["stride_list"][1];
  for (const char* key : {"index", "start_s", "end_s", "length_m", "height_change_m", "heading_deg", "start_m", "end_m",
                          "valid", "flags"}) {
    CAPTURE(key);
    CHECK(s0.contains(key));
  }
  // The walk ends where it started (three laps of the corridor).
  CHECK(j["closure_m"].get<double>() < 1.0);
  // The trajectory: a header and one row per navigated sample.
  std::ifstream traj(dir + "/traj.csv");
  std::getline(traj, line);
  CHECK(line.rfind("t_s,x_m,y_m,z_m,", 0) == 0);
  int rows = 0;
  while (std::getline(traj, line)) ++rows;
  CHECK(rows > 20000);
  CHECK(rows <= j["samples"].get<int>());
  fs::remove_all(dir);
}

TEST_CASE("foot on the real CSV recordings with a column map, units and a rate") {
  auto r = test::run_command(exe() + " foot " + xio("short_walk") + kXioArgs);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(r.out.find("strides:") != std::string::npos);
  CHECK(r.out.find("closure:") != std::string::npos);
  CHECK(r.out.find("duplicate times") != std::string::npos);
  r = test::run_command(exe() + " foot " + xio("short_walk") + kXioArgs + " --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["closure_m"].get<double>() <= 0.15);
  r = test::run_command(exe() + " foot " + test::data_path("foot-ins/openshoe/OpenShoeDataSet.txt") +
                        " --columns ax,ay,az,gx,gy,gz --rate 819.2 --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto o = nlohmann::json::parse(r.out);
  CHECK(o["closure_m"].get<double>() <= 0.5);
  CHECK(o["distance_m"].get<double>() >= 75.0);
}

TEST_CASE("foot: bad input gives one line that says what to do, and the documented exit code") {
  SUBCASE("missing file") {
    auto r = test::run_command(exe() + " foot /nonexistent/walk.csv");
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("cannot open") != std::string::npos);
  }
  SUBCASE("a header that is not the standard one, without a column map") {
    auto r = test::run_command(exe() + " foot " + xio("short_walk"));
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("--columns") != std::string::npos);
  }
  SUBCASE("no time column and no rate") {
    auto r = test::run_command(exe() + " foot " + test::data_path("foot-ins/openshoe/OpenShoeDataSet.txt") +
                               " --columns ax,ay,az,gx,gy,gz");
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("--rate") != std::string::npos);
  }
  SUBCASE("the gyro left in deg/s") {
    auto r = test::run_command(exe() + " foot " + xio("short_walk") + " --columns t,gx,gy,gz,ax,ay,az --acc-unit g");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("--gyr-unit dps") != std::string::npos);
    CHECK(r.err.find("line ") != std::string::npos);
  }
  SUBCASE("the accelerometer left in g") {
    auto r = test::run_command(exe() + " foot " + xio("short_walk") + " --columns t,gx,gy,gz,ax,ay,az --gyr-unit dps");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("--acc-unit g") != std::string::npos);
  }
  SUBCASE("a bad column map") {
    auto r = test::run_command(exe() + " foot " + xio("short_walk") + " --columns t,gx,gy,gz,ax,ay,bogus");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("bogus") != std::string::npos);
  }
  SUBCASE("a CSV row with a missing value") {
    const std::string dir = temp_dir();
    std::ofstream(dir + "/bad.csv") << "t_s,ax,ay,az,gx,gy,gz\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0\n";
    auto r = test::run_command(exe() + " foot " + dir + "/bad.csv");
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("line 3") != std::string::npos);
    fs::remove_all(dir);
  }
  SUBCASE("a recording without a still start") {
    const std::string dir = temp_dir();
    std::ofstream f(dir + "/spin.csv");
    f << "t_s,ax,ay,az,gx,gy,gz\n";
    for (int i = 0; i < 500; ++i) f << i * 0.01 << ",0,0,9.8,0,0,3\n";
    f.close();
    auto r = test::run_command(exe() + " foot " + dir + "/spin.csv");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("still") != std::string::npos);
    fs::remove_all(dir);
  }
}

TEST_CASE("foot --print-options lists every parameter with its unit") {
  auto r = test::run_command(exe() + " foot " + xio("short_walk") + kXioArgs + " --print-options");
  REQUIRE(r.exit_code == 0);
  CHECK(r.err.find("detector.gyr_level") != std::string::npos);
  CHECK(r.err.find("filter.zupt_sigma") != std::string::npos);
}

// `stepcal pocket`: .mtb recordings from `stepcal sim --out` (foot and pocket IMU of the
// same walk) against their ground truth — a full calibration on the calibration walk,
// every mode with --gt in the layout of the paper's Table 3, the JSON keys of the issue —
// and one clear line (and the documented exit code) for each kind of bad input.
// The two walks are simulated once per test binary and shared by the test cases.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "run_command.hpp"

using namespace stepcal;
namespace fs = std::filesystem;

namespace {

std::string exe() { return STEPCAL_EXE; }

std::string temp_dir() {
  std::string tmpl = (fs::temp_directory_path() / "stepcal-pocket-XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  return tmpl;
}

// Σ of the true stride lengths (strides.csv, column 8).
double true_distance(const std::string& dir) {
  std::ifstream truth(dir + "/strides.csv");
  std::string line;
  std::getline(truth, line);
  double d = 0.0;
  while (std::getline(truth, line)) {
    std::stringstream ss(line);
    std::string field;
    for (int i = 0; i < 8; ++i) std::getline(ss, field, ',');
    d += std::stod(field);
  }
  return d;
}

struct SimWalk {
  std::string dir;
  double true_distance_m = 0.0;
  [[nodiscard]] std::string files() const { return " --foot " + dir + "/foot.mtb --pocket " + dir + "/pocket.mtb"; }
};

// The paper's user 2 (a = 0.0523 m/deg, b = −0.7 m) on a simulated walk; removed at exit.
const SimWalk& walk(const std::string& route) {
  static std::map<std::string, SimWalk> walks;
  static struct Cleanup {
    std::map<std::string, SimWalk>* w;
    ~Cleanup() {
      for (const auto& [name, s] : *w) fs::remove_all(s.dir);
    }
  } cleanup{&walks};
  if (auto it = walks.find(route); it != walks.end()) return it->second;
  SimWalk s;
  s.dir = temp_dir();
  auto r = test::run_command(exe() + " sim --realism ideal --route " + route + " --user 2 --seed 11 --out " + s.dir + " --truth " + s.dir);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  s.true_distance_m = true_distance(s.dir);
  return walks.emplace(route, s).first->second;
}

bool one_line(const std::string& err) { return std::count(err.begin(), err.end(), '\n') == 1; }

}  // namespace

TEST_CASE("pocket --mode full on a calibration walk: the user's slope and offset, the issue's JSON keys") {
  const SimWalk& w = walk("calibration");
  auto r = test::run_command(exe() + " pocket" + w.files() + " --mode full --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"slope_m_per_deg", "offset_m", "n_strides", "r2", "slope_se", "offset_se", "trustworthy",
                          "distance_m", "foot_distance_m", "modes", "pocket", "foot"}) {
    CAPTURE(key);
    CHECK(j.contains(key));
  }
  CHECK(j["mode"] == "full");
  CHECK(j["trustworthy"].get<bool>());
  CHECK(j["slope_m_per_deg"].get<double>() == doctest::Approx(0.0523).epsilon(0.05).scale(0));
  CHECK(std::abs(j["offset_m"].get<double>() - (-0.7)) <= 0.03);
  CHECK(j["n_strides"].get<int>() >= 200);
  CHECK(j["r2"].get<double>() > 0.9);
  CHECK(j["slope_se"].get<double>() > 0.0);
  CHECK(j["offset_se"].get<double>() > 0.0);
  // The pocket track uses the fitted model from the moment the fit is trusted, the
  // universal one before: within 3 % of the walk; the foot INS within 1 %.
  CHECK(j["distance_m"].get<double>() == doctest::Approx(w.true_distance_m).epsilon(0.03).scale(0));
  CHECK(j["foot_distance_m"].get<double>() == doctest::Approx(w.true_distance_m).epsilon(0.01).scale(0));
  CHECK(j["pocket"]["cycles"].get<int>() > 200);

  // The same walk as text: the model line and the quality columns.
  r = test::run_command(exe() + " pocket" + w.files() + " --mode full");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  CHECK(r.out.find("s = a*dtheta + b") != std::string::npos);
  CHECK(r.out.find("trustworthy") != std::string::npos);
  CHECK(r.out.find("foot INS") != std::string::npos);
}

TEST_CASE("pocket --mode all with --gt: every mode evaluated, as the paper's Table 3") {
  const SimWalk& w = walk("corridor");
  const std::string gt = " --gt " + w.dir + "/gt_points.csv";
  // The user's stored calibration (user 2's true parameters) and the known distance.
  const std::string args = w.files() + " --mode all --slope 0.0523 --offset -0.7 --known-distance " +
                           std::to_string(w.true_distance_m) + gt;
  auto r = test::run_command(exe() + " pocket" + args + " --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  REQUIRE(j["modes"].size() == 5);
  CHECK(j["ground_truth"]["matched"] == j["ground_truth"]["points"]);
  for (const auto& m : j["modes"]) {
    CAPTURE(m["mode"].get<std::string>());
    REQUIRE(m.contains("metrics"));
    for (const char* key : {"slope_m_per_deg", "offset_m", "n_strides", "trustworthy", "distance_m", "foot_distance_m"}) {
      CAPTURE(key);
      CHECK(m.contains(key));
    }
    for (const char* metric : {"e_d_m", "e_psi_deg", "e_h"}) {
      CAPTURE(metric);
      REQUIRE(m["metrics"].contains(metric));
      CHECK(m["metrics"][metric].contains("mean"));
      CHECK(m["metrics"][metric].contains("q3"));
      CHECK(m["metrics"][metric].contains("cdf"));
    }
    CHECK(m["metrics"]["e_psi_deg"]["mean"].get<double>() <= 10.0);
    // Every mode but universal knows this user: within 3 % of the distance walked.
    if (m["mode"] != "universal") {
      CHECK(m["distance_m"].get<double>() == doctest::Approx(w.true_distance_m).epsilon(0.03).scale(0));
    }
  }
  CHECK(j["modes"][0]["mode"] == "universal");

  r = test::run_command(exe() + " pocket" + args);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  for (const char* row : {"System description", "Universal parameters", "Manual calibration", "Offset calibration",
                          "Full calibration", "Hybrid calibration"}) {
    CAPTURE(row);
    CHECK(r.out.find(row) != std::string::npos);
  }
}

TEST_CASE("pocket --mode hybrid: the stored slope, the offset of this walk") {
  const SimWalk& w = walk("corridor");
  auto r = test::run_command(exe() + " pocket" + w.files() + " --mode hybrid --slope 0.0523 --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["slope_m_per_deg"].get<double>() == doctest::Approx(0.0523));
  CHECK(j["converged"].get<bool>());
  CHECK(std::abs(j["offset_m"].get<double>() - (-0.7)) <= 0.03);
}

TEST_CASE("pocket: bad input gives one line that says what to do, and the documented exit code") {
  SUBCASE("hybrid without the user's slope") {
    const SimWalk& w = walk("corridor");
    auto r = test::run_command(exe() + " pocket" + w.files() + " --mode hybrid");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("--slope") != std::string::npos);
    CHECK(one_line(r.err));
  }
  SUBCASE("a mode that calibrates from the foot INS without the foot recording") {
    const SimWalk& w = walk("corridor");
    auto r = test::run_command(exe() + " pocket --pocket " + w.dir + "/pocket.mtb --mode offset");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("--foot") != std::string::npos);
    CHECK(one_line(r.err));
  }
  SUBCASE("manual without the distance") {
    const SimWalk& w = walk("corridor");
    auto r = test::run_command(exe() + " pocket" + w.files() + " --mode manual");
    CHECK(r.exit_code == 2);
    CHECK(r.err.find("--known-distance") != std::string::npos);
    CHECK(one_line(r.err));
  }
  SUBCASE("an .mtb read as CSV") {
    const SimWalk& w = walk("corridor");
    auto r = test::run_command(exe() + " pocket --pocket " + w.dir + "/pocket.mtb --mode universal --format csv");
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("--format xbus") != std::string::npos);
    CHECK(one_line(r.err));
  }
  SUBCASE("the thigh recording given as the foot recording: a warning") {
    const SimWalk& w = walk("corridor");
    auto r = test::run_command(exe() + " pocket --pocket " + w.dir + "/pocket.mtb --foot " + w.dir +
                               "/pocket.mtb --mode offset");
    CHECK(r.exit_code == 0);
    // Said either by the strides that do not look like a foot's or by the pairing.
    CHECK((r.out.find("probably not a foot IMU") != std::string::npos ||
           r.out.find("were paired one-to-one") != std::string::npos));
  }
  SUBCASE("a missing recording") {
    auto r = test::run_command(exe() + " pocket --pocket /nonexistent/pocket.mtb --mode universal");
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("/nonexistent/pocket.mtb") != std::string::npos);
    CHECK(one_line(r.err));
  }
  SUBCASE("a ground-truth file without coordinates") {
    const SimWalk& w = walk("corridor");
    const std::string dir = temp_dir();
    std::ofstream(dir + "/gt.csv") << "id,east,north\nA,0,0\nB,35,0\n";
    auto r = test::run_command(exe() + " pocket" + w.files() + " --mode universal --gt " + dir + "/gt.csv");
    CHECK(r.exit_code == 3);
    CHECK(r.err.find("x_m") != std::string::npos);
    CHECK(one_line(r.err));
    fs::remove_all(dir);
  }
  SUBCASE("a thigh recording without walking") {
    const std::string dir = temp_dir();
    std::ofstream f(dir + "/still.csv");
    f << "t_s,ax,ay,az,gx,gy,gz\n";
    for (int i = 0; i < 3000; ++i) f << i * 0.01 << ",0.1,0.2,9.8,0.001,0,0\n";
    f.close();
    auto r = test::run_command(exe() + " pocket --pocket " + dir + "/still.csv --mode universal");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("no walking") != std::string::npos);
    CHECK(one_line(r.err));
    fs::remove_all(dir);
  }
  SUBCASE("the gyro left in deg/s") {
    const std::string dir = temp_dir();
    std::ofstream f(dir + "/dps.csv");
    f << "t_s,ax,ay,az,gx,gy,gz\n";
    for (int i = 0; i < 300; ++i) f << i * 0.01 << ",0,0,9.8,0,0," << (i < 150 ? 0 : 300) << "\n";
    f.close();
    auto r = test::run_command(exe() + " pocket --pocket " + dir + "/dps.csv --mode universal");
    CHECK(r.exit_code == 1);
    CHECK(r.err.find("line ") != std::string::npos);
    CHECK(r.err.find("--gyr-unit dps") != std::string::npos);
    CHECK(one_line(r.err));
    fs::remove_all(dir);
  }
}

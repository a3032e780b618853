// The whole demo flow as a test (hardware in the loop with the simulated pair): `stepcal
// demo` records a calibration walk through the serial driver, calibrates it, records a
// building walk that reuses the stored slope (hybrid), processes and evaluates it. Checks
// what a user would look at: the stored profile against the walker's true model, a result
// per mode, the accuracy of the hybrid mode, the trajectory file and the figures.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

#include "run_command.hpp"

using namespace stepcal::test;
namespace fs = std::filesystem;

TEST_CASE("stepcal demo: calibration walk, profile, hybrid building walk, every mode evaluated, figures") {
  std::string tmpl = (fs::temp_directory_path() / "stepcal_demo_XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  const fs::path dir = fs::path(tmpl) / "demo";
  const std::string exe = STEPCAL_EXE;
  const auto r = run_command(exe + " demo --user 3 --dir " + dir.string());
  INFO(r.out.substr(r.out.size() > 4000 ? r.out.size() - 4000 : 0));
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string env = "STEPCAL_DB=" + (dir / "stepcal.db").string() + " ";

  // The profile: the paper's user 3 walks with a = 0.0450 m/deg.
  const auto p = run_command(env + exe + " profiles demo-user3 --json");
  REQUIRE(p.exit_code == 0);
  const auto pj = nlohmann::json::parse(p.out);
  REQUIRE(pj.contains("profiles"));
  REQUIRE(pj["profiles"].size() == 1);
  CHECK(pj["profiles"][0]["slope_m_per_deg"].get<double>() == doctest::Approx(0.0450).epsilon(0.03).scale(0));

  // Two walks; the building walk has results of every mode, hybrid with the stored slope.
  const auto w = run_command(env + exe + " walks list --json");
  REQUIRE(w.exit_code == 0);
  const auto walks = nlohmann::json::parse(w.out);
  REQUIRE(walks.size() == 2);
  const auto building = walks[0]["id"].get<std::int64_t>();
  const auto e = run_command(env + exe + " evaluate --walk " + std::to_string(building) + " --gt " +
                             (dir / "building-truth" / "gt_points.csv").string() + " --mode hybrid --json");
  REQUIRE(e.exit_code == 0);
  const auto ej = nlohmann::json::parse(e.out);
  CHECK(ej["slope_m_per_deg"].get<double>() == doctest::Approx(pj["profiles"][0]["slope_m_per_deg"].get<double>()));
  const double e_d = ej["metrics"]["e_d_m"]["mean"].get<double>();
  MESSAGE("hybrid e_d mean " << e_d << " m");
  CHECK(e_d < 0.5);
  for (const char* mode : {"Universal", "Manual", "Offset", "Full", "Hybrid"}) {
    CHECK_MESSAGE(r.out.find(std::string(mode) + " ") != std::string::npos, mode << " missing from the table");
  }

  // The trajectory and the figures.
  std::ifstream g(dir / "building.geojson");
  const std::string geojson{std::istreambuf_iterator<char>(g), std::istreambuf_iterator<char>()};
  CHECK(nlohmann::json::parse(geojson)["type"] == "FeatureCollection");
  for (const char* f : {"trajectory.svg", "height.svg", "step_length_fit.svg", "offset_convergence.svg", "cdf_e_d.svg"}) {
    CHECK_MESSAGE(fs::file_size(dir / "plots" / f) > 2000, f);
  }
  // A second run into the same folder is refused (it would mix two demos).
  CHECK(run_command(exe + " demo --dir " + dir.string()).exit_code == 1);
  std::error_code ec;
  fs::remove_all(tmpl, ec);
}

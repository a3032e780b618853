// `stepcal pocket --gt` as a user runs it on `stepcal sim`'s default (typical) profile,
// whose two devices have clocks of their own: gt_points.csv times the stops from the
// start of the recordings, the pocket INS finds them on the pocket device's clock. The
// same walk simulated on one clock (the profile with the clock knobs at 0) must give
// the same points matched and the same e_d; clocks.json tells what the clocks were.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "run_command.hpp"
#include "temp_dir.hpp"

using namespace stepcal;

namespace {

std::string exe() { return STEPCAL_EXE; }

// User 2 on the corridor; seed 3021 starts the pocket clock 9.3 s before the walk
// (clocks.json), several stop lengths away from the walk's time.
nlohmann::json run_pocket(const test::ScopedTempDir& dir, const std::string& walk, const std::string& realism) {
  const std::string d = dir.file(walk);
  auto r = test::run_command(exe() + " sim --route corridor --user 2 --seed 3021 " + realism + " --out " + d + " --truth " + d);
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  r = test::run_command(exe() + " pocket --foot " + d + "/foot.mtb --pocket " + d + "/pocket.mtb --mode all --gt " + d +
                        "/gt_points.csv --json");
  REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  nlohmann::json j = nlohmann::json::parse(r.out);
  std::ifstream clocks(d + "/clocks.json");
  REQUIRE(clocks);
  j["truth_clocks"] = nlohmann::json::parse(clocks);
  return j;
}

double e_d(const nlohmann::json& report, const std::string& mode) {
  for (const auto& m : report["modes"]) {
    if (m["mode"] == mode) return m["metrics"]["e_d_m"]["mean"].get<double>();
  }
  FAIL("no metrics for " << mode);
  return 0.0;
}

}  // namespace

TEST_CASE("pocket --gt on two device clocks: the points matched and e_d as on one clock") {
  const test::ScopedTempDir dir;
  const std::string one_clock =
      dir.write("one_clock.json", R"({"base": "typical", "sensor": {"clock_drift_sigma_ppm": 0, "clock_offset_max_s": 0}})");
  const auto two = run_pocket(dir, "two", "--realism typical");
  const auto one = run_pocket(dir, "one", "--realism-file " + one_clock);

  const auto& pocket_clock = two["truth_clocks"]["pocket"];
  REQUIRE(std::abs(pocket_clock["clock_offset_s"].get<double>()) > 3.0);
  CHECK(one["truth_clocks"]["pocket"]["clock_offset_s"].get<double>() == 0.0);
  // The report counts its times from the first pocket sample and says where that was on
  // the device clock: the truth's clock at walk start, within a sample period or two.
  CHECK(std::abs(two["pocket"]["start_device_s"].get<double>() - pocket_clock["device_s_at_walk_start"].get<double>()) <
        0.05);
  CHECK(two["pocket"]["mounting"]["t_s"].get<double>() ==
        doctest::Approx(one["pocket"]["mounting"]["t_s"].get<double>()).epsilon(0.02).scale(0));

  for (const auto* j : {&two, &one}) {
    CHECK((*j)["ground_truth"]["matched"] == (*j)["ground_truth"]["points"]);
    CHECK((*j)["ground_truth"]["points"].get<int>() == 6);
  }
  for (const char* mode : {"universal", "offset"}) {
    CAPTURE(mode);
    CHECK(std::abs(e_d(two, mode) - e_d(one, mode)) < 0.03);
  }
  // Full calibrates on this walk's own strides, paired across the clocks. On one speed the
  // walk is a poor calibration walk, and its trust sits at the edge (Δθ spread 4.0° against
  // 4.0° needed, slope SE 5–6 % against 5 %): the clang and g++ builds decide it apart. The
  // pairing is what this test is about: the same strides paired, and the same e_d when both
  // runs trust the line.
  const auto full_of = [](const nlohmann::json& j) -> const nlohmann::json& {
    for (const auto& m : j["modes"]) {
      if (m["mode"] == "full") return m;
    }
    FAIL("no full mode");
    return j;
  };
  const auto& full_two = full_of(two);
  const auto& full_one = full_of(one);
  CHECK(full_two["pairing"]["pairs"].get<int>() == doctest::Approx(full_one["pairing"]["pairs"].get<int>()).epsilon(0.02).scale(0));
  CHECK(full_two["clocks"]["confident"].get<bool>());
  if (full_two["trustworthy"].get<bool>() && full_one["trustworthy"].get<bool>()) {
    CHECK(std::abs(e_d(two, "full") - e_d(one, "full")) < 0.03);
  } else {
    MESSAGE("full: trusted on two clocks " << full_two["trustworthy"] << ", on one " << full_one["trustworthy"]);
  }
}

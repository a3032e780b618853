// `stepcal evaluate --walk ID --gt points.csv`: the paper's Table 3 metrics for a stored
// walk, identical to `stepcal pocket --gt` on the files the walk was imported from (one
// analysis, one Xbus → sample conversion), and stored as results.
#include <doctest/doctest.h>

#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/results.hpp"
#include "stored_walks.hpp"

using namespace stepcal;
using nlohmann::json;
using test::json_of;
using test::run_stepcal;

namespace {

struct Fixture {
  test::TempDir dir;
  std::string db = dir / "e.db";
  std::string sim = dir / "cor";
  std::int64_t walk = 0;
  Fixture() {
    REQUIRE(run_stepcal("users add cy", db).exit_code == 0);
    test::simulate("corridor", 2, 11, sim);
    walk = test::import_walk(db, "cy", sim);
    // cy's stored calibration: the simulator's user 2 (a = 0.0523 m/deg, b = −0.7 m).
    auto d = storage::Database::open(db);
    REQUIRE(d);
    storage::Profile p;
    p.user_id = storage::find_user(*d, "cy")->id;
    p.slope_m_per_deg = 0.0523;
    p.offset_m = -0.7;
    p.n_strides = 300;
    p.trustworthy = true;
    REQUIRE(storage::add_profile(*d, p));
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

}  // namespace

TEST_CASE("evaluate --mode all: e_d, e_psi, e_h per mode, the same as stepcal pocket --gt on the files, stored") {
  const auto& f = fixture();
  const std::string gt = f.sim + "/gt_points.csv";
  const auto j = json_of(run_stepcal("evaluate --walk " + std::to_string(f.walk) + " --gt " + gt + " --json", f.db));
  REQUIRE(j["modes"].size() == 5);
  CHECK(j["ground_truth"]["matched"] == j["ground_truth"]["points"]);
  const auto p = test::run_command(test::exe() + " pocket --foot " + f.sim + "/foot.mtb --pocket " + f.sim +
                                   "/pocket.mtb --mode all --slope 0.0523 --offset -0.7 --gt " + gt + " --json");
  REQUIRE_MESSAGE(p.exit_code == 0, p.err);
  const auto pj = json::parse(p.out);
  int evaluated = 0;
  for (std::size_t i = 0; i < j["modes"].size(); ++i) {
    const auto& m = j["modes"][i];
    CAPTURE(m["mode"].get<std::string>());
    if (m["mode"] == "manual") {
      CHECK(m.contains("skipped"));
      continue;
    }
    REQUIRE(m.contains("metrics"));
    ++evaluated;
    for (const char* metric : {"e_d_m", "e_psi_deg", "e_h"}) {
      CAPTURE(metric);
      CHECK(m["metrics"][metric].contains("mean"));
      CHECK(m["metrics"][metric].contains("std"));
      CHECK(m["metrics"][metric].contains("q3"));
      // The stored walk's samples are the file's: the same numbers to the last digit.
      CHECK(m["metrics"][metric]["mean"] == pj["modes"][i]["metrics"][metric]["mean"]);
    }
    CHECK(m["metrics"]["e_psi_deg"]["mean"].get<double>() <= 10.0);
    CHECK(m["distance_m"] == pj["modes"][i]["distance_m"]);
  }
  CHECK(evaluated == 4);

  auto db = storage::Database::open(f.db);
  REQUIRE(db);
  auto rows = storage::list_results(*db, f.walk);
  REQUIRE(rows);
  REQUIRE(rows->size() >= 4);
  const auto& last = rows->back();
  CHECK(last.mode == "hybrid");
  CHECK(last.metrics["command"] == "evaluate");
  CHECK(last.metrics["metrics"]["e_d_m"]["mean"] == j["modes"][4]["metrics"]["e_d_m"]["mean"]);

  // As text: the layout of the paper's Table 3.
  const auto t = run_stepcal("evaluate --walk " + std::to_string(f.walk) + " --gt " + gt, f.db);
  REQUIRE(t.exit_code == 0);
  CHECK(t.out.find("System description") != std::string::npos);
  CHECK(t.out.find("Hybrid calibration") != std::string::npos);
}

TEST_CASE("evaluate: bad input gives one line with the fix and the documented exit code") {
  const auto& f = fixture();
  const std::string walk = " --walk " + std::to_string(f.walk);
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"evaluate" + walk + " --gt " + (f.dir / "nope.csv"), 3, "nope.csv"},
      {"evaluate --walk 999 --gt " + f.sim + "/gt_points.csv", 1, "stepcal walks list"},
      {"evaluate" + walk + " --gt " + f.sim + "/gt_points.csv --mode manual", 2, "--known-distance"},
  };
  for (const auto& c : cases) {
    CAPTURE(c.args);
    const auto r = run_stepcal(c.args, f.db);
    CHECK(r.exit_code == c.code);
    CHECK(test::one_line(r.err));
    CHECK(r.err.find(c.says) != std::string::npos);
  }
  CHECK(test::run_command(test::exe() + " evaluate --help").out.find("Examples:") != std::string::npos);
}

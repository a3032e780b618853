// Accuracy of the foot INS on the real recordings, all with the default options (no
// per-dataset tuning): OpenShoe's figure-8 returns to its start within 0.5 m over a
// 75–81 m path; x-io's short and long loops close within 0.15 m and 0.45 m (x-io's own
// method: 0.082 m and 0.421 m). The figures go to docs/foot-ins.md.
#include <doctest/doctest.h>

#include <cstdio>

#include "foot_datasets.hpp"

using namespace stepcal;

namespace {

void report(const test::Dataset& d, const test::DatasetRun& r) {
  std::printf("%-16s %d strides, path %.2f m, mean stride %.3f m, closure %.3f m (3-D %.3f m), %.1f Hz\n",
              d.name.c_str(), r.summary.strides, r.summary.distance_m,
              r.summary.strides > 0 ? r.summary.distance_m / r.summary.strides : 0.0, r.closure_m, r.closure_3d_m,
              r.summary.nominal_rate_hz);
}

}  // namespace

TEST_CASE("OpenShoe figure-8: back at the start within 0.5 m, path 75-81 m") {
  const auto d = test::openshoe();
  const auto r = test::run_dataset(d);
  report(d, r);
  CHECK(r.closure_m <= 0.5);
  CHECK(r.summary.distance_m >= 75.0);
  CHECK(r.summary.distance_m <= 81.0);
  CHECK(r.summary.strides >= 45);
  CHECK(r.summary.invalid_strides == 0);
}

TEST_CASE("x-io short walk: closure within 0.15 m") {
  const auto d = test::xio("short_walk");
  const auto r = test::run_dataset(d);
  report(d, r);
  CHECK(r.closure_m <= 0.15);
  CHECK(r.summary.strides >= 14);
  CHECK(r.summary.distance_m > 20.0);  // "about 25 m"
  CHECK(r.summary.distance_m < 30.0);
  // The recording repeats time stamps and loses samples: counted, bridged, not fatal.
  CHECK(r.summary.duplicate_times > 100);
  CHECK(r.summary.gaps > 10);
  CHECK(r.summary.breaks == 0);
}

TEST_CASE("x-io long walk: closure within 0.45 m") {
  const auto d = test::xio("long_walk");
  const auto r = test::run_dataset(d);
  report(d, r);
  CHECK(r.closure_m <= 0.45);
  CHECK(r.summary.strides >= 34);
  CHECK(r.summary.distance_m > 50.0);  // "about 60 m"
  CHECK(r.summary.distance_m < 70.0);
}

TEST_CASE("the other detectors and the 9-state filter also navigate the real walks") {
  // Not the accuracy targets (those are for the defaults), but no failure and a sane path.
  for (auto kind : {nav::foot::DetectorKind::are, nav::foot::DetectorKind::mv, nav::foot::DetectorKind::mag}) {
    nav::foot::FootInsOptions o;
    o.detector.kind = kind;
    const auto r = test::run_dataset(test::xio("short_walk"), o);
    CAPTURE(nav::foot::detector_kind_name(kind));
    std::printf("x-io short walk, %s: %d strides, path %.2f m, closure %.3f m\n",
                std::string(nav::foot::detector_kind_name(kind)).c_str(), r.summary.strides, r.summary.distance_m,
                r.closure_m);
    CHECK(r.summary.distance_m > 15.0);
    CHECK(r.summary.distance_m < 30.0);
  }
  nav::foot::FootInsOptions nine;
  nine.filter.states = nav::foot::FilterStates::nine;
  const auto r = test::run_dataset(test::openshoe(), nine);
  std::printf("OpenShoe, 9 states: %d strides, path %.2f m, closure %.3f m\n", r.summary.strides, r.summary.distance_m,
              r.closure_m);
  CHECK(r.summary.distance_m == doctest::Approx(78.0).epsilon(0.05).scale(0));
}

// Live calibration guidance: normal pace first, then a different speed until the spread
// of Δθ is there, then more strides, then "enough" — exactly when the offline verdict's
// criteria hold.
#include <doctest/doctest.h>

#include "live/calibration_guidance.hpp"

using namespace stepcal;
using stepcal::app::calibration_guidance;
using stepcal::app::LiveNavStatus;

namespace {

LiveNavStatus walking(std::size_t n, double p10, double p90, double std_deg, double recent) {
  LiveNavStatus st;
  st.pocket_mounted = true;
  st.foot_strides = static_cast<int>(n) + 5;
  st.quality.n = n;
  st.quality.amplitude_p10_deg = p10;
  st.quality.amplitude_p90_deg = p90;
  st.quality.amplitude_std_deg = std_deg;
  st.recent_amplitude_deg = recent;
  nav::calibration::LineEstimate fit;
  fit.slope = 0.03;
  fit.slope_se = 0.0005;  // 1.7 %
  st.fit = fit;
  return st;
}

}  // namespace

TEST_CASE("before walking, and for the first strides: the normal pace") {
  LiveNavStatus st;
  CHECK(calibration_guidance(st).advice == "walk at your normal pace");
  CHECK(calibration_guidance(walking(10, 40, 41, 0.4, 40.5)).advice == "walk at your normal pace");
  CHECK_FALSE(calibration_guidance(walking(10, 40, 41, 0.4, 40.5)).enough);
}

TEST_CASE("one speed so far: faster; at the top of the range: slower") {
  CHECK(calibration_guidance(walking(30, 40, 40.5, 0.3, 40.2)).advice == "now walk faster");
  CHECK(calibration_guidance(walking(60, 40, 42.5, 1.0, 42.4)).advice == "now walk slower");
  CHECK(calibration_guidance(walking(60, 40, 42.5, 1.0, 40.1)).advice == "now walk faster");
  // Spread wide enough but the standard deviation not yet: still a speed change.
  CHECK(calibration_guidance(walking(60, 40, 44.5, 1.2, 44.0)).advice == "now walk slower");
}

TEST_CASE("spread there but too few strides or a loose slope: keep walking; all criteria: enough") {
  const auto few = calibration_guidance(walking(35, 38, 45, 2.5, 41));
  CHECK(few.advice == "keep walking, changing your speed now and then");
  CHECK(few.progress == "35/40 strides, speed spread 7.0/4.0 deg");
  auto loose = walking(80, 38, 45, 2.5, 41);
  loose.fit->slope_se = 0.003;  // 10 % of the slope
  CHECK_FALSE(calibration_guidance(loose).enough);
  const auto done = calibration_guidance(walking(80, 38, 45, 2.5, 41));
  CHECK(done.enough);
  CHECK(done.advice.rfind("enough", 0) == 0);
}

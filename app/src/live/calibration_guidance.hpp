#pragma once
// What the walker should do next during a live calibration walk, from the strides paired
// so far. A full calibration is only trustworthy with enough strides and enough spread of
// the thigh amplitude Δθ, i.e. of walking speed (nav/calibration/calibration_quality.hpp,
// TrustOptions); the guidance asks for a different speed until the spread is there, then
// for more strides, then says that the walk is enough. Pure: no I/O.
#include <string>

#include "live/live_navigator.hpp"
#include "stepcal/nav/calibration/calibration_quality.hpp"

namespace stepcal::app {

struct CalibrationGuidance {
  std::string advice;     // "now walk faster", "keep walking", "enough: stop with Ctrl-C ...", ...
  std::string progress;   // "31/40 strides, dtheta spread 2.6/4.0 deg"
  bool enough = false;    // every criterion the offline verdict will check is met
};

[[nodiscard]] CalibrationGuidance calibration_guidance(const LiveNavStatus& status,
                                                       const nav::calibration::TrustOptions& trust = {});

}  // namespace stepcal::app

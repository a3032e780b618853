#include "live/calibration_guidance.hpp"

#include <cmath>

#include <fmt/core.h>

namespace stepcal::app {

CalibrationGuidance calibration_guidance(const LiveNavStatus& st, const nav::calibration::TrustOptions& trust) {
  CalibrationGuidance g;
  const auto& q = st.quality;
  const double span_deg = q.n > 0 ? q.amplitude_p90_deg - q.amplitude_p10_deg : 0.0;
  g.progress = fmt::format("{}/{} strides, speed spread {:.1f}/{:.1f} deg", q.n, trust.min_strides, span_deg,
                           trust.min_amplitude_span_deg);
  if (!st.pocket_mounted || st.foot_strides == 0) {
    g.advice = "walk at your normal pace";
    return g;
  }
  const bool spread_ok = q.n >= 2 && span_deg >= trust.min_amplitude_span_deg &&
                         q.amplitude_std_deg >= trust.min_amplitude_std_deg;
  const bool strides_ok = q.n >= trust.min_strides;
  bool slope_ok = false;
  if (st.fit && std::isfinite(st.fit->slope) && st.fit->slope > 0 && std::isfinite(st.fit->slope_se)) {
    slope_ok = st.fit->slope_se / st.fit->slope <= trust.max_slope_rel_se;
  }
  // A few strides at one pace first: the offset of that pace, and a reference for "faster".
  constexpr std::size_t kFirstPaceStrides = 20;
  if (q.n < kFirstPaceStrides) {
    g.advice = "walk at your normal pace";
  } else if (!spread_ok) {
    // Ask for the speed the walk has least of: faster while the walker is in the lower half
    // of the range so far (or has not varied at all yet), otherwise slower.
    const double mid_deg = 0.5 * (q.amplitude_p10_deg + q.amplitude_p90_deg);
    const bool near_top = st.recent_amplitude_deg && span_deg >= 1.0 && *st.recent_amplitude_deg > mid_deg;
    g.advice = near_top ? "now walk slower" : "now walk faster";
  } else if (!strides_ok || !slope_ok) {
    g.advice = "keep walking, changing your speed now and then";
  } else {
    g.advice = "enough speed variety: stop with Ctrl-C (or walk on)";
    g.enough = true;
  }
  return g;
}

}  // namespace stepcal::app

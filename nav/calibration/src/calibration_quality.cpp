#include "stepcal/nav/calibration/calibration_quality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "stepcal/nav/calibration/robust.hpp"
#include "not_a_number.hpp"

namespace stepcal::nav::calibration {

namespace {
using detail::kNaN;

std::string fmt(const char* f, double a, double b = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}
}  // namespace

FitQuality quality_of(const std::vector<double>& x, const std::vector<double>& y, double slope, double offset,
                      double slope_se, double offset_se) {
  FitQuality q;
  const std::size_t n = std::min(x.size(), y.size());
  q.n = n;
  q.r2 = kNaN;
  q.slope_se = slope_se;
  q.offset_se = offset_se;
  if (n == 0) return q;
  q.amplitude_min_deg = *std::min_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
  q.amplitude_max_deg = *std::max_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double var = 0.0, rss = 0.0, tss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    var += (x[i] - mx) * (x[i] - mx);
    const double r = y[i] - (slope * x[i] + offset);
    rss += r * r;
    tss += (y[i] - my) * (y[i] - my);
  }
  q.amplitude_mean_deg = mx;
  q.amplitude_std_deg = std::sqrt(var / static_cast<double>(n));
  q.amplitude_p10_deg = quantile(x, 0.1);
  q.amplitude_p90_deg = quantile(x, 0.9);
  q.residual_rms_m = std::sqrt(rss / static_cast<double>(n));
  if (tss > 0.0) q.r2 = 1.0 - rss / tss;
  return q;
}

Trust assess_full(const FitQuality& q, double slope, const TrustOptions& o) {
  Trust t;
  bool speed = false;
  if (q.n < o.min_strides) {
    t.reasons.push_back(fmt("only %.0f usable strides (needs at least %.0f)", static_cast<double>(q.n),
                            static_cast<double>(o.min_strides)));
  }
  const double span = q.amplitude_p90_deg - q.amplitude_p10_deg;
  if (q.n > 0 && q.amplitude_std_deg < o.min_amplitude_std_deg) {
    t.reasons.push_back(fmt("the thigh swing varied too little: std of delta-theta %.2f deg (needs at least %.2f deg)",
                            q.amplitude_std_deg, o.min_amplitude_std_deg));
    speed = true;
  }
  if (q.n > 0 && span < o.min_amplitude_span_deg) {
    t.reasons.push_back(fmt("delta-theta spread over only %.1f deg between its 10th and 90th percentiles (needs %.1f deg)",
                            span, o.min_amplitude_span_deg));
    speed = true;
  }
  const double rel = std::abs(q.slope_se / slope);
  if (!(std::isfinite(rel) && rel <= o.max_slope_rel_se)) {
    t.reasons.push_back(fmt("the slope is uncertain: standard error %.1f %% of the slope (at most %.1f %%)",
                            100.0 * rel, 100.0 * o.max_slope_rel_se));
    speed = true;
  }
  if (!(slope >= o.min_slope_m_per_deg && slope <= o.max_slope_m_per_deg)) {
    t.reasons.push_back(fmt("slope %.4f m/deg is outside the human range %.3f", slope, o.min_slope_m_per_deg) +
                        fmt(" … %.3f m/deg", o.max_slope_m_per_deg));
  }
  t.trustworthy = t.reasons.empty();
  if (!t.trustworthy) {
    if (speed) {
      t.advice =
          "walk slower, then faster: for example two minutes each at about 4, 5 and 6 km/h (or 5, 6 and 7 km/h) on level "
          "ground, with both sensors on, then calibrate again";
    } else if (q.n < o.min_strides) {
      t.advice = "walk longer on level ground with both sensors on (at least a few minutes), then calibrate again";
    } else {
      t.advice = "check that both sensors are on the same leg and firmly attached, then calibrate again";
    }
  }
  return t;
}

}  // namespace stepcal::nav::calibration

#include "analysis/calibrate_walk.hpp"

#include <cmath>

#include <fmt/core.h>

#include "analysis/stored_walk_samples.hpp"
#include "exit_codes.hpp"

namespace stepcal::app {

namespace cal = nav::calibration;

namespace {

std::string joined(const std::vector<std::string>& parts) {
  std::string s;
  for (const auto& p : parts) s += (s.empty() ? "" : "; ") + p;
  return s;
}

}  // namespace

tl::expected<CalibrationOutcome, AnalysisError> calibrate_stored_walk(
    storage::Database& db, std::int64_t walk_id,
    const std::function<void(std::uint64_t done, std::uint64_t total)>& on_progress) {
  StoredAnalysisRequest rq;
  rq.modes = {cal::Mode::full};
  rq.tolerate_skips = false;  // a walk without foot data cannot be a calibration walk
  rq.use_profile = false;     // calibrate on this walk, whatever is stored
  rq.on_progress = on_progress;
  auto analysis = analyse_stored_walk(db, walk_id, rq);
  if (!analysis) return tl::unexpected(analysis.error());

  CalibrationOutcome out;
  out.analysis = std::move(*analysis);
  const cal::ModeRun& run = *out.analysis.run.modes.front().run;
  const cal::CalibrationResult& r = run.result;
  if (r.fit) {
    out.slope_m_per_deg = r.fit->slope;
    out.offset_m = r.fit->offset;
  }
  out.trustworthy = r.trust && r.trust->trustworthy;
  const cal::FitQuality& q = r.quality;
  if (!out.trustworthy) {
    const std::string why = r.trust ? joined(r.trust->reasons) : std::string("no fit was possible");
    const std::string what = r.trust && !r.trust->advice.empty() ? r.trust->advice : "record a calibration walk";
    out.verdict = fmt::format("Not trustworthy, so nothing was stored: {}. What to do: {}.", why, what);
    return out;
  }

  storage::Profile p;
  p.user_id = out.analysis.walk.user_id;
  p.method = storage::CalibrationMethod::full;
  p.slope_m_per_deg = *out.slope_m_per_deg;
  p.offset_m = *out.offset_m;
  p.n_strides = static_cast<std::int64_t>(q.n);
  p.dtheta_min_deg = q.amplitude_min_deg;
  p.dtheta_max_deg = q.amplitude_max_deg;
  auto finite = [](double v) { return std::isfinite(v) ? std::optional<double>(v) : std::nullopt; };
  p.r_squared = finite(q.r2);
  p.slope_se_m_per_deg = finite(q.slope_se);
  p.offset_se_m = finite(q.offset_se);
  p.residual_rms_m = finite(q.residual_rms_m);
  p.trustworthy = true;
  p.source_walk_id = walk_id;
  p.pocket_device_id = out.analysis.walk.pocket_device_id;
  auto stored = storage::add_profile(db, p);
  if (!stored) return tl::unexpected(storage_failure(stored.error()));
  out.stored = *stored;
  out.verdict = fmt::format("Trustworthy: {} strides with delta-theta from {:.1f} to {:.1f} deg (the walking speed "
                            "varied enough), R2 {:.3f}; stored as profile {}, which hybrid mode now uses for {}'s walks.",
                            q.n, q.amplitude_min_deg, q.amplitude_max_deg, q.r2, stored->id,
                            out.analysis.walk.user_name);
  return out;
}

}  // namespace stepcal::app

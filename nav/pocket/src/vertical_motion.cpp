#include "stepcal/nav/pocket/vertical_motion.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace stepcal::nav::pocket {

namespace {
// The reference is the mean of the newest kReferenceMean anchors: a constant (a line fitted
// to a few noisy cycle means and extrapolated over a flight of stairs drifted by more than
// a riser on the realistic building walks).
constexpr std::size_t kReferenceMean = 2;
constexpr double kUnknownMps = std::numeric_limits<double>::quiet_NaN();
}  // namespace

void VerticalMotion::push(std::int64_t t_ns, double a_up_mps2, bool still) {
  if (have_last_) {
    const double dt = 1e-9 * static_cast<double>(t_ns - last_ns_);
    v_ += 0.5 * (a_up_mps2 + a_prev_) * dt;
  }
  have_last_ = true;
  last_ns_ = t_ns;
  a_prev_ = a_up_mps2;
  if (still) {
    // At rest the velocity is zero: the integral starts again, and the rest is the anchor.
    v_ = 0.0;
    if (!was_still_) anchors_mps_.assign(1, 0.0);
  }
  was_still_ = still;
  hist_.push_back({t_ns, v_});
  while (!hist_.empty() && hist_.front().t_ns < t_ns - window_ns_) hist_.pop_front();
}

void VerticalMotion::reset() {
  anchors_mps_.clear();
  hist_.clear();
  v_ = 0.0;
  have_last_ = false;
  was_still_ = false;
}

std::optional<double> VerticalMotion::raw_integral(std::int64_t t0_ns, std::int64_t t1_ns, double* mean_v) const {
  if (hist_.empty() || t1_ns <= t0_ns || hist_.front().t_ns > t0_ns || hist_.back().t_ns < t1_ns) return std::nullopt;
  double sum = 0.0;
  const Sample* prev = nullptr;
  // The history is in time order: start at t0 rather than at its oldest sample.
  auto it = std::lower_bound(hist_.begin(), hist_.end(), t0_ns,
                             [](const Sample& s, std::int64_t t) { return s.t_ns < t; });
  for (; it != hist_.end() && it->t_ns <= t1_ns; ++it) {
    if (prev != nullptr) sum += 0.5 * (it->v_mps + prev->v_mps) * 1e-9 * static_cast<double>(it->t_ns - prev->t_ns);
    prev = &*it;
  }
  if (mean_v != nullptr) *mean_v = sum / (1e-9 * static_cast<double>(t1_ns - t0_ns));
  return sum;
}

double VerticalMotion::reference_mps() const {
  if (anchors_mps_.empty()) return kUnknownMps;
  double sum = 0.0;
  for (const double v : anchors_mps_) sum += v;
  return sum / static_cast<double>(anchors_mps_.size());
}

std::optional<double> VerticalMotion::rise_m(std::int64_t t0_ns, std::int64_t t1_ns) const {
  if (anchors_mps_.empty()) return std::nullopt;
  const auto raw = raw_integral(t0_ns, t1_ns, nullptr);
  if (!raw) return std::nullopt;
  return *raw - reference_mps() * 1e-9 * static_cast<double>(t1_ns - t0_ns);
}

void VerticalMotion::level_cycle(std::int64_t t0_ns, std::int64_t t1_ns) {
  double mean_v = 0.0;
  if (!raw_integral(t0_ns, t1_ns, &mean_v)) return;
  anchors_mps_.push_back(mean_v);
  while (anchors_mps_.size() > kReferenceMean) anchors_mps_.pop_front();
}

}  // namespace stepcal::nav::pocket

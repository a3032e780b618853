#include "stepcal/nav/calibration/offset_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stepcal/nav/calibration/robust.hpp"
#include "not_a_number.hpp"

namespace stepcal::nav::calibration {

namespace {
using detail::kNaN;
}  // namespace

OffsetEstimator::OffsetEstimator(double slope, double prior, const OutlierOptions& outliers)
    : slope_(slope), prior_(prior), o_(outliers) {
  warming_ = o_.warmup > 0;
}

void OffsetEstimator::restart(double prior) {
  prior_ = prior;
  warming_ = o_.warmup > 0;
  warm_.clear();
  warm_ids_.clear();
  k_ = 0;
  b_ = 0.0;
  m2_ = 0.0;
}

void OffsetEstimator::count(double r) {
  ++k_;
  const double k = static_cast<double>(k_);
  const double b_old = b_;
  b_ = b_old * (k - 1.0) / k + r / k;  // Eq. 2
  m2_ += (r - b_old) * (r - b_);
}

void OffsetEstimator::finish_warmup() {
  warming_ = false;
  if (warm_.empty()) return;
  const double m = median(warm_);
  const double scale = std::max(warm_.size() >= 3 ? mad_sigma(warm_) : 0.0, o_.sigma_floor_m);
  for (std::size_t i = 0; i < warm_.size(); ++i) {
    if (std::abs(warm_[i] - m) <= o_.k * scale) {
      count(warm_[i]);
    } else {
      ++rejected_;
      rejected_ids_.push_back(warm_ids_[i]);
    }
  }
  warm_.clear();
  warm_ids_.clear();
}

std::vector<int> OffsetEstimator::take_rejected_ids() {
  std::vector<int> out;
  out.swap(rejected_ids_);
  return out;
}

AddResult OffsetEstimator::add(double amplitude_deg, double length_m, int id) {
  return add_residual(length_m - slope_ * amplitude_deg, id);
}

AddResult OffsetEstimator::add_residual(double r, int id) {
  if (warming_) {
    warm_.push_back(r);
    warm_ids_.push_back(id);
    if (static_cast<int>(warm_.size()) >= o_.warmup) finish_warmup();
    return AddResult::pending;
  }
  if (k_ >= 1) {
    const double sd = k_ >= 2 ? std::sqrt(m2_ / static_cast<double>(k_ - 1)) : 0.0;
    if (std::abs(r - b_) > o_.k * std::max(sd, o_.sigma_floor_m)) {
      ++rejected_;
      rejected_ids_.push_back(id);
      return AddResult::rejected;
    }
  }
  count(r);
  return AddResult::accepted;
}

void OffsetEstimator::flush() {
  if (warming_) finish_warmup();
}

OffsetStatus OffsetEstimator::status() const {
  OffsetStatus s;
  s.n = k_;
  s.offset_m = k_ > 0 ? b_ : prior_;
  if (k_ >= 2) {
    s.residual_sd_m = std::sqrt(m2_ / static_cast<double>(k_ - 1));
    s.se_m = s.residual_sd_m / std::sqrt(static_cast<double>(k_));
  } else {
    s.residual_sd_m = s.se_m = kNaN;
  }
  return s;
}

OffsetStatus offset_batch(const std::vector<double>& amp, const std::vector<double>& len, double slope,
                          const OutlierOptions& o, std::vector<bool>* kept_out) {
  const std::size_t n = std::min(amp.size(), len.size());
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = len[i] - slope * amp[i];
  std::vector<bool> kept(n, false);
  double center = median(r);
  double scale = std::max(n >= 3 ? mad_sigma(r) : 0.0, o.sigma_floor_m);
  for (int iter = 0; iter < 20; ++iter) {
    std::vector<bool> now(n);
    for (std::size_t i = 0; i < n; ++i) now[i] = std::abs(r[i] - center) <= o.k * scale;
    if (iter > 0 && now == kept) break;
    kept = now;
    // The kept residuals' mean and standard deviation become the next centre and scale.
    double sum = 0.0;
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (kept[i]) {
        sum += r[i];
        ++m;
      }
    }
    if (m == 0) break;
    const double mean = sum / static_cast<double>(m);
    double sum2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (kept[i]) sum2 += (r[i] - mean) * (r[i] - mean);
    }
    center = mean;
    scale = std::max(m >= 2 ? std::sqrt(sum2 / static_cast<double>(m - 1)) : 0.0, o.sigma_floor_m);
  }
  // Eq. 2 over the kept residuals, in order.
  OffsetEstimator e(slope, 0.0, OutlierOptions{0, std::numeric_limits<double>::infinity(), o.sigma_floor_m});
  for (std::size_t i = 0; i < n; ++i) {
    if (kept[i]) e.add(amp[i], len[i]);
  }
  if (kept_out) *kept_out = kept;
  return e.status();
}

}  // namespace stepcal::nav::calibration

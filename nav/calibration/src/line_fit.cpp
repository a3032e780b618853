#include "stepcal/nav/calibration/line_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "not_a_number.hpp"

namespace stepcal::nav::calibration {

namespace {

using detail::kNaN;

std::optional<LineEstimate> make_estimate(std::size_t n, double mx, double my, double sxx, double sxy, double syy) {
  if (n < 2 || !(sxx > 0.0)) return std::nullopt;
  LineEstimate e;
  e.n = n;
  e.slope = sxy / sxx;
  e.offset = my - e.slope * mx;
  e.x_mean = mx;
  const double dn = static_cast<double>(n);
  e.x_std = std::sqrt(sxx / dn);
  const double rss = std::max(0.0, syy - sxy * sxy / sxx);
  e.r2 = syy > 0.0 ? (sxy * sxy) / (sxx * syy) : kNaN;
  e.residual_rms = std::sqrt(rss / dn);
  if (n > 2) {
    const double s = std::sqrt(rss / (dn - 2.0));
    e.residual_sd = s;
    e.slope_se = s / std::sqrt(sxx);
    e.offset_se = s * std::sqrt(1.0 / dn + mx * mx / sxx);
  } else {
    e.residual_sd = e.slope_se = e.offset_se = kNaN;
  }
  return e;
}

}  // namespace

void LineFit::add(double x, double y) {
  ++n_;
  const double dn = static_cast<double>(n_);
  const double dx = x - mx_;
  const double dy = y - my_;
  mx_ += dx / dn;
  my_ += dy / dn;
  sxx_ += dx * (x - mx_);
  sxy_ += dx * (y - my_);
  syy_ += dy * (y - my_);
}

std::optional<LineEstimate> LineFit::estimate() const { return make_estimate(n_, mx_, my_, sxx_, sxy_, syy_); }

double LineFit::residual(double x, double y) const {
  if (!(sxx_ > 0.0)) return y - my_;
  const double a = sxy_ / sxx_;
  return y - (my_ + a * (x - mx_));
}

std::optional<LineEstimate> fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return std::nullopt;
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(n);
  my /= static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - mx;
    const double dy = y[i] - my;
    sxx += dx * dx;
    sxy += dx * dy;
    syy += dy * dy;
  }
  return make_estimate(n, mx, my, sxx, sxy, syy);
}

std::optional<LineEstimate> fit_line_raw_sums(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n < 2) return std::nullopt;
  long double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto xi = static_cast<long double>(x[i]);
    const auto yi = static_cast<long double>(y[i]);
    sx += xi;
    sy += yi;
    sxx += xi * xi;
    sxy += xi * yi;
    syy += yi * yi;
  }
  const long double dn = static_cast<long double>(n);
  const long double den = dn * sxx - sx * sx;  // Eq. 4–5's denominator
  if (!(den > 0)) return std::nullopt;
  const double a = static_cast<double>((dn * sxy - sx * sy) / den);  // Eq. 4
  const double b = static_cast<double>((sxx * sy - sxy * sx) / den);  // Eq. 5
  auto e = make_estimate(n, static_cast<double>(sx / dn), static_cast<double>(sy / dn),
                         static_cast<double>(sxx - sx * sx / dn), static_cast<double>(sxy - sx * sy / dn),
                         static_cast<double>(syy - sy * sy / dn));
  if (e) {
    e->slope = a;
    e->offset = b;
  }
  return e;
}

}  // namespace stepcal::nav::calibration

// The estimators of nav/calibration: Eq. 4–5 with stable sums (online = batch = the
// paper's formula), Eq. 2, the outlier rule, quality and trust.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "stepcal/nav/calibration/calibration_quality.hpp"
#include "stepcal/nav/calibration/full_fit.hpp"
#include "stepcal/nav/calibration/line_fit.hpp"
#include "stepcal/nav/calibration/offset_estimator.hpp"
#include "stepcal/nav/calibration/robust.hpp"

namespace cal = stepcal::nav::calibration;

namespace {

struct Data {
  std::vector<double> x, y;
};

// Strides of a user with s = a·Δθ + b + e at three speeds (Δθ around 42, 45, 48°).
Data strides(double a, double b, int n, double noise_m, std::uint64_t seed, double spread_deg = 3.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> jitter(0.0, 0.6), e(0.0, noise_m);
  Data d;
  for (int i = 0; i < n; ++i) {
    const double x = 45.0 + spread_deg * ((3 * i / n) - 1) + jitter(rng);
    d.x.push_back(x);
    d.y.push_back(a * x + b + e(rng));
  }
  return d;
}

}  // namespace

TEST_CASE("Eq. 4–5: online (Welford), two-pass batch and the paper's raw-sum formula agree") {
  const Data d = strides(0.0288, 0.1, 300, 0.03, 1);
  cal::LineFit online;
  for (std::size_t i = 0; i < d.x.size(); ++i) online.add(d.x[i], d.y[i]);
  const auto o = online.estimate();
  const auto b = cal::fit_line(d.x, d.y);
  const auto raw = cal::fit_line_raw_sums(d.x, d.y);
  REQUIRE(o);
  REQUIRE(b);
  REQUIRE(raw);
  CHECK(o->slope == doctest::Approx(b->slope).epsilon(1e-12).scale(0));
  CHECK(o->offset == doctest::Approx(b->offset).epsilon(1e-12).scale(0));
  CHECK(b->slope == doctest::Approx(raw->slope).epsilon(1e-9).scale(0));
  CHECK(b->offset == doctest::Approx(raw->offset).epsilon(1e-9).scale(0));
  CHECK(o->r2 == doctest::Approx(b->r2).epsilon(1e-10).scale(0));
  CHECK(o->slope_se == doctest::Approx(b->slope_se).epsilon(1e-9).scale(0));
  CHECK(o->offset_se == doctest::Approx(b->offset_se).epsilon(1e-9).scale(0));
  // The estimate is right and its standard errors are honest.
  CHECK(std::abs(b->slope - 0.0288) < 4.0 * b->slope_se);
  CHECK(std::abs(b->offset - 0.1) < 4.0 * b->offset_se);
  CHECK(b->residual_sd == doctest::Approx(0.03).epsilon(0.15).scale(0));
  CHECK(b->n == 300);
}

TEST_CASE("the centred sums stay exact where the raw sums of Eq. 4–5 lose their digits") {
  // Δθ with a large common part and a tiny spread (e.g. a bias in the pitch reference):
  // n·Σx² and (Σx)² agree in their first ~14 digits.
  Data d;
  for (int i = 0; i < 200; ++i) {
    const double x = 1.0e6 + 0.01 * (i % 10);
    d.x.push_back(x);
    d.y.push_back(0.05 * x - 49999.0 + 1e-4 * ((i * 7) % 3 - 1));
  }
  cal::LineFit online;
  for (std::size_t i = 0; i < d.x.size(); ++i) online.add(d.x[i], d.y[i]);
  const auto o = online.estimate();
  const auto b = cal::fit_line(d.x, d.y);
  REQUIRE(o);
  REQUIRE(b);
  CHECK(o->slope == doctest::Approx(0.05).epsilon(0.01).scale(0));
  CHECK(b->slope == doctest::Approx(0.05).epsilon(0.01).scale(0));
  // Plain double raw sums (what Eq. 4–5 computed naively gives) are far off here.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < d.x.size(); ++i) {
    sx += d.x[i];
    sy += d.y[i];
    sxx += d.x[i] * d.x[i];
    sxy += d.x[i] * d.y[i];
  }
  const double n = 200.0;
  const double naive = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  CHECK(std::abs(naive - 0.05) > 0.01);
}

TEST_CASE("no spread in Δθ: no slope, and Eq. 2 still gives the offset") {
  cal::LineFit f;
  for (int i = 0; i < 10; ++i) f.add(45.0, 1.4 + 0.01 * i);
  CHECK_FALSE(f.estimate());
  cal::OffsetEstimator e(0.05, -0.6, cal::OutlierOptions{0, 3.5, 0.03});
  for (int i = 0; i < 10; ++i) e.add(45.0, 1.4 + 0.01 * i);
  CHECK(e.status().offset_m == doctest::Approx(1.445 - 0.05 * 45.0));
}

TEST_CASE("Eq. 2 is the running mean of s_f − a·Δθ, online equal to batch") {
  const Data d = strides(0.05, -0.7, 200, 0.03, 2);
  cal::OutlierOptions o;
  cal::OffsetEstimator e(0.05, -0.6, o);
  CHECK(e.status().offset_m == -0.6);  // the prior before any stride
  for (std::size_t i = 0; i < d.x.size(); ++i) e.add(d.x[i], d.y[i]);
  e.flush();
  double mean = 0.0;
  for (std::size_t i = 0; i < d.x.size(); ++i) mean += (d.y[i] - 0.05 * d.x[i]) / static_cast<double>(d.x.size());
  const auto batch = cal::offset_batch(d.x, d.y, 0.05, o);
  CHECK(e.rejected() == 0);
  CHECK(e.status().n == 200);
  CHECK(e.status().offset_m == doctest::Approx(mean).epsilon(1e-12).scale(0));
  CHECK(batch.offset_m == doctest::Approx(mean).epsilon(1e-12).scale(0));
  CHECK(e.status().se_m == doctest::Approx(0.03 / std::sqrt(200.0)).epsilon(0.2).scale(0));
}

TEST_CASE("one bad stride cannot move the estimates (outlier rule)") {
  Data d = strides(0.0288, 0.1, 300, 0.03, 3);
  const auto clean = cal::full_fit_batch(d.x, d.y, {});
  REQUIRE(clean.fit);
  for (std::size_t bad : {5U, 150U}) {  // during the warm-up and later
    for (double len : {4.5, 0.2}) {
      Data dd = d;
      dd.y[bad] = len;  // a foot-INS glitch or a stumble
      cal::FullFit online({});
      for (std::size_t i = 0; i < dd.x.size(); ++i) online.add(dd.x[i], dd.y[i], static_cast<int>(i));
      online.flush();
      const auto ids = online.take_rejected_ids();
      const auto batch = cal::full_fit_batch(dd.x, dd.y, {});
      REQUIRE(online.estimate());
      REQUIRE(batch.fit);
      CHECK(std::find(ids.begin(), ids.end(), static_cast<int>(bad)) != ids.end());
      CHECK_FALSE(batch.kept[bad]);
      CHECK(online.estimate()->slope == doctest::Approx(clean.fit->slope).epsilon(0.01).scale(0));
      CHECK(batch.fit->slope == doctest::Approx(clean.fit->slope).epsilon(0.01).scale(0));
      // Without the rule the same stride moves the slope by far more.
      const auto plain = cal::fit_line(dd.x, dd.y);
      CHECK(std::abs(plain->slope - clean.fit->slope) > 5.0 * std::abs(batch.fit->slope - clean.fit->slope));
      cal::OffsetEstimator off(0.0288, 0.0, {});
      for (std::size_t i = 0; i < dd.x.size(); ++i) off.add(dd.x[i], dd.y[i], static_cast<int>(i));
      off.flush();
      const auto off_ids = off.take_rejected_ids();
      CHECK(std::find(off_ids.begin(), off_ids.end(), static_cast<int>(bad)) != off_ids.end());
    }
  }
}

TEST_CASE("online full calibration with the outlier rule agrees with the batch fit") {
  Data d = strides(0.045, -0.5, 400, 0.03, 4);
  std::mt19937_64 rng(9);
  std::uniform_int_distribution<std::size_t> pick(0, d.x.size() - 1);
  for (int k = 0; k < 12; ++k) d.y[pick(rng)] += (k % 2 ? 0.5 : -0.4);  // 3 % bad strides
  cal::FullFit online({});
  for (std::size_t i = 0; i < d.x.size(); ++i) online.add(d.x[i], d.y[i]);
  online.flush();
  const auto batch = cal::full_fit_batch(d.x, d.y, {});
  REQUIRE(online.estimate());
  REQUIRE(batch.fit);
  const double se = batch.fit->slope_se;
  CHECK(std::abs(online.estimate()->slope - batch.fit->slope) < 0.25 * se);
  CHECK(std::abs(online.estimate()->offset - batch.fit->offset) < 0.25 * batch.fit->offset_se);
  CHECK(online.rejected() >= 12);
  CHECK(batch.rejected >= 12);
  CHECK(std::abs(batch.fit->slope - 0.045) < 4.0 * se);
}

TEST_CASE("a full calibration without speed variety is untrustworthy, with the reason and what to do") {
  // One speed: Δθ spreads only by the stride-to-stride jitter (≈ 0.6°).
  const Data one_speed = strides(0.05, -0.6, 300, 0.03, 5, 0.0);
  const auto f1 = cal::fit_line(one_speed.x, one_speed.y);
  REQUIRE(f1);
  const auto q1 = cal::quality_of(one_speed.x, one_speed.y, f1->slope, f1->offset, f1->slope_se, f1->offset_se);
  const auto t1 = cal::assess_full(q1, f1->slope, {});
  CHECK_FALSE(t1.trustworthy);
  REQUIRE_FALSE(t1.reasons.empty());
  CHECK(t1.reasons.front().find("varied too little") != std::string::npos);
  CHECK(t1.advice.find("walk slower, then faster") != std::string::npos);

  // Three speeds: trustworthy.
  const Data three = strides(0.05, -0.6, 300, 0.03, 6, 3.0);
  const auto f3 = cal::fit_line(three.x, three.y);
  const auto q3 = cal::quality_of(three.x, three.y, f3->slope, f3->offset, f3->slope_se, f3->offset_se);
  const auto t3 = cal::assess_full(q3, f3->slope, {});
  CHECK(t3.trustworthy);
  CHECK(t3.reasons.empty());
  CHECK(t3.advice.empty());
  CHECK(q3.n == 300);
  CHECK(q3.amplitude_p90_deg - q3.amplitude_p10_deg > 4.0);
  CHECK(q3.r2 == doctest::Approx(f3->r2).epsilon(1e-9).scale(0));
  CHECK(q3.residual_rms_m == doctest::Approx(f3->residual_rms).epsilon(1e-9).scale(0));

  // Too few strides, and a slope no human has.
  const Data few(strides(0.05, -0.6, 12, 0.03, 7, 3.0));
  const auto ff = cal::fit_line(few.x, few.y);
  const auto qf = cal::quality_of(few.x, few.y, ff->slope, ff->offset, ff->slope_se, ff->offset_se);
  const auto tf = cal::assess_full(qf, ff->slope, {});
  CHECK_FALSE(tf.trustworthy);
  CHECK(tf.reasons.front().find("usable strides") != std::string::npos);
  const auto tneg = cal::assess_full(q3, -0.01, {});
  CHECK_FALSE(tneg.trustworthy);
}

TEST_CASE("robust helpers: quantiles, MAD, Theil–Sen") {
  CHECK(cal::quantile({1, 2, 3, 4}, 0.75) == doctest::Approx(3.25));
  CHECK(cal::median({5, 1, 3}) == 3.0);
  CHECK(std::isnan(cal::median({})));
  CHECK(cal::mad_sigma({1, 1, 1, 1, 100}) == 0.0);
  std::vector<double> x, y;
  for (int i = 0; i < 30; ++i) {
    x.push_back(i);
    y.push_back(2.0 * i + 1.0);
  }
  y[3] = 500.0;
  y[17] = -200.0;
  const auto ts = cal::theil_sen(x, y);
  REQUIRE(ts);
  CHECK(ts->slope == doctest::Approx(2.0));
  CHECK(ts->offset == doctest::Approx(1.0));
}

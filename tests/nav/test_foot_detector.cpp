// Zero-velocity detection: the statistic's documented scaling with noise, window and
// rate; every detector separates still from moving; the defaults find every stance of
// a simulated walk at 60 Hz … 1 kHz; the stance gate's hysteresis and minimum duration;
// the still alignment.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "stepcal/nav/foot/alignment.hpp"
#include "stepcal/nav/foot/stance_gate.hpp"
#include "stepcal/nav/foot/zero_velocity_detector.hpp"
#include "stepcal/nav/rotation.hpp"
#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal;
using namespace stepcal::nav::foot;

namespace {

constexpr double kG = 9.81;

std::vector<double> statistics(ZeroVelocityDetector& d, const std::vector<Eigen::Vector3d>& f,
                               const std::vector<Eigen::Vector3d>& w) {
  std::vector<double> t;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (auto s = d.push(f[i], w[i])) t.push_back(*s);
  }
  d.flush(t);
  return t;
}

}  // namespace

TEST_CASE("the window is the odd sample count nearest window_s x rate, at least 3") {
  DetectorOptions o;  // 0.04 s
  CHECK(ZeroVelocityDetector::window_samples(o, 60.0) == 3);
  CHECK(ZeroVelocityDetector::window_samples(o, 100.0) == 5);
  CHECK(ZeroVelocityDetector::window_samples(o, 400.0) == 17);
  CHECK(ZeroVelocityDetector::window_samples(o, 820.0) == 33);
  CHECK(ZeroVelocityDetector::window_samples(o, 1000.0) == 41);
  CHECK(ZeroVelocityDetector::window_samples(o, 20.0) == 3);
}

TEST_CASE("at rest the statistic is 3 sg^2/w0^2 + (3 - 2/W) sa^2/a0^2: the documented noise floor") {
  // The documented scaling: sensor noise adds its per-sample variance over the rest
  // levels. GLRT compares each f with g along the window's mean direction: the radial
  // part keeps its whole variance, the two horizontal ones lose the 1/W of the mean.
  DetectorOptions o;
  std::mt19937_64 rng(5);
  const double sa = 0.05, sg = 0.5 * nav::kRadPerDeg;  // a noisy MEMS at 1 kHz
  std::normal_distribution<double> na(0.0, sa), ng(0.0, sg);
  std::vector<Eigen::Vector3d> f(20000), w(20000);
  for (std::size_t i = 0; i < f.size(); ++i) {
    f[i] = Eigen::Vector3d(na(rng), na(rng), kG + na(rng));
    w[i] = Eigen::Vector3d(ng(rng), ng(rng), ng(rng));
  }
  const double expected_are = 3 * sg * sg / (o.gyr_level_radps * o.gyr_level_radps);
  for (int window : {3, 11, 41}) {
    for (DetectorKind kind : {DetectorKind::glrt, DetectorKind::are}) {
      o.kind = kind;
      ZeroVelocityDetector d(o, kG, window);
      const auto t = statistics(d, f, w);
      REQUIRE(t.size() == f.size());
      double mean = 0;
      for (double v : t) mean += v;
      mean /= static_cast<double>(t.size());
      const double expected_glrt = 3 * sg * sg / (o.gyr_level_radps * o.gyr_level_radps) +
                                   (3.0 - 2.0 / window) * sa * sa / (o.acc_level_mps2 * o.acc_level_mps2);
      const double expected = kind == DetectorKind::glrt ? expected_glrt : expected_are;
      CAPTURE(window);
      CAPTURE(detector_kind_name(kind));
      CHECK(mean == doctest::Approx(expected).epsilon(0.05).scale(0.0));  // relative: the values are ~0.005
      CHECK(mean < 0.01);  // far below the threshold of 1: rest stays rest at any rate
    }
  }
}

TEST_CASE("every detector tells rest from motion") {
  // Half a second still, then a foot-like motion: rotating at 120 °/s while the specific
  // force swings by ±6 m/s² at 8 Hz (swing accelerations have most of their power at
  // 5–20 Hz).
  std::vector<Eigen::Vector3d> f, w;
  const double rate = 200.0;
  for (int i = 0; i < 200; ++i) {
    const double t = i / rate;
    const bool moving = i >= 100;
    const double a = moving ? 6.0 * std::sin(2 * nav::kPi * 8.0 * t) : 0.0;
    f.emplace_back(a, 0.5 * a, kG + a);
    w.emplace_back(0.0, moving ? 120.0 * nav::kRadPerDeg : 0.0, 0.0);
  }
  for (DetectorKind kind : {DetectorKind::glrt, DetectorKind::are, DetectorKind::mv, DetectorKind::mag}) {
    DetectorOptions o;
    o.kind = kind;
    ZeroVelocityDetector d(o, kG, ZeroVelocityDetector::window_samples(o, rate));
    const auto t = statistics(d, f, w);
    CAPTURE(detector_kind_name(kind));
    REQUIRE(t.size() == f.size());
    for (int i = 0; i < 90; ++i) CHECK(t[static_cast<std::size_t>(i)] < 1e-9);
    int moving = 0;
    for (int i = 120; i < 200; ++i) moving += t[static_cast<std::size_t>(i)] > 1.0 ? 1 : 0;
    // The acceleration-only detectors miss the zero crossings of the swing signal.
    CHECK(moving >= (kind == DetectorKind::glrt || kind == DetectorKind::are ? 80 : 50));
  }
}

TEST_CASE("the default GLRT finds every still stance of a walk and no mid-swing, 60 Hz to 1 kHz") {
  sim::WalkOptions wo;
  wo.seed = 4;
  auto walk = sim::make_walk(*sim::builtin_route("corridor"), *sim::user_preset(3), wo);
  REQUIRE(walk.has_value());
  const std::int64_t end_ns = 90'000'000'000;  // 90 s: ~60 strides
  for (double rate : {60.0, 100.0, 400.0, 1000.0}) {
    sim::SimulatedImu imu(walk->foot(), sim::ImuErrorModel::mtw(), 4, 1);
    DetectorOptions o;
    const int window = ZeroVelocityDetector::window_samples(o, rate);
    ZeroVelocityDetector det(o, 9.8062, window);
    StanceGate gate(o.threshold, o.exit_threshold, std::max(1, static_cast<int>(std::lround(o.min_stance_s * rate))));
    const std::int64_t dt = std::llround(1e9 / rate);
    std::vector<std::int64_t> times;
    std::vector<bool> stance;
    for (std::int64_t t = dt; t <= end_ns; t += dt) {
      const auto m = imu.measure(t, dt);
      times.push_back(t);
      if (auto s = det.push(m.acc_mps2, m.gyr_radps)) gate.push(*s);
      while (gate.has_decision()) stance.push_back(gate.pop_decision());
    }
    std::vector<double> rest;
    det.flush(rest);
    for (double s : rest) gate.push(s);
    gate.flush();
    while (gate.has_decision()) stance.push_back(gate.pop_decision());
    REQUIRE(stance.size() == times.size());
    // Still intervals (shrunk by the window's half width at each end) must be stance;
    // the middle third of every swing must be motion.
    std::size_t still = 0, still_hit = 0, swing = 0, swing_hit = 0;
    const std::int64_t margin = (window / 2 + 1) * dt;
    for (const auto& st : walk->stances()) {
      for (std::size_t i = 0; i < times.size(); ++i) {
        if (times[i] >= st.start_ns + margin && times[i] <= st.end_ns - margin && times[i] < end_ns) {
          ++still;
          if (stance[i]) ++still_hit;
        }
      }
    }
    for (const auto& s : walk->strides()) {
      const std::int64_t a = s.toe_off_ns + (s.heel_strike_ns - s.toe_off_ns) / 3;
      const std::int64_t b = s.heel_strike_ns - (s.heel_strike_ns - s.toe_off_ns) / 3;
      for (std::size_t i = 0; i < times.size(); ++i) {
        if (times[i] >= a && times[i] <= b) {
          ++swing;
          if (stance[i]) ++swing_hit;
        }
      }
    }
    std::printf("%4.0f Hz (W = %d): %zu of %zu still samples in stance, %zu of %zu mid-swing samples\n", rate, window,
                still_hit, still, swing_hit, swing);
    CAPTURE(rate);
    CHECK(still > 100);
    CHECK(static_cast<double>(still_hit) >= 0.99 * static_cast<double>(still));
    CHECK(swing > 100);
    CHECK(swing_hit == 0);
  }
}

TEST_CASE("stance gate: minimum duration, hysteresis, decisions in order, flush") {
  SUBCASE("runs shorter than the minimum are motion") {
    StanceGate g(1.0, 1.0, 4);
    const double t[] = {5, 0.1, 0.1, 0.1, 5, 0.1, 0.1, 0.1, 0.1, 0.1, 5};
    std::vector<bool> d;
    for (double v : t) {
      g.push(v);
      while (g.has_decision()) d.push_back(g.pop_decision());
    }
    g.flush();
    while (g.has_decision()) d.push_back(g.pop_decision());
    const std::vector<bool> expected = {false, false, false, false, false, true, true, true, true, true, false};
    CHECK(d == expected);
  }
  SUBCASE("hysteresis: once in stance, values between the thresholds stay stance") {
    StanceGate g(1.0, 2.0, 1);
    const double t[] = {1.5, 0.5, 1.5, 1.9, 2.1, 1.5, 0.9};
    std::vector<bool> d;
    for (double v : t) {
      g.push(v);
      while (g.has_decision()) d.push_back(g.pop_decision());
    }
    const std::vector<bool> expected = {false, true, true, true, false, false, true};
    CHECK(d == expected);
  }
  SUBCASE("a run cut off by the end of the data shorter than the minimum is motion") {
    StanceGate g(1.0, 1.0, 10);
    for (int i = 0; i < 5; ++i) g.push(0.0);
    CHECK_FALSE(g.has_decision());
    g.flush();
    int n = 0;
    while (g.has_decision()) {
      CHECK_FALSE(g.pop_decision());
      ++n;
    }
    CHECK(n == 5);
  }
}

TEST_CASE("alignment: roll and pitch from gravity, yaw given or from the magnetometer, gyro bias") {
  const double roll = 12.0 * nav::kRadPerDeg, pitch = -25.0 * nav::kRadPerDeg, yaw = 40.0 * nav::kRadPerDeg;
  const Eigen::Quaterniond q = nav::quat_from_euler(roll, pitch, yaw);
  // Earth field: north and 64° down; declination 4° east.
  const double decl = 4.0 * nav::kRadPerDeg, incl = 64.0 * nav::kRadPerDeg;
  const Eigen::Vector3d m_n(std::cos(incl) * std::sin(decl), std::cos(incl) * std::cos(decl), -std::sin(incl));
  StillAccumulator still;
  for (int i = 0; i < 100; ++i) {
    nav::ImuSample s;
    s.t_ns = i * 10'000'000;
    s.acc_mps2 = q.conjugate() * Eigen::Vector3d(0, 0, kG);
    s.gyr_radps = Eigen::Vector3d(0.01, -0.02, 0.005);
    s.mag_b = q.conjugate() * m_n * 48.0;
    still.add(s);
  }
  AlignmentOptions o;
  o.initial_yaw_deg = 40.0;
  auto a = align(still, o, kG);
  REQUIRE(a.has_value());
  CHECK(a->q_nb.angularDistance(q) < 1e-9);
  CHECK((a->gyr_bias_radps - Eigen::Vector3d(0.01, -0.02, 0.005)).norm() < 1e-12);
  CHECK_FALSE(a->yaw_from_mag);

  o.initial_yaw_deg = 0.0;
  o.yaw_from_mag = true;
  o.mag_declination_deg = 4.0;
  a = align(still, o, kG);
  REQUIRE(a.has_value());
  CHECK(a->yaw_from_mag);
  CHECK(a->yaw_rad * nav::kDegPerRad == doctest::Approx(40.0).epsilon(1e-9).scale(0));
  CHECK(a->q_nb.angularDistance(q) < 1e-9);

  SUBCASE("an accelerometer in g is refused with the fix") {
    StillAccumulator g_units;
    nav::ImuSample s;
    s.acc_mps2 = Eigen::Vector3d(0.0, 0.0, 1.0);
    g_units.add(s);
    auto r = align(g_units, AlignmentOptions{}, kG);
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().code == nav::NavErrc::implausible_sample);
    CHECK(r.error().message.find("look like g") != std::string::npos);
  }
  SUBCASE("yaw from the magnetometer without one is refused") {
    StillAccumulator no_mag;
    nav::ImuSample s;
    s.acc_mps2 = Eigen::Vector3d(0.0, 0.0, kG);
    no_mag.add(s);
    AlignmentOptions m;
    m.yaw_from_mag = true;
    auto r = align(no_mag, m, kG);
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().code == nav::NavErrc::no_alignment);
  }
}

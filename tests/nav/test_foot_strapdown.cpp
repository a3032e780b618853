// Strapdown mechanization: exact at rest, exact for a constant rotation at swing rates,
// second-order accurate for coning and for a real swing (the walker's foot at
// 500–900 °/s), and the coning term matters there. Gravity model values.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>

#include "stepcal/nav/foot/strapdown.hpp"
#include "stepcal/nav/gravity.hpp"
#include "stepcal/nav/rotation.hpp"
#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal;
using nav::foot::NavState;
using nav::foot::Strapdown;

namespace {

constexpr double kG = 9.81;

// Integrates ideal interval-mean samples of a trajectory (the simulated IMU with no
// errors) from t0 to t1 at `rate_hz`; returns the attitude [deg] and position [m] error.
struct Err {
  double att_deg = 0.0;
  double pos_m = 0.0;
  double max_rate_dps = 0.0;
};

Err integrate(const sim::ImuTrajectory& tr, std::int64_t t0, std::int64_t t1, double rate_hz, bool coning = true) {
  sim::ImuErrorModel model = sim::ImuErrorModel::ideal();
  model.gravity_override_mps2 = kG;
  model.internal_rate_hz = 20000.0;
  sim::SimulatedImu imu(tr, model, 1);
  const auto x0 = tr.at(t0);
  NavState x;
  x.t_ns = t0;
  x.q_nb = x0.q_nb;
  x.v_n = x0.v_n;
  x.p_n = x0.p_n;
  Strapdown sd(kG);
  const std::int64_t dt = std::llround(1e9 / rate_hz);
  Err e;
  for (std::int64_t t = t0 + dt; t <= t1; t += dt) {
    const auto m = imu.measure(t, dt);
    if (!coning) sd.reset_history();
    sd.step(x, m.gyr_radps, m.acc_mps2, static_cast<double>(dt) * 1e-9);
    e.max_rate_dps = std::max(e.max_rate_dps, m.gyr_radps.norm() * nav::kDegPerRad);
    const auto tru = tr.at(t);
    e.att_deg = std::max(e.att_deg, x.q_nb.angularDistance(tru.q_nb) * nav::kDegPerRad);
    e.pos_m = std::max(e.pos_m, (x.p_n - tru.p_n).norm());
  }
  return e;
}

}  // namespace

TEST_CASE("normal gravity matches the published WGS-84 values") {
  CHECK(nav::normal_gravity_mps2(0.0, 0.0) == doctest::Approx(9.7803253359).epsilon(1e-10).scale(0));
  CHECK(nav::normal_gravity_mps2(90.0, 0.0) == doctest::Approx(9.8321849378).epsilon(1e-10).scale(0));
  CHECK(nav::normal_gravity_mps2(45.0, 0.0) == doctest::Approx(9.80620).epsilon(1e-5).scale(0));
  // Free-air reduction: about −3.086e-6 m/s² per metre.
  CHECK(nav::normal_gravity_mps2(45.0, 1000.0) - nav::normal_gravity_mps2(45.0, 0.0) ==
        doctest::Approx(-3.086e-3).epsilon(0.01).scale(0));
}

TEST_CASE("an IMU at rest stays exactly at rest for ten minutes") {
  Strapdown sd(kG);
  NavState x;
  x.q_nb = nav::quat_from_euler(0.3, -0.2, 1.0);
  const Eigen::Vector3d f_b = x.q_nb.conjugate() * Eigen::Vector3d(0, 0, kG);
  for (int i = 0; i < 60000; ++i) sd.step(x, Eigen::Vector3d::Zero(), f_b, 0.01);
  CHECK(x.v_n.norm() < 1e-9);
  CHECK(x.p_n.norm() < 1e-6);
}

TEST_CASE("a constant rotation at 1000 deg/s is integrated exactly") {
  Strapdown sd(kG);
  NavState x;
  const Eigen::Vector3d w = Eigen::Vector3d(1.0, -2.0, 0.5).normalized() * (1000.0 * nav::kRadPerDeg);
  for (int i = 0; i < 100; ++i) sd.step(x, w, Eigen::Vector3d(0, 0, kG), 0.01);  // 1 s
  const Eigen::Quaterniond exact = nav::quat_from_rotvec(w * 1.0);
  CHECK(x.q_nb.angularDistance(exact) * nav::kDegPerRad < 1e-9);
}

TEST_CASE("coning motion: second-order accurate, and the coning term matters") {
  // Spin at 400 °/s about a tilted axis with a ±17°, 1.3 Hz nod: the classic coning case.
  sim::SpinningHelixParams hp;
  hp.duration_ns = 30'000'000'000;
  const sim::SpinningHelixTrajectory helix(hp);
  const Err e100 = integrate(helix, 0, 10'000'000'000, 100.0);
  const Err e200 = integrate(helix, 0, 10'000'000'000, 200.0);
  const Err e100_plain = integrate(helix, 0, 10'000'000'000, 100.0, false);
  std::printf("helix 10 s: attitude error %.2e deg at 100 Hz, %.2e at 200 Hz, %.2e without coning term\n",
              e100.att_deg, e200.att_deg, e100_plain.att_deg);
  CHECK(e100.max_rate_dps > 400.0);
  CHECK(e100.att_deg < 0.02);
  CHECK(e200.att_deg < e100.att_deg / 3.0);  // second order: ≈ 1/4
  CHECK(e100_plain.att_deg > 3.0 * e100.att_deg);

  // The same at a foot's peak swing rates: 700 °/s spin with a faster, deeper nod.
  hp.spin_radps = 700.0 * nav::kRadPerDeg;
  hp.nod_rad = 0.5;
  hp.nod_radps = 2.0 * nav::kPi * 2.0;
  const sim::SpinningHelixTrajectory fast(hp);
  for (double rate : {100.0, 400.0, 1000.0}) {
    const Err e = integrate(fast, 0, 10'000'000'000, rate);
    std::printf("helix at up to %.0f deg/s, %4.0f Hz: attitude error %.2e deg after 10 s\n", e.max_rate_dps, rate,
                e.att_deg);
    CHECK(e.max_rate_dps > 750.0);
    CHECK(e.att_deg < (rate < 200.0 ? 0.05 : 0.002));
  }
}

TEST_CASE("a walker's fastest swing: attitude and position stay accurate from 60 Hz to 1 kHz") {
  auto walk = sim::make_walk(*sim::builtin_route("calibration"), *sim::user_preset(2), {});
  REQUIRE(walk.has_value());
  // The fastest level stride (7 km/h block): from the still stance before it to the next.
  const sim::TrueStride* fast = &walk->strides().front();
  for (const auto& t : walk->strides()) {
    if (t.kind == sim::StrideKind::level && t.speed_mps > fast->speed_mps) fast = &t;
  }
  const auto& s = *fast;
  const auto& st = walk->stances();
  const std::int64_t t0 = st[static_cast<std::size_t>(s.index)].end_ns - 50'000'000;
  const std::int64_t t1 = st[static_cast<std::size_t>(s.index) + 1].start_ns + 100'000'000;
  for (double rate : {60.0, 100.0, 200.0, 1000.0}) {
    const Err e = integrate(walk->foot(), t0, t1, rate);
    std::printf("swing at %4.0f Hz: peak rate %.0f deg/s, attitude error %.2e deg, position error %.2e m\n", rate,
                e.max_rate_dps, e.att_deg, e.pos_m);
    CHECK(e.max_rate_dps > 450.0);
    CHECK(e.att_deg < 0.01);
    // The position error is the integrator's O(dt²) term: a few mm at 60 Hz, µm at 1 kHz.
    CHECK(e.pos_m < (rate < 100.0 ? 0.01 : 0.002));
  }
}

// Thigh attitude filter, stillness and gyro bias (nav/pocket).
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "stepcal/nav/pocket/attitude_filter.hpp"
#include "stepcal/nav/pocket/gyro_bias.hpp"
#include "stepcal/nav/pocket/still_detector.hpp"
#include "stepcal/nav/rotation.hpp"
#include "walk_pipeline.hpp"

namespace pk = stepcal::nav::pocket;
namespace sim = stepcal::sim;
using stepcal::nav::kDegPerRad;
using stepcal::nav::kRadPerDeg;

namespace {

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;
}

// A short walk: stand, 30 m, stop, turn back, 30 m, stand.
sim::Walk short_walk(std::uint64_t seed) {
  auto route = sim::parse_route(R"({"start": {"stand_s": 12}, "speed_kmh": 5,
    "segments": [{"type": "straight", "length_m": 30}, {"type": "stop", "gt_id": "A"},
                 {"type": "turn", "turn_deg": 180, "radius_m": 0.8},
                 {"type": "straight", "length_m": 30}, {"type": "stand", "duration_s": 4}]})");
  REQUIRE(route);
  sim::WalkOptions o;
  o.seed = seed;
  auto walk = sim::make_walk(*route, *sim::user_preset(3), o);
  REQUIRE(walk);
  return std::move(*walk);
}

struct TiltErrors {
  double max_deg = 0.0;
  double rms_deg = 0.0;
};

// Runs the filter over the thigh IMU of a walk and compares its "up" with the truth.
TiltErrors tilt_errors(const sim::Walk& walk, const pk::AttitudeOptions& o, const sim::ImuErrorModel& model) {
  sim::SimulatedImu imu(walk.thigh(), model, 5, 2);
  pk::AttitudeFilter f(o, model.gravity_mps2());
  const std::int64_t dt = 10'000'000;
  TiltErrors e;
  double sum2 = 0.0;
  int n = 0;
  for (std::int64_t t = dt; t <= walk.duration_ns(); t += dt) {
    const sim::ImuSample s = imu.measure(t, dt);
    const auto truth = walk.thigh().at(t);
    // The filter is judged with the gyro bias removed (PocketIns estimates it when still).
    const Eigen::Vector3d bias = imu.gyr_bias() + truth.q_nb.conjugate() * model.earth_rate_n();
    f.update(s.gyr_radps - bias, s.acc_mps2, 1e-9 * static_cast<double>(dt));
    if (t < 10'000'000'000) continue;  // after the initial levelling
    const Eigen::Vector3d up_true = truth.q_nb.conjugate() * Eigen::Vector3d::UnitZ();
    const double err = angle_deg(f.up_b(), up_true);
    e.max_deg = std::max(e.max_deg, err);
    sum2 += err * err;
    ++n;
  }
  e.rms_deg = std::sqrt(sum2 / n);
  return e;
}

}  // namespace

TEST_CASE("the attitude filter levels from a wrong start while still, for any orientation") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Quaterniond q_nb = Eigen::Quaterniond(nd(rng), nd(rng), nd(rng), nd(rng)).normalized();
    const Eigen::Vector3d f_b = q_nb.conjugate() * Eigen::Vector3d(0, 0, 9.81);
    pk::AttitudeFilter f(pk::AttitudeOptions{}, 9.81);
    // Start 20° off: the true "up" in b turned about a perpendicular axis.
    const Eigen::Vector3d up = f_b.normalized();
    f.initialize(Eigen::AngleAxisd(20.0 * kRadPerDeg, up.unitOrthogonal()) * f_b);
    CHECK(angle_deg(f.up_b(), up) == doctest::Approx(20.0).epsilon(1e-6).scale(0));
    for (int i = 0; i < 1000; ++i) f.update(Eigen::Vector3d::Zero(), f_b, 0.01);  // 10 s at 100 Hz
    CHECK(angle_deg(f.up_b(), up) < 0.01);  // time constant 1 s: 20° · e^−10 ≈ 0.001°
  }
}

TEST_CASE("the attitude filter integrates rotation and leaves yaw to the gyro") {
  pk::AttitudeFilter f(pk::AttitudeOptions{}, 9.81);
  f.initialize(Eigen::Vector3d(0, 0, 9.81), 0.3);
  // 90° about the navigation z axis in 1 s, accelerometer reading gravity throughout.
  const Eigen::Vector3d w(0, 0, 90.0 * kRadPerDeg);
  for (int i = 0; i < 100; ++i) f.update(w, Eigen::Vector3d(0, 0, 9.81), 0.01);
  const auto e = stepcal::nav::euler_from_rotation(f.q_nb().toRotationMatrix());
  CHECK(e.yaw == doctest::Approx(0.3 + 90.0 * kRadPerDeg).epsilon(1e-6).scale(0));
  CHECK(std::abs(e.roll) < 1e-9);
  CHECK(std::abs(e.pitch) < 1e-9);
  f.rotate_yaw(-0.3);
  CHECK(stepcal::nav::euler_from_rotation(f.q_nb().toRotationMatrix()).yaw ==
        doctest::Approx(90.0 * kRadPerDeg).epsilon(1e-9).scale(0));
}

TEST_CASE("walking accelerations do not tilt the thigh attitude; the adaptive weighting is what prevents it") {
  const sim::Walk walk = short_walk(11);
  const TiltErrors adaptive = tilt_errors(walk, pk::AttitudeOptions{}, sim::ImuErrorModel::mtw());
  pk::AttitudeOptions fixed;
  fixed.min_gain_per_s = fixed.still_gain_per_s;  // the same gain whatever the motion
  const TiltErrors plain = tilt_errors(walk, fixed, sim::ImuErrorModel::mtw());
  INFO("adaptive: max " << adaptive.max_deg << "°, rms " << adaptive.rms_deg << "°; fixed gain: max " << plain.max_deg
                        << "°, rms " << plain.rms_deg << "°");
  // What is left comes from the gyro's own errors (0.1° misalignment turned through 180°
  // turns is 0.3° of tilt) until the next still period re-levels.
  CHECK(adaptive.max_deg < 2.0);
  CHECK(adaptive.rms_deg < 1.0);
  CHECK(plain.rms_deg > 3.0 * adaptive.rms_deg);
}

TEST_CASE("still runs are found where the thigh is still, and their interior gives the gyro bias") {
  const sim::Walk walk = short_walk(12);
  sim::ImuErrorModel model = sim::ImuErrorModel::mtw();
  model.gyr.bias = Eigen::Vector3d(0.3, -0.2, 0.25) * kRadPerDeg;  // on top of the drawn turn-on bias
  sim::SimulatedImu imu(walk.thigh(), model, 6, 2);
  pk::StillDetector still(pk::StillOptions{});
  pk::GyroBiasEstimator bias(pk::GyroBiasOptions{});
  std::vector<pk::StillRun> runs;
  const std::int64_t dt = 10'000'000;
  Eigen::Vector3d true_bias = Eigen::Vector3d::Zero();
  for (std::int64_t t = dt; t <= walk.duration_ns(); t += dt) {
    const sim::ImuSample s = imu.measure(t, dt);
    const auto step = still.push(t, s.acc_mps2, s.gyr_radps, bias.bias_radps());
    if (step.ended) {
      runs.push_back(*step.ended);
      CHECK(bias.update(*step.ended));
    }
    if (t == 10'000'000'000) {
      // Sensor bias plus the Earth's rate in the sensor frame (still: both are "bias").
      const auto truth = walk.thigh().at(t);
      true_bias = imu.gyr_bias() + truth.q_nb.conjugate() * model.earth_rate_n();
    }
  }
  if (auto r = still.flush()) {
    runs.push_back(*r);
    CHECK(bias.update(*r));
  }
  // The initial standing, the stop at A, the final standing.
  REQUIRE(runs.size() == 3);
  CHECK(runs[0].start_ns <= 200'000'000);
  CHECK(runs[0].end_ns > 11'000'000'000);
  const auto& gt = walk.gt_points().at(0);
  CHECK(std::llabs(runs[1].start_ns - gt.stop_start_ns) < 250'000'000);
  CHECK(std::llabs(runs[1].end_ns - gt.stop_end_ns) < 250'000'000);
  // The first run (12 s) pins the bias to ≈ noise / √(samples) ≈ 0.003 °/s.
  CHECK((runs[0].gyr_mean_radps - true_bias).norm() * kDegPerRad < 0.01);
  CHECK((bias.bias_radps() - true_bias).norm() * kDegPerRad < 0.01);
  CHECK(bias.updates() == 3);
}

TEST_CASE("a slow turn on the spot is not stillness and does not become gyro bias") {
  pk::StillDetector still(pk::StillOptions{});
  pk::GyroBiasEstimator bias(pk::GyroBiasOptions{});
  const Eigen::Vector3d f(0, 0, 9.81);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 0.1 * kRadPerDeg);
  int still_runs = 0;
  // 10 s still, then 20 s turning at 3 °/s about the vertical, then 5 s still.
  for (int i = 1; i <= 3500; ++i) {
    const std::int64_t t = static_cast<std::int64_t>(i) * 10'000'000;
    const double rate = (i > 1000 && i <= 3000) ? 3.0 * kRadPerDeg : 0.0;
    const Eigen::Vector3d g(noise(rng), noise(rng), rate + noise(rng));
    const auto step = still.push(t, f, g, bias.bias_radps());
    if (step.ended) {
      ++still_runs;
      bias.update(*step.ended);
      CHECK(step.ended->gyr_mean_radps.norm() * kDegPerRad < 0.05);
    }
  }
  if (auto r = still.flush()) {
    ++still_runs;
    bias.update(*r);
  }
  CHECK(still_runs == 2);
  CHECK(bias.bias_radps().norm() * kDegPerRad < 0.05);

  // A still run whose mean is far from a well-known bias is refused by the gate.
  pk::StillRun odd;
  odd.samples = 500;
  odd.start_ns = 40'000'000'000;
  odd.end_ns = 45'000'000'000;
  odd.gyr_mean_radps = Eigen::Vector3d(0, 0, 1.2 * kRadPerDeg);
  odd.gyr_var_radps2 = Eigen::Vector3d::Constant(std::pow(0.1 * kRadPerDeg, 2));
  CHECK_FALSE(bias.update(odd));
}

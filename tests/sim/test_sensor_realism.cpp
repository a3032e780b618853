// Sensor realism knobs (sensor_realism.hpp) on the IMU model: warm-up bias drift, gyro
// g-sensitivity, indoor magnetic disturbances; each gives its documented magnitude on
// fixed data, switching one off leaves the others' draws as they were, same seed → same
// samples; strict JSON and the presets. The device knobs are in test_device_realism.cpp.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/indoor_magnetic_field.hpp"
#include "stepcal/sim/sensor_realism.hpp"

using namespace stepcal::sim;

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;
constexpr double kDegR = 0.017453292519943295;

// Mean of the gyro (or accelerometer) output of a still IMU over [t − 10 ms, t].
Eigen::Vector3d gyr_at(SimulatedImu& imu, std::int64_t t) { return imu.measure(t, 10 * kMs).gyr_radps; }

SensorRealism only_temperature() {
  const SensorRealism t = SensorRealism::typical();
  SensorRealism r;
  r.temp_start_c = t.temp_start_c;
  r.temp_rise_k = t.temp_rise_k;
  r.temp_tau_s = t.temp_tau_s;
  r.gyr_bias_tempco_sigma_dps_per_k = t.gyr_bias_tempco_sigma_dps_per_k;
  r.acc_bias_tempco_sigma_mg_per_k = t.acc_bias_tempco_sigma_mg_per_k;
  return r;
}

SensorRealism only_g_sensitivity() {
  SensorRealism r;
  r.gyr_g_sensitivity_sigma_dps_per_g = SensorRealism::typical().gyr_g_sensitivity_sigma_dps_per_g;
  return r;
}

// An L-shaped corridor walk: 40 m east, 20 m north at 1.3 m/s, sampled at 100 Hz, the
// sensor 0.9 m above the floor (a trouser pocket).
std::vector<Eigen::Vector3d> corridor_path() {
  std::vector<Eigen::Vector3d> p;
  const double step = 1.3 / 100.0;
  for (double s = 0.0; s <= 60.0; s += step) {
    p.emplace_back(s <= 40.0 ? s : 40.0, s <= 40.0 ? 0.0 : s - 40.0, 0.9);
  }
  return p;
}

}  // namespace

TEST_CASE("off by default: apply() changes nothing; is_off; presets are on") {
  const SensorRealism off;
  CHECK(off.is_off());
  CHECK_FALSE(SensorRealism::typical().is_off());
  CHECK_FALSE(SensorRealism::harsh().is_off());

  ImuErrorModel m = ImuErrorModel::mtw();
  apply(off, m);
  CHECK(m.describe() == ImuErrorModel::mtw().describe());
  CHECK(m.mag_dipoles.empty());

  // The same samples as the untouched model, bit for bit.
  StillTrajectory still;
  SimulatedImu a(still, ImuErrorModel::mtw(), 5, 1);
  SimulatedImu b(still, m, 5, 1);
  for (std::int64_t t = 10 * kMs; t <= 2 * kS; t += 10 * kMs) {
    const ImuSample x = a.measure(t, 10 * kMs);
    const ImuSample y = b.measure(t, 10 * kMs);
    REQUIRE(x.gyr_radps == y.gyr_radps);
    REQUIRE(x.acc_mps2 == y.acc_mps2);
    REQUIRE(x.delta_q.coeffs() == y.delta_q.coeffs());
    REQUIRE(x.mag_au == y.mag_au);
  }
  CHECK(indoor_dipoles(off, corridor_path()).empty());
}

TEST_CASE("warm-up: the bias changes by k·ΔT·(1 − e^(−t/τ)), k drawn with the documented σ") {
  const SensorRealism r = only_temperature();
  ImuErrorModel m = ImuErrorModel::ideal();
  apply(r, m);
  CHECK(m.temperature.at(0) == r.temp_start_c);
  CHECK(m.temperature.at(static_cast<std::int64_t>(r.temp_tau_s) * kS) ==
        doctest::Approx(r.temp_start_c + r.temp_rise_k * (1.0 - std::exp(-1.0))).epsilon(1e-12).scale(0));

  StillTrajectory still(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 4 * 3600 * kS);
  SimulatedImu imu(still, m, 11, 1);
  const Eigen::Vector3d k = imu.gyr_bias_tempco();
  const Eigen::Vector3d ka = imu.acc_bias_tempco();
  const Eigen::Vector3d g0 = gyr_at(imu, 10 * kMs);
  const Eigen::Vector3d g1 = gyr_at(imu, 3600 * kS);  // after six time constants
  const double dT_start = m.temperature.at(10 * kMs) - r.temp_start_c;
  const double dT_end = m.temperature.at(3600 * kS) - r.temp_start_c;
  CHECK(dT_end == doctest::Approx(r.temp_rise_k * (1.0 - std::exp(-6.0))));
  for (int i = 0; i < 3; ++i) {
    CHECK(g0[i] == doctest::Approx(k[i] * dT_start).epsilon(1e-9).scale(0));
    CHECK(g1[i] - g0[i] == doctest::Approx(k[i] * (dT_end - dT_start)).epsilon(1e-9).scale(0));
    CHECK(imu.acc_temperature_bias()[i] == doctest::Approx(ka[i] * dT_end).epsilon(1e-12).scale(0));
  }

  // σ of the drawn coefficients over many seeds: 0.005 °/s/K and 0.2 mg/K (typical), so the
  // whole 9 K warm-up moves each gyro axis by 0.045 °/s (1σ) and each accelerometer axis by
  // 1.8 mg.
  double sg = 0.0, sa = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 400; ++seed) {
    SimulatedImu x(still, m, seed, 2);
    for (int i = 0; i < 3; ++i) {
      sg += x.gyr_bias_tempco()[i] * x.gyr_bias_tempco()[i];
      sa += x.acc_bias_tempco()[i] * x.acc_bias_tempco()[i];
      ++n;
    }
  }
  const double sigma_g_dps = std::sqrt(sg / n) / kDegR;
  const double sigma_a_mg = std::sqrt(sa / n) / (1e-3 * kStandardGravity);
  MESSAGE("tempco sigma: gyro ", sigma_g_dps, " deg/s/K, accel ", sigma_a_mg, " mg/K");
  CHECK(sigma_g_dps == doctest::Approx(r.gyr_bias_tempco_sigma_dps_per_k).epsilon(0.08).scale(0));
  CHECK(sigma_a_mg == doctest::Approx(r.acc_bias_tempco_sigma_mg_per_k).epsilon(0.08).scale(0));
}

TEST_CASE("g-sensitivity: gyro error G·f under 1 g with the documented σ") {
  ImuErrorModel m = ImuErrorModel::ideal();
  apply(only_g_sensitivity(), m);
  // Still, z up: the accelerometer senses +|g| on z, so the gyro error is G's third column·|g|.
  StillTrajectory still;
  const double g = m.gravity_mps2();
  double s2 = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    SimulatedImu imu(still, m, seed, 1);
    const Eigen::Vector3d w = gyr_at(imu, 10 * kMs);
    const Eigen::Vector3d expect = imu.gyr_g_sensitivity().col(2) * g;
    for (int i = 0; i < 3; ++i) {
      REQUIRE(w[i] == doctest::Approx(expect[i]).epsilon(1e-9).scale(0));
      s2 += w[i] * w[i];
      ++n;
    }
  }
  // Per axis, under 1 g: σ = 0.015 °/s (typical; ADIS16445-class calibrated IMU).
  const double sigma_dps = std::sqrt(s2 / n) / kDegR * (kStandardGravity / g);
  MESSAGE("gyro error under 1 g: ", sigma_dps, " deg/s (1 sigma per axis)");
  CHECK(sigma_dps == doctest::Approx(SensorRealism::typical().gyr_g_sensitivity_sigma_dps_per_g).epsilon(0.1).scale(0));

  // Turned upside down the error changes sign (linear in f).
  const Eigen::Quaterniond flip(Eigen::AngleAxisd(3.141592653589793, Eigen::Vector3d::UnitX()));
  StillTrajectory down(flip);
  SimulatedImu up_imu(still, m, 3, 1);
  SimulatedImu down_imu(down, m, 3, 1);
  const Eigen::Vector3d wu = gyr_at(up_imu, 10 * kMs);
  const Eigen::Vector3d wd = gyr_at(down_imu, 10 * kMs);
  for (int i = 0; i < 3; ++i) CHECK(wd[i] == doctest::Approx(-wu[i]).epsilon(1e-9).scale(0));
}

TEST_CASE("switching one effect off leaves the other effects' draws and the rest unchanged") {
  StillTrajectory still(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 4 * 3600 * kS);
  SensorRealism both = only_temperature();
  both.gyr_g_sensitivity_sigma_dps_per_g = only_g_sensitivity().gyr_g_sensitivity_sigma_dps_per_g;

  ImuErrorModel m_both = ImuErrorModel::mtw();
  ImuErrorModel m_temp = ImuErrorModel::mtw();
  ImuErrorModel m_g = ImuErrorModel::mtw();
  apply(both, m_both);
  apply(only_temperature(), m_temp);
  apply(only_g_sensitivity(), m_g);
  SimulatedImu a(still, m_both, 21, 2);
  SimulatedImu b(still, m_temp, 21, 2);
  SimulatedImu c(still, m_g, 21, 2);
  SimulatedImu base(still, ImuErrorModel::mtw(), 21, 2);
  for (const SimulatedImu* x : {&a, &b, &c}) {
    CHECK(x->gyr_turn_on_bias() == base.gyr_turn_on_bias());
    CHECK(x->acc_turn_on_bias() == base.acc_turn_on_bias());
    CHECK(x->gyr_sensitivity() == base.gyr_sensitivity());
    CHECK(x->acc_sensitivity() == base.acc_sensitivity());
    CHECK(x->mag_bias() == base.mag_bias());
  }
  CHECK(a.gyr_bias_tempco() == b.gyr_bias_tempco());
  CHECK(a.acc_bias_tempco() == b.acc_bias_tempco());
  CHECK(a.gyr_g_sensitivity() == c.gyr_g_sensitivity());
  CHECK(b.gyr_g_sensitivity().isZero(0.0));
  CHECK(c.gyr_bias_tempco().isZero(0.0));

  // On an otherwise ideal model the output with both effects is the g-sensitivity-only
  // output plus the temperature bias: turning the warm-up off removes exactly that.
  ImuErrorModel i_both = ImuErrorModel::ideal();
  ImuErrorModel i_g = ImuErrorModel::ideal();
  apply(both, i_both);
  apply(only_g_sensitivity(), i_g);
  SimulatedImu p(still, i_both, 4, 1);
  SimulatedImu q(still, i_g, 4, 1);
  for (std::int64_t t : {10 * kMs, 60 * kS, 600 * kS, 1800 * kS}) {
    const ImuSample x = p.measure(t, 10 * kMs);
    const ImuSample y = q.measure(t, 10 * kMs);
    const double dT = i_both.temperature.at(t) - i_both.bias_temp_ref_c;
    for (int i = 0; i < 3; ++i) {
      CHECK(x.gyr_radps[i] - y.gyr_radps[i] == doctest::Approx(p.gyr_bias_tempco()[i] * dT).epsilon(1e-9).scale(0));
      CHECK(x.acc_mps2[i] - y.acc_mps2[i] == doctest::Approx(p.acc_bias_tempco()[i] * dT).epsilon(1e-6).scale(0));
    }
  }
}

TEST_CASE("same seed + settings → bit-identical samples; another seed differs") {
  SpinningHelixTrajectory helix;
  ImuErrorModel m = ImuErrorModel::mtw();
  apply(SensorRealism::harsh(), m);
  SimulatedImu a(helix, m, 9, 1);
  SimulatedImu b(helix, m, 9, 1);
  SimulatedImu c(helix, m, 10, 1);
  bool differs = false;
  for (std::int64_t t = 10 * kMs; t <= 3 * kS; t += 10 * kMs) {
    const ImuSample x = a.measure(t, 10 * kMs);
    const ImuSample y = b.measure(t, 10 * kMs);
    const ImuSample z = c.measure(t, 10 * kMs);
    REQUIRE(x.gyr_radps == y.gyr_radps);
    REQUIRE(x.acc_mps2 == y.acc_mps2);
    REQUIRE(x.delta_q.coeffs() == y.delta_q.coeffs());
    REQUIRE(x.delta_v_mps == y.delta_v_mps);
    differs = differs || x.gyr_radps != z.gyr_radps;
  }
  CHECK(differs);
}

TEST_CASE("indoor magnetic field: the documented deviation along a corridor walk") {
  const std::vector<Eigen::Vector3d> path = corridor_path();
  for (const SensorRealism& r : {SensorRealism::typical(), SensorRealism::harsh()}) {
    const std::vector<MagneticDipole> building = indoor_dipoles(r, path);
    REQUIRE(!building.empty());
    ImuErrorModel m = ImuErrorModel::ideal();
    apply(r, m, building);
    CHECK(m.mag_dipoles.size() == building.size());
    const IndoorFieldStats st = indoor_field_stats(m, path);
    MESSAGE("rms ", r.mag_disturbance_rms_uT, " uT: dipoles ", building.size(), ", |dB| rms ", st.rms_deviation_uT,
            " max ", st.max_deviation_uT, " uT; |B| std ", st.magnitude_std_uT, " max dev ", st.magnitude_max_dev_uT,
            " uT; heading dev rms ", st.rms_heading_dev_deg, " max ", st.max_heading_dev_deg, " deg; inclination rms ",
            st.rms_inclination_dev_deg, " deg");
    CHECK(st.rms_deviation_uT == doctest::Approx(r.mag_disturbance_rms_uT).epsilon(1e-9).scale(0));
    // Field-magnitude spread: of the order of the published indoor values (room centres
    // 1.2 µT, corners 2.6 µT SD; up to ±10 µT), a fraction of the vector RMS.
    CHECK(st.magnitude_std_uT > 0.2 * r.mag_disturbance_rms_uT);
    CHECK(st.magnitude_std_uT < 1.2 * r.mag_disturbance_rms_uT);
    CHECK(st.max_deviation_uT > 1.5 * r.mag_disturbance_rms_uT);
  }
  // Deterministic from the seed; another seed, another building.
  SensorRealism r = SensorRealism::typical();
  const auto a = indoor_dipoles(r, path);
  const auto b = indoor_dipoles(r, path);
  r.seed = 2;
  const auto c = indoor_dipoles(r, path);
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].p_n == b[i].p_n);
    CHECK(a[i].moment_n_Am2 == b[i].moment_n_Am2);
  }
  CHECK(c.front().moment_n_Am2 != a.front().moment_n_Am2);

  // The magnetic knob alone touches only the dipoles.
  SensorRealism mag_only;
  mag_only.mag_disturbance_rms_uT = 3.0;
  ImuErrorModel m = ImuErrorModel::mtw();
  apply(mag_only, m, a);
  m.mag_dipoles.clear();
  CHECK(m.describe() == ImuErrorModel::mtw().describe());
}

TEST_CASE("JSON: round trip, strict keys, types and ranges") {
  for (const SensorRealism& r : {SensorRealism::off(), SensorRealism::typical(), SensorRealism::harsh()}) {
    const auto back = parse_sensor_realism(sensor_realism_json(r));
    REQUIRE(back.has_value());
    CHECK(sensor_realism_json(*back) == sensor_realism_json(r));
    CHECK(back->describe() == r.describe());
  }
  // Missing keys keep their (off) defaults.
  auto partial = parse_sensor_realism(R"({"loss_rate": 0.02, "seed": 4})");
  REQUIRE(partial.has_value());
  CHECK(partial->loss_rate == 0.02);
  CHECK(partial->seed == 4);
  CHECK(partial->mag_disturbance_rms_uT == 0.0);

  auto unknown = parse_sensor_realism(R"({"loss_rat": 0.02})", "r.json");
  REQUIRE(!unknown.has_value());
  CHECK(unknown.error().code == WalkErrc::bad_options);
  CHECK(unknown.error().message.find("r.json: unknown key 'loss_rat'") == 0);
  CHECK(unknown.error().message.find('\n') == std::string::npos);

  auto wrong_type = parse_sensor_realism(R"({"temp_rise_k": "9"})", "r.json");
  REQUIRE(!wrong_type.has_value());
  CHECK(wrong_type.error().code == WalkErrc::bad_options);
  CHECK(wrong_type.error().message.find("'temp_rise_k' must be a number [K]") != std::string::npos);

  // A rad/s-per-K value would pass; a value in the wrong unit by orders of magnitude
  // (e.g. m°/s) is out of range and the message says the unit.
  auto range = parse_sensor_realism(R"({"gyr_bias_tempco_sigma_dps_per_k": 5})", "r.json");
  REQUIRE(!range.has_value());
  CHECK(range.error().code == WalkErrc::bad_options);
  CHECK(range.error().message.find("r.json: 'gyr_bias_tempco_sigma_dps_per_k' = 5 is outside [0, 1] deg/s per K") ==
        0);
  CHECK(!parse_sensor_realism(R"({"seed": -1})").has_value());
  CHECK(!parse_sensor_realism("[1]").has_value());
  auto bad = parse_sensor_realism("{");
  REQUIRE(!bad.has_value());
  CHECK(bad.error().code == WalkErrc::bad_json);

  CHECK(sensor_realism_preset("typical")->loss_rate == SensorRealism::typical().loss_rate);
  CHECK(sensor_realism_preset("ideal")->is_off());
  CHECK(sensor_realism_preset("harsh").has_value());
  auto none = sensor_realism_preset("extreme");
  REQUIRE(!none.has_value());
  CHECK(none.error().code == WalkErrc::bad_options);
  CHECK(validate_sensor_realism(SensorRealism::typical()).has_value());
  CHECK(validate_sensor_realism(SensorRealism::harsh()).has_value());

  const std::string d = SensorRealism::typical().describe();
  CHECK(d.find("warm-up") != std::string::npos);
  CHECK(d.find("deg/s/g") != std::string::npos);
  CHECK(d.find("ppm") != std::string::npos);
  CHECK(d.find("mean burst") != std::string::npos);
  CHECK(d.find("uT RMS") != std::string::npos);
  ImuErrorModel m = ImuErrorModel::mtw();
  apply(SensorRealism::typical(), m);
  CHECK(m.describe().find("bias tempco") != std::string::npos);
  CHECK(m.describe().find("g-sensitivity") != std::string::npos);
}

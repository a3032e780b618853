// IMU sensor model: exactness of the noise-free increments (strapdown over 10 minutes of
// an analytic spinning helix), interval means, noise statistics, biases, scale factors,
// saturation, quantisation, gravity, magnetic field, Earth rotation, determinism.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "stepcal/sim/imu_model.hpp"

using namespace stepcal::sim;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double angle_between(const Quaterniond& a, const Quaterniond& b) { return a.angularDistance(b); }

struct StrapdownResult {
  double max_pos_err_m = 0.0;
  double max_att_err_rad = 0.0;
  double max_vel_err_mps = 0.0;
};

// Output times k·1e9/rate_hz (integer ns), as a device clock would give them.
std::int64_t output_time(std::int64_t k, std::int64_t rate_hz) { return (k * 1'000'000'000) / rate_hz; }

// Strapdown from delta_q / delta_v: q ← q ⊗ Δq, v ← v + R Δv + g Δt,
// p ← p + v Δt + ½ (R Δv + g Δt) Δt.
StrapdownResult integrate_increments(const ImuTrajectory& traj, SimulatedImu& imu, std::int64_t rate_hz,
                                     double seconds, const Vector3d& g_n) {
  const ImuTruth start = traj.at(0);
  Quaterniond q = start.q_nb;
  Vector3d v = start.v_n;
  Vector3d p = start.p_n;
  StrapdownResult r;
  const auto n = static_cast<std::int64_t>(seconds * static_cast<double>(rate_hz));
  for (std::int64_t k = 1; k <= n; ++k) {
    const std::int64_t t = output_time(k, rate_hz);
    const std::int64_t dt_ns = t - output_time(k - 1, rate_hz);
    const double dt = static_cast<double>(dt_ns) * 1e-9;
    const ImuSample s = imu.measure(t, dt_ns);
    const Vector3d dv_n = q * s.delta_v_mps + g_n * dt;
    p += v * dt + 0.5 * dv_n * dt;
    v += dv_n;
    q = (q * s.delta_q).normalized();
    if (k % 50 == 0 || k == n) {
      const ImuTruth truth = traj.at(t);
      r.max_pos_err_m = std::max(r.max_pos_err_m, (p - truth.p_n).norm());
      r.max_vel_err_mps = std::max(r.max_vel_err_mps, (v - truth.v_n).norm());
      r.max_att_err_rad = std::max(r.max_att_err_rad, angle_between(q, truth.q_nb));
    }
  }
  return r;
}

Quaterniond qexp(const Vector3d& rv) {
  const double th = rv.norm();
  if (th < 1e-12) return Quaterniond(1.0, 0.5 * rv.x(), 0.5 * rv.y(), 0.5 * rv.z()).normalized();
  return Quaterniond(Eigen::AngleAxisd(th, rv / th));
}

// A plain second-order strapdown on acc / gyr: attitude by the rotation vector ω·h,
// specific force rotated with the mid-step attitude, p += v h + ½ a h², v += a h.
StrapdownResult integrate_rates(const ImuTrajectory& traj, SimulatedImu& imu, std::int64_t rate_hz,
                                double seconds, const Vector3d& g_n) {
  const ImuTruth start = traj.at(0);
  Quaterniond q = start.q_nb;
  Vector3d v = start.v_n;
  Vector3d p = start.p_n;
  StrapdownResult r;
  const auto n = static_cast<std::int64_t>(seconds * static_cast<double>(rate_hz));
  for (std::int64_t k = 1; k <= n; ++k) {
    const std::int64_t t = output_time(k, rate_hz);
    const std::int64_t dt_ns = t - output_time(k - 1, rate_hz);
    const double h = static_cast<double>(dt_ns) * 1e-9;
    const ImuSample s = imu.measure(t, dt_ns);
    const Quaterniond half = qexp(s.gyr_radps * (0.5 * h));
    const Quaterniond q_mid = q * half;
    const Vector3d a = q_mid * s.acc_mps2 + g_n;
    p += v * h + 0.5 * a * h * h;
    v += a * h;
    q = (q_mid * half).normalized();
    if (k % 500 == 0 || k == n) {
      const ImuTruth truth = traj.at(t);
      r.max_pos_err_m = std::max(r.max_pos_err_m, (p - truth.p_n).norm());
      r.max_vel_err_mps = std::max(r.max_vel_err_mps, (v - truth.v_n).norm());
      r.max_att_err_rad = std::max(r.max_att_err_rad, angle_between(q, truth.q_nb));
    }
  }
  return r;
}

// Only white noise, nothing else.
ImuErrorModel noise_only() {
  const ImuErrorModel mtw = ImuErrorModel::mtw();
  ImuErrorModel m = ImuErrorModel::ideal();
  m.gyr.noise_density = mtw.gyr.noise_density;
  m.acc.noise_density = mtw.acc.noise_density;
  m.mag.noise_density = mtw.mag.noise_density;
  return m;
}

struct Stats {
  Vector3d mean = Vector3d::Zero();
  Vector3d std = Vector3d::Zero();
};

Stats stats(const std::vector<Vector3d>& xs) {
  Stats s;
  for (const Vector3d& x : xs) s.mean += x;
  s.mean /= static_cast<double>(xs.size());
  for (const Vector3d& x : xs) s.std += (x - s.mean).cwiseAbs2();
  s.std = (s.std / static_cast<double>(xs.size() - 1)).cwiseSqrt();
  return s;
}

void append_bytes(std::vector<unsigned char>& out, const double* p, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + n * sizeof(double));
  std::memcpy(out.data() + at, p, n * sizeof(double));
}

std::vector<unsigned char> sample_bytes(const ImuSample& s) {
  std::vector<unsigned char> out;
  append_bytes(out, s.acc_mps2.data(), 3);
  append_bytes(out, s.gyr_radps.data(), 3);
  append_bytes(out, s.mag_au.data(), 3);
  append_bytes(out, s.delta_q.coeffs().data(), 4);
  append_bytes(out, s.delta_v_mps.data(), 3);
  out.push_back(static_cast<unsigned char>(s.acc_clipped));
  out.push_back(static_cast<unsigned char>(s.gyr_clipped));
  return out;
}

std::vector<unsigned char> run_bytes(const ImuTrajectory& traj, const ImuErrorModel& m, std::uint64_t seed,
                                     std::uint64_t stream, int samples) {
  SimulatedImu imu(traj, m, seed, stream);
  std::vector<unsigned char> all;
  for (int k = 1; k <= samples; ++k) {
    const std::vector<unsigned char> b = sample_bytes(imu.measure(k * 10'000'000LL, 10'000'000LL));
    all.insert(all.end(), b.begin(), b.end());
  }
  return all;
}

// A trajectory with a constant rotation rate about one body axis and an optional
// sinusoidal acceleration along x (for scale-factor and saturation tests).
class ConstantRate final : public ImuTrajectory {
 public:
  ConstantRate(Vector3d w_b, double acc_amp, double acc_radps) : w_b_(w_b), amp_(acc_amp), nu_(acc_radps) {}
  [[nodiscard]] ImuTruth at(std::int64_t t_ns) const override {
    const double t = static_cast<double>(t_ns) * 1e-9;
    ImuTruth s;
    s.t_ns = t_ns;
    const double w = w_b_.norm();
    s.q_nb = w > 0 ? Quaterniond(Eigen::AngleAxisd(w * t, w_b_ / w)) : Quaterniond::Identity();
    s.w_b = w_b_;
    if (nu_ > 0) {
      s.p_n = {-amp_ / (nu_ * nu_) * std::sin(nu_ * t), 0, 0};
      s.v_n = {-amp_ / nu_ * std::cos(nu_ * t), 0, 0};
      s.a_n = {amp_ * std::sin(nu_ * t), 0, 0};
    }
    return s;
  }
  [[nodiscard]] std::int64_t duration_ns() const override { return 3'600'000'000'000; }

 private:
  Vector3d w_b_;
  double amp_;
  double nu_;
};

}  // namespace

TEST_CASE("normal gravity: WGS-84 values and Munich") {
  CHECK(normal_gravity_mps2(0.0, 0.0) == doctest::Approx(9.7803253359).epsilon(1e-12).scale(0));
  CHECK(normal_gravity_mps2(90.0, 0.0) == doctest::Approx(9.8321849378).epsilon(1e-10).scale(0));
  CHECK(normal_gravity_mps2(45.0, 0.0) == doctest::Approx(9.806197769).epsilon(1e-9).scale(0));
  // Free-air gradient ≈ −0.3086 mGal/m.
  const double grad = (normal_gravity_mps2(48.137, 100.0) - normal_gravity_mps2(48.137, 0.0)) / 100.0;
  CHECK(grad == doctest::Approx(-3.086e-6).epsilon(0.01).scale(0));
  // Munich, 500 m: about 9.807 (PTB's gravity zone for Munich: 9.807 m/s²).
  const ImuErrorModel m = ImuErrorModel::mtw();
  MESSAGE("g(48.137 N, 500 m) = " << m.gravity_mps2());
  CHECK(m.gravity_mps2() == doctest::Approx(9.8075).epsilon(1e-4).scale(0));
  CHECK(m.gravity_n().z() == -m.gravity_mps2());
  ImuErrorModel o = m;
  o.gravity_override_mps2 = kStandardGravity;
  CHECK(o.gravity_mps2() == kStandardGravity);
}

TEST_CASE("spinning helix: analytic derivatives agree with finite differences") {
  const SpinningHelixTrajectory traj;
  for (const std::int64_t t : {0LL, 1'234'567'891LL, 77'000'000'003LL, 599'000'000'000LL}) {
    const std::int64_t e = 1000;  // 1 µs
    const ImuTruth m = traj.at(t - e);
    const ImuTruth c = traj.at(t);
    const ImuTruth p = traj.at(t + e);
    const double h = 1e-6;
    CHECK(((p.p_n - m.p_n) / (2 * h) - c.v_n).norm() < 1e-6);
    CHECK(((p.v_n - m.v_n) / (2 * h) - c.a_n).norm() < 1e-5);
    const Quaterniond dq = m.q_nb.conjugate() * p.q_nb;
    const Vector3d w_fd = 2.0 * dq.vec() / (2 * h);
    CHECK((w_fd - c.w_b).norm() < 1e-4);
  }
  CHECK(traj.at(0).w_b.norm() > 300.0 * kDeg);
}

TEST_CASE("ideal: delta_q / delta_v at 100 Hz reproduce 10 minutes of the spinning helix") {
  const SpinningHelixTrajectory traj;
  // The ideal increments come from the truth at the interval ends, so the internal rate
  // does not change them (checked bit for bit); 100 Hz internal keeps this test fast in
  // sanitizer builds. The default 1 kHz runs in the output-rate test below.
  ImuErrorModel m = ImuErrorModel::ideal();
  m.internal_rate_hz = 100.0;
  {
    SimulatedImu fine(traj, ImuErrorModel::ideal(), 1);
    SimulatedImu coarse(traj, m, 1);
    for (int k = 1; k <= 100; ++k) {
      const ImuSample a = fine.measure(k * 10'000'000LL, 10'000'000LL);
      const ImuSample b = coarse.measure(k * 10'000'000LL, 10'000'000LL);
      CHECK(a.delta_q.coeffs() == b.delta_q.coeffs());
      CHECK(a.delta_v_mps == b.delta_v_mps);
    }
  }
  SimulatedImu imu(traj, m, 1);
  const StrapdownResult r = integrate_increments(traj, imu, 100, 600.0, m.gravity_n());
  MESSAGE("100 Hz dq/dv strapdown, 10 min: max position error " << r.max_pos_err_m << " m, velocity "
                                                                << r.max_vel_err_mps << " m/s, attitude "
                                                                << r.max_att_err_rad / kDeg << " deg");
  CHECK(r.max_pos_err_m < 0.01);
  CHECK(r.max_att_err_rad < 0.01 * kDeg);
}

TEST_CASE("ideal: acc / gyr at 1 kHz with a second-order strapdown") {
  const SpinningHelixTrajectory traj;
  const ImuErrorModel m = ImuErrorModel::ideal();
  SimulatedImu imu(traj, m, 1);
  const StrapdownResult r = integrate_rates(traj, imu, 1000, 40.0, m.gravity_n());
  MESSAGE("1 kHz acc/gyr strapdown, 40 s: max position error " << r.max_pos_err_m << " m, velocity "
                                                                << r.max_vel_err_mps << " m/s, attitude "
                                                                << r.max_att_err_rad / kDeg << " deg");
  CHECK(r.max_pos_err_m < 0.01);
  CHECK(r.max_att_err_rad < 0.01 * kDeg);
}

TEST_CASE("ideal: acc / gyr are the interval means of specific force and angular rate") {
  const SpinningHelixTrajectory traj;
  const ImuErrorModel m = ImuErrorModel::ideal();
  const Vector3d g = m.gravity_n();
  // 5-point Gauss–Legendre on 40 sub-intervals of each 10 ms interval: the reference mean.
  const double xg[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640};
  const double wg[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                        0.2369268850561891};
  SimulatedImu imu(traj, m, 1);
  double max_f = 0.0;
  double max_w = 0.0;
  double max_inst_f = 0.0;
  for (int k = 1; k <= 150; ++k) {
    const std::int64_t t = k * 10'000'000LL + 3'000'000'000LL * (k % 7);
    const ImuSample s = imu.measure(t, 10'000'000);
    Vector3d f_mean = Vector3d::Zero();
    Vector3d w_mean = Vector3d::Zero();
    const int parts = 40;
    const double len = 0.01 / parts;
    for (int j = 0; j < parts; ++j) {
      const double c = static_cast<double>(t) * 1e-9 - 0.01 + (j + 0.5) * len;
      for (int i = 0; i < 5; ++i) {
        // at() takes integer ns; rounding the nodes changes the mean by < 1e-8.
        const auto tn = static_cast<std::int64_t>(std::llround((c + 0.5 * len * xg[i]) * 1e9));
        const ImuTruth x = traj.at(tn);
        f_mean += wg[i] * 0.5 * len * (x.q_nb.conjugate() * (x.a_n - g));
        w_mean += wg[i] * 0.5 * len * x.w_b;
      }
    }
    f_mean /= 0.01;
    w_mean /= 0.01;
    max_f = std::max(max_f, (s.acc_mps2 - f_mean).norm());
    max_w = std::max(max_w, (s.gyr_radps - w_mean).norm());
    const ImuTruth end = traj.at(t);
    max_inst_f = std::max(max_inst_f, (s.acc_mps2 - end.q_nb.conjugate() * (end.a_n - g)).norm());
  }
  MESSAGE("100 Hz means vs quadrature: acc " << max_f << " m/s^2, gyr " << max_w
                                             << " rad/s (instantaneous end value differs by " << max_inst_f
                                             << " m/s^2)");
  CHECK(max_f < 1e-4);
  CHECK(max_w < 5e-5);  // the coning term h²/12·|ω×dω/dt| of the 1 ms internal step
  CHECK(max_inst_f > 100 * max_f);  // the mean is not the point value
}

TEST_CASE("ideal: output rates other than the internal step (120, 60, 100 Hz, 1 kHz internal)") {
  const SpinningHelixTrajectory traj;
  for (const std::int64_t rate : {120LL, 60LL, 100LL, 7LL}) {
    ImuErrorModel m = ImuErrorModel::ideal();
    SimulatedImu imu(traj, m, 3);
    const StrapdownResult r = integrate_increments(traj, imu, rate, 20.0, m.gravity_n());
    MESSAGE(rate << " Hz dq/dv strapdown, 20 s: position " << r.max_pos_err_m << " m, attitude "
                 << r.max_att_err_rad / kDeg << " deg");
    CHECK(r.max_pos_err_m < (rate >= 60 ? 1e-3 : 0.05));
    CHECK(r.max_att_err_rad < 1e-6);
  }
}

TEST_CASE("non-ideal path with errors that do nothing equals the exact path") {
  const SpinningHelixTrajectory traj;
  ImuErrorModel inert = ImuErrorModel::ideal();
  inert.gyr.range = 1e9;  // finite range: takes the sensor-error path, never clips
  inert.acc.range = 1e9;
  SimulatedImu a(traj, ImuErrorModel::ideal(), 5);
  SimulatedImu b(traj, inert, 5);
  double dq_err = 0.0;
  double dv_err = 0.0;
  double acc_err = 0.0;
  for (int k = 1; k <= 500; ++k) {
    const ImuSample x = a.measure(k * 8'333'333LL, 8'333'333LL);
    const ImuSample y = b.measure(k * 8'333'333LL, 8'333'333LL);
    dq_err = std::max(dq_err, x.delta_q.angularDistance(y.delta_q));
    dv_err = std::max(dv_err, (x.delta_v_mps - y.delta_v_mps).norm());
    acc_err = std::max(acc_err, (x.acc_mps2 - y.acc_mps2).norm());
    CHECK_FALSE(y.acc_clipped);
    CHECK_FALSE(y.gyr_clipped);
  }
  CHECK(dq_err < 1e-12);
  CHECK(dv_err < 1e-12);
  CHECK(acc_err < 1e-12);
}

TEST_CASE("white noise: std of a still recording is density·sqrt(rate)") {
  const StillTrajectory still(Quaterniond(Eigen::AngleAxisd(0.4, Vector3d(1, 2, 3).normalized())));
  const ImuErrorModel m = noise_only();
  for (const std::int64_t rate : {100LL, 120LL, 60LL}) {
    SimulatedImu imu(still, m, 11, 1);
    std::vector<Vector3d> g;
    std::vector<Vector3d> a;
    std::vector<Vector3d> mg;
    const int n = 3000;
    for (int k = 1; k <= n; ++k) {
      const std::int64_t t = output_time(k, rate);
      const ImuSample s = imu.measure(t, t - output_time(k - 1, rate));
      g.push_back(s.gyr_radps);
      a.push_back(s.acc_mps2);
      mg.push_back(s.mag_au);
    }
    const double sr = std::sqrt(static_cast<double>(rate));
    const Stats sg = stats(g);
    const Stats sa = stats(a);
    const Stats sm = stats(mg);
    MESSAGE(rate << " Hz: gyr std " << sg.std.transpose() / kDeg << " deg/s (expected "
                 << m.gyr.noise_density * sr / kDeg << "), acc std " << sa.std.transpose() << " (expected "
                 << m.acc.noise_density * sr << ")");
    for (int i = 0; i < 3; ++i) {
      CHECK(sg.std[i] == doctest::Approx(m.gyr.noise_density * sr).epsilon(0.05).scale(0));
      CHECK(sa.std[i] == doctest::Approx(m.acc.noise_density * sr).epsilon(0.05).scale(0));
      CHECK(sm.std[i] == doctest::Approx(m.mag.noise_density * sr).epsilon(0.05).scale(0));
      CHECK(std::abs(sg.mean[i]) < 4 * m.gyr.noise_density * sr / std::sqrt(n));
    }
    CHECK(std::abs(sa.mean.norm() - m.gravity_mps2()) < 1e-3);
  }
}

TEST_CASE("constant bias and scale factor are applied as configured") {
  const double w = 200.0 * kDeg;
  const ConstantRate traj(Vector3d(0, 0, w), 0.0, 0.0);
  ImuErrorModel m = ImuErrorModel::ideal();
  m.gyr.bias = Vector3d(0.01, -0.02, 0.03);
  m.gyr.scale = Vector3d(0.0, 0.0, 0.02);
  m.acc.bias = Vector3d(0.1, -0.2, 0.3);
  m.acc.scale = Vector3d(0.0, 0.0, -0.01);
  SimulatedImu imu(traj, m, 1);
  CHECK(imu.gyr_turn_on_bias().isApprox(m.gyr.bias));
  const double g = m.gravity_mps2();
  for (int k = 1; k <= 100; ++k) {
    const ImuSample s = imu.measure(k * 10'000'000LL, 10'000'000LL);
    CHECK(s.gyr_radps.x() == doctest::Approx(0.01).epsilon(1e-9).scale(0));
    CHECK(s.gyr_radps.y() == doctest::Approx(-0.02).epsilon(1e-9).scale(0));
    CHECK(s.gyr_radps.z() == doctest::Approx(1.02 * w + 0.03).epsilon(1e-9).scale(0));
    CHECK(s.acc_mps2.x() == doctest::Approx(0.1).epsilon(1e-9).scale(0));
    CHECK(s.acc_mps2.y() == doctest::Approx(-0.2).epsilon(1e-9).scale(0));
    CHECK(s.acc_mps2.z() == doctest::Approx(0.99 * g + 0.3).epsilon(1e-9).scale(0));
    // delta_q integrates the measured rate: the spin angle over 10 ms is scaled too.
    const Eigen::AngleAxisd aa(s.delta_q);
    CHECK(aa.angle() == doctest::Approx(Vector3d(0.01, -0.02, 1.02 * w + 0.03).norm() * 0.01).epsilon(1e-6).scale(0));
  }
  // Drawn realisation: turn-on bias and scale factor with the configured σ over many seeds.
  ImuErrorModel d = ImuErrorModel::ideal();
  d.gyr.bias_sigma = 0.1 * kDeg;
  d.acc.scale_sigma = 1e-3;
  d.acc.misalignment_sigma_rad = 0.1 * kDeg;
  std::vector<Vector3d> biases;
  std::vector<Vector3d> scales;
  double off = 0.0;
  for (std::uint64_t seed = 0; seed < 400; ++seed) {
    const SimulatedImu x(traj, d, seed);
    biases.push_back(x.gyr_turn_on_bias());
    scales.push_back(x.acc_sensitivity().diagonal() - Vector3d::Ones());
    off += x.acc_sensitivity()(0, 1) * x.acc_sensitivity()(0, 1);
  }
  for (int i = 0; i < 3; ++i) {
    CHECK(stats(biases).std[i] == doctest::Approx(0.1 * kDeg).epsilon(0.15).scale(0));
    CHECK(stats(scales).std[i] == doctest::Approx(1e-3).epsilon(0.15).scale(0));
  }
  CHECK(std::sqrt(off / 400) == doctest::Approx(0.1 * kDeg).epsilon(0.15).scale(0));
}

TEST_CASE("in-run bias: random walk and Gauss–Markov statistics") {
  const StillTrajectory still;
  ImuErrorModel m = ImuErrorModel::ideal();
  m.internal_rate_hz = 4.0;  // the bias evolves per output interval; keep the test cheap
  m.gyr.bias_random_walk = 1e-3;
  m.acc.bias_instability = 0.05;
  m.acc.bias_correlation_s = 20.0;
  SimulatedImu imu(still, m, 21);
  std::vector<Vector3d> steps;
  std::vector<Vector3d> gm;
  Vector3d prev = Vector3d::Zero();
  double lag = 0.0;
  double var = 0.0;
  Vector3d prev_gm = Vector3d::Zero();
  for (int k = 1; k <= 3000; ++k) {
    const ImuSample s = imu.measure(k * 1'000'000'000LL, 1'000'000'000LL);
    (void)s;
    const Vector3d b = imu.gyr_bias();
    if (k > 1) steps.push_back(b - prev);
    prev = b;
    const Vector3d ba = imu.acc_bias();
    if (k > 1) {
      lag += ba.dot(prev_gm);
      var += ba.squaredNorm();
    }
    gm.push_back(ba);
    prev_gm = ba;
  }
  for (int i = 0; i < 3; ++i) {
    CHECK(stats(steps).std[i] == doctest::Approx(1e-3).epsilon(0.08).scale(0));
    CHECK(stats(gm).std[i] == doctest::Approx(0.05).epsilon(0.25).scale(0));
  }
  CHECK(lag / var == doctest::Approx(std::exp(-1.0 / 20.0)).epsilon(0.03).scale(0));
}

TEST_CASE("saturation clips at the range and flags the sample") {
  ImuErrorModel m = ImuErrorModel::ideal();
  m.gyr.range = 2000.0 * kDeg;
  m.acc.range = 16.0 * kStandardGravity;
  {
    const ConstantRate slow(Vector3d(0, 1900.0 * kDeg, 0), 10.0 * kStandardGravity, 2 * kPi * 3);
    SimulatedImu imu(slow, m, 1);
    for (int k = 1; k <= 200; ++k) {
      const ImuSample s = imu.measure(k * 10'000'000LL, 10'000'000LL);
      CHECK_FALSE(s.gyr_clipped);
      CHECK_FALSE(s.acc_clipped);
    }
  }
  const ConstantRate fast(Vector3d(0, 0, -2500.0 * kDeg), 25.0 * kStandardGravity, 2 * kPi * 3);
  SimulatedImu imu(fast, m, 1);
  int acc_flags = 0;
  for (int k = 1; k <= 200; ++k) {
    const ImuSample s = imu.measure(k * 10'000'000LL, 10'000'000LL);
    CHECK(s.gyr_clipped);
    CHECK(s.gyr_radps.z() == doctest::Approx(-2000.0 * kDeg).epsilon(1e-12).scale(0));
    CHECK(s.gyr_radps.cwiseAbs().maxCoeff() <= m.gyr.range);
    CHECK(s.acc_mps2.cwiseAbs().maxCoeff() <= m.acc.range);
    CHECK(std::abs(Eigen::AngleAxisd(s.delta_q).angle()) == doctest::Approx(2000.0 * kDeg * 0.01).epsilon(1e-9).scale(0));
    acc_flags += s.acc_clipped ? 1 : 0;
  }
  // The x acceleration (25 g amplitude, in a frame spinning about z) exceeds 16 g part of the time.
  CHECK(acc_flags > 20);
  CHECK(acc_flags < 200);
}

TEST_CASE("quantisation: internal samples are rounded to the LSB") {
  const StillTrajectory still;
  ImuErrorModel m = ImuErrorModel::ideal();
  m.gyr.bias = Vector3d(0.123, -0.026, 0.0);
  m.gyr.lsb = 0.05;
  m.acc.lsb = 0.25;
  SimulatedImu imu(still, m, 1);
  const ImuSample s = imu.measure(10'000'000, 10'000'000);
  CHECK(s.gyr_radps.x() == doctest::Approx(0.10).epsilon(1e-12).scale(0));
  CHECK(s.gyr_radps.y() == doctest::Approx(-0.05).epsilon(1e-12).scale(0));
  CHECK(s.gyr_radps.z() == 0.0);
  const double g = m.gravity_mps2();
  CHECK(s.acc_mps2.z() == doctest::Approx(0.25 * std::round(g / 0.25)).epsilon(1e-12).scale(0));
  // With noise the quantisation is dithered: the mean recovers a sub-LSB bias.
  ImuErrorModel n = m;
  n.gyr.noise_density = 0.002;  // σ = 0.063 rad/s per 1 ms internal sample > LSB
  SimulatedImu noisy(still, n, 2);
  Vector3d sum = Vector3d::Zero();
  for (int k = 1; k <= 1000; ++k) sum += noisy.measure(k * 10'000'000LL, 10'000'000LL).gyr_radps;
  CHECK(sum.x() / 1000 == doctest::Approx(0.123).epsilon(0.05).scale(0));
}

TEST_CASE("magnetometer: unit norm, inclination and declination of the local field; dipoles") {
  const ImuErrorModel m = ImuErrorModel::ideal();
  const Vector3d e = m.earth_field_n();
  CHECK(e.norm() == doctest::Approx(1.0).epsilon(1e-12).scale(0));
  CHECK(std::asin(-e.z()) / kDeg == doctest::Approx(64.39).epsilon(1e-9).scale(0));
  CHECK(std::atan2(e.x(), e.y()) / kDeg == doctest::Approx(4.20).epsilon(1e-9).scale(0));
  const Quaterniond q(Eigen::AngleAxisd(2.0, Vector3d(0.3, -1.0, 0.5).normalized()));
  const StillTrajectory still(q);
  SimulatedImu imu(still, m, 1);
  const ImuSample s = imu.measure(10'000'000, 10'000'000);
  CHECK(s.mag_au.norm() == doctest::Approx(1.0).epsilon(1e-12).scale(0));
  const Vector3d up_b = s.acc_mps2.normalized();  // specific force points up when still
  CHECK(std::asin(-s.mag_au.dot(up_b)) / kDeg == doctest::Approx(64.39).epsilon(1e-9).scale(0));
  CHECK((q * s.mag_au - e).norm() < 1e-12);

  // A dipole 0.5 m below, moment along +z: on the axis B = μ0/4π · 2m / r³.
  ImuErrorModel d = m;
  d.mag_dipoles.push_back({Vector3d(0, 0, -0.5), Vector3d(0, 0, 2.0)});
  const Vector3d field = d.magnetic_field_n(Vector3d::Zero());
  const double expected = 1e-7 * 2.0 * 2.0 / 0.125 / (d.mag_total_uT * 1e-6);
  CHECK((field - e).x() == doctest::Approx(0.0));
  CHECK((field - e).z() == doctest::Approx(expected).epsilon(1e-12).scale(0));
  // Far away the disturbance vanishes; next to it the field stays finite.
  CHECK((d.magnetic_field_n(Vector3d(30, 0, 0)) - e).norm() < 1e-5);
  CHECK(std::isfinite(d.magnetic_field_n(Vector3d(0, 0, -0.5)).norm()));
  const StillTrajectory origin(Quaterniond::Identity(), Vector3d::Zero());
  SimulatedImu near(origin, d, 1);
  CHECK((near.measure(10'000'000, 10'000'000).mag_au - field).norm() < 1e-12);
}

TEST_CASE("Earth rotation: a still IMU senses ω_ie and the increments stay consistent") {
  ImuErrorModel m = ImuErrorModel::ideal();
  m.earth_rotation = true;
  const Quaterniond q(Eigen::AngleAxisd(0.7, Vector3d(1, 1, 0).normalized()));
  const StillTrajectory still(q);
  SimulatedImu imu(still, m, 1);
  const ImuSample s = imu.measure(10'000'000, 10'000'000);
  const Vector3d w_b = q.conjugate() * m.earth_rate_n();
  CHECK((s.gyr_radps - w_b).norm() < 1e-12);  // rounding of 1 ms quaternion increments
  CHECK(m.earth_rate_n().norm() * 3600 / kDeg == doctest::Approx(15.04).epsilon(1e-3).scale(0));
  CHECK((s.acc_mps2 - q.conjugate() * (-m.gravity_n())).norm() < 1e-12);
  CHECK((Eigen::AngleAxisd(s.delta_q).angle() - m.earth_rate_n().norm() * 0.01) < 1e-15);
  // The mtw model has it on; ideal has it off.
  CHECK(ImuErrorModel::mtw().earth_rotation);
  CHECK_FALSE(ImuErrorModel::ideal().earth_rotation);
}

TEST_CASE("determinism: same seed gives identical bytes, other seeds and streams differ") {
  const SpinningHelixTrajectory traj;
  const ImuErrorModel m = ImuErrorModel::mtw();
  const auto a = run_bytes(traj, m, 42, 1, 300);
  const auto b = run_bytes(traj, m, 42, 1, 300);
  const auto c = run_bytes(traj, m, 43, 1, 300);
  const auto d = run_bytes(traj, m, 42, 2, 300);
  CHECK(a == b);
  CHECK(a != c);
  CHECK(a != d);
  // The ideal model does not depend on the seed at all.
  CHECK(run_bytes(traj, ImuErrorModel::ideal(), 1, 1, 50) == run_bytes(traj, ImuErrorModel::ideal(), 2, 3, 50));
}

TEST_CASE("mtw preset: values, description, and a still recording looks like an MTw") {
  const ImuErrorModel m = ImuErrorModel::mtw();
  CHECK(m.gyr.noise_density / kDeg == doctest::Approx(0.01));
  CHECK(m.acc.noise_density == doctest::Approx(200e-6 * kStandardGravity));
  CHECK(m.gyr.range / kDeg == doctest::Approx(2000.0));
  CHECK(m.acc.range == doctest::Approx(16.0 * kStandardGravity));
  CHECK(m.gyr.bias_instability * 0.6174 * 3600 / kDeg == doctest::Approx(10.0));
  CHECK(ImuErrorModel::ideal().gyr.is_ideal());
  CHECK_FALSE(m.gyr.is_ideal());
  const std::string text = m.describe();
  CHECK(text.find("noise density") != std::string::npos);
  CHECK(text.find("gyroscope") != std::string::npos);
  MESSAGE(text);

  const StillTrajectory still;
  SimulatedImu imu(still, m, 7, 1);
  std::vector<Vector3d> g;
  Vector3d acc = Vector3d::Zero();
  Vector3d mag = Vector3d::Zero();
  for (int k = 1; k <= 1000; ++k) {
    const ImuSample s = imu.measure(k * 10'000'000LL, 10'000'000LL);
    g.push_back(s.gyr_radps);
    acc += s.acc_mps2;
    mag += s.mag_au;
    CHECK_FALSE(s.gyr_clipped);
    CHECK_FALSE(s.acc_clipped);
  }
  const Stats sg = stats(g);
  for (int i = 0; i < 3; ++i) CHECK(sg.std[i] / kDeg == doctest::Approx(0.1).epsilon(0.1).scale(0));
  CHECK(std::abs(acc.norm() / 1000 - m.gravity_mps2()) < 0.1);
  CHECK(std::abs(mag.norm() / 1000 - 1.0) < 0.05);
  CHECK((sg.mean - imu.gyr_bias() - imu.gyr_sensitivity() * m.earth_rate_n()).norm() < 5e-4);
}

TEST_CASE("bad input does not crash: dt <= 0, times before the start") {
  const SpinningHelixTrajectory traj;
  SimulatedImu imu(traj, ImuErrorModel::mtw(), 1);
  const ImuSample a = imu.measure(5'000'000, 0);
  CHECK(std::isfinite(a.acc_mps2.norm()));
  const ImuSample b = imu.measure(-20'000'000, -5);
  CHECK(std::isfinite(b.delta_v_mps.norm()));
  CHECK(std::abs(b.delta_q.norm() - 1.0) < 1e-12);
}

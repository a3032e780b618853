// The simulated walker: exact stillness, the step-length relation, human gait ranges,
// determinism, derivative consistency, ground truth. Published ranges are cited in
// docs/sim.md ("Checked against").
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>

#include "stepcal/sim/detail/gait_kinematics.hpp"
#include "stepcal/sim/truth_csv.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal::sim;

namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;
const Eigen::Vector3d kG(0.0, 0.0, -9.81);

Walk walk_of(const std::string& route, int user, std::uint64_t seed = 1, double residual = -1.0) {
  auto r = builtin_route(route);
  REQUIRE(r.has_value());
  auto u = user_preset(user);
  REQUIRE(u.has_value());
  if (residual >= 0.0) u->residual_m = residual;
  WalkOptions opt;
  opt.seed = seed;
  auto w = make_walk(*r, *u, opt);
  REQUIRE_MESSAGE(w.has_value(), (w ? "" : w.error().message));
  return std::move(*w);
}

struct Fit {
  double a = 0, b = 0, se_a = 0, se_b = 0, resid_sd = 0;
  int n = 0;
};

// Least squares s = a·Δθ + b over the strides the model holds for (the paper's Eq. 4–5).
Fit fit(const Walk& w) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& s : w.strides()) {
    if (!s.model_valid) continue;
    sx += s.thigh_amplitude_deg;
    sy += s.length_m;
    sxx += s.thigh_amplitude_deg * s.thigh_amplitude_deg;
    sxy += s.thigh_amplitude_deg * s.length_m;
    ++n;
  }
  Fit f;
  f.n = n;
  const double den = n * sxx - sx * sx;
  f.a = (n * sxy - sx * sy) / den;
  f.b = (sxx * sy - sxy * sx) / den;
  double ss = 0;
  for (const auto& s : w.strides()) {
    if (!s.model_valid) continue;
    const double e = s.length_m - (f.a * s.thigh_amplitude_deg + f.b);
    ss += e * e;
  }
  f.resid_sd = std::sqrt(ss / (n - 2));
  const double var = ss / (n - 2);
  f.se_a = std::sqrt(var * n / den);
  f.se_b = std::sqrt(var * sxx / den);
  return f;
}

bool same(const ImuTruth& a, const ImuTruth& b) {
  return a.t_ns == b.t_ns && a.p_n == b.p_n && a.v_n == b.v_n && a.a_n == b.a_n &&
         a.q_nb.coeffs() == b.q_nb.coeffs() && a.w_b == b.w_b;
}

const TrueStride* steady_stride(const Walk& w, double v_lo, double v_hi, int skip = 0) {
  for (const auto& s : w.strides()) {
    if (s.kind == StrideKind::level && s.model_valid && s.speed_mps > v_lo && s.speed_mps < v_hi &&
        std::abs(s.heading_deg - w.strides()[static_cast<std::size_t>(std::max(0, s.index - 1))].heading_deg) < 2.0) {
      if (skip-- == 0) return &s;
    }
  }
  return nullptr;
}

}  // namespace

TEST_CASE("the foot is exactly still in its stance intervals, both IMUs at the stops") {
  const Walk w = walk_of("building", 2);
  REQUIRE(w.stances().size() == w.strides().size() + 1);
  std::mt19937_64 rng(3);
  int checked = 0;
  for (const auto& st : w.stances()) {
    REQUIRE(st.end_ns > st.start_ns);
    std::uniform_int_distribution<std::int64_t> pick(st.start_ns, st.end_ns);
    for (int k = 0; k < 6; ++k) {
      const std::int64_t t = k == 0 ? st.start_ns : k == 1 ? st.end_ns : pick(rng);
      const ImuTruth x = w.foot().at(t);
      CHECK(x.v_n.norm() <= 1e-12);
      CHECK(x.w_b.norm() <= 1e-12);
      CHECK(x.a_n.norm() <= 1e-12);
      CHECK((x.p_n - st.foot_position_m).norm() <= 1e-12);
      ++checked;
    }
  }
  CHECK(checked > 4000);
  for (const auto& g : w.gt_points()) {
    REQUIRE(g.stop_end_ns - g.stop_start_ns > 1'900'000'000);
    for (std::int64_t t = g.stop_start_ns; t <= g.stop_end_ns; t += 250'000'000) {
      for (const ImuTrajectory* tr : {&w.foot(), &w.thigh()}) {
        const ImuTruth x = tr->at(t);
        CHECK(x.v_n.norm() <= 1e-12);
        CHECK(x.w_b.norm() <= 1e-12);
        CHECK(x.a_n.norm() <= 1e-9);
      }
    }
    // The point is under the body, between the feet.
    CHECK((g.foot_imu_m.head<2>() - g.position_m.head<2>()).norm() < 0.3);
    CHECK(g.foot_imu_m.z() - g.position_m.z() == doctest::Approx(0.25 * 0.152 * w.user().height_m).epsilon(0.01).scale(0));
  }
}

TEST_CASE("stance-to-stance displacement is the stride length") {
  const Walk w = walk_of("calibration", 4);
  for (const auto& s : w.strides()) {
    const auto& a = w.stances()[static_cast<std::size_t>(s.index)];
    const auto& b = w.stances()[static_cast<std::size_t>(s.index) + 1];
    const Eigen::Vector3d d = b.foot_position_m - a.foot_position_m;
    CHECK(d.head<2>().norm() == doctest::Approx(s.length_m).epsilon(1e-12).scale(0));
    CHECK(s.start_ns == a.start_ns);
    CHECK(s.end_ns == b.start_ns);
    CHECK(s.toe_off_ns > a.end_ns);
    CHECK(s.heel_strike_ns > s.toe_off_ns);
    CHECK(s.heel_strike_ns < b.start_ns);
    CHECK(s.thigh_min_ns < s.thigh_max_ns);
  }
}

TEST_CASE("stride length and thigh amplitude fit back to the user's a and b") {
  SUBCASE("without residual: exactly") {
    for (int user = 1; user <= 4; ++user) {
      const Walk w = walk_of("calibration", user, 5, 0.0);
      const Fit f = fit(w);
      const UserModel& u = w.user();
      CHECK(f.n > 250);
      CHECK(std::abs(f.a - u.slope_m_per_deg) < 0.01 * u.slope_m_per_deg);
      CHECK(std::abs(f.b - u.offset_m) < 0.01 * std::max(std::abs(u.offset_m), 0.1));
      CHECK(f.resid_sd < 1e-9);
    }
  }
  SUBCASE("with the preset residual: within the statistical expectation") {
    for (int user = 1; user <= 4; ++user) {
      const Walk w = walk_of("calibration", user, 100 + static_cast<std::uint64_t>(user));
      const Fit f = fit(w);
      const UserModel& u = w.user();
      std::printf("user %d: n=%d a=%.5f±%.5f (true %.4f) b=%.3f±%.3f (true %.2f) resid %.3f m\n", user, f.n,
                  f.a, f.se_a, u.slope_m_per_deg, f.b, f.se_b, u.offset_m, f.resid_sd);
      CHECK(std::abs(f.a - u.slope_m_per_deg) < 4.0 * f.se_a);
      CHECK(std::abs(f.b - u.offset_m) < 4.0 * f.se_b);
      CHECK(f.resid_sd > 0.8 * u.residual_m);
      CHECK(f.resid_sd < 1.2 * u.residual_m);
    }
  }
  SUBCASE("the truth table's Δθ is the thigh pitch's peak-to-peak in each cycle") {
    const Walk w = walk_of("corridor", 2);
    int n = 0;
    for (const auto& s : w.strides()) {
      double lo = 1e9, hi = -1e9;
      for (std::int64_t t = s.thigh_min_ns - 150'000'000; t <= s.thigh_max_ns + 50'000'000; t += 1'000'000) {
        const double th = w.thigh_pitch_rad(t) / kDeg;
        lo = std::min(lo, th);
        hi = std::max(hi, th);
      }
      CHECK(w.thigh_pitch_rad(s.thigh_min_ns) / kDeg == doctest::Approx(s.thigh_min_deg).epsilon(1e-9).scale(0));
      CHECK(w.thigh_pitch_rad(s.thigh_max_ns) / kDeg == doctest::Approx(s.thigh_max_deg).epsilon(1e-9).scale(0));
      CHECK(lo >= s.thigh_min_deg - 1e-6);  // monotone between the extremes: no overshoot
      CHECK(hi <= s.thigh_max_deg + 1e-6);
      CHECK(s.thigh_amplitude_deg == doctest::Approx(s.thigh_max_deg - s.thigh_min_deg));
      ++n;
    }
    CHECK(n > 50);
  }
}

TEST_CASE("gait timing and signal ranges are human") {
  // Level, steady strides at normal speed (5 km/h block of the calibration walk), for all
  // four users; ranges and sources in docs/sim.md.
  for (int user = 1; user <= 4; ++user) {
    CAPTURE(user);
    const Walk w = walk_of("calibration", user, 9);
    const auto& ft = static_cast<const detail::FootTrajectory&>(w.foot());
    const double L = 0.152 * w.user().height_m;
    int n = 0;
    for (int k = 0; k < 6; ++k) {
      const TrueStride* s = steady_stride(w, 1.25, 1.55, 2 * k);
      REQUIRE(s != nullptr);
      const auto& st0 = w.stances()[static_cast<std::size_t>(s->index)];
      const auto& st1 = w.stances()[static_cast<std::size_t>(s->index) + 1];
      const double cycle = 120.0 / s->cadence_spm;
      CHECK(s->cadence_spm > 100.0);
      CHECK(s->cadence_spm < 125.0);
      CHECK(s->length_m > 1.25);
      // Strides up to 1.65 m, or 0.9 × height for the tall, long-striding user 2.
      CHECK(s->length_m < std::max(1.65, 0.9 * w.user().height_m));
      CHECK(s->thigh_amplitude_deg > 35.0);
      // Published thigh ranges are 45–50° at normal to fast speeds; a person's own range
      // may lie a little above (user 4 ≈ 50°).
      CHECK(s->thigh_amplitude_deg < 52.0);
      // Swing ≈ 38–42 % of the cycle; exactly still (foot flat) ≈ 20–35 %.
      const double swing = static_cast<double>(s->heel_strike_ns - s->toe_off_ns) * 1e-9 / cycle;
      CHECK(swing > 0.34);
      CHECK(swing < 0.43);
      const double still = static_cast<double>(st1.end_ns - st1.start_ns) * 1e-9 / cycle;
      CHECK(still > 0.20);
      CHECK(still < 0.35);
      double foot_w = 0, foot_f = 0, thigh_w = 0, thigh_f = 0, pmin = 0, pmax = 0, zlo = 1e9, zhi = -1e9;
      double tip_min = 1e9, heel_min = 1e9;
      const auto& th = static_cast<const detail::ThighTrajectory&>(w.thigh());
      for (std::int64_t t = st0.start_ns; t < st1.start_ns; t += 2'000'000) {
        const ImuTruth f = w.foot().at(t);
        const ImuTruth h = w.thigh().at(t);
        foot_w = std::max(foot_w, f.w_b.norm());
        foot_f = std::max(foot_f, (f.a_n - kG).norm());
        thigh_w = std::max(thigh_w, h.w_b.norm());
        thigh_f = std::max(thigh_f, (h.a_n - kG).norm());
        const detail::FootPose p = ft.pose(static_cast<double>(t) * 1e-9);
        pmin = std::min(pmin, p.pitch.v);
        pmax = std::max(pmax, p.pitch.v);
        const double hz = th.hip(static_cast<double>(t) * 1e-9).v.z();
        zlo = std::min(zlo, hz);
        zhi = std::max(zhi, hz);
        if (p.mode == detail::FootMode::swing) {
          const double u = static_cast<double>(t - s->toe_off_ns) / static_cast<double>(s->heel_strike_ns - s->toe_off_ns);
          heel_min = std::min(heel_min, p.origin.v.z());
          if (u > 0.15 && u < 0.85) {
            tip_min = std::min(tip_min, (p.origin.v + p.r_nf.v * Eigen::Vector3d(L, 0, 0)).z());
          }
        }
      }
      CHECK(foot_w / kDeg > 380.0);  // peak foot gyro in swing 400–700 °/s
      CHECK(foot_w / kDeg < 700.0);
      CHECK(foot_f < 16.0 * 9.81);   // inside the MTw's ±16 g
      CHECK(thigh_w / kDeg < 200.0); // thigh |ω| ≲ 200 °/s
      CHECK(thigh_w / kDeg > 120.0);
      CHECK(thigh_f < 2.5 * 9.81);   // thigh |a| ≲ 2.5 g
      CHECK(pmin / kDeg < -35.0);    // push-off: toes down 35–50°
      CHECK(pmin / kDeg > -52.0);
      CHECK(pmax / kDeg > 12.0);     // heel strike: toes up ≈ 20°
      CHECK(pmax / kDeg < 25.0);
      CHECK(zhi - zlo > 0.025);      // pelvis vertical excursion 3–5 cm
      CHECK(zhi - zlo < 0.06);
      CHECK(heel_min >= -1e-9);      // never through the floor
      CHECK(tip_min > 0.005);        // minimum toe clearance ≈ 1–2 cm
      CHECK(tip_min < 0.03);
      ++n;
    }
    CHECK(n == 6);
  }
}

TEST_CASE("faster walking: longer strides, higher cadence, larger Δθ, shorter stance") {
  const Walk w = walk_of("calibration", 3, 21);
  const TrueStride* slow = steady_stride(w, 1.25, 1.5);
  const TrueStride* fast = steady_stride(w, 1.8, 2.2);
  REQUIRE(slow != nullptr);
  REQUIRE(fast != nullptr);
  CHECK(fast->length_m > slow->length_m + 0.15);
  CHECK(fast->cadence_spm > slow->cadence_spm + 8.0);
  CHECK(fast->thigh_amplitude_deg > slow->thigh_amplitude_deg + 3.0);
  CHECK(fast->cadence_spm < 145.0);
  auto still = [&](const TrueStride& s) {
    const auto& st = w.stances()[static_cast<std::size_t>(s.index) + 1];
    return static_cast<double>(st.end_ns - st.start_ns) * 1e-9 * s.cadence_spm / 120.0;
  };
  CHECK(still(*fast) < still(*slow));
  double thigh_w = 0;
  for (std::int64_t t = fast->start_ns; t < fast->end_ns; t += 2'000'000) {
    thigh_w = std::max(thigh_w, w.thigh().at(t).w_b.norm());
  }
  CHECK(thigh_w / kDeg < 260.0);
}

TEST_CASE("stairs: one riser per step, larger thigh swing going up") {
  const Walk w = walk_of("building", 1, 4);
  int up = 0, down = 0;
  double up_amp = 0, level_amp = 0;
  int n_level = 0;
  for (const auto& s : w.strides()) {
    if (s.kind == StrideKind::stairs_up && std::abs(s.height_change_m - 0.35) < 1e-9) {
      ++up;
      up_amp += s.thigh_amplitude_deg;
      CHECK(s.length_m == doctest::Approx(0.56).epsilon(1e-6).scale(0));
      CHECK_FALSE(s.model_valid);
    }
    if (s.kind == StrideKind::stairs_down && std::abs(s.height_change_m + 0.35) < 1e-9) ++down;
    if (s.kind == StrideKind::level && s.model_valid) {
      level_amp += s.thigh_amplitude_deg;
      ++n_level;
    }
  }
  CHECK(up > 20);
  CHECK(down > 20);
  CHECK(up_amp / up > level_amp / n_level + 8.0);
  // Floors: every stop's height is a multiple of 3.5 m, and the walk ends where it began.
  for (const auto& g : w.gt_points()) {
    const double f = g.position_m.z() / 3.5;
    CHECK(std::abs(f - std::round(f)) < 1e-9);
  }
  CHECK(std::abs(w.gt_points().back().position_m.z()) < 1e-9);
  // The sole never enters a stair: the heel stays above the lower of the two floors.
  const auto& ft = static_cast<const detail::FootTrajectory&>(w.foot());
  for (const auto& s : w.strides()) {
    if (s.kind != StrideKind::stairs_up && s.kind != StrideKind::stairs_down) continue;
    const double z0 = w.stances()[static_cast<std::size_t>(s.index)].foot_position_m.z();
    const double z1 = w.stances()[static_cast<std::size_t>(s.index) + 1].foot_position_m.z();
    const double lever_z = 0.25 * 0.152 * w.user().height_m;
    for (std::int64_t t = s.toe_off_ns; t < s.heel_strike_ns; t += 5'000'000) {
      CHECK(ft.pose(static_cast<double>(t) * 1e-9).origin.v.z() > std::min(z0, z1) - lever_z - 1e-9);
    }
  }
}

TEST_CASE("determinism: the same seed gives the same walk, another seed another") {
  const Walk a = walk_of("corridor", 3, 42);
  const Walk b = walk_of("corridor", 3, 42);
  const Walk c = walk_of("corridor", 3, 43);
  REQUIRE(a.duration_ns() == b.duration_ns());
  REQUIRE(a.strides().size() == b.strides().size());
  for (std::size_t i = 0; i < a.strides().size(); ++i) {
    CHECK(a.strides()[i].length_m == b.strides()[i].length_m);
    CHECK(a.strides()[i].thigh_amplitude_deg == b.strides()[i].thigh_amplitude_deg);
  }
  for (std::int64_t t = 0; t < a.duration_ns(); t += 7'777'777) {
    CHECK(same(a.foot().at(t), b.foot().at(t)));
    CHECK(same(a.thigh().at(t), b.thigh().at(t)));
  }
  CHECK(a.thigh_mounting().angularDistance(c.thigh_mounting()) > 1.0 * kDeg);
  CHECK(a.foot_mounting().angularDistance(c.foot_mounting()) > 0.1 * kDeg);
  bool differs = false;
  for (std::size_t i = 0; i < std::min(a.strides().size(), c.strides().size()); ++i) {
    differs = differs || a.strides()[i].length_m != c.strides()[i].length_m;
  }
  CHECK(differs);
}

TEST_CASE("mounting: random by default with the swing axis off the case axes; overrides honoured") {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Walk w = walk_of("corridor", 1, seed);
    // Dominant axis of the thigh gyro while walking, in the case frame.
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    const auto& s0 = w.strides()[3];
    for (std::int64_t t = s0.start_ns; t < w.strides()[12].end_ns; t += 5'000'000) {
      const Eigen::Vector3d g = w.thigh().at(t).w_b;
      c += g * g.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(c);
    const Eigen::Vector3d axis = es.eigenvectors().col(2);
    CAPTURE(seed);
    CHECK(axis.cwiseAbs().maxCoeff() < 0.95);
    // ... and it is the leg's medio-lateral axis seen through the mounting.
    const Eigen::Vector3d lat = w.thigh_mounting().conjugate() * Eigen::Vector3d::UnitY();
    CHECK(std::abs(axis.dot(lat)) > 0.97);
  }
  auto r = builtin_route("corridor");
  auto u = user_preset(2);
  WalkOptions opt;
  opt.thigh_mounting = Eigen::Quaterniond::Identity();
  opt.foot_mounting = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  auto w = make_walk(*r, *u, opt);
  REQUIRE(w.has_value());
  CHECK(w->thigh_mounting().angularDistance(Eigen::Quaterniond::Identity()) < 1e-12);
  CHECK(w->foot_mounting().angularDistance(*opt.foot_mounting) < 1e-12);
  // Identity mounting, standing: case axes = thigh axes = body (yaw 0 → east) axes.
  const ImuTruth x = w->thigh().at(1'000'000'000);
  CHECK(x.q_nb.angularDistance(Eigen::Quaterniond::Identity()) < 1e-9);
  opt.thigh_mounting = Eigen::Quaterniond(2, 0, 0, 0);
  auto bad = make_walk(*r, *u, opt);
  REQUIRE_FALSE(bad.has_value());
  CHECK(bad.error().code == WalkErrc::bad_options);
  UserModel nobody = *u;
  nobody.height_m = 3.0;
  auto bad_user = make_walk(*r, nobody, {});
  REQUIRE_FALSE(bad_user.has_value());
  CHECK(bad_user.error().code == WalkErrc::bad_user);
  CHECK(bad_user.error().message.find("height") != std::string::npos);
}

TEST_CASE("derivatives agree with central finite differences, and are continuous at every phase switch") {
  const Walk w = walk_of("building", 3, 8);
  const auto& ft = static_cast<const detail::FootTrajectory&>(w.foot());
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<std::int64_t> pick(1'000'000, w.duration_ns() - 1'000'000);
  const std::int64_t h = 20'000;  // 20 µs
  const double hs = 2e-5;
  auto check_fd = [&](const ImuTrajectory& tr, std::int64_t t) {
    const ImuTruth m = tr.at(t - h);
    const ImuTruth x = tr.at(t);
    const ImuTruth p = tr.at(t + h);
    const Eigen::Vector3d v_fd = (p.p_n - m.p_n) / (2 * hs);
    const Eigen::Vector3d a_fd = (p.v_n - m.v_n) / (2 * hs);
    // ω from the attitude change: q(t−h)⁻¹ q(t+h) ≈ exp(ω·2h) in the body frame.
    const Eigen::AngleAxisd d(m.q_nb.conjugate() * p.q_nb);
    const Eigen::Vector3d w_fd = d.axis() * d.angle() / (2 * hs);
    CHECK((v_fd - x.v_n).norm() < 1e-6 + 1e-6 * x.v_n.norm());
    CHECK((a_fd - x.a_n).norm() < 2e-3 + 1e-4 * x.a_n.norm());
    CHECK((w_fd - x.w_b).norm() < 1e-6 + 1e-5 * x.w_b.norm());
  };
  for (int i = 0; i < 3000; ++i) {
    const std::int64_t t = pick(rng);
    check_fd(w.foot(), t);
    check_fd(w.thigh(), t);
  }
  // At every switch of the foot's mode (heel off, toe off, heel strike, foot flat) the
  // values on both sides agree: position, velocity, acceleration, attitude, rate.
  int switches = 0;
  for (std::size_t i = 1; i < ft.phases.size(); ++i) {
    const auto t = static_cast<std::int64_t>(std::llround(ft.phases[i].t0 * 1e9));
    const ImuTruth a = w.foot().at(t - 10);
    const ImuTruth b = w.foot().at(t + 10);
    CHECK((a.p_n - b.p_n).norm() < 1e-6);
    CHECK((a.v_n - b.v_n).norm() < 1e-5);
    CHECK((a.a_n - b.a_n).norm() < 1e-3);
    CHECK(a.q_nb.angularDistance(b.q_nb) < 1e-6);
    CHECK((a.w_b - b.w_b).norm() < 1e-5);
    check_fd(w.foot(), t);
    ++switches;
  }
  CHECK(switches > 2000);
}

TEST_CASE("truth CSV files") {
  const Walk w = walk_of("corridor", 2);
  const std::string dir = std::filesystem::temp_directory_path().string() + "/stepcal_truth_" +
                          std::to_string(std::random_device{}());
  auto r = write_truth_csv(dir, w, 20.0);
  REQUIRE_MESSAGE(r.has_value(), (r ? "" : r.error().message));
  auto lines = [&](const std::string& f, std::string& header) {
    std::ifstream in(dir + "/" + f);
    REQUIRE(in.good());
    std::getline(in, header);
    std::string l;
    int n = 0;
    std::string last;
    while (std::getline(in, l)) {
      ++n;
      last = l;
    }
    CHECK(std::count(last.begin(), last.end(), ',') == std::count(header.begin(), header.end(), ','));
    return n;
  };
  std::string h;
  const int samples = lines("foot_truth.csv", h);
  CHECK(h == "t_s,px_m,py_m,pz_m,vx_mps,vy_mps,vz_mps,qw,qx,qy,qz,wx_radps,wy_radps,wz_radps");
  CHECK(samples == static_cast<int>(w.duration_ns() / 50'000'000) + 1);
  CHECK(lines("thigh_truth.csv", h) == samples);
  CHECK(lines("strides.csv", h) == static_cast<int>(w.strides().size()));
  CHECK(h.rfind("index,kind,model_valid,", 0) == 0);
  CHECK(lines("stances.csv", h) == static_cast<int>(w.stances().size()));
  CHECK(lines("gt_points.csv", h) == static_cast<int>(w.gt_points().size()));
  CHECK(h.rfind("id,visit,x_m,y_m,z_m,stop_start_s,stop_end_s", 0) == 0);
  CHECK_FALSE(write_truth_csv(dir, w, 0.0).has_value());
  CHECK(write_truth_csv("/proc/stepcal_no_such_dir", w, 10.0).error().code == WalkErrc::io);
  std::filesystem::remove_all(dir);
}

TEST_CASE("corridor: repeated visits of a point are at the same true position") {
  const Walk w = walk_of("corridor", 1);
  REQUIRE(w.gt_points().size() == 6);
  for (const auto& g : w.gt_points()) {
    for (const auto& o : w.gt_points()) {
      if (g.id == o.id) CHECK((g.position_m - o.position_m).norm() < 1e-9);
    }
  }
  CHECK((w.gt_points()[0].position_m - w.gt_points()[1].position_m).head<2>().norm() ==
        doctest::Approx(std::hypot(35.0, 1.2)).epsilon(1e-9).scale(0));
  CHECK(w.gt_points()[2].visit == 1);
  // Standing start of at least 10 s: both IMUs exactly still.
  for (std::int64_t t = 0; t < 10'000'000'000; t += 500'000'000) {
    CHECK(w.foot().at(t).v_n.norm() == 0.0);
    CHECK(w.thigh().at(t).w_b.norm() == 0.0);
  }
}

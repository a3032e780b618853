// Body effects (trajectory decorators): each effect has its documented magnitude on a
// simple synthetic base, switching it off gives exactly the base and leaves the others
// unchanged, p/v/a and q/w_b stay exact derivatives, same seed → same values, micro-motion
// keeps the mean stance position; strict JSON. Magnitudes and sources: docs/sim.md,
// "Body effects".
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "stepcal/sim/body_effects.hpp"
#include "stepcal/sim/detail/jet.hpp"
#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal::sim;

namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;
constexpr double kG = 9.81;
constexpr std::int64_t kSec = 1'000'000'000;

// A thigh-like segment swinging about its y axis, θ = 20°·sin(2π·0.9·t), on a hip that
// moves forward at 1.3 m/s, IMU 0.3 m below the hip: exact jets.
class SwingingSegment final : public ImuTrajectory {
 public:
  explicit SwingingSegment(std::int64_t duration_ns) : duration_ns_(duration_ns) {}
  [[nodiscard]] ImuTruth at(std::int64_t t_ns) const override {
    using namespace stepcal::sim::detail;
    const double t = static_cast<double>(t_ns) * 1e-9;
    const double w = 2.0 * 3.141592653589793 * 0.9;
    const double A = 20.0 * kDeg;
    const Jet th{A * std::sin(w * t), A * w * std::cos(w * t), -A * w * w * std::sin(w * t)};
    const Mat3Jet r = rot(1, th);
    Vec3Jet p = r * Eigen::Vector3d(0.0, 0.0, -0.3);
    p.v += Eigen::Vector3d(1.3 * t, 0.0, 0.9);
    p.d += Eigen::Vector3d(1.3, 0.0, 0.0);
    ImuTruth s;
    s.t_ns = t_ns;
    s.p_n = p.v;
    s.v_n = p.d;
    s.a_n = p.dd;
    s.q_nb = Eigen::Quaterniond(Eigen::AngleAxisd(th.v, Eigen::Vector3d::UnitY()));
    s.w_b = body_rate(r);
    return s;
  }
  [[nodiscard]] std::int64_t duration_ns() const override { return duration_ns_; }

 private:
  std::int64_t duration_ns_;
};

// Heel strikes every 1.1 s from 1 s on; still stances from 0.12 s to 0.45 s after each.
// With a stop: no heel strikes in [stop_from, stop_to).
GaitEvents synthetic_events(double duration_s, double stop_from = 1e9, double stop_to = 1e9) {
  GaitEvents ev;
  ev.duration_ns = static_cast<std::int64_t>(duration_s * 1e9);
  for (double t = 1.0; t + 1.2 < duration_s; t += 1.1) {
    if (t >= stop_from && t < stop_to) continue;
    const auto hs = static_cast<std::int64_t>(std::llround(t * 1e9));
    ev.heel_strikes_ns.push_back(hs);
    ev.stances.push_back({hs + 120'000'000, hs + 450'000'000});
  }
  return ev;
}

std::shared_ptr<const ImuTrajectory> still_base(double duration_s) {
  return std::make_shared<StillTrajectory>(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
                                           Eigen::Vector3d(2.0, -1.0, 0.05),
                                           static_cast<std::int64_t>(duration_s * 1e9));
}

std::shared_ptr<const ImuTrajectory> swinging_base(double duration_s) {
  return std::make_shared<SwingingSegment>(static_cast<std::int64_t>(duration_s * 1e9));
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

bool identical(const ImuTruth& a, const ImuTruth& b) {
  return a.t_ns == b.t_ns && a.p_n == b.p_n && a.v_n == b.v_n && a.a_n == b.a_n &&
         a.q_nb.coeffs() == b.q_nb.coeffs() && a.w_b == b.w_b;
}

Eigen::Vector3d rotvec(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);
  return aa.angle() * aa.axis();
}

// Times to check: random over the whole walk plus random ones in the first 0.5 s after
// every heel strike (where the events live).
std::vector<std::int64_t> check_times(const GaitEvents& ev, std::uint64_t seed, int n_random = 300) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::int64_t> all(10'000, ev.duration_ns - 10'000);
  std::uniform_int_distribution<std::int64_t> near(0, 500'000'000);
  std::vector<std::int64_t> t;
  for (int i = 0; i < n_random; ++i) t.push_back(all(rng));
  for (std::int64_t hs : ev.heel_strikes_ns) {
    for (int i = 0; i < 3; ++i) t.push_back(std::min(hs + near(rng), ev.duration_ns - 10'000));
  }
  return t;
}

// Central differences: v ≈ dp/dt, a ≈ dv/dt, w_b ≈ body rate of q.
void check_consistency(const ImuTrajectory& tr, const std::vector<std::int64_t>& times) {
  constexpr std::int64_t h_ns = 2'000;  // 2 µs
  const double h = static_cast<double>(h_ns) * 1e-9;
  double worst_v = 0, worst_a = 0, worst_w = 0;
  for (std::int64_t t : times) {
    const ImuTruth m = tr.at(t - h_ns);
    const ImuTruth c = tr.at(t);
    const ImuTruth p = tr.at(t + h_ns);
    const Eigen::Vector3d v_fd = (p.p_n - m.p_n) / (2 * h);
    const Eigen::Vector3d a_fd = (p.v_n - m.v_n) / (2 * h);
    const Eigen::Vector3d w_fd = (rotvec(c.q_nb.conjugate() * p.q_nb) + rotvec(m.q_nb.conjugate() * c.q_nb)) / (2 * h);
    worst_v = std::max(worst_v, (v_fd - c.v_n).norm());
    worst_a = std::max(worst_a, (a_fd - c.a_n).norm());
    worst_w = std::max(worst_w, (w_fd - c.w_b).norm());
  }
  CHECK(worst_v < 1e-6);   // m/s
  CHECK(worst_a < 2e-3);   // m/s² (truncation of the difference at 30 Hz, 10 g is ~1e-4)
  CHECK(worst_w < 1e-5);   // rad/s
  MESSAGE("worst |Δv| ", worst_v, " m/s, |Δa| ", worst_a, " m/s², |Δw| ", worst_w, " rad/s");
}

// Samples tr and base every step_ns over [a, b] and returns the max of f(tr, base).
template <class F>
double max_over(const ImuTrajectory& tr, const ImuTrajectory& base, std::int64_t a, std::int64_t b,
                std::int64_t step_ns, F f) {
  double m = 0.0;
  for (std::int64_t t = a; t <= b; t += step_ns) m = std::max(m, f(tr.at(t), base.at(t)));
  return m;
}

BodyEffects only(const BodyEffects& all, int which) {
  BodyEffects f;
  if (which == 0) f.thigh_wobble = all.thigh_wobble;
  if (which == 1) f.pocket_drift = all.pocket_drift;
  if (which == 2) f.pocket_slips = all.pocket_slips;
  if (which == 3) f.heel_strike = all.heel_strike;
  if (which == 4) f.stance_micro_motion = all.stance_micro_motion;
  return f;
}

}  // namespace

// ---- 1. thigh wobble ----------------------------------------------------------------------

TEST_CASE("thigh wobble: peak rotation and displacement as set, at the set frequency, only after heel strikes") {
  const GaitEvents ev = synthetic_events(20.0);
  const auto base = swinging_base(20.0);
  ThighWobble k = BodyEffects::typical().thigh_wobble;
  k.jitter = 0.0;
  const auto tr = make_thigh_wobble(base, k, ev, 7);
  const auto* osc = dynamic_cast<const EventOscillationTrajectory*>(tr.get());
  REQUIRE(osc != nullptr);
  REQUIRE(osc->events().size() == ev.heel_strikes_ns.size());

  const std::int64_t hs = ev.heel_strikes_ns[3];
  const auto& e = osc->events()[3];
  const auto t_end = static_cast<std::int64_t>(e.t_end * 1e9);
  const double peak_angle = max_over(*tr, *base, hs, t_end, 100'000, [](const ImuTruth& a, const ImuTruth& b) {
    return angle_between(b.q_nb, a.q_nb);
  });
  const double peak_disp = max_over(*tr, *base, hs, t_end, 100'000, [](const ImuTruth& a, const ImuTruth& b) {
    return (a.p_n - b.p_n).norm();
  });
  CHECK(peak_angle / kDeg == doctest::Approx(k.angle_deg).epsilon(0.01).scale(0));
  CHECK(peak_disp * 1e3 == doctest::Approx(k.displacement_mm).epsilon(0.01).scale(0));

  // Frequency from the zero crossings of the displacement along its direction.
  int crossings = 0;
  double prev = 0.0;
  double first = 0, last = 0;
  for (std::int64_t t = hs + 1'000'000; t < t_end; t += 100'000) {
    const double x = (tr->at(t).p_n - base->at(t).p_n).dot(e.dir_n);
    if (prev != 0.0 && (x > 0) != (prev > 0)) {
      if (crossings == 0) first = static_cast<double>(t) * 1e-9;
      last = static_cast<double>(t) * 1e-9;
      ++crossings;
    }
    prev = x;
  }
  REQUIRE(crossings >= 6);
  const double f = 0.5 * (crossings - 1) / (last - first);
  CHECK(f == doctest::Approx(k.frequency_hz).epsilon(0.03).scale(0));

  // Before the first heel strike the base is untouched, bit for bit.
  for (std::int64_t t = 0; t < ev.heel_strikes_ns.front(); t += 37'000'000) CHECK(identical(tr->at(t), base->at(t)));
  // Decayed: 0.35 s after a heel strike less than 2 % of the peak.
  CHECK(angle_between(base->at(hs + 350'000'000).q_nb, tr->at(hs + 350'000'000).q_nb) < 0.02 * k.angle_deg * kDeg);
}

TEST_CASE("thigh wobble: jitter scales events within [1 − jitter, 1] of the peak") {
  const GaitEvents ev = synthetic_events(30.0);
  const auto base = still_base(30.0);
  ThighWobble k = BodyEffects::typical().thigh_wobble;
  k.displacement_mm = 0.0;
  const auto tr = make_thigh_wobble(base, k, ev, 3);
  double lo = 1e9, hi = 0;
  for (std::int64_t hs : ev.heel_strikes_ns) {
    const double a = max_over(*tr, *base, hs, hs + 300'000'000, 200'000, [](const ImuTruth& x, const ImuTruth& y) {
      return angle_between(y.q_nb, x.q_nb);
    });
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  CHECK(hi / kDeg <= k.angle_deg * 1.001);
  CHECK(lo / kDeg >= k.angle_deg * (1.0 - k.jitter) * 0.99);
  CHECK(hi - lo > 0.05 * k.angle_deg * kDeg);  // it does vary
}

// ---- 2. pocket drift -----------------------------------------------------------------------

TEST_CASE("pocket drift: rate per minute of walking, no drift while stopped") {
  // Walk from 1 s to 20 s, stop until 40 s, walk on to 60 s.
  const GaitEvents ev = synthetic_events(60.0, 20.0, 40.0);
  const auto base = swinging_base(60.0);
  const PocketDrift k{.rate_deg_per_min = 3.0};
  const auto tr = make_pocket_drift(base, k, ev, 11);
  const auto* st = dynamic_cast<const SmoothStepRotationTrajectory*>(tr.get());
  REQUIRE(st != nullptr);
  double walking = 0.0;
  for (const auto& s : st->steps()) walking += s.t1 - s.t0;
  const std::int64_t t_end = ev.heel_strikes_ns.back() + 1;
  const double total = angle_between(base->at(t_end).q_nb, tr->at(t_end).q_nb);
  CHECK(total / kDeg == doctest::Approx(k.rate_deg_per_min * walking / 60.0).epsilon(1e-9).scale(0));
  // Walking time counted: every stride of 1.1 s except across the stop.
  CHECK(walking == doctest::Approx(1.1 * static_cast<double>(ev.heel_strikes_ns.size() - 2)).epsilon(1e-6).scale(0));
  // During the stop the drift angle does not change.
  const double a25 = angle_between(base->at(25 * kSec).q_nb, tr->at(25 * kSec).q_nb);
  const double a35 = angle_between(base->at(35 * kSec).q_nb, tr->at(35 * kSec).q_nb);
  CHECK(a25 == doctest::Approx(a35).epsilon(1e-12).scale(0));
  CHECK(a25 > 0.0);
  // Before walking starts: exactly the base.
  CHECK(identical(tr->at(kSec / 2), base->at(kSec / 2)));
}

// ---- 3. pocket slips -----------------------------------------------------------------------

TEST_CASE("pocket slips: Poisson count, each a rotation of the reported angle within its duration") {
  const GaitEvents ev = synthetic_events(600.0);
  const auto base = still_base(600.0);
  const PocketSlips k{.rate_per_min = 2.0, .angle_min_deg = 3.0, .angle_max_deg = 8.0, .duration_s = 0.2};
  std::vector<MountEvent> slips;
  const auto tr = make_pocket_slips(base, k, ev, 5, &slips);
  // Walking time ≈ 598 s → expect ≈ 20 slips; a Poisson count within ±3.5σ.
  const double expected = 2.0 * 1.1 * static_cast<double>(ev.heel_strikes_ns.size() - 1) / 60.0;
  CHECK(std::abs(static_cast<double>(slips.size()) - expected) < 3.5 * std::sqrt(expected));
  REQUIRE(!slips.empty());
  Eigen::Quaterniond before = Eigen::Quaterniond::Identity();
  for (std::size_t i = 0; i < slips.size(); ++i) {
    const MountEvent& s = slips[i];
    CHECK(std::abs(s.angle_deg) >= k.angle_min_deg);
    CHECK(std::abs(s.angle_deg) <= k.angle_max_deg);
    CHECK(static_cast<double>(s.end_ns - s.start_ns) * 1e-9 == doctest::Approx(k.duration_s).epsilon(1e-6).scale(0));
    CHECK(s.axis_b.norm() == doctest::Approx(1.0));
    if (i > 0) CHECK(s.start_ns > slips[i - 1].end_ns);
    // Relative rotation (sensor side) just before and just after the slip.
    const Eigen::Quaterniond q0 = base->at(s.start_ns - 1).q_nb.conjugate() * tr->at(s.start_ns - 1).q_nb;
    const Eigen::Quaterniond q1 = base->at(s.end_ns + 1).q_nb.conjugate() * tr->at(s.end_ns + 1).q_nb;
    CHECK(angle_between(before, q0) < 1e-12);
    const Eigen::Quaterniond expected_q = q0 * Eigen::Quaterniond(Eigen::AngleAxisd(s.angle_deg * kDeg, s.axis_b));
    CHECK(angle_between(expected_q, q1) < 1e-9);
    // Quick: the peak rate of a septic step is 35/16 × the mean rate.
    const double mean_rate = std::abs(s.angle_deg) * kDeg / k.duration_s;
    const double peak = tr->at((s.start_ns + s.end_ns) / 2).w_b.norm();
    CHECK(peak == doctest::Approx(35.0 / 16.0 * mean_rate).epsilon(1e-6).scale(0));
    before = q1;
  }
}

// ---- 4. heel-strike transient --------------------------------------------------------------

TEST_CASE("heel-strike transient: peak acceleration and rate as set, gone before the foot is flat") {
  const GaitEvents ev = synthetic_events(20.0);
  const auto base = still_base(20.0);
  const HeelStrikeTransient k = BodyEffects::typical().heel_strike;
  const auto tr = make_heel_strike_transient(base, k, ev, 9);
  for (std::size_t i = 2; i < 5; ++i) {
    const std::int64_t hs = ev.heel_strikes_ns[i];
    const double peak_a = max_over(*tr, *base, hs, hs + 120'000'000, 20'000, [](const ImuTruth& a, const ImuTruth& b) {
      return (a.a_n - b.a_n).norm();
    });
    const double peak_w = max_over(*tr, *base, hs, hs + 120'000'000, 20'000, [](const ImuTruth& a, const ImuTruth&) {
      return a.w_b.norm();
    });
    CHECK(peak_a / kG == doctest::Approx(k.accel_g).epsilon(0.01).scale(0));
    CHECK(peak_w / kDeg == doctest::Approx(k.rate_dps).epsilon(0.01).scale(0));
    // Decays in tens of ms: 50 ms after the strike below 5 % of the peak.
    double late = 0.0;
    for (std::int64_t t = hs + 50'000'000; t < hs + 120'000'000; t += 100'000) {
      late = std::max(late, (tr->at(t).a_n - base->at(t).a_n).norm());
    }
    CHECK(late < 0.05 * peak_a);
    // The still stance stays exactly still.
    const ImuTruth s = tr->at(ev.stances[i].start_ns + 50'000'000);
    CHECK(identical(s, base->at(s.t_ns)));
  }
}

TEST_CASE("heel-strike transient: what a 100 Hz ideal IMU shows of it depends on the phase") {
  // 50 heel strikes whose phase within the 10 ms sample interval steps by 0.2 ms.
  GaitEvents ev;
  ev.duration_ns = 60 * kSec;
  for (int i = 0; i < 50; ++i) {
    const std::int64_t hs = kSec + i * 1'100'000'000LL + i * 200'000LL;
    ev.heel_strikes_ns.push_back(hs);
    ev.stances.push_back({hs + 120'000'000, hs + 450'000'000});
  }
  const auto base = still_base(60.0);
  const HeelStrikeTransient k = BodyEffects::typical().heel_strike;
  const auto tr = make_heel_strike_transient(base, k, ev, 9);
  SimulatedImu imu(*tr, ImuErrorModel::ideal(), 1);
  SimulatedImu ref(*base, ImuErrorModel::ideal(), 1);
  std::vector<double> acc(ev.heel_strikes_ns.size(), 0.0);
  std::vector<double> rate(ev.heel_strikes_ns.size(), 0.0);
  for (std::int64_t t = 10'000'000; t < 59 * kSec; t += 10'000'000) {
    const ImuSample s = imu.measure(t, 10'000'000);
    const ImuSample r = ref.measure(t, 10'000'000);
    const auto i = static_cast<std::size_t>(std::max<std::int64_t>(0, (t - kSec) / 1'100'000'000));
    if (i >= acc.size()) continue;
    acc[i] = std::max(acc[i], (s.acc_mps2 - r.acc_mps2).norm() / kG);
    rate[i] = std::max(rate[i], s.gyr_radps.norm() / kDeg);
  }
  std::sort(acc.begin(), acc.end());
  std::sort(rate.begin(), rate.end());
  MESSAGE("100 Hz: accel ", acc.front(), " / ", acc[25], " / ", acc.back(), " g, rate ", rate.front(), " / ",
          rate[25], " / ", rate.back(), " deg/s (min / median / max)");
  // Documented (docs/sim.md): accel ≈ 10–40 % of accel_g (median ≈ 25 %), rate ≈ 35–50 %.
  CHECK(acc.back() > 0.35 * k.accel_g);
  CHECK(acc.back() < 0.45 * k.accel_g);
  CHECK(acc[25] > 0.2 * k.accel_g);
  CHECK(acc[25] < 0.3 * k.accel_g);
  CHECK(rate.front() > 0.3 * k.rate_dps);
  CHECK(rate.back() < 0.55 * k.rate_dps);
  // Far above a zero-velocity detector's thresholds in every case.
  CHECK(acc.front() * kG > 1.0);
  CHECK(rate.front() > 10.0);
}

// ---- 5. stance micro-motion ----------------------------------------------------------------

TEST_CASE("stance micro-motion: documented peaks, zero mean over each stance, exact at its ends") {
  const GaitEvents ev = synthetic_events(20.0);
  const auto base = still_base(20.0);
  const StanceMicroMotion k = BodyEffects::typical().stance_micro_motion;
  const auto tr = make_stance_micro_motion(base, k, ev, 13);
  for (std::size_t i = 1; i < ev.stances.size() - 1; ++i) {
    const auto [a, b] = ev.stances[i];
    const double peak_d = max_over(*tr, *base, a, b, 100'000, [](const ImuTruth& x, const ImuTruth& y) {
      return (x.p_n - y.p_n).norm();
    });
    const double peak_w = max_over(*tr, *base, a, b, 100'000, [](const ImuTruth& x, const ImuTruth&) {
      return x.w_b.norm();
    });
    CHECK(peak_d * 1e3 == doctest::Approx(k.displacement_mm).epsilon(0.005).scale(0));
    CHECK(peak_w / kDeg == doctest::Approx(k.rate_dps).epsilon(0.005).scale(0));
    // Mean position over the stance (Simpson, 2000 intervals) is the walker's.
    const int n = 2000;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int j = 0; j <= n; ++j) {
      const std::int64_t t = a + (b - a) * j / n;
      const double w = (j == 0 || j == n) ? 1.0 : (j % 2 ? 4.0 : 2.0);
      sum += w * (tr->at(t).p_n - base->at(t).p_n);
    }
    const Eigen::Vector3d mean = sum / (3.0 * n);
    CHECK(mean.norm() < 1e-12);
    // Stance boundaries: exactly the base (stride lengths unchanged).
    CHECK(identical(tr->at(a), base->at(a)));
    CHECK(identical(tr->at(b), base->at(b)));
    // The attitude returns too.
    CHECK(angle_between(tr->at(b - 1000).q_nb, base->at(b - 1000).q_nb) < 1e-9);
  }
  // Between stances (swing) nothing changes.
  CHECK(identical(tr->at(ev.stances[2].end_ns + 100'000'000), base->at(ev.stances[2].end_ns + 100'000'000)));
}

TEST_CASE("stance micro-motion: long still intervals are left exactly still") {
  GaitEvents ev = synthetic_events(20.0);
  ev.stances.insert(ev.stances.begin(), GaitEvents::Interval{0, 900'000'000});  // 0.9 s: rocks
  ev.stances.push_back({19 * kSec, 20 * kSec - 1});                         // 1 s: rocks
  StanceMicroMotion k = BodyEffects::typical().stance_micro_motion;
  k.max_interval_s = 0.5;  // only the 0.33 s stances rock now
  const auto base = still_base(20.0);
  const auto tr = make_stance_micro_motion(base, k, ev, 13);
  CHECK(identical(tr->at(400'000'000), base->at(400'000'000)));
  CHECK(identical(tr->at(19 * kSec + 500'000'000), base->at(19 * kSec + 500'000'000)));
  const std::int64_t mid = (ev.stances[3].start_ns + ev.stances[3].end_ns) / 2 + 20'000'000;
  CHECK(!identical(tr->at(mid), base->at(mid)));
}

// ---- all: off, independence, consistency, determinism -------------------------------------

TEST_CASE("each effect off gives exactly the base; switching one off leaves the others unchanged") {
  const GaitEvents ev = synthetic_events(120.0);
  const auto thigh = swinging_base(120.0);
  const auto foot = still_base(120.0);
  const BodyEffects none;
  CHECK(apply_thigh_effects(thigh, none, ev, 1).get() == thigh.get());
  CHECK(apply_foot_effects(foot, none, ev, 1).get() == foot.get());
  CHECK_FALSE(none.any());

  const BodyEffects all = BodyEffects::harsh();
  const auto times = check_times(ev, 99, 200);
  for (int off = 0; off < 5; ++off) {
    BodyEffects fx = all;
    if (off == 0) fx.thigh_wobble = {};
    if (off == 1) fx.pocket_drift = {};
    if (off == 2) fx.pocket_slips = {};
    if (off == 3) fx.heel_strike = {};
    if (off == 4) fx.stance_micro_motion = {};
    // The chain built from the remaining effects one by one.
    std::shared_ptr<const ImuTrajectory> t = thigh;
    std::shared_ptr<const ImuTrajectory> f = foot;
    std::vector<MountEvent> slips_a, slips_b;
    if (off != 0) t = make_thigh_wobble(t, all.thigh_wobble, ev, 4);
    if (off != 1) t = make_pocket_drift(t, all.pocket_drift, ev, 4);
    if (off != 2) t = make_pocket_slips(t, all.pocket_slips, ev, 4, &slips_b);
    if (off != 3) f = make_heel_strike_transient(f, all.heel_strike, ev, 4);
    if (off != 4) f = make_stance_micro_motion(f, all.stance_micro_motion, ev, 4);
    const auto t2 = apply_thigh_effects(thigh, fx, ev, 4, &slips_a);
    const auto f2 = apply_foot_effects(foot, fx, ev, 4);
    CHECK(slips_a.size() == slips_b.size());
    int same = 0;
    for (std::int64_t tt : times) same += identical(t->at(tt), t2->at(tt)) && identical(f->at(tt), f2->at(tt));
    CHECK(same == static_cast<int>(times.size()));
  }
  // And each alone on a base differs from it (it does something).
  for (int which = 0; which < 5; ++which) {
    const BodyEffects fx = only(all, which);
    const auto t = apply_thigh_effects(thigh, fx, ev, 4);
    const auto f = apply_foot_effects(foot, fx, ev, 4);
    int changed = 0;
    for (std::int64_t tt : times) changed += !identical(t->at(tt), thigh->at(tt)) || !identical(f->at(tt), foot->at(tt));
    CHECK(changed > 0);
  }
}

TEST_CASE("kinematic consistency: finite differences of p, v and q agree with v, a and w_b") {
  const GaitEvents ev = synthetic_events(90.0);
  const auto times = check_times(ev, 5);
  for (int which = 0; which < 5; ++which) {
    CAPTURE(which);
    const BodyEffects fx = only(BodyEffects::harsh(), which);
    check_consistency(*apply_thigh_effects(swinging_base(90.0), fx, ev, 21), times);
    check_consistency(*apply_foot_effects(swinging_base(90.0), fx, ev, 21), times);
  }
  // All together, typical and harsh.
  check_consistency(*apply_thigh_effects(swinging_base(90.0), BodyEffects::typical(), ev, 22), times);
  check_consistency(*apply_thigh_effects(swinging_base(90.0), BodyEffects::harsh(), ev, 22), times);
  check_consistency(*apply_foot_effects(swinging_base(90.0), BodyEffects::harsh(), ev, 22), times);
}

TEST_CASE("determinism: the same seed gives identical values, another seed others") {
  const GaitEvents ev = synthetic_events(120.0);
  const BodyEffects fx = BodyEffects::harsh();
  std::vector<MountEvent> s1, s2, s3;
  const auto a = apply_thigh_effects(swinging_base(120.0), fx, ev, 77, &s1);
  const auto b = apply_thigh_effects(swinging_base(120.0), fx, ev, 77, &s2);
  const auto c = apply_thigh_effects(swinging_base(120.0), fx, ev, 78, &s3);
  const auto fa = apply_foot_effects(still_base(120.0), fx, ev, 77);
  const auto fb = apply_foot_effects(still_base(120.0), fx, ev, 77);
  const auto fc = apply_foot_effects(still_base(120.0), fx, ev, 78);
  REQUIRE(s1.size() == s2.size());
  for (std::size_t i = 0; i < s1.size(); ++i) {
    CHECK(s1[i].start_ns == s2[i].start_ns);
    CHECK(s1[i].angle_deg == s2[i].angle_deg);
    CHECK(s1[i].axis_b == s2[i].axis_b);
  }
  int same = 0, same_other = 0, n = 0;
  for (std::int64_t t : check_times(ev, 3)) {
    same += identical(a->at(t), b->at(t)) && identical(fa->at(t), fb->at(t));
    same_other += identical(a->at(t), c->at(t)) && identical(fa->at(t), fc->at(t));
    ++n;
  }
  CHECK(same == n);
  CHECK(same_other < n / 2);
}

// ---- on a planned walk ------------------------------------------------------------------------

TEST_CASE("on a planned walk: events from the walk, typical effects consistent, strides unchanged") {
  auto route = builtin_route("corridor");
  REQUIRE(route.has_value());
  auto user = user_preset(3);
  REQUIRE(user.has_value());
  WalkOptions opt;
  opt.seed = 5;
  auto walk = make_walk(*route, *user, opt);
  REQUIRE(walk.has_value());
  const GaitEvents ev = gait_events_of(*walk);
  CHECK(ev.heel_strikes_ns.size() == walk->strides().size());
  CHECK(ev.stances.size() == walk->stances().size());
  CHECK(ev.duration_ns == walk->duration_ns());
  // Non-owning views of the walk's trajectories (the walk outlives them here).
  const std::shared_ptr<const ImuTrajectory> foot(&walk->foot(), [](const ImuTrajectory*) {});
  const std::shared_ptr<const ImuTrajectory> thigh(&walk->thigh(), [](const ImuTrajectory*) {});
  const auto f = apply_foot_effects(foot, BodyEffects::typical(), ev, 5);
  std::vector<MountEvent> slips;
  const auto t = apply_thigh_effects(thigh, BodyEffects::typical(), ev, 5, &slips);
  const auto times = check_times(ev, 8, 400);
  check_consistency(*f, times);
  check_consistency(*t, times);
  // Stride lengths: the foot at the start and end of every still stance is where the walker put it.
  for (const StanceInterval& s : walk->stances()) {
    CHECK(identical(f->at(s.start_ns), walk->foot().at(s.start_ns)));
    CHECK(identical(f->at(s.end_ns), walk->foot().at(s.end_ns)));
  }
  // The micro-motion really moves the foot during (short) stances.
  double moved = 0.0;
  for (const StanceInterval& s : walk->stances()) {
    const std::int64_t mid = s.start_ns + (s.end_ns - s.start_ns) / 3;
    moved = std::max(moved, f->at(mid).w_b.norm());
  }
  CHECK(moved / kDeg > 1.0);
}

// ---- knobs and JSON ----------------------------------------------------------------------------

TEST_CASE("BodyEffects: presets valid, describe, JSON round trip") {
  for (const BodyEffects& fx : {BodyEffects::none(), BodyEffects::typical(), BodyEffects::harsh()}) {
    REQUIRE(validate_body_effects(fx).has_value());
    const nlohmann::json j = body_effects_to_json(fx);
    auto back = body_effects_from_json(j);
    REQUIRE(back.has_value());
    CHECK(body_effects_to_json(*back) == j);
    auto parsed = parse_body_effects(j.dump());
    REQUIRE(parsed.has_value());
    CHECK(body_effects_to_json(*parsed) == j);
  }
  CHECK(BodyEffects::typical().any());
  const std::string d0 = BodyEffects::none().describe();
  CHECK(d0.find("thigh wobble: off") != std::string::npos);
  CHECK(d0.find("stance micro-motion: off") != std::string::npos);
  const std::string d1 = BodyEffects::typical().describe();
  CHECK(d1.find("14 Hz") != std::string::npos);
  CHECK(d1.find("off") == std::string::npos);
  // Missing keys keep their defaults.
  auto partial = parse_body_effects(R"({"heel_strike": {"accel_g": 4}})");
  REQUIRE(partial.has_value());
  CHECK(partial->heel_strike.accel_g == 4.0);
  CHECK(partial->heel_strike.frequency_hz == HeelStrikeTransient{}.frequency_hz);
  CHECK_FALSE(partial->thigh_wobble.enabled());
}

TEST_CASE("BodyEffects JSON: unknown keys, wrong types and out-of-range values are one-line errors") {
  auto e1 = parse_body_effects(R"({"thigh_wobbel": {}})", "fx.json");
  REQUIRE_FALSE(e1.has_value());
  CHECK(e1.error().code == WalkErrc::bad_options);
  CHECK(e1.error().message.find("fx.json: unknown key 'thigh_wobbel'") == 0);
  auto e2 = parse_body_effects(R"({"pocket_slips": {"rate_per_minute": 1}})");
  REQUIRE_FALSE(e2.has_value());
  CHECK(e2.error().message.find("pocket_slips: unknown key 'rate_per_minute'") != std::string::npos);
  auto e3 = parse_body_effects(R"({"thigh_wobble": {"frequency_hz": 90}})");
  REQUIRE_FALSE(e3.has_value());
  CHECK(e3.error().message == "body effects: thigh_wobble.frequency_hz = 90 is out of range [5, 40]");
  auto e4 = parse_body_effects(R"({"heel_strike": {"accel_g": "3"}})");
  REQUIRE_FALSE(e4.has_value());
  CHECK(e4.error().message.find("heel_strike.accel_g must be a number") != std::string::npos);
  auto e5 = parse_body_effects("{not json");
  REQUIRE_FALSE(e5.has_value());
  CHECK(e5.error().code == WalkErrc::bad_json);
  auto e6 = parse_body_effects(R"({"pocket_slips": {"angle_min_deg": 9, "angle_max_deg": 4}})");
  REQUIRE_FALSE(e6.has_value());
  CHECK(e6.error().message.find("angle_max_deg") != std::string::npos);
  auto e7 = parse_body_effects("[1, 2]");
  REQUIRE_FALSE(e7.has_value());
  for (const auto* e : {&e1, &e2, &e3, &e4, &e5, &e6, &e7}) CHECK(e->error().message.find('\n') == std::string::npos);
}

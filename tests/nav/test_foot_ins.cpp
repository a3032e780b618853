// FootIns, the pipeline: bad input is refused with a named error and a message that
// says what to do, and never turns into NaN; gaps, breaks, repeated times and clipping
// are flagged; events come in order; per-sample states and the RTS smoother; options.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "stepcal/nav/foot/foot_ins.hpp"
#include "stepcal/nav/rotation.hpp"
#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/walker.hpp"

using namespace stepcal;
using namespace stepcal::nav::foot;

namespace {

struct SimWalk {
  sim::Walk walk;
  std::vector<nav::ImuSample> samples;
};

// The first `seconds` of the corridor walk (15 s standing, then walking), MTw-grade.
SimWalk corridor(double seconds, double rate_hz = 100.0, sim::ImuErrorModel model = sim::ImuErrorModel::mtw()) {
  sim::WalkOptions wo;
  wo.seed = 3;
  auto walk = sim::make_walk(*sim::builtin_route("corridor"), *sim::user_preset(2), wo);
  REQUIRE(walk.has_value());
  SimWalk w{std::move(*walk), {}};
  sim::SimulatedImu imu(w.walk.foot(), model, 3, 1);
  const std::int64_t dt = std::llround(1e9 / rate_hz);
  for (std::int64_t t = dt; t <= static_cast<std::int64_t>(seconds * 1e9); t += dt) {
    const auto m = imu.measure(t, dt);
    nav::ImuSample s;
    s.t_ns = t;
    s.acc_mps2 = m.acc_mps2;
    s.gyr_radps = m.gyr_radps;
    s.mag_b = m.mag_au;
    s.acc_clipped = m.acc_clipped;
    s.gyr_clipped = m.gyr_clipped;
    w.samples.push_back(s);
  }
  return w;
}

// True length of the strides that end before t_ns.
double true_distance(const sim::Walk& w, std::int64_t t_ns) {
  double d = 0;
  for (const auto& s : w.strides()) {
    if (s.end_ns + 600'000'000 < t_ns) d += s.length_m;
  }
  return d;
}

struct Run {
  std::vector<FootEvent> events;
  std::vector<Stride> strides;
  FootInsSummary summary;
};

Run run(const std::vector<nav::ImuSample>& samples, const FootInsOptions& o = {}) {
  auto ins = FootIns::create(o);
  REQUIRE(ins.has_value());
  for (const auto& s : samples) {
    auto r = ins->push(s);
    REQUIRE_MESSAGE(r.has_value(), r.error().message);
  }
  auto f = ins->finish();
  REQUIRE_MESSAGE(f.has_value(), f.error().message);
  Run out;
  ins->take_events(out.events);
  for (const auto& e : out.events) {
    if (const auto* s = std::get_if<Stride>(&e)) out.strides.push_back(*s);
  }
  out.summary = ins->summary();
  return out;
}

bool finite(const FootEvent& e) {
  if (const auto* s = std::get_if<Stride>(&e)) {
    return s->start_p_n.allFinite() && s->end_p_n.allFinite() && std::isfinite(s->length_m) &&
           std::isfinite(s->heading_deg) && std::isfinite(s->height_change_m);
  }
  if (const auto* s = std::get_if<FootState>(&e)) {
    return s->p_n.allFinite() && s->v_n.allFinite() && s->q_nb.coeffs().allFinite() && s->p_sigma_m.allFinite();
  }
  if (const auto* s = std::get_if<StanceEndEvent>(&e)) return s->p_n.allFinite();
  return true;
}

}  // namespace

TEST_CASE("bad samples are refused with a named error; the filter goes on unharmed") {
  const SimWalk w = corridor(40.0);
  auto ins = FootIns::create();
  REQUIRE(ins.has_value());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < w.samples.size(); ++i) {
    REQUIRE(ins->push(w.samples[i]).has_value());
    if (i == 1800) {  // in the walk
      nav::ImuSample bad = w.samples[i + 1];
      bad.acc_mps2.y() = nan;
      auto r = ins->push(bad);
      REQUIRE_FALSE(r.has_value());
      CHECK(r.error().code == nav::NavErrc::non_finite_sample);
      CHECK(r.error().message.find("accelerometer") != std::string::npos);
      bad = w.samples[i + 1];
      bad.gyr_radps.z() = std::numeric_limits<double>::infinity();
      CHECK(ins->push(bad).error().code == nav::NavErrc::non_finite_sample);
      bad = w.samples[i + 1];
      bad.mag_b = Eigen::Vector3d(nan, 0, 0);
      CHECK(ins->push(bad).error().code == nav::NavErrc::non_finite_sample);
      bad = w.samples[i - 5];  // older than the last sample
      r = ins->push(bad);
      REQUIRE_FALSE(r.has_value());
      CHECK(r.error().code == nav::NavErrc::time_backwards);
      CHECK(r.error().message.find("time order") != std::string::npos);
      bad = w.samples[i + 1];
      bad.gyr_radps *= nav::kDegPerRad * 30.0;  // a gyro in deg/s, read as rad/s
      r = ins->push(bad);
      REQUIRE_FALSE(r.has_value());
      CHECK(r.error().code == nav::NavErrc::implausible_sample);
      CHECK(r.error().message.find("deg/s") != std::string::npos);
    }
  }
  REQUIRE(ins->finish().has_value());
  std::vector<FootEvent> ev;
  ins->take_events(ev);
  for (const auto& e : ev) CHECK(finite(e));
  const Run clean = run(w.samples);
  // The refused samples left no trace: the same strides as without them.
  CHECK(ins->summary().strides == clean.summary.strides);
  CHECK(ins->summary().distance_m == doctest::Approx(clean.summary.distance_m).epsilon(1e-12).scale(0));
  CHECK(ins->push(w.samples.back()).error().code == nav::NavErrc::finished);
}

TEST_CASE("an accelerometer in g fails at the alignment, with the fix, and stays failed") {
  SimWalk w = corridor(5.0);
  for (auto& s : w.samples) s.acc_mps2 /= 9.80665;
  auto ins = FootIns::create();
  REQUIRE(ins.has_value());
  std::optional<nav::NavError> err;
  for (const auto& s : w.samples) {
    auto r = ins->push(s);
    if (!r) {
      err = r.error();
      break;
    }
  }
  REQUIRE(err.has_value());
  CHECK(err->code == nav::NavErrc::implausible_sample);
  CHECK(err->message.find("g") != std::string::npos);
  CHECK(ins->push(w.samples.back()).error().code == nav::NavErrc::implausible_sample);
  CHECK(ins->finish().error().code == nav::NavErrc::implausible_sample);
}

TEST_CASE("data that cannot be navigated is refused: no still period, too slow, frozen clock") {
  SUBCASE("no still period of alignment length") {
    const SimWalk w = corridor(27.0);
    std::vector<nav::ImuSample> walking(w.samples.begin() + 1600, w.samples.end());  // from 16 s: walking
    auto ins = FootIns::create();
    for (const auto& s : walking) REQUIRE(ins->push(s).has_value());
    auto r = ins->finish();
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().code == nav::NavErrc::no_alignment);
    CHECK(r.error().message.find("still") != std::string::npos);
  }
  SUBCASE("20 Hz") {
    const SimWalk w = corridor(10.0, 20.0);
    auto ins = FootIns::create();
    std::optional<nav::NavError> err;
    for (const auto& s : w.samples) {
      if (auto r = ins->push(s); !r) {
        err = r.error();
        break;
      }
    }
    REQUIRE(err.has_value());
    CHECK(err->code == nav::NavErrc::bad_timing);
    CHECK(err->message.find("20.0 Hz") != std::string::npos);
  }
  SUBCASE("timestamps that never advance") {
    SimWalk w = corridor(2.0);
    for (auto& s : w.samples) s.t_ns = 1000;
    auto ins = FootIns::create();
    std::optional<nav::NavError> err;
    for (const auto& s : w.samples) {
      if (auto r = ins->push(s); !r) {
        err = r.error();
        break;
      }
    }
    REQUIRE(err.has_value());
    CHECK(err->code == nav::NavErrc::bad_timing);
  }
  SUBCASE("bad options name the option") {
    FootInsOptions o;
    o.detector.gyr_level_radps = -1.0;
    auto ins = FootIns::create(o);
    REQUIRE_FALSE(ins.has_value());
    CHECK(ins.error().code == nav::NavErrc::bad_options);
    CHECK(ins.error().message.find("detector.gyr_level_radps") != std::string::npos);
  }
}

TEST_CASE("repeated times, lost samples and a break are flagged; the break's stride is invalid") {
  const SimWalk w = corridor(60.0);
  std::vector<nav::ImuSample> s;
  int duplicates = 0;
  for (std::size_t i = 0; i < w.samples.size(); ++i) {
    const std::int64_t t = w.samples[i].t_ns;
    // Three samples lost every 5 s of walking, a 1.2 s break at 40 s.
    if (t > 20'000'000'000 && (t % 5'000'000'000) < 30'000'000) continue;
    if (t > 40'000'000'000 && t < 41'200'000'000) continue;
    nav::ImuSample x = w.samples[i];
    if (i > 2000 && i % 300 == 0 && !s.empty()) {
      x.t_ns = s.back().t_ns;  // time stamped twice, as a batching host does
      ++duplicates;
    }
    s.push_back(x);
  }
  const Run r = run(s);
  CHECK(r.summary.duplicate_times == static_cast<std::uint64_t>(duplicates));
  CHECK(r.summary.gaps >= 7);
  CHECK(r.summary.breaks == 1);
  int invalid = 0, gapped = 0;
  double valid_away = 0;  // valid strides that end away from the break
  for (const auto& st : r.strides) {
    if (!st.valid) {
      ++invalid;
      CHECK((st.flags & kBreak) != 0U);
    }
    if ((st.flags & kGap) != 0U) ++gapped;
    if (st.valid && (st.end_ns < 39'500'000'000 || st.start_ns > 41'200'000'000)) valid_away += st.length_m;
  }
  CHECK(invalid == 1);
  CHECK(gapped >= 5);
  for (const auto& e : r.events) CHECK(finite(e));
  // Away from the break the strides still measure the walk, lost samples and all.
  const Run clean = run(w.samples);
  double clean_away = 0;
  for (const auto& st : clean.strides) {
    if (st.end_ns < 39'500'000'000 || st.start_ns > 41'200'000'000) clean_away += st.length_m;
  }
  CHECK(valid_away == doctest::Approx(clean_away).epsilon(0.02).scale(0));
}

TEST_CASE("clipping is flagged and never turns into NaN; clipped impacts only cost a little") {
  // ±2 g clips most of every swing: the strides are flagged and finite but short, as they
  // must be (the missing acceleration largely cancels by the next stance, so the zero-
  // velocity update cannot see it). ±8 g clips only heel strikes: still within 3 %.
  for (double range_g : {2.0, 8.0}) {
    sim::ImuErrorModel m = sim::ImuErrorModel::mtw();
    m.acc.range = range_g * 9.80665;
    const SimWalk w = corridor(60.0, 100.0, m);
    FootInsOptions o;
    o.input.acc_range_mps2 = range_g * 9.80665;
    const Run r = run(w.samples, o);
    CAPTURE(range_g);
    CHECK(r.summary.acc_clipped > (range_g < 4.0 ? 500U : 20U));
    int flagged = 0;
    for (const auto& st : r.strides) flagged += (st.flags & kAccClipped) != 0U ? 1 : 0;
    CHECK(flagged >= r.summary.strides / 2);
    for (const auto& e : r.events) CHECK(finite(e));
    const double truth = true_distance(w.walk, w.samples.back().t_ns);
    std::printf("accelerometer clipped at %.0f g: %d strides, %.2f m (truth %.2f m), %d strides flagged\n", range_g,
                r.summary.strides, r.summary.distance_m, truth, flagged);
    if (range_g > 4.0) CHECK(r.summary.distance_m == doctest::Approx(truth).epsilon(0.03).scale(0));
  }
}

TEST_CASE("events: stances and strides alternate in time order; states for every sample") {
  const SimWalk w = corridor(45.0);
  FootInsOptions o;
  o.output.per_sample_state = true;
  const Run r = run(w.samples, o);
  std::int64_t last_state = 0;
  int states = 0, starts = 0, ends = 0;
  bool in = false;
  for (const auto& e : r.events) {
    if (const auto* s = std::get_if<FootState>(&e)) {
      CHECK(s->t_ns > last_state);
      last_state = s->t_ns;
      ++states;
    } else if (const auto* a = std::get_if<StanceStartEvent>(&e)) {
      CHECK_FALSE(in);
      CHECK(a->index == starts);
      in = true;
      ++starts;
    } else if (const auto* b = std::get_if<StanceEndEvent>(&e)) {
      CHECK(in);
      CHECK(b->end_ns > b->start_ns);
      in = false;
      ++ends;
    }
  }
  CHECK(static_cast<std::uint64_t>(states) == r.summary.samples_navigated);
  CHECK(starts == ends);
  CHECK(r.summary.strides == starts - 1);
  for (std::size_t i = 0; i < r.strides.size(); ++i) {
    CHECK(r.strides[i].index == static_cast<int>(i));
    CHECK(r.strides[i].start_ns < r.strides[i].swing_start_ns);
    CHECK(r.strides[i].swing_start_ns < r.strides[i].end_ns);
    if (i > 0) CHECK(r.strides[i].start_ns == r.strides[i - 1].end_ns);
  }
  const double truth = true_distance(w.walk, w.samples.back().t_ns);
  CHECK(r.summary.distance_m == doctest::Approx(truth).epsilon(0.01).scale(0));
}

TEST_CASE("the RTS smoother makes the trajectory consistent with its velocities; strides stay") {
  // The filtered trajectory jumps when a stance's first zero-velocity updates correct the
  // swing's drift; the smoothed one spreads the correction over the stride, so that
  // Δp/Δt matches the mean velocity everywhere but at the window joins (inside stances).
  const SimWalk w = corridor(45.0);
  FootInsOptions o;
  o.output.per_sample_state = true;
  const Run filtered = run(w.samples, o);
  o.output.smoother = true;
  const Run smoothed = run(w.samples, o);
  REQUIRE(filtered.strides.size() == smoothed.strides.size());
  for (std::size_t i = 0; i < filtered.strides.size(); ++i) {
    CHECK((filtered.strides[i].end_p_n - smoothed.strides[i].end_p_n).norm() == 0.0);
  }
  auto residuals = [](const Run& r, int& smoothed_states) {
    std::vector<double> res;
    const FootState* prev = nullptr;
    smoothed_states = 0;
    for (const auto& e : r.events) {
      const auto* s = std::get_if<FootState>(&e);
      if (s == nullptr) continue;
      smoothed_states += s->smoothed ? 1 : 0;
      if (prev != nullptr) {
        CHECK(s->t_ns > prev->t_ns);
        const double dt = static_cast<double>(s->t_ns - prev->t_ns) * 1e-9;
        res.push_back(((s->p_n - prev->p_n) / dt - 0.5 * (s->v_n + prev->v_n)).norm());
      }
      prev = s;
    }
    std::sort(res.begin(), res.end());
    return res[res.size() * 99 / 100];
  };
  int n_filtered = 0, n_smoothed = 0;
  const double rf = residuals(filtered, n_filtered), rs = residuals(smoothed, n_smoothed);
  std::printf("99th percentile of |dp/dt - v|: filtered %.4f m/s, smoothed %.4f m/s\n", rf, rs);
  CHECK(n_filtered == 0);
  CHECK(n_smoothed >= static_cast<int>(smoothed.summary.samples_navigated) - 2);
  CHECK(static_cast<std::uint64_t>(n_smoothed) <= smoothed.summary.samples_navigated);
  CHECK(rs < 0.1 * rf);
}

TEST_CASE("the 9-state filter and every detector navigate the walk") {
  const SimWalk w = corridor(45.0);
  const double truth = true_distance(w.walk, w.samples.back().t_ns);
  FootInsOptions o;
  o.filter.states = FilterStates::nine;
  CHECK(run(w.samples, o).summary.distance_m == doctest::Approx(truth).epsilon(0.01).scale(0));
  for (DetectorKind k : {DetectorKind::are, DetectorKind::mv, DetectorKind::mag}) {
    FootInsOptions d;
    d.detector.kind = k;
    const Run r = run(w.samples, d);
    CAPTURE(detector_kind_name(k));
    CHECK(r.summary.distance_m == doctest::Approx(truth).epsilon(0.03).scale(0));
  }
}

TEST_CASE("describe() lists every option with its unit") {
  const std::string d = describe(FootInsOptions{});
  for (const char* key : {"detector.kind", "detector.gyr_level", "detector.window", "filter.states", "filter.zupt_sigma",
                          "filter.heading_hold", "input.break", "strides.min_swing", "output.smoother",
                          "environment.gravity (in use)"}) {
    CAPTURE(key);
    CHECK(d.find(key) != std::string::npos);
  }
  CHECK(d.find("deg/s") != std::string::npos);
}

#include "stepcal/nav/foot/foot_ins.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "ring_queue.hpp"
#include "stepcal/nav/foot/alignment.hpp"
#include "stepcal/nav/foot/error_state_filter.hpp"
#include "stepcal/nav/foot/input_check.hpp"
#include "stepcal/nav/foot/rts_smoother.hpp"
#include "stepcal/nav/foot/stance_gate.hpp"
#include "stepcal/nav/foot/stride_tracker.hpp"
#include "stepcal/nav/foot/zero_velocity_detector.hpp"
#include "stepcal/nav/gravity.hpp"
#include "stepcal/nav/gyro_bias_trend.hpp"

namespace stepcal::nav::foot {

// The type-erased pipeline (9 or 15 states).
class FootIns::Impl {
 public:
  explicit Impl(const FootInsOptions& o) : options(o) {}
  virtual ~Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  virtual NavResult<void> push(const ImuSample& s) = 0;
  virtual NavResult<void> finish() = 0;
  [[nodiscard]] virtual std::optional<FootState> state() const = 0;

  FootInsOptions options;
  FootInsSummary summary;
  std::vector<FootEvent> events;
};

namespace {

// Samples buffered to estimate the nominal rate when it is not given.
constexpr std::size_t kStartupSamples = 65;
// After a break the velocity is unknown (a walking foot moves at up to ~5 m/s) and the
// attitude is less certain.
constexpr double kBreakVelocitySigma = 2.0;
constexpr double kBreakAttitudeSigma = 2.0 * kRadPerDeg;
// While standing the updates run at most at 50 Hz (see process()).
constexpr std::int64_t kStandingUpdateNs = 20'000'000;
// A standing period gives the bias trend a measurement if it lasted this long [ns].
constexpr std::int64_t kTrendMinNs = 500'000'000;
// Gaps at least this long lose motion that the interpolation does not follow [ns].
constexpr std::int64_t kMinLostNs = 20'000'000;
// Smallest σ of the unknown acceleration over a gap in motion [m/s²].
constexpr double kLostAccFloor = 2.0;
// Stance-to-stance change of the field's direction: start, floor, and the weight of each
// new pair in its running mean square.
constexpr double kFieldSigmaInit = 10.0 * kRadPerDeg;
constexpr double kFieldSigmaFloor = 1.0 * kRadPerDeg;
constexpr double kFieldVarGain = 0.05;
// After lost samples the first kRelevelS of the next stance give the tilt from gravity,
// if it differs from the filter's by more than kRelevelMinRad and 3σ. The level of a
// still foot is good to about a degree (accelerometer bias of ≈ 10 mg, a rolling foot).
constexpr double kRelevelS = 0.05;
constexpr double kRelevelMinRad = 2.0 * kRadPerDeg;
constexpr double kRelevelTiltSigma = 1.0 * kRadPerDeg;
// Floor of a trend measurement's σ (quantised or noise-free data) [rad/s]: 1e-4 °/s.
constexpr double kTrendFloorRadps = 1e-4 * kRadPerDeg;

GyroBiasTrendOptions trend_options(const FilterOptions& f) {
  GyroBiasTrendOptions t;
  t.random_walk_dps_per_sqrt_s = f.gyr_bias_random_walk * kDegPerRad;
  t.initial_drift_sigma_dps_per_min = f.bias_drift_sigma_radps2 * kDegPerRad * 60.0;
  t.drift_random_walk_dps_per_min_per_sqrt_s = f.bias_drift_random_walk_radps2_per_sqrt_s * kDegPerRad * 60.0;
  return t;
}

std::string fmt_double(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

struct Pending {
  ImuSample s;
  std::int64_t dt_ns = 0;
  Interval interval = Interval::first;
  std::uint32_t flags = 0;
};

template <int N>
class Pipeline final : public FootIns::Impl {
 public:
  using Filter = ErrorStateFilter<N>;

  explicit Pipeline(const FootInsOptions& o)
      : Impl(o),
        g_(gravity_mps2(o.environment)),
        filter_(o.filter, g_),
        tracker_(o.strides),
        standing_ns_(static_cast<std::int64_t>(o.filter.standing_s * 1e9)),
        trend_(trend_options(o.filter)) {
    if (o.environment.earth_rate) {
      w_earth_n_ = Eigen::Vector3d(0.0, 0.0, kEarthRateRadps * std::sin(o.environment.latitude_deg * kRadPerDeg));
    }
    if (o.output.smoother) smoother_.emplace(filter_, o.output.smoother_max_window_s);
  }

  NavResult<void> push(const ImuSample& s) override {
    if (fatal_) return tl::unexpected(*fatal_);
    if (finished_) return nav_error(NavErrc::finished, "push() after finish(); use a new FootIns for new data");
    const std::uint64_t index = index_++;
    if (auto r = check_sample(s, index, options.input); !r) return r;
    if (have_last_ && s.t_ns < last_t_ns_) {
      return nav_error(NavErrc::time_backwards,
                       "sample " + std::to_string(index) + " (t = " + fmt_double("%.6f", static_cast<double>(s.t_ns) * 1e-9) +
                           " s) is " + fmt_double("%.3f", static_cast<double>(last_t_ns_ - s.t_ns) * 1e-6) +
                           " ms older than the previous one; samples must come in time order (the sample was refused)");
    }
    have_last_ = true;
    last_t_ns_ = s.t_ns;
    ++summary.samples_in;
    if (!configured_) {
      startup_.push_back(s);
      if (options.input.rate_hz > 0.0 || startup_.size() >= kStartupSamples) return configure();
      return {};
    }
    return guard(ingest(s));
  }

  NavResult<void> finish() override {
    if (fatal_) return tl::unexpected(*fatal_);
    if (finished_) return {};
    finished_ = true;
    if (!configured_) {
      if (startup_.size() < 3) {
        return fail(NavError{NavErrc::no_alignment, "only " + std::to_string(startup_.size()) +
                                                        " samples: too few to navigate (the alignment alone needs " +
                                                        fmt_double("%.1f", options.alignment.still_s) + " s of still foot)"});
      }
      if (auto r = configure(); !r) return r;
    }
    if (auto r = guard(flush_pipeline()); !r) return r;
    if (!aligned_) {
      const double span = static_cast<double>(last_t_ns_ - first_t_ns_) * 1e-9;
      return fail(NavError{
          NavErrc::no_alignment,
          "no still period of " + fmt_double("%.1f", options.alignment.still_s) + " s in " + fmt_double("%.1f", span) +
              " s of data: the foot INS aligns on the foot standing still (start recordings with the foot still; "
              "a gyro in deg/s read as rad/s never looks still: check the units)"});
    }
    tracker_.finish(filter_.nav().t_ns, filter_.nav().p_n, events);
    if (smoother_) smoother_->flush(events);
    update_summary();
    return {};
  }

  [[nodiscard]] std::optional<FootState> state() const override {
    if (!aligned_) return std::nullopt;
    return current_state(prev_stance_, 0);
  }

 private:
  NavResult<void> fail(NavError e) {
    fatal_ = e;
    return tl::unexpected(std::move(e));
  }
  NavResult<void> guard(NavResult<void> r) {
    if (!r) return fail(r.error());
    return r;
  }

  NavResult<void> configure() {
    double dt = 0.0;
    if (options.input.rate_hz > 0.0) {
      dt = 1.0 / options.input.rate_hz;
    } else {
      std::vector<std::int64_t> intervals;
      for (std::size_t i = 1; i < startup_.size(); ++i) {
        const std::int64_t d = startup_[i].t_ns - startup_[i - 1].t_ns;
        if (d > 0) intervals.push_back(d);
      }
      if (intervals.empty()) {
        return fail(NavError{NavErrc::bad_timing, "the first " + std::to_string(startup_.size()) +
                                                      " samples all have the same time; timestamps must advance "
                                                      "(give the sample rate if the data has no time column)"});
      }
      std::nth_element(intervals.begin(), intervals.begin() + static_cast<long>(intervals.size() / 2), intervals.end());
      dt = static_cast<double>(intervals[intervals.size() / 2]) * 1e-9;
    }
    const double rate = 1.0 / dt;
    if (rate < options.input.min_rate_hz) {
      return fail(NavError{NavErrc::bad_timing,
                           "the samples come at " + fmt_double("%.1f", rate) + " Hz; the foot INS needs at least " +
                               fmt_double("%.0f", options.input.min_rate_hz) +
                               " Hz to follow a swing (are the times in seconds where nanoseconds are expected?)"});
    }
    if (rate > 100000.0) {
      return fail(NavError{NavErrc::bad_timing, "the samples come at " + fmt_double("%.0f", rate) +
                                                    " Hz, faster than any IMU; are the times in the wrong unit?"});
    }
    // Whatever the foot does, gravity dominates the specific force on average: a median
    // far from |g| is a unit error, found here rather than as "never still" at the end.
    if (auto r = check_units(); !r) return fail(r.error());
    nominal_dt_s_ = dt;
    const int w = ZeroVelocityDetector::window_samples(options.detector, rate);
    const int m = std::max(1, static_cast<int>(std::lround(options.detector.min_stance_s * rate)));
    n_align_ = std::max(1, static_cast<int>(std::lround(options.alignment.still_s * rate)));
    n_relevel_ = std::max(3, static_cast<int>(std::lround(kRelevelS * rate)));
    det_.emplace(options.detector, g_, w);
    gate_.emplace(options.detector.threshold, options.detector.exit_threshold, m);
    summary.nominal_rate_hz = rate;
    summary.detector_window = w;
    configured_ = true;
    first_t_ns_ = startup_.empty() ? 0 : startup_.front().t_ns;
    for (const ImuSample& s : startup_) {
      if (auto r = ingest(s); !r) return fail(r.error());
    }
    startup_.clear();
    startup_.shrink_to_fit();
    return {};
  }

  NavResult<void> check_units() const {
    if (startup_.empty()) return {};
    std::vector<double> norms;
    norms.reserve(startup_.size());
    for (const ImuSample& s : startup_) norms.push_back(s.acc_mps2.norm());
    std::nth_element(norms.begin(), norms.begin() + static_cast<long>(norms.size() / 2), norms.end());
    const double m = norms[norms.size() / 2];
    if (m > 0.25 * g_ && m < 4.0 * g_) return {};
    std::string hint = "check the accelerometer's unit";
    if (m > 0.5 && m < 2.0) hint = "the values look like g: convert them to m/s² (e.g. --acc-unit g)";
    return nav_error(NavErrc::implausible_sample, "the specific force has a median of " + fmt_double("%.3f", m) +
                                                      " m/s² over the first samples, but gravity is " +
                                                      fmt_double("%.3f", g_) + " m/s²; " + hint);
  }

  // Lost samples: the rate and force in between are unknown. Holding the sample after the
  // gap over the whole gap turns a swing's angular acceleration (≈ 100 rad/s²) into
  // degrees of tilt over a few tens of ms; steps at the nominal interval with the inputs
  // interpolated between the samples either side follow the swing to second order.
  void predict_across_gap(const ImuSample& s, std::int64_t dt_ns) {
    const std::int64_t t0_ns = s.t_ns - dt_ns;
    const double dt_s = static_cast<double>(dt_ns) * 1e-9;
    const int n = std::max(1, static_cast<int>(std::lround(dt_s / nominal_dt_s_)));
    for (int k = 1; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      const std::int64_t t_ns = k == n ? s.t_ns : t0_ns + static_cast<std::int64_t>(std::llround(u * static_cast<double>(dt_ns)));
      // Each sub-step's inputs are the means over it (the midpoint of the line).
      const double um = (static_cast<double>(k) - 0.5) / n;
      const Eigen::Vector3d w = last_gyr_radps_ + um * (s.gyr_radps - last_gyr_radps_);
      const Eigen::Vector3d f = last_acc_mps2_ + um * (s.acc_mps2 - last_acc_mps2_);
      filter_.predict(t_ns, w, f, dt_s / n, w_earth_n_);
    }
  }

  NavResult<void> ingest(const ImuSample& s) {
    Pending p;
    p.s = s;
    if (segment_start_) {
      segment_start_ = false;
    } else {
      p.dt_ns = s.t_ns - prev_t_ns_;
      p.interval = classify_interval(p.dt_ns, nominal_dt_s_, options.input);
    }
    prev_t_ns_ = s.t_ns;
    if (acc_clipped(s, options.input)) {
      p.flags |= kAccClipped;
      ++summary.acc_clipped;
    }
    if (gyr_clipped(s, options.input)) {
      p.flags |= kGyrClipped;
      ++summary.gyr_clipped;
    }
    if (p.interval == Interval::duplicate) ++summary.duplicate_times;
    if (p.interval == Interval::gap) {
      p.flags |= kGap;
      ++summary.gaps;
    }
    if (p.interval == Interval::brk) {
      ++summary.breaks;
      if (auto r = flush_pipeline(); !r) return r;
      // Every sample before the break is decided now: was the foot still at its end?
      break_from_stance_ = aligned_ && prev_stance_;
      on_break();
    }
    queue_.push_back(std::move(p));
    if (auto t = det_->push(s.acc_mps2, s.gyr_radps)) gate_->push(*t);
    return drain();
  }

  NavResult<void> drain() {
    while (gate_->has_decision()) {
      const bool stance = gate_->pop_decision();
      const Pending p = queue_.pop_front();
      if (auto r = process(p, stance); !r) return r;
    }
    return {};
  }

  NavResult<void> flush_pipeline() {
    flush_buf_.clear();
    det_->flush(flush_buf_);
    for (double t : flush_buf_) gate_->push(t);
    gate_->flush();
    return drain();
  }

  void on_break() {
    if (!aligned_) {
      still_.clear();
      return;
    }
    if (smoother_) smoother_->flush(events);
    end_standing();
    prev_stance_ = false;
  }

  FootState current_state(bool stance, std::uint32_t flags) const {
    FootState st;
    const NavState& x = filter_.nav();
    st.t_ns = x.t_ns;
    st.p_n = x.p_n;
    st.v_n = x.v_n;
    st.q_nb = x.q_nb;
    st.acc_bias_mps2 = filter_.acc_bias();
    st.gyr_bias_radps = filter_.gyr_bias();
    st.p_sigma_m = filter_.covariance().diagonal().template head<3>().cwiseMax(0.0).cwiseSqrt();
    st.stance = stance;
    st.flags = flags;
    return st;
  }

  NavResult<void> start_navigation(const ImuSample& s) {
    auto a = align(still_, options.alignment, g_);
    if (!a) return tl::unexpected(a.error());
    NavState x;
    x.t_ns = s.t_ns;
    x.q_nb = a->q_nb;
    const double yaw_sigma = a->yaw_from_mag ? 5.0 * kRadPerDeg : options.filter.init_yaw_sigma_rad;
    // The still foot's mean rate is the gyro bias plus the Earth's rate; predict()
    // takes the Earth's rate out itself (when enabled), so the filter's bias must not
    // hold it too (else a 9-state filter, without ZARU, would drift in yaw all walk).
    // The detector only needs the rate at rest to read zero: it takes the whole mean.
    const Eigen::Vector3d w_earth_b = x.q_nb.conjugate() * w_earth_n_;
    filter_.initialize(x, Eigen::Vector3d::Zero(), a->gyr_bias_radps - w_earth_b, yaw_sigma);
    det_->set_gyr_bias(a->gyr_bias_radps);
    aligned_ = true;
    summary.aligned = true;
    summary.aligned_ns = s.t_ns;
    AlignedEvent ev;
    ev.t_ns = s.t_ns;
    ev.roll_deg = a->roll_rad * kDegPerRad;
    ev.pitch_deg = a->pitch_rad * kDegPerRad;
    ev.yaw_deg = a->yaw_rad * kDegPerRad;
    ev.yaw_from_mag = a->yaw_from_mag;
    ev.gyr_bias_radps = a->gyr_bias_radps;
    ev.specific_force_mps2 = a->specific_force_mps2;
    ev.gravity_mps2 = g_;
    events.emplace_back(ev);
    tracker_.start(still_.first_ns(), events);
    run_start_ns_ = still_.first_ns();
    prev_stance_ = true;
    last_good_ = filter_.nav();
    ++summary.samples_navigated;  // the first state
    emit_or_record(true, 0);
    if (tracker_.post(s.t_ns, true, x.p_n, 0.0, 0, events) && smoother_) smoother_->close(events);
    update_summary();
    return {};
  }

  void emit_or_record(bool stance, std::uint32_t flags) {
    if (smoother_) {
      smoother_->record(stance, flags);
    } else if (options.output.per_sample_state) {
      events.emplace_back(current_state(stance, flags));
    }
  }

  void begin_standing() {
    standing_ = true;
    standing_last_ns_ = std::numeric_limits<std::int64_t>::min() / 2;  // update at once
    standing_gyr_sum_.setZero();
    standing_gyr_sum2_.setZero();
    standing_n_ = 0;
    // Hold the heading of the body axis that lies most horizontal.
    const Eigen::Matrix3d r = filter_.nav().q_nb.toRotationMatrix();
    heading_axis_ = 0;
    double best = -1.0;
    for (int i = 0; i < 3; ++i) {
      const double h = std::hypot(r(0, i), r(1, i));
      if (h > best) {
        best = h;
        heading_axis_ = i;
      }
    }
    Eigen::Vector3d unused;
    heading_ok_ = Filter::axis_heading(r, heading_axis_, yaw_ref_, unused);
  }

  [[nodiscard]] bool use_trend() const { return Filter::kBiases && options.filter.bias_trend; }

  // Standing ended (the foot moved, turned on the floor, or the data broke): the still
  // part is a measurement of the bias for the trend, whose drift then moves the bias
  // estimate while walking.
  void end_standing() {
    if (standing_ && use_trend() && trend_n_ > 1 && trend_t1_ns_ - trend_t0_ns_ >= kTrendMinNs) {
      const double n = static_cast<double>(trend_n_);
      const Eigen::Vector3d mean = trend_sum_ / n;
      const Eigen::Vector3d var = (trend_sum2_ / n - mean.cwiseProduct(mean)).cwiseMax(0.0);
      Eigen::Matrix3d r = Eigen::Matrix3d(var.asDiagonal()) / n;
      r.diagonal().array() += kTrendFloorRadps * kTrendFloorRadps;
      const Eigen::Vector3d w_earth_b = filter_.nav().q_nb.conjugate() * w_earth_n_;
      const GyroBiasTrend::Outcome oc = trend_.update(trend_t0_ns_ + (trend_t1_ns_ - trend_t0_ns_) / 2, mean - w_earth_b, r);
      if (oc != GyroBiasTrend::Outcome::refused) {
        // The trend's level is the bias as every standing period so far sees it; the
        // filter's ZARU is loose on purpose (σ 0.5 °/s: a foot may still roll) and sees
        // this standing period only. The filter takes the trend's component about the
        // vertical, the one walking does not observe (the ZUPTs see the others) and the
        // heading drifts with.
        const std::int64_t t = filter_.nav().t_ns;
        const Eigen::Vector3d up_b = filter_.nav().q_nb.conjugate() * Eigen::Vector3d::UnitZ();
        filter_.gyr_bias_update(up_b, up_b.dot(trend_.bias_at(t)), up_b.dot(trend_.covariance_at(t) * up_b));
      }
      if (trend_.updates() >= 2) filter_.set_gyr_bias_drift(trend_.drift_radps2());
    }
    standing_ = false;
    trend_n_ = 0;
    trend_sum_.setZero();
    trend_sum2_.setZero();
  }

  // The field of the stance that just ended (its mean in b, turned to n by the attitude
  // at its last sample, when the ZUPTs have settled the tilt: a tilt error of 1° moves the
  // field's horizontal direction by ≈ tan(inclination)·1°). After a loss it measures the
  // yaw the loss cost against the stance before it; otherwise consecutive stances measure
  // how much the field's direction changes from one stance to the next (the building's
  // disturbance). Then it becomes the reference.
  void close_stance_field() {
    if (stance_mag_n_ >= n_relevel_) {
      Eigen::Vector3d m = stance_q_last_ * (stance_mag_sum_ / stance_mag_n_);
      if (mag_pending_) {
        const double turned = magnetic_heading_after_loss(m);
        m = Eigen::AngleAxisd(turned, Eigen::Vector3d::UnitZ()) * m;
        mag_pending_ = false;
      } else if (have_field_ref_ && !loss_since_ref_ && comparable_to_ref(m)) {
        const double d = wrap_pi(std::atan2(m.y(), m.x()) - std::atan2(field_ref_.y(), field_ref_.x()));
        // Robust running mean square (a step beyond 3σ counts as 3σ).
        const double lim = 3.0 * std::sqrt(field_var_);
        const double dc = std::clamp(d, -lim, lim);
        field_var_ += kFieldVarGain * (dc * dc - field_var_);
        field_var_ = std::max(field_var_, kFieldSigmaFloor * kFieldSigmaFloor);
      }
      field_ref_ = m;
      have_field_ref_ = true;
      loss_since_ref_ = false;
    }
    stance_mag_sum_.setZero();
    stance_mag_n_ = 0;
  }
  [[nodiscard]] static bool field_ok(const Eigen::Vector3d& m) { return m.head<2>().norm() > 0.1 * m.norm(); }
  // Magnitude within 5 % and inclination within 3°: the same undisturbed field, most likely.
  [[nodiscard]] static bool same_field(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const double na = a.norm(), nb = b.norm();
    if (!(na > 0.0) || !(nb > 0.0) || std::abs(na / nb - 1.0) > 0.05) return false;
    const double dip_a = std::atan2(a.z(), a.head<2>().norm()), dip_b = std::atan2(b.z(), b.head<2>().norm());
    return std::abs(dip_a - dip_b) < 3.0 * kRadPerDeg;
  }
  // Both fields have a horizontal part to compare and look like the same field.
  [[nodiscard]] bool comparable_to_ref(const Eigen::Vector3d& m) const {
    return field_ok(m) && field_ok(field_ref_) && same_field(m, field_ref_);
  }
  // After a loss: the field's horizontal direction now against before measures the yaw
  // the loss cost, if the field looks the same (magnitude, inclination).
  // Returns the yaw applied [rad].
  double magnetic_heading_after_loss(const Eigen::Vector3d& m) {
    if (!comparable_to_ref(m)) return 0.0;
    const double innov = wrap_pi(std::atan2(field_ref_.y(), field_ref_.x()) - std::atan2(m.y(), m.x()));
    const double var = field_var_;
    const double s_var = filter_.covariance()(Filter::kTh + 2, Filter::kTh + 2) + var;
    if (innov * innov > 9.0 * s_var) return 0.0;  // beyond 3σ: a disturbed field after all
    ++summary.magnetic_headings;
    return filter_.yaw_update(innov, var) * innov;
  }

  NavResult<void> process(const Pending& p, bool stance) {
    const ImuSample& s = p.s;
    if (!aligned_) {
      ++summary.samples_before_alignment;
      if (!stance || p.interval == Interval::brk) {
        still_.clear();
        return {};
      }
      still_.add(s);
      if (still_.count() >= n_align_) return start_navigation(s);
      return {};
    }
    std::uint32_t flags = p.flags;
    // Lost samples while the foot may have moved: the rotation over them is unknown.
    // (A gap shorter than kMinLostNs is bridged to second order by the interpolation.)
    bool lost_motion = p.interval == Interval::gap && p.dt_ns >= kMinLostNs && !(stance && prev_stance_);
    if (p.interval == Interval::brk) {
      // A break between two stance samples shorter than the shortest swing of a stride
      // (strides.min_swing_s: the tracker would merge the two stances anyway) lost no
      // motion: the foot stood, and position, velocity and attitude hold exactly. Any
      // other break lost motion: the velocity is unknown and the stride is not measured.
      const bool still = break_from_stance_ && stance &&
                         static_cast<double>(p.dt_ns) * 1e-9 < options.strides.min_swing_s;
      if (still) {
        flags |= kGap;
        ++summary.still_breaks;
        events.emplace_back(DataEvent{DataEvent::Kind::gap, s.t_ns, static_cast<double>(p.dt_ns) * 1e-9});
      } else {
        flags |= kBreak;
        lost_motion = true;
        filter_.restart_velocity(kBreakVelocitySigma, kBreakAttitudeSigma);
        events.emplace_back(DataEvent{DataEvent::Kind::brk, s.t_ns, static_cast<double>(p.dt_ns) * 1e-9});
      }
    }
    if (p.interval == Interval::gap) events.emplace_back(DataEvent{DataEvent::Kind::gap, s.t_ns, static_cast<double>(p.dt_ns) * 1e-9});

    if (tracker_.pre(s.t_ns, stance, filter_.nav().p_n, events) && smoother_) smoother_->close(events);
    const Eigen::Vector3d gyr_before_radps = last_gyr_radps_;  // the last sample before this interval
    const Eigen::Vector3d acc_before_mps2 = last_acc_mps2_;

    // Coning and sculling corrections use the previous interval's increments; across a
    // bridged gap that interval is not adjacent, so they start afresh.
    if (p.interval == Interval::gap) filter_.reset_strapdown_history();
    if (p.interval == Interval::gap && have_last_input_) {
      predict_across_gap(s, p.dt_ns);
    } else if (p.interval == Interval::normal || p.interval == Interval::gap) {
      const double dt = static_cast<double>(p.dt_ns) * 1e-9;
      filter_.predict(s.t_ns, s.gyr_radps, s.acc_mps2, dt, w_earth_n_);
    } else {
      filter_.hold(s.t_ns);  // no interval to integrate (duplicate time, or after a break)
    }
    last_gyr_radps_ = s.gyr_radps;
    last_acc_mps2_ = s.acc_mps2;
    have_last_input_ = p.interval != Interval::brk;
    ++summary.samples_navigated;

    if (lost_motion) {
      // The foot may have turned while unseen, by about its rate about the vertical at
      // the edges of the loss times its length (linear interpolation for a gap, none for
      // a break: either way the error is of that size).
      const Eigen::Matrix3d r_nb = filter_.nav().q_nb.toRotationMatrix();
      const double wz0 = std::abs((r_nb * (gyr_before_radps - filter_.gyr_bias())).z());
      const double wz1 = std::abs((r_nb * (s.gyr_radps - filter_.gyr_bias())).z());
      const double lost_yaw = 0.5 * (wz0 + wz1) * static_cast<double>(p.dt_ns) * 1e-9;
      filter_.add_yaw_variance(lost_yaw * lost_yaw);
      if (p.interval == Interval::gap) {
        // The acceleration over the gap is known only as well as it is large at its
        // edges (a break restarts the velocity instead).
        const Eigen::Vector3d up = Eigen::Vector3d::UnitZ() * g_;
        const double a0 = (r_nb * (acc_before_mps2 - filter_.acc_bias()) - up).norm();
        const double a1 = (r_nb * (s.acc_mps2 - filter_.acc_bias()) - up).norm();
        filter_.add_lost_acceleration(std::max({a0, a1, kLostAccFloor}), static_cast<double>(p.dt_ns) * 1e-9);
      }
      // The field of the stance before the loss is the heading's reference.
      close_stance_field();
      mag_pending_ = have_field_ref_;
      loss_since_ref_ = true;
      relevel_pending_ = true;
      relevel_sum_.setZero();
      relevel_n_ = 0;
    }
    if (stance && relevel_pending_) {
      relevel_sum_ += s.acc_mps2;
      if (++relevel_n_ >= n_relevel_) {
        const Eigen::Vector3d f = relevel_sum_ / relevel_n_;
        const auto& cov = filter_.covariance();
        const double sigma_h = std::sqrt(std::max(0.0, cov(Filter::kTh, Filter::kTh) + cov(Filter::kTh + 1, Filter::kTh + 1)));
        if (filter_.tilt_error(f) > std::max(kRelevelMinRad, 3.0 * sigma_h)) {
          filter_.relevel(f, kRelevelTiltSigma);
          ++summary.relevels;
        }
        relevel_pending_ = false;
      }
    } else if (!stance) {
      relevel_sum_.setZero();
      relevel_n_ = 0;
    }
    if (stance && !relevel_pending_ && s.mag_b) {
      stance_mag_sum_ += *s.mag_b;
      ++stance_mag_n_;
      stance_q_last_ = filter_.nav().q_nb;
    }
    if (!stance && prev_stance_) close_stance_field();
    if (stance) {
      ++summary.stance_samples;
      if (!prev_stance_) run_start_ns_ = s.t_ns;
      if (s.t_ns - run_start_ns_ < standing_ns_) {
        filter_.zupt(s.gyr_radps);
      } else {
        // Standing: the state is pinned and each update adds little, so the updates run
        // at most every kStandingUpdateNs. ZARU takes the mean rate since the last one,
        // with σ/√n, which keeps its information as if every sample had been used.
        if (!standing_) begin_standing();
        standing_gyr_sum_ += s.gyr_radps;
        standing_gyr_sum2_ += s.gyr_radps.cwiseProduct(s.gyr_radps);
        ++standing_n_;
        if (s.t_ns - standing_last_ns_ >= kStandingUpdateNs) {
          const Eigen::Vector3d mean = standing_gyr_sum_ / standing_n_;
          filter_.zupt(s.gyr_radps);
          const double limit = options.filter.standing_max_rate_radps +
                               (use_trend() && trend_.updates() > 0 ? 3.0 * trend_.sigma_at(s.t_ns) : 0.0);
          if ((mean - filter_.gyr_bias()).norm() > limit) {
            // The foot turns on the floor: its rotation is real. No ZARU, no heading hold;
            // standing begins again, with the new heading, once it is quiet.
            ++summary.standing_pivots;
            end_standing();
          } else {
            if (options.filter.zaru) {
              const Eigen::Vector3d w_earth_b = filter_.nav().q_nb.conjugate() * w_earth_n_;
              filter_.zaru(mean, w_earth_b, 1.0 / std::sqrt(static_cast<double>(standing_n_)));
            }
            if (options.filter.heading_hold && heading_ok_) filter_.heading_hold(heading_axis_, yaw_ref_);
            if (trend_n_ == 0) trend_t0_ns_ = s.t_ns;
            trend_t1_ns_ = s.t_ns;
            trend_sum_ += standing_gyr_sum_;
            trend_sum2_ += standing_gyr_sum2_;
            trend_n_ += standing_n_;
          }
          standing_last_ns_ = s.t_ns;
          standing_gyr_sum_.setZero();
          standing_gyr_sum2_.setZero();
          standing_n_ = 0;
        }
      }
    } else {
      end_standing();
    }
    prev_stance_ = stance;

    if (!healthy()) {
      // Never seen; a safety net so that no NaN can come out: restart from the last
      // stance position with the initial uncertainty, and flag the stride invalid.
      // The biases are kept when they are finite (the detector goes on using its own).
      NavState x = last_good_;
      x.t_ns = s.t_ns;
      const Eigen::Vector3d b_a = filter_.acc_bias().allFinite() ? filter_.acc_bias() : Eigen::Vector3d::Zero();
      const Eigen::Vector3d b_g = filter_.gyr_bias().allFinite() ? filter_.gyr_bias() : Eigen::Vector3d::Zero();
      filter_.initialize(x, b_a, b_g, kPi);
      flags |= kBreak;
      events.emplace_back(DataEvent{DataEvent::Kind::brk, s.t_ns, 0.0});
      ++summary.breaks;
    }
    emit_or_record(stance, flags);
    const double rate = (s.gyr_radps - filter_.gyr_bias()).norm();
    const bool anchored = tracker_.post(s.t_ns, stance, filter_.nav().p_n, rate, flags, events);
    if (anchored) last_good_ = filter_.nav();
    if (smoother_ && (anchored || smoother_->full())) smoother_->close(events);
    update_summary();
    return {};
  }

  [[nodiscard]] bool healthy() const {
    const NavState& x = filter_.nav();
    if (!x.p_n.allFinite() || !x.v_n.allFinite() || !x.q_nb.coeffs().allFinite()) return false;
    // The covariance diagonal is enough: an off-diagonal NaN reaches it in one step.
    return filter_.covariance().diagonal().allFinite();
  }

  void update_summary() {
    summary.last_ns = last_t_ns_;
    summary.stances = tracker_.stances();
    summary.strides = tracker_.strides();
    summary.invalid_strides = tracker_.invalid_strides();
    summary.distance_m = tracker_.distance_m();
    summary.bridged_m = tracker_.bridged_m();
    if (aligned_) summary.end_p_n = filter_.nav().p_n;
  }

  double g_;
  Eigen::Vector3d w_earth_n_ = Eigen::Vector3d::Zero();
  Filter filter_;
  StrideTracker tracker_;
  std::optional<RtsSmoother<N>> smoother_;
  std::int64_t standing_ns_;

  std::optional<NavError> fatal_;
  bool finished_ = false;
  std::uint64_t index_ = 0;
  bool have_last_ = false;
  std::int64_t last_t_ns_ = 0;
  std::int64_t first_t_ns_ = 0;

  bool configured_ = false;
  std::vector<ImuSample> startup_;
  double nominal_dt_s_ = 0.01;
  int n_align_ = 1;
  std::optional<ZeroVelocityDetector> det_;
  std::optional<StanceGate> gate_;
  std::vector<double> flush_buf_;
  detail::RingQueue<Pending> queue_;
  bool segment_start_ = true;
  std::int64_t prev_t_ns_ = 0;
  // The last navigated sample's inputs (for bridging a gap to the next one).
  Eigen::Vector3d last_gyr_radps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_acc_mps2_ = Eigen::Vector3d::Zero();
  bool have_last_input_ = false;

  StillAccumulator still_;
  bool aligned_ = false;
  bool prev_stance_ = false;
  std::int64_t run_start_ns_ = 0;
  bool standing_ = false;
  std::int64_t standing_last_ns_ = 0;
  Eigen::Vector3d standing_gyr_sum_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d standing_gyr_sum2_ = Eigen::Vector3d::Zero();
  int standing_n_ = 0;
  // The bias trend and the still samples of the standing period in progress.
  GyroBiasTrend trend_;
  Eigen::Vector3d trend_sum_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d trend_sum2_ = Eigen::Vector3d::Zero();
  std::int64_t trend_n_ = 0;
  std::int64_t trend_t0_ns_ = 0;
  std::int64_t trend_t1_ns_ = 0;
  // The magnetic field of stances (heading across lost samples).
  Eigen::Vector3d stance_mag_sum_ = Eigen::Vector3d::Zero();
  int stance_mag_n_ = 0;
  Eigen::Vector3d field_ref_ = Eigen::Vector3d::Zero();
  bool have_field_ref_ = false;
  bool mag_pending_ = false;
  bool loss_since_ref_ = false;
  Eigen::Quaterniond stance_q_last_ = Eigen::Quaterniond::Identity();
  double field_var_ = kFieldSigmaInit * kFieldSigmaInit;
  bool break_from_stance_ = false;  // the sample before the break in progress was in stance
  // Tilt from gravity at the first stance after lost data.
  bool relevel_pending_ = false;
  Eigen::Vector3d relevel_sum_ = Eigen::Vector3d::Zero();
  int relevel_n_ = 0;
  int n_relevel_ = 3;
  int heading_axis_ = 0;
  bool heading_ok_ = false;
  double yaw_ref_ = 0.0;
  NavState last_good_;
};

}  // namespace

NavResult<FootIns> FootIns::create(const FootInsOptions& options) {
  if (auto ok = validate(options); !ok) return tl::unexpected(ok.error());
  if (options.filter.states == FilterStates::nine) return FootIns(std::make_unique<Pipeline<9>>(options));
  return FootIns(std::make_unique<Pipeline<15>>(options));
}

FootIns::FootIns(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FootIns::FootIns(FootIns&&) noexcept = default;
FootIns& FootIns::operator=(FootIns&&) noexcept = default;
FootIns::~FootIns() = default;

NavResult<void> FootIns::push(const ImuSample& sample) { return impl_->push(sample); }
NavResult<void> FootIns::finish() { return impl_->finish(); }

void FootIns::take_events(std::vector<FootEvent>& out) {
  if (out.empty()) {
    out.swap(impl_->events);
  } else {
    out.insert(out.end(), std::make_move_iterator(impl_->events.begin()), std::make_move_iterator(impl_->events.end()));
  }
  impl_->events.clear();
}

const FootInsSummary& FootIns::summary() const { return impl_->summary; }
const FootInsOptions& FootIns::options() const { return impl_->options; }
std::optional<FootState> FootIns::state() const { return impl_->state(); }

}  // namespace stepcal::nav::foot

#include "stepcal/nav/pocket/pocket_ins.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <string>

#include "lookback_buffer.hpp"
#include "stepcal/nav/pocket/activity_classifier.hpp"
#include "stepcal/nav/pocket/attitude_filter.hpp"
#include "stepcal/nav/pocket/dead_reckoning.hpp"
#include "stepcal/nav/pocket/gait_cycle_detector.hpp"
#include "stepcal/nav/pocket/gyro_bias.hpp"
#include "stepcal/nav/pocket/mag_heading_aid.hpp"
#include "stepcal/nav/pocket/mounting_estimator.hpp"
#include "stepcal/nav/pocket/slip_detector.hpp"
#include "stepcal/nav/pocket/still_detector.hpp"
#include "stepcal/nav/pocket/thigh_frame.hpp"
#include "stepcal/nav/pocket/vertical_motion.hpp"
#include "stepcal/nav/rotation.hpp"

namespace stepcal::nav::pocket {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A still posture's up vector replaces the pitch reference only if it moves it by more
// than this [deg]: the level-walking extremes learned so far stay valid otherwise.
constexpr double kReferenceChangeDeg = 3.0;
// Published cycles kept for correcting the ones a sensor move ran through (it is
// confirmed a few steady cycles later; turns and stairs in between do not count).
constexpr std::size_t kRecentCycles = 64;
// Neighbours on each side whose Δθ stands in for a corrupted one.
constexpr int kNeighbours = 3;
// Rises that decide at a flight's ends, in risers (apply_rise): a cycle that went the other
// way than the pitch says by more than a quarter riser; a flight's first cycle that fell
// (descent) or rose (ascent, on a fresh reference) by less than half a riser (a stair cycle
// climbs two; level walking returns within a few cm).
constexpr double kRiseEdgeRisers = 0.25;
constexpr double kFlightStartRisers = 0.5;

std::string at_time(const ImuSample& s, std::uint64_t index) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "pocket sample %llu at t = %.3f s: ", static_cast<unsigned long long>(index),
                1e-9 * static_cast<double>(s.t_ns));
  return buf;
}

Eigen::Vector3d up_from_q(const Eigen::Quaterniond& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  return {2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)};
}

}  // namespace

class PocketIns::Impl {
 public:
  explicit Impl(const PocketInsOptions& o)
      : o_(o),
        still_(o.still),
        bias_(o.gyro_bias),
        att_(o.attitude),
        mag_(o.mag),
        mount_(o.mounting),
        slip_(o.slip),
        gait_(o.gait),
        act_(o.activity),
        dr_(o.stairs),
        lookback_(static_cast<std::size_t>(std::ceil(o.mounting.lookback_s * o.input.max_rate_hz)) + 1),
        vert_(o.mounting.lookback_s + 2.0 * o.gait.max_period_s),
        model_(o.step_model) {}

  NavResult<void> push(const ImuSample& s);
  void finish();

  PocketInsOptions o_;
  StillDetector still_;
  GyroBiasEstimator bias_;
  AttitudeFilter att_;
  MagHeadingAid mag_;
  MountingEstimator mount_;
  SlipDetector slip_;
  GaitCycleDetector gait_;
  ActivityClassifier act_;
  DeadReckoning dr_;
  LookbackBuffer lookback_;
  VerticalMotion vert_;  // the thigh's rise per cycle (apply_rise)
  StepModel model_;
  std::vector<PocketEvent> events_;
  PocketInsSummary sum_;

  bool have_last_ = false;
  std::int64_t last_ns_ = 0;
  std::uint64_t index_ = 0;
  std::int64_t interval_sum_ns_ = 0;
  double bias_sigma_radps_ = 0.0;
  std::int64_t bias_sigma_ns_ = 0;
  bool bias_sigma_stale_ = true;
  std::uint64_t intervals_ = 0;

  // Thigh frame and pitch reference.
  ThighFrame frame_;
  bool mounted_ = false;
  bool standing_ref_ = false;       // the pitch reference is a standing posture
  std::optional<Eigen::Vector3d> last_still_up_b_;  // up in b over the last still period
  bool after_shift_ = false;

  // Gait state.
  bool gait_was_still_ = false;
  // The rate since the last gait cycle (its own swing axis).
  RateCovariance cycle_rate_;
  Eigen::Vector3d pending_axis_b_ = Eigen::Vector3d::Zero();  // the raw cycle being emitted
  std::deque<GaitCycle> recent_;  // published, for corrections after a sensor move
  Eigen::Vector2d fwd_sum_ = Eigen::Vector2d::Zero();
  bool have_heading_ = false;
  double last_heading_deg_ = 0.0;
  bool heading_offset_set_ = false;
  double heading_offset_deg_ = 0.0;
  double pitch_deg_ = kNaN;
  double heading_deg_ = kNaN;
  Activity activity_ = Activity::unknown;
  int bout_ = -1;
  std::optional<GaitCycle> held_;       // a stair look-alike waiting for the next cycle
  std::optional<GaitCycle> pending_;    // the last cycle, waiting for the next one's minimum (its rise)
  Activity prev_activity_ = Activity::unknown;  // the cycle before it, as decided
  int anchors_since_flight_ = 0;  // level reference cycles since the last stair cycle
  double prev_period_s_ = 0.0;          // the last cycle's, for the steadiness test
  double prev_amplitude_deg_ = 0.0;
  bool last_published_stairs_ = false;

  // Magnetometer reference, averaged over the first still period.
  Eigen::Vector3d mag_sum_n_ = Eigen::Vector3d::Zero();
  int mag_count_ = 0;
  double mag_accepted_s_ = 0.0;

 private:
  void set_activity(std::int64_t t_ns, Activity a);
  void on_still_start(std::int64_t t_ns);
  void on_still_end(const StillRun& run);
  void on_mounting(std::int64_t t_ns, MountingEstimator::Change change);
  void process_gait(std::int64_t t_ns, const Eigen::Quaterniond& q, bool still, bool replayed);
  void emit_cycle(const RawCycle& raw, bool replayed);
  GaitCycle make_cycle(const RawCycle& raw, bool replayed);
  void publish(GaitCycle c);
  void release_held();
  void end_bout(std::optional<std::int64_t> end_ns);
  void finalize_pending(std::optional<std::int64_t> end_ns, bool next_follows);
  void route_cycle(const GaitCycle& c);
  void apply_rise(GaitCycle& c);
  void rebuild_frame(const Eigen::Vector3d& reference_up_b);
  void on_slip(const SlipDetection& d, std::int64_t t_ns);
  [[nodiscard]] std::vector<double> neighbour_amplitudes(int index, int bout, const std::vector<int>& affected) const;
};

void PocketIns::Impl::set_activity(std::int64_t t_ns, Activity a) {
  if (a == activity_) return;
  events_.emplace_back(ActivityEvent{t_ns, activity_, a});
  activity_ = a;
}

void PocketIns::Impl::rebuild_frame(const Eigen::Vector3d& reference_up_b) {
  const Eigen::Vector3d e = mount_.estimate()->swing_axis_b;
  const Eigen::Vector3d old_up = frame_.valid() ? frame_.up_b() : reference_up_b;
  frame_ = ThighFrame(e, reference_up_b);
  const double change = std::acos(std::clamp(old_up.dot(frame_.up_b()), -1.0, 1.0)) * kDegPerRad;
  if (change > kReferenceChangeDeg) act_.reset_level();
}

void PocketIns::Impl::on_still_start(std::int64_t t_ns) {
  // A short walk that stopped before the estimator had its blocks: use what it had
  // (the look-back replays the walk into the gait pipeline).
  if (!mounted_ && mount_.settle() == MountingEstimator::Change::initial) on_mounting(t_ns, MountingEstimator::Change::initial);
  if (!mounted_) {
    set_activity(t_ns, Activity::still_other);
    return;
  }
  const double pitch = frame_.pitch_rad(att_.up_b()) * kDegPerRad;
  set_activity(t_ns, act_.classify_still(pitch));
}

void PocketIns::Impl::on_still_end(const StillRun& run) {
  StillPeriod p;
  p.start_ns = run.start_ns;
  p.end_ns = run.end_ns;
  p.gyr_mean_radps = run.gyr_mean_radps;
  // What the attitude turned about the vertical over the interior, with the bias it
  // had then: a still thigh did not turn, so once the run counts as still (the bias
  // accepts it) that yaw is the bias's error and is taken back.
  const std::int64_t mid_ns = run.interior_start_ns + (run.interior_end_ns - run.interior_start_ns) / 2;
  const Eigen::Vector3d up_run_b = run.acc_mean_mps2.normalized();
  const double yaw_drift_rad = up_run_b.dot(run.gyr_mean_radps - bias_.bias_at(mid_ns)) * run.interior_s();
  p.bias_updated = bias_.update(run);
  if (p.bias_updated) {
    ++sum_.bias_updates;
    if (o_.gyro_bias.heading_hold && std::isfinite(yaw_drift_rad)) att_.rotate_yaw(-yaw_drift_rad);
  } else {
    ++sum_.bias_rejected;
  }
  p.gyr_bias_radps = bias_.bias_at(run.end_ns);
  bias_sigma_stale_ = true;  // the bias changed: its σ too
  // |g| as this accelerometer reads it, for the attitude filter's weighting.
  const double g = run.acc_mean_mps2.norm();
  if (g > 5.0 && g < 15.0) att_.set_gravity(g);
  const Eigen::Vector3d up_b = run.acc_mean_mps2.normalized();
  last_still_up_b_ = up_b;
  p.pitch_deg = kNaN;
  p.posture = Activity::still_other;
  if (mounted_) {
    p.pitch_deg = frame_.pitch_rad(up_b) * kDegPerRad;
    p.posture = act_.classify_still(p.pitch_deg);
    if (p.posture == Activity::standing) {
      mount_.set_standing_up(up_b);
      rebuild_frame(up_b);
      standing_ref_ = true;
      after_shift_ = false;
      p.pitch_deg = 0.0;
    }
  }
  if (o_.mag.enabled && !mag_.has_reference() && mag_count_ > 0) {
    const Eigen::Vector3d m = mag_sum_n_ / static_cast<double>(mag_count_);
    mag_.set_reference(m);
    if (mag_.has_reference() && !o_.heading.initial_heading_deg) {
      // North up: turn the frame so that the field's horizontal part points to
      // magnetic north, i.e. to ENU yaw 90° − declination.
      const double target = (90.0 - o_.heading.mag_declination_deg) * kRadPerDeg;
      const double d = wrap_pi(target - mag_.reference_heading_rad());
      att_.rotate_yaw(d);
      mag_.set_reference(Eigen::AngleAxisd(d, Eigen::Vector3d::UnitZ()) * m);
    }
  }
  mag_sum_n_.setZero();
  mag_count_ = 0;
  ++sum_.still_periods;
  events_.emplace_back(p);
  set_activity(run.end_ns, Activity::unknown);
}

void PocketIns::Impl::on_mounting(std::int64_t t_ns, MountingEstimator::Change change) {
  const MountingEstimate& e = *mount_.estimate();
  if (change == MountingEstimator::Change::refined) {
    frame_ = ThighFrame(e.swing_axis_b, frame_.up_b());
    return;
  }
  MountingEvent ev;
  ev.t_ns = t_ns;
  ev.swing_axis_b = e.swing_axis_b;
  ev.thigh_axis_b = e.thigh_axis_b;
  ev.axis_ratio = e.axis_ratio;
  ev.skewness = e.skewness;
  ev.sign_ambiguous = e.sign_ambiguous;
  ++sum_.mounting_estimates;
  if (change == MountingEstimator::Change::initial) {
    ev.reason = MountingEvent::Reason::initial;
    // A still period before the walk counts as the standing reference if the thigh was
    // near its walking posture then (a seated start would be far off).
    standing_ref_ = false;
    Eigen::Vector3d ref = e.thigh_axis_b;
    if (last_still_up_b_) {
      const double pitch = ThighFrame(e.swing_axis_b, e.thigh_axis_b).pitch_rad(*last_still_up_b_) * kDegPerRad;
      if (std::abs(pitch) <= o_.activity.standing_max_deg) {
        ref = *last_still_up_b_;
        standing_ref_ = true;
        mount_.set_standing_up(ref);
      }
    }
    frame_ = ThighFrame(e.swing_axis_b, ref);
    mounted_ = true;
    sum_.mounted = true;
    slip_.reset();
    events_.emplace_back(ev);
    // Replay the look-back (it ends with the current sample).
    for (std::size_t i = 0; i < lookback_.size(); ++i) {
      const LookbackBuffer::Record& r = lookback_.at(i);
      process_gait(r.t_ns, r.q(), r.still, true);
    }
    return;
  }
  finalize_pending(std::nullopt, false);
  release_held();
  ev.reason = MountingEvent::Reason::shifted;
  ev.change_deg = mount_.last_shift_deg();
  ++sum_.shifts;
  // A move too large for the slip detector: the same consequences for the calibration.
  SensorMoved moved;
  moved.kind = SensorMoved::Kind::shift;
  moved.detected_ns = t_ns;
  moved.t_ns = t_ns - static_cast<std::int64_t>(std::llround(o_.mounting.shift_confirm * o_.mounting.block_s * 1e9));
  moved.angle_deg = ev.change_deg;
  moved.swing_axis_before_b = frame_.swing_axis_b();
  moved.swing_axis_after_b = e.swing_axis_b;
  moved.first_cycle_after = sum_.cycles;
  ++sum_.sensor_moves;
  slip_.reset();
  standing_ref_ = false;
  after_shift_ = true;
  frame_ = ThighFrame(e.swing_axis_b, e.thigh_axis_b);
  act_.reset_level();
  events_.emplace_back(ev);
  events_.emplace_back(std::move(moved));
}

// A cycle that looks like stairs is taken for stairs only next to another one: a flight
// has at least three risers, so at least two consecutive stair cycles of one leg, while
// level walking gives isolated look-alikes (the half swing from standing, a slipped
// pocket, a step onto a kerb). Such a cycle waits for the next one to decide.
//
// Before that, each cycle waits for the next one's minimum: its rise is measured from its own
// minimum (this leg's toe off) to the next (this leg's next toe off), the span in which its
// foot lands and the body follows it up or down.
void PocketIns::Impl::emit_cycle(const RawCycle& raw, bool replayed) {
  GaitCycle c = make_cycle(raw, replayed);
  if (pending_) finalize_pending(c.t_min_ns, true);
  pending_ = c;
}

// next_follows: end_ns is the next cycle's minimum (a whole gait period), not a stop.
void PocketIns::Impl::finalize_pending(std::optional<std::int64_t> end_ns, bool next_follows) {
  if (!pending_) return;
  GaitCycle c = *pending_;
  pending_.reset();
  if (end_ns) {
    if (auto r = vert_.rise_m(c.t_min_ns, *end_ns)) c.rise_m = *r;
    if (auto r = vert_.rise_m(c.t_min_ns, c.t_max_ns)) c.swing_rise_m = *r;
  }
  const Activity by_pitch = c.activity;
  apply_rise(c);
  // A level cycle is the vertical velocity's reference: its mean vertical velocity is zero.
  // Not the first after a flight, nor one the rise decided: if either was a stair cycle after
  // all, the reference would carry the flight's velocity into the next ones.
  const bool after_flight = prev_activity_ == Activity::stairs_up || prev_activity_ == Activity::stairs_down;
  if (c.activity == Activity::walking && by_pitch == Activity::walking && !after_flight && next_follows && end_ns) {
    vert_.level_cycle(c.t_min_ns, *end_ns);
    ++anchors_since_flight_;
  }
  if (c.activity == Activity::stairs_up || c.activity == Activity::stairs_down) anchors_since_flight_ = 0;
  prev_activity_ = c.activity;
  route_cycle(c);
}

// Where the pitch pattern says less than the body, the thigh's own rise decides
// (docs/pocket-ins.md gives the figures). A flight keeps its direction to its end: a cycle
// right after a stair cycle that the pitch takes for the other direction, while the thigh
// went on the flight's way, is the flight's last (the last step down ends on a floor, and
// the swing onto it flexes the hip like a climb).
void PocketIns::Impl::apply_rise(GaitCycle& c) {
  if (!std::isfinite(c.rise_m)) return;
  const double edge_m = kRiseEdgeRisers * o_.stairs.riser_m;
  if (c.activity == Activity::stairs_up && prev_activity_ == Activity::stairs_down && c.rise_m < -edge_m) {
    c.activity = Activity::stairs_down;
    ++sum_.stairs_by_rise;
  } else if (c.activity == Activity::stairs_down && prev_activity_ == Activity::stairs_up && c.rise_m > edge_m) {
    c.activity = Activity::stairs_up;
    ++sum_.stairs_by_rise;
  }
  // A descent's first cycle must go down: a thigh whose minimum is raised for another reason
  // (the half swing from standing, a short step, a pocket that turned) while the body stayed
  // level does not start one. (A bout's first cycle too: its rise counts from the rest.)
  const bool starts_flight = c.activity != prev_activity_;
  const double start_m = kFlightStartRisers * o_.stairs.riser_m;
  if (starts_flight && c.activity == Activity::stairs_down && c.rise_m > -start_m) {
    c.activity = Activity::walking;
    ++sum_.stairs_by_rise;
  }
  // An ascent's first cycle must go up, when the reference was set on level ground since
  // the last flight (both cycles of its mean): then a level body's rise stays within a few
  // cm, and a climb's first cycle rises one or two risers.
  if (starts_flight && c.activity == Activity::stairs_up && anchors_since_flight_ >= 2 && c.rise_m < start_m) {
    c.activity = Activity::walking;
    ++sum_.stairs_by_rise;
  }
}

void PocketIns::Impl::route_cycle(const GaitCycle& c) {
  const bool stairs = c.activity == Activity::stairs_up || c.activity == Activity::stairs_down;
  if (!stairs) {
    release_held();
    publish(c);
    return;
  }
  if (held_) {
    GaitCycle first = *held_;
    held_.reset();
    publish(first);
    publish(c);
  } else if (last_published_stairs_ && !c.first_of_bout) {
    publish(c);
  } else {
    held_ = c;
  }
}

// A stair look-alike with no stair cycle beside it is level walking after all.
void PocketIns::Impl::release_held() {
  if (!held_) return;
  GaitCycle c = *held_;
  held_.reset();
  c.activity = Activity::walking;
  ++sum_.stairs_unconfirmed;
  publish(c);
}

// A stop or a break ends the walking bout: a waiting stair look-alike is level walking,
// the next flight must confirm itself again, and the levelling span starts afresh.
void PocketIns::Impl::end_bout(std::optional<std::int64_t> end_ns) {
  if (pending_) pending_->last_of_bout = true;
  finalize_pending(end_ns, false);
  prev_activity_ = Activity::unknown;
  release_held();
  last_published_stairs_ = false;
  att_.reset_span();
}

GaitCycle PocketIns::Impl::make_cycle(const RawCycle& raw, bool replayed) {
  GaitCycle c;
  if (raw.first_of_bout || bout_ < 0) ++bout_;
  c.bout = bout_;
  c.first_of_bout = raw.first_of_bout;
  c.t_min_ns = raw.t_min_ns;
  c.t_max_ns = raw.t_max_ns;
  c.t_ns = raw.t_ns;
  c.pitch_min_deg = raw.pitch_min_deg;
  c.pitch_max_deg = raw.pitch_max_deg;
  c.amplitude_deg = raw.amplitude_deg();
  c.period_s = raw.period_s;
  c.activity = act_.classify_cycle(raw, standing_ref_);
  c.model = model_;  // the model in force when the cycle was seen (it may wait to be published)
  double heading = std::atan2(fwd_sum_.y(), fwd_sum_.x()) * kDegPerRad;
  fwd_sum_.setZero();
  if (!heading_offset_set_) {
    heading_offset_set_ = true;
    if (o_.heading.initial_heading_deg) heading_offset_deg_ = *o_.heading.initial_heading_deg - heading;
  }
  heading = wrap_pi((heading + heading_offset_deg_) * kRadPerDeg) * kDegPerRad;
  c.heading_deg = heading;
  c.turn_deg = have_heading_ ? wrap_pi((heading - last_heading_deg_) * kRadPerDeg) * kDegPerRad : 0.0;
  have_heading_ = true;
  last_heading_deg_ = heading;
  if (replayed) c.flags |= kReplayed;
  if (!standing_ref_) c.flags |= kRelativePitch;
  if (after_shift_) c.flags |= kAfterShift;
  c.swing_axis_b = replayed ? Eigen::Vector3d::Zero() : pending_axis_b_;
  return c;
}

void PocketIns::Impl::publish(GaitCycle c) {
  c.index = sum_.cycles;
  dr_.apply(c);
  ++sum_.cycles;
  last_published_stairs_ = c.activity == Activity::stairs_up || c.activity == Activity::stairs_down;
  if (c.activity == Activity::stairs_up) ++sum_.stair_cycles_up;
  if (c.activity == Activity::stairs_down) ++sum_.stair_cycles_down;
  sum_.distance_m = dr_.distance_m();
  sum_.height_m = dr_.p_n().z();
  sum_.p_n = dr_.p_n();
  // A cycle published at a stop (it waited for its rise) does not undo the posture.
  if (!still_.still()) set_activity(c.t_ns, c.activity);
  events_.emplace_back(c);

  recent_.push_back(c);
  while (recent_.size() > kRecentCycles) recent_.pop_front();
  SlipObservation obs;
  obs.index = c.index;
  obs.first_of_bout = c.first_of_bout;
  obs.activity = c.activity;
  obs.turn_deg = c.turn_deg;
  obs.period_s = c.period_s;
  obs.t_start_ns = c.t_ns - static_cast<std::int64_t>(std::llround(c.period_s * 1e9));
  obs.t_end_ns = c.t_ns;
  obs.swing_axis_b = c.swing_axis_b;
  if (auto d = slip_.push(obs)) on_slip(*d, c.t_ns);
}

std::vector<double> PocketIns::Impl::neighbour_amplitudes(int index, int bout, const std::vector<int>& affected) const {
  auto usable = [&](const GaitCycle& g) {
    return g.bout == bout && g.activity == Activity::walking && !g.first_of_bout &&
           std::find(affected.begin(), affected.end(), g.index) == affected.end();
  };
  std::vector<double> out;
  int before = 0;
  for (auto it = recent_.rbegin(); it != recent_.rend() && before < kNeighbours; ++it) {
    if (it->index < index && usable(*it)) {
      out.push_back(it->amplitude_deg);
      ++before;
    }
  }
  int after = 0;
  for (const GaitCycle& g : recent_) {
    if (after >= kNeighbours) break;
    if (g.index > index && usable(g)) {
      out.push_back(g.amplitude_deg);
      ++after;
    }
  }
  return out;
}

// The sensor turned in the pocket: flag (and, where its pitch is evidently in the swing,
// correct) the cycles it ran through, then turn the mounting with it so that the pitch
// and the heading follow the thigh again.
void PocketIns::Impl::on_slip(const SlipDetection& d, std::int64_t t_ns) {
  SensorMoved ev;
  ev.kind = SensorMoved::Kind::slip;
  ev.t_ns = d.t_ns;
  ev.detected_ns = t_ns;
  ev.angle_deg = d.change_deg;
  ev.swing_axis_before_b = d.axis_before_b;
  ev.swing_axis_after_b = d.axis_after_b;
  ev.first_cycle_after = d.first_cycle_after;
  for (const int index : d.affected) {
    const auto it = std::find_if(recent_.begin(), recent_.end(), [&](const GaitCycle& g) { return g.index == index; });
    if (it == recent_.end()) continue;
    GaitCycle& g = *it;
    g.flags |= kSensorMoved;
    CycleCorrection k;
    k.index = index;
    k.amplitude_deg = k.original_amplitude_deg = g.amplitude_deg;
    k.stride_m = k.original_stride_m = g.stride_m;
    // Only where the neighbours predict it: a steady level cycle within a bout (a stride
    // into a stop, out of one or round a turn differs from its neighbours by itself).
    const auto next = std::find_if(recent_.begin(), recent_.end(), [&](const GaitCycle& n) { return n.index == index + 1; });
    const auto steady = [&](const GaitCycle& c) {
      return c.activity == Activity::walking && !c.first_of_bout && std::abs(c.turn_deg) <= o_.slip.max_turn_deg &&
             c.period_s >= o_.slip.min_period_s && c.period_s <= o_.slip.max_period_s;
    };
    if (steady(g) && next != recent_.end() && steady(*next) && next->bout == g.bout) {
      if (auto a = replacement_amplitude(g.amplitude_deg, neighbour_amplitudes(index, g.bout, d.affected), o_.slip)) {
        k.amplitude_deg = *a;
        k.stride_m = cycle_stride_m(g.activity, *a, g.model, o_.stairs);
        dr_.correct(g, k.stride_m);
        g.amplitude_deg = k.amplitude_deg;
        g.stride_m = k.stride_m;
      }
    }
    ev.corrected.push_back(k);
  }
  sum_.distance_m = dr_.distance_m();
  sum_.p_n = dr_.p_n();
  // The mounting turns as the per-cycle axes did; the standing reference with it.
  const Eigen::Quaterniond r = Eigen::Quaterniond::FromTwoVectors(d.axis_before_b, d.axis_after_b);
  const Eigen::Vector3d up = r * frame_.up_b();
  mount_.readopt(d.axis_before_b, d.axis_after_b);
  frame_ = ThighFrame(mount_.estimate()->swing_axis_b, up);
  ++sum_.sensor_moves;
  events_.emplace_back(std::move(ev));
}

void PocketIns::Impl::process_gait(std::int64_t t_ns, const Eigen::Quaterniond& q, bool still, bool replayed) {
  const double pitch = frame_.pitch_rad(up_from_q(q)) * kDegPerRad;
  pitch_deg_ = pitch;
  const Eigen::Vector3d f = frame_.forward_n(q);
  heading_deg_ = std::atan2(f.y(), f.x()) * kDegPerRad + heading_offset_deg_;
  if (still) {
    // The last swing into standing ends with the stop (its peak may never have been
    // confirmed); then the stop ends the bout, and a turn while standing must not leak
    // into the next heading.
    if (!gait_was_still_) {
      if (auto raw = gait_.flush_at_stop(t_ns)) {
        prev_period_s_ = 0.0;
        emit_cycle(*raw, replayed);
      }
    }
    end_bout(t_ns);
    fwd_sum_.setZero();
    if (!gait_was_still_) gait_.reset();
    gait_was_still_ = true;
    return;
  }
  gait_was_still_ = false;
  fwd_sum_ += Eigen::Vector2d(f.x(), f.y());
  if (auto raw = gait_.push(t_ns, pitch)) {
    // This cycle's own swing axis, from the live samples since the previous one.
    pending_axis_b_ = Eigen::Vector3d::Zero();
    if (!replayed) {
      pending_axis_b_ = cycle_rate_.principal_axis(frame_.swing_axis_b());
      cycle_rate_.clear();
    }
    // Level on the cycle just completed (live samples only: a replay's attitudes are past).
    if (!replayed) {
      // Only a cycle like the one before it (period within 10 %, amplitude within 15 %)
      // is steady walking: speeding up, slowing down and stepping onto stairs accelerate
      // the body, and their mean is not gravity. A span shorter than 0.6 s is no gait
      // cycle (walking: 0.8–1.5 s).
      const bool steady = !raw->first_of_bout && prev_period_s_ > 0.0 &&
                          std::abs(raw->period_s - prev_period_s_) <= 0.1 * prev_period_s_ &&
                          std::abs(raw->amplitude_deg() - prev_amplitude_deg_) <= 0.15 * prev_amplitude_deg_;
      att_.level_over_span(steady ? o_.attitude.cycle_level_gain : 0.0, 0.6, o_.gait.max_period_s,
                           o_.attitude.cycle_level_norm_tolerance);
    }
    prev_period_s_ = raw->first_of_bout ? 0.0 : raw->period_s;
    prev_amplitude_deg_ = raw->amplitude_deg();
    emit_cycle(*raw, replayed);
  }
  sum_.cycles_rejected = gait_.rejected();
}

NavResult<void> PocketIns::Impl::push(const ImuSample& s) {
  const std::uint64_t index = index_;
  if (!s.acc_mps2.allFinite() || !s.gyr_radps.allFinite() || (s.mag_b && !s.mag_b->allFinite())) {
    return nav_error(NavErrc::non_finite_sample, at_time(s, index) + "a value is NaN or infinite; the sample was refused");
  }
  if (s.acc_mps2.cwiseAbs().maxCoeff() > o_.input.max_acc_mps2) {
    return nav_error(NavErrc::implausible_sample,
                     at_time(s, index) +
                         "a specific force beyond any body-worn IMU; the sample was refused (is the accelerometer "
                         "in m/s²?)");
  }
  if (s.gyr_radps.cwiseAbs().maxCoeff() > o_.input.max_gyr_radps) {
    return nav_error(NavErrc::implausible_sample,
                     at_time(s, index) +
                         "an angular rate beyond any body-worn gyro; the sample was refused (is the gyro in deg/s? "
                         "convert it to rad/s, e.g. --gyr-unit dps)");
  }
  if (have_last_ && s.t_ns < last_ns_) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "time goes backwards by %.3f ms; samples must be in time order",
                  1e-6 * static_cast<double>(last_ns_ - s.t_ns));
    return nav_error(NavErrc::time_backwards, at_time(s, index) + buf);
  }
  ++index_;
  ++sum_.samples_in;
  if (have_last_ && s.t_ns == last_ns_) {
    ++sum_.duplicate_times;
    return {};
  }
  double dt = 0.0;
  if (have_last_) {
    const std::int64_t dt_ns = s.t_ns - last_ns_;
    dt = 1e-9 * static_cast<double>(dt_ns);
    if (dt > o_.input.break_s) {
      ++sum_.breaks;
      events_.emplace_back(BreakEvent{s.t_ns, dt});
      if (auto run = still_.flush()) on_still_end(*run);
      end_bout(std::nullopt);
      gait_.reset();
      vert_.reset();
      gait_was_still_ = false;
      fwd_sum_.setZero();
      cycle_rate_.clear();
      dt = 0.0;  // the attitude across the break is unknown; gravity re-levels it
    } else {
      interval_sum_ns_ += dt_ns;
      ++intervals_;
      sum_.nominal_rate_hz = 1e9 * static_cast<double>(intervals_) / static_cast<double>(interval_sum_ns_);
    }
  } else {
    sum_.first_ns = s.t_ns;
  }
  have_last_ = true;
  last_ns_ = s.t_ns;
  sum_.last_ns = s.t_ns;

  // The bias's σ changes slowly: recomputed every 0.1 s (and after an update).
  if (bias_sigma_stale_ || s.t_ns - bias_sigma_ns_ >= 100'000'000) {
    bias_sigma_radps_ = bias_.sigma_radps(s.t_ns);
    bias_sigma_ns_ = s.t_ns;
    bias_sigma_stale_ = false;
  }
  const Eigen::Vector3d bias = bias_.bias_at(s.t_ns);
  const StillDetector::Step st = still_.push(s.t_ns, s.acc_mps2, s.gyr_radps, bias, bias_sigma_radps_);
  if (st.ended) on_still_end(*st.ended);
  if (st.became_still) on_still_start(s.t_ns);
  const bool still = still_.still();

  const Eigen::Vector3d w = s.gyr_radps - bias_.bias_at(s.t_ns);
  att_.update(w, s.acc_mps2, dt);
  vert_.push(s.t_ns, (att_.q_nb() * s.acc_mps2).z() - att_.gravity_mps2(), still);
  if (o_.mag.enabled && s.mag_b) {
    if (still && !mag_.has_reference()) {
      mag_sum_n_ += att_.q_nb() * *s.mag_b;
      ++mag_count_;
    }
    const double d = mag_.update(*s.mag_b, att_.q_nb(), dt);
    if (d != 0.0) att_.rotate_yaw(d);
    sum_.mag_accepted_s = static_cast<int>(mag_.accepted_s());
  }

  lookback_.push(s.t_ns, att_.q_nb(), still);
  const MountingEstimator::Change change = mount_.push(s.t_ns, w, att_.up_b(), still);
  const bool was_mounted = mounted_;
  if (change != MountingEstimator::Change::none) on_mounting(s.t_ns, change);
  // The rate for the next cycle's own swing axis (standing sway says nothing of it).
  if (mounted_ && !still) cycle_rate_.add(w);
  if (was_mounted) process_gait(s.t_ns, att_.q_nb(), still, false);

  if (o_.state_every > 0 && index % static_cast<std::uint64_t>(o_.state_every) == 0) {
    PocketState ps;
    ps.t_ns = s.t_ns;
    ps.q_nb = att_.q_nb();
    ps.pitch_deg = mounted_ ? pitch_deg_ : kNaN;
    ps.heading_deg = mounted_ ? heading_deg_ : kNaN;
    ps.p_n = dr_.p_n();
    ps.activity = activity_;
    events_.emplace_back(ps);
  }
  return {};
}

void PocketIns::Impl::finish() {
  if (!mounted_ && mount_.settle() == MountingEstimator::Change::initial) on_mounting(last_ns_, MountingEstimator::Change::initial);
  if (auto run = still_.flush()) on_still_end(*run);
  if (pending_) pending_->last_of_bout = true;  // the walk ends with it
  finalize_pending(last_ns_, false);
  release_held();
}

// --- PocketIns ---------------------------------------------------------------------

NavResult<PocketIns> PocketIns::create(const PocketInsOptions& options) {
  if (auto ok = validate(options); !ok) return tl::unexpected(ok.error());
  return PocketIns(std::make_unique<Impl>(options));
}

PocketIns::PocketIns(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PocketIns::PocketIns(PocketIns&&) noexcept = default;
PocketIns& PocketIns::operator=(PocketIns&&) noexcept = default;
PocketIns::~PocketIns() = default;

NavResult<void> PocketIns::push(const ImuSample& sample) { return impl_->push(sample); }
void PocketIns::finish() { impl_->finish(); }

void PocketIns::take_events(std::vector<PocketEvent>& out) {
  if (out.empty()) {
    out.swap(impl_->events_);
  } else {
    out.insert(out.end(), std::make_move_iterator(impl_->events_.begin()), std::make_move_iterator(impl_->events_.end()));
  }
  impl_->events_.clear();
}

void PocketIns::set_step_model(const StepModel& model) { impl_->model_ = model; }
const StepModel& PocketIns::step_model() const { return impl_->model_; }
const PocketInsSummary& PocketIns::summary() const { return impl_->sum_; }
const PocketInsOptions& PocketIns::options() const { return impl_->o_; }

PocketState PocketIns::state() const {
  PocketState ps;
  ps.t_ns = impl_->last_ns_;
  ps.q_nb = impl_->att_.q_nb();
  ps.pitch_deg = impl_->mounted_ ? impl_->pitch_deg_ : kNaN;
  ps.heading_deg = impl_->mounted_ ? impl_->heading_deg_ : kNaN;
  ps.p_n = impl_->dr_.p_n();
  ps.activity = impl_->activity_;
  return ps;
}

}  // namespace stepcal::nav::pocket

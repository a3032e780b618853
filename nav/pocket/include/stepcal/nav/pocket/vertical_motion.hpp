#pragma once
// How far the thigh rose or fell over a gait cycle, from its accelerometer.
//
// Why: the pitch extremes cannot tell where a flight begins and ends (a cycle's minimum is
// set by where the other foot landed, docs/pocket-ins.md), and a thigh that swings higher
// for any other reason (a pocket that turned, a long stride) looks like a climb. The body
// itself says it: a level gait cycle returns it to the height it started at, a stair cycle
// lifts or lowers it by two risers.
//
// The vertical velocity is the integral of the vertical specific force less gravity. It is
// known at rest (zero), and a level cycle's mean vertical velocity is zero as well: the
// last level cycles (or the rest) give the reference (what the accelerometer's bias and
// the attitude's tilt error have added to the integral) that the cycle's velocity is
// measured against. A cycle's rise is then the integral of the referenced velocity over
// one gait period (PocketIns takes it from the cycle's toe off to the next).

#include <cstdint>
#include <deque>
#include <optional>

namespace stepcal::nav::pocket {

class VerticalMotion {
 public:
  // Up to `window_s` of velocity history is kept (a few gait periods).
  explicit VerticalMotion(double window_s = 6.0) : window_ns_(static_cast<std::int64_t>(window_s * 1e9)) {}

  // One sample: the vertical specific force less gravity [m/s²], and whether the thigh is still.
  void push(std::int64_t t_ns, double a_up_mps2, bool still);
  // The height change [m] from t0 to t1 against the reference (nullopt: the span is not
  // in the history, or there is no reference since the last break).
  [[nodiscard]] std::optional<double> rise_m(std::int64_t t0_ns, std::int64_t t1_ns) const;
  // [t0, t1] was a level gait cycle: its mean velocity joins the reference.
  void level_cycle(std::int64_t t0_ns, std::int64_t t1_ns);
  // A break in the samples: nothing is known until the thigh is still or walks level again.
  void reset();

 private:
  struct Sample {
    std::int64_t t_ns;
    double v_mps;  // raw integral since the last rest
  };
  [[nodiscard]] double reference_mps() const;
  [[nodiscard]] std::optional<double> raw_integral(std::int64_t t0_ns, std::int64_t t1_ns, double* mean_v) const;

  std::int64_t window_ns_;
  std::deque<Sample> hist_;
  // The raw velocity that was truly zero mean: the rest, then the last level cycles'
  // means (at most kReferenceMean, newest last).
  std::deque<double> anchors_mps_;
  double v_ = 0.0;
  double a_prev_ = 0.0;
  std::int64_t last_ns_ = 0;
  bool have_last_ = false;
  bool was_still_ = false;
};

}  // namespace stepcal::nav::pocket

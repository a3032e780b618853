#pragma once
// Step-and-heading dead reckoning: at each gait cycle the position advances by the
// stride along the cycle's heading and rises or falls on stairs. On level ground the
// stride comes from the step-length model s = a·Δθ + b; on stairs the model does not
// hold (the paper's model is for level walking), so the horizontal advance is the
// treads climbed (steps_per_cycle · tread) and the height change steps_per_cycle · riser.

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "stepcal/nav/pocket/events.hpp"
#include "stepcal/nav/pocket/options.hpp"
#include "stepcal/nav/pocket/start_stride.hpp"

namespace stepcal::nav::pocket {

// Horizontal advance [m] and height change [m] of one cycle.
[[nodiscard]] double cycle_stride_m(Activity activity, double amplitude_deg, const StepModel& model,
                                    const StairsOptions& stairs);
[[nodiscard]] double cycle_height_change_m(Activity activity, const StairsOptions& stairs);

class DeadReckoning {
 public:
  explicit DeadReckoning(const StairsOptions& stairs) : stairs_(stairs) {}
  // Fills c.stride_m, c.height_change_m and c.p_n from c.activity, c.amplitude_deg,
  // c.model and c.heading_deg, and advances the position.
  void apply(GaitCycle& c);
  // The same with the horizontal advance given (a lead-off stride: start_stride.hpp).
  void apply(GaitCycle& c, double stride_m);
  // A cycle already applied advanced by another stride after all (its Δθ corrected
  // later): the position and distance move by the difference along its heading.
  void correct(const GaitCycle& c, double new_stride_m);
  [[nodiscard]] const Eigen::Vector3d& p_n() const { return p_; }
  [[nodiscard]] double distance_m() const { return distance_m_; }

 private:
  StairsOptions stairs_;
  Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  double distance_m_ = 0.0;
};

// A trajectory as positions after each cycle, for evaluation and for comparing models.
struct TrackPoint {
  std::int64_t t_ns = 0;  // the cycle's maximum (the position holds from then on)
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();
};

class Track {
 public:
  void push(std::int64_t t_ns, const Eigen::Vector3d& p_n) { points_.push_back({t_ns, p_n}); }
  // Position at t: the last point at or before t (the origin before the first).
  [[nodiscard]] Eigen::Vector3d at(std::int64_t t_ns) const;
  [[nodiscard]] const std::vector<TrackPoint>& points() const { return points_; }
  [[nodiscard]] double distance_m() const { return distance_m_; }
  void add_distance(double d) { distance_m_ += d; }

 private:
  std::vector<TrackPoint> points_;
  double distance_m_ = 0.0;
};

// Re-runs the dead reckoning over recorded cycles with another model per cycle (the
// headings, amplitudes and activities stay those of the pocket INS). A bout's lead-off
// stride is start.steps of the next cycle's (start_stride.hpp): the recorded walk is
// known past it.
[[nodiscard]] Track retrack(const std::vector<GaitCycle>& cycles,
                            const std::function<StepModel(const GaitCycle&)>& model_for,
                            const StairsOptions& stairs, const StartStrideOptions& start = {});

}  // namespace stepcal::nav::pocket

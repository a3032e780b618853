#include "stepcal/nav/pocket/dead_reckoning.hpp"

#include <algorithm>
#include <cmath>

#include "stepcal/nav/rotation.hpp"

namespace stepcal::nav::pocket {

double cycle_stride_m(Activity activity, double amplitude_deg, const StepModel& model, const StairsOptions& stairs) {
  if (activity == Activity::stairs_up || activity == Activity::stairs_down) {
    return stairs.steps_per_cycle * stairs.tread_m;
  }
  return model.stride_m(amplitude_deg);
}

double cycle_height_change_m(Activity activity, const StairsOptions& stairs) {
  if (activity == Activity::stairs_up) return stairs.steps_per_cycle * stairs.riser_m;
  if (activity == Activity::stairs_down) return -stairs.steps_per_cycle * stairs.riser_m;
  return 0.0;
}

void DeadReckoning::apply(GaitCycle& c) { apply(c, cycle_stride_m(c.activity, c.amplitude_deg, c.model, stairs_)); }

void DeadReckoning::apply(GaitCycle& c, double stride_m) {
  c.stride_m = stride_m;
  c.height_change_m = cycle_height_change_m(c.activity, stairs_);
  const double psi = c.heading_deg * kRadPerDeg;
  p_ += Eigen::Vector3d(c.stride_m * std::cos(psi), c.stride_m * std::sin(psi), c.height_change_m);
  distance_m_ += c.stride_m;
  c.p_n = p_;
}

void DeadReckoning::correct(const GaitCycle& c, double new_stride_m) {
  const double d = new_stride_m - c.stride_m;
  const double psi = c.heading_deg * kRadPerDeg;
  p_ += Eigen::Vector3d(d * std::cos(psi), d * std::sin(psi), 0.0);
  distance_m_ += d;
}

Eigen::Vector3d Track::at(std::int64_t t_ns) const {
  const auto it = std::upper_bound(points_.begin(), points_.end(), t_ns,
                                   [](std::int64_t t, const TrackPoint& p) { return t < p.t_ns; });
  if (it == points_.begin()) return Eigen::Vector3d::Zero();
  return std::prev(it)->p_n;
}

Track retrack(const std::vector<GaitCycle>& cycles, const std::function<StepModel(const GaitCycle&)>& model_for,
              const StairsOptions& stairs, const StartStrideOptions& start) {
  Track track;
  DeadReckoning dr(stairs);
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    GaitCycle c = cycles[i];
    c.model = model_for(c);
    const std::size_t ref = is_lead_off(c, start) ? lead_off_reference(cycles, i, start) : cycles.size();
    if (ref < cycles.size()) {
      const GaitCycle& next = cycles[ref];
      dr.apply(c, start.steps * model_for(next).stride_m(next.amplitude_deg));
    } else {
      dr.apply(c);
    }
    track.push(c.t_max_ns, c.p_n);
    track.add_distance(c.stride_m);
  }
  return track;
}

}  // namespace stepcal::nav::pocket

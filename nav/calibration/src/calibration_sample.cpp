#include "stepcal/nav/calibration/calibration_sample.hpp"

#include <algorithm>
#include <cmath>

namespace stepcal::nav::calibration {

std::string_view exclusion_name(Exclusion e) noexcept {
  switch (e) {
    case Exclusion::none: return "none";
    case Exclusion::foot_invalid: return "foot_invalid";
    case Exclusion::sensor_moved: return "sensor_moved";
    case Exclusion::not_level: return "not_level";
    case Exclusion::bout_start: return "bout_start";
    case Exclusion::bout_end: return "bout_end";
    case Exclusion::turn: return "turn";
    case Exclusion::implausible: return "implausible";
    case Exclusion::outlier: return "outlier";
  }
  return "unknown";
}

void ExclusionCounts::count(Exclusion e) {
  switch (e) {
    case Exclusion::none: break;
    case Exclusion::foot_invalid: ++foot_invalid; break;
    case Exclusion::sensor_moved: ++sensor_moved; break;
    case Exclusion::not_level: ++not_level; break;
    case Exclusion::bout_start: ++bout_start; break;
    case Exclusion::bout_end: ++bout_end; break;
    case Exclusion::turn: ++turn; break;
    case Exclusion::implausible: ++implausible; break;
    case Exclusion::outlier: ++outlier; break;
  }
}

CalibrationSample make_sample(const StridePair& p, const ExclusionOptions& o) {
  CalibrationSample s;
  s.t_ns = std::max(p.cycle.t_ns, p.stride.end_ns);
  s.amplitude_deg = p.cycle.amplitude_deg;
  s.length_m = p.stride.length_m;
  s.stride_index = p.stride.index;
  s.cycle_index = p.cycle.index;
  const bool level_cycle = p.cycle.activity == pocket::Activity::walking;
  if (!p.stride.valid || !std::isfinite(p.stride.length_m)) {
    s.excluded = Exclusion::foot_invalid;
  } else if ((p.cycle.flags & pocket::kSensorMoved) != 0U) {
    s.excluded = Exclusion::sensor_moved;
  } else if (!level_cycle || std::abs(p.stride.height_change_m) > o.max_height_change_m) {
    s.excluded = Exclusion::not_level;
  } else if (o.exclude_bout_start && p.cycle.first_of_bout) {
    s.excluded = Exclusion::bout_start;
  } else if (o.exclude_bout_end && p.cycle.last_of_bout) {
    s.excluded = Exclusion::bout_end;
  } else if (std::abs(p.cycle.turn_deg) > o.max_turn_deg) {
    s.excluded = Exclusion::turn;
  } else if (s.amplitude_deg < o.min_amplitude_deg || s.amplitude_deg > o.max_amplitude_deg ||
             s.length_m < o.min_length_m || s.length_m > o.max_length_m) {
    s.excluded = Exclusion::implausible;
  }
  return s;
}

}  // namespace stepcal::nav::calibration

#include "stepcal/nav/calibration/modes.hpp"

#include "stepcal/nav/pocket/dead_reckoning.hpp"

namespace stepcal::nav::calibration {

std::string_view mode_name(Mode m) noexcept {
  switch (m) {
    case Mode::universal: return "universal";
    case Mode::manual: return "manual";
    case Mode::offset: return "offset";
    case Mode::full: return "full";
    case Mode::hybrid: return "hybrid";
  }
  return "unknown";
}

std::optional<Mode> mode_from_name(std::string_view name) noexcept {
  for (Mode m : kAllModes) {
    if (name == mode_name(m)) return m;
  }
  return std::nullopt;
}

std::optional<ManualCalibration> manual_offset(double d, double a, const std::vector<pocket::GaitCycle>& cycles,
                                               const pocket::StairsOptions& stairs, const pocket::StartStrideOptions& start) {
  ManualCalibration m;
  m.level_distance_m = d;
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    const auto& c = cycles[i];
    if (c.activity == pocket::Activity::stairs_up || c.activity == pocket::Activity::stairs_down) {
      m.level_distance_m -= pocket::cycle_stride_m(c.activity, c.amplitude_deg, c.model, stairs);
      continue;
    }
    ++m.strides;
    const std::size_t ref = pocket::is_lead_off(c, start) ? pocket::lead_off_reference(cycles, i, start) : cycles.size();
    if (ref < cycles.size()) {
      m.stride_weight += start.steps;
      m.amplitude_sum_deg += start.steps * cycles[ref].amplitude_deg;
    } else {
      m.stride_weight += 1.0;
      m.amplitude_sum_deg += c.amplitude_deg;
    }
  }
  if (m.strides == 0) return std::nullopt;
  m.offset_m = (m.level_distance_m - a * m.amplitude_sum_deg) / m.stride_weight;
  return m;
}

}  // namespace stepcal::nav::calibration

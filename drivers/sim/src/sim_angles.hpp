#pragma once
// Angle constants of the simulator's own sources (private to drivers/sim; the simulator
// shares no header with the code it measures).
#include <numbers>

namespace stepcal::sim::detail_angles {
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;
}  // namespace stepcal::sim::detail_angles

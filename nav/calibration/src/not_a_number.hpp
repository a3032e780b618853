#pragma once
// The "no value yet" of the calibration's results, one definition for every source file.
#include <limits>

namespace stepcal::nav::calibration::detail {
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace stepcal::nav::calibration::detail

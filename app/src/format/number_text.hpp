#pragma once
// Small number conversions shared by the text reports.
#include <cmath>
#include <cstdint>
#include <string>

#include <fmt/core.h>

namespace stepcal::app {

// Nanoseconds as seconds.
inline double sec(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
// `v` formatted with the fmt pattern `f`, or "-" when it is not a finite number.
inline std::string fnum(double v, const char* f) { return std::isfinite(v) ? fmt::format(fmt::runtime(f), v) : "-"; }

}  // namespace stepcal::app

#include "analysis/sim_walk_time.hpp"

#include <cmath>

namespace stepcal::app {

std::int64_t walk_time_ns(std::int64_t device_ns, std::int64_t offset_ns, double drift_ppm) {
  return offset_ns + static_cast<std::int64_t>(std::llround(static_cast<double>(device_ns) / (1.0 + drift_ppm * 1e-6)));
}

}  // namespace stepcal::app

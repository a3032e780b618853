#pragma once
// Walk time of a simulated device's time stamp. The simulator's truth (strides, sensor
// motion) is on walk time; on realistic profiles each device's clock reads 0 at walk time
// offset_ns and runs fast by drift_ppm (stepcal/sim/sim_device.hpp), and the analysis
// sees only device time. SimRecording carries both numbers for each device. (The
// ground-truth points need no conversion: their stop times count from the start of the
// recording, which the analysis matches against its first pocket sample.)
#include <cstdint>

namespace stepcal::app {

[[nodiscard]] std::int64_t walk_time_ns(std::int64_t device_ns, std::int64_t offset_ns, double drift_ppm);

}  // namespace stepcal::app

#include "input/device_clock.hpp"

namespace stepcal::app {

std::optional<std::int64_t> DeviceClock::map(std::int64_t device_ns) {
  if (!last_device_ns_) {
    last_device_ns_ = device_ns;
    last_out_ns_ = device_ns;
    return device_ns;
  }
  const std::int64_t step_ns = device_ns - *last_device_ns_;
  if (step_ns == 0) {
    ++duplicates_;
    return std::nullopt;
  }
  if (step_ns < 0 || step_ns > options_.max_forward_step_ns) {
    // A new clock: its first sample lands one gap after the last sample of the old one.
    ++restarts_;
    shift_ns_ = last_out_ns_ + options_.restart_gap_ns - device_ns;
  }
  last_device_ns_ = device_ns;
  last_out_ns_ = device_ns + shift_ns_;
  return last_out_ns_;
}

}  // namespace stepcal::app

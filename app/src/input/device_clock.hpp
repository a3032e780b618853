#pragma once
// Device time that never goes back. A device that reconnects mid-walk may have rebooted:
// its SampleTimeFine starts again near zero, so the unwrapped time steps back (or, read
// as an unsigned difference, leaps ~119 h forward). The INS need strictly increasing
// time, so such a restart is bridged: the samples after it continue `restart_gap_ns`
// after the last one before it. The gap is longer than both INS's break threshold
// (foot 0.1 s, pocket 0.25 s), so they treat the motion across it as unknown rather than
// integrating through it.
#include <cstdint>
#include <optional>

namespace stepcal::app {

struct DeviceClockOptions {
  // Where the samples after a restart continue, after the last one before it [ns]. Default 1 s.
  std::int64_t restart_gap_ns = 1'000'000'000;
  // A forward step longer than this is a restart too (no recording is silent for an hour
  // while its device keeps counting; a misread wrap is ~119 h) [ns]. Default 1 h.
  std::int64_t max_forward_step_ns = 3'600'000'000'000;
};

class DeviceClock {
 public:
  explicit DeviceClock(DeviceClockOptions options = {}) : options_(options) {}

  // The monotonic time of a sample stamped `device_ns` (unwrapped device time), or
  // nullopt for a duplicate (the same stamp as the previous sample: drop it).
  std::optional<std::int64_t> map(std::int64_t device_ns);

  [[nodiscard]] int restarts() const noexcept { return restarts_; }
  [[nodiscard]] std::uint64_t duplicates() const noexcept { return duplicates_; }

 private:
  DeviceClockOptions options_;
  std::optional<std::int64_t> last_device_ns_;
  std::int64_t last_out_ns_ = 0;
  std::int64_t shift_ns_ = 0;  // added to device time since the latest restart
  int restarts_ = 0;
  std::uint64_t duplicates_ = 0;
};

}  // namespace stepcal::app

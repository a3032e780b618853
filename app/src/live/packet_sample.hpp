#pragma once
// A device packet (drivers, SI units) as a nav sample: nav never sees driver types, so
// the app converts. Time is the device clock (unwrapped SampleTimeFine), which is what
// the offline readers use too, so a live run and a replay of its walk agree.
#include <cstdint>
#include <optional>

#include "stepcal/device/device_packet.hpp"
#include "stepcal/nav/imu_sample.hpp"

namespace stepcal::app {


// Empty when the packet has no device time or no acceleration / rate of turn.
std::optional<nav::ImuSample> to_imu_sample(const device::DevicePacket& packet);

}  // namespace stepcal::app

#pragma once
// The two simulated Xsens devices of `stepcal sim` (foot and pocket), defined once: their
// ids, line speed, the noise streams of their sensor models, and how a walk becomes their
// .mtb bytes. `stepcal sim --out` and the in-memory recordings of bench/paper use the same
// definition, so both give the same bytes for the same seed.
#include <cstdint>
#include <functional>
#include <span>

#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/sim_device.hpp"

namespace stepcal::app {

// 921600 baud is what MTw-class devices use, and leaves room for 2 devices at up to
// 400 Hz with the default items.
inline constexpr std::uint32_t kSimBaud = 921600;

struct SimulatedRole {
  const char* name;         // "foot", "pocket"
  std::uint32_t device_id;  // as the device reports it
  std::uint64_t stream;     // the sensor model's noise stream (with the walk's seed)
};
inline constexpr SimulatedRole kSimFoot{"foot", 0x00B42A01, 1};
inline constexpr SimulatedRole kSimPocket{"pocket", 0x00B42A02, 2};

// The device of `role` streaming `source` at `rate_hz` (faults seeded from the walk's seed).
[[nodiscard]] sim::SimDeviceConfig simulated_device_config(const SimulatedRole& role, sim::ImuSource* source,
                                                           std::uint64_t seed, std::uint16_t rate_hz);

// An .mtb recording of the device from power-up in Measurement to `duration_ns`: the
// header messages first, then the MTData2 of one walk second per call of `write`.
// Returns the MTData2 packets sent.
std::uint64_t write_mtb(sim::SimDeviceConfig config, std::int64_t duration_ns,
               const std::function<void(std::span<const std::uint8_t>)>& write);

}  // namespace stepcal::app

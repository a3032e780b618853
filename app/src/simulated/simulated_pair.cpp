#include "simulated/simulated_pair.hpp"

#include <algorithm>
#include <vector>

namespace stepcal::app {

sim::SimDeviceConfig simulated_device_config(const SimulatedRole& role, sim::ImuSource* source, std::uint64_t seed,
                                             std::uint16_t rate_hz) {
  sim::SimDeviceConfig c;
  c.device_id = role.device_id;
  c.source = source;
  c.baud = kSimBaud;
  c.output_configuration = sim::SimDeviceConfig::default_output_configuration(rate_hz);
  c.faults.seed = seed * 2 + role.stream;
  return c;
}

std::uint64_t write_mtb(sim::SimDeviceConfig config, std::int64_t duration_ns,
               const std::function<void(std::span<const std::uint8_t>)>& write) {
  config.power_up = sim::PowerUp::measurement;  // a recording: streaming from the start
  sim::SimDevice device(config);
  std::vector<std::uint8_t> bytes = device.mtb_header();
  constexpr std::int64_t kStep = 1'000'000'000;  // one walk second at a time: bounded memory
  for (std::int64_t t = 0;; t += kStep) {
    const std::int64_t now = std::min(t, duration_ns);
    device.advance(now, bytes);
    write(bytes);
    bytes.clear();
    if (now >= duration_ns) break;
  }
  return device.stats().packets_sent;
}

}  // namespace stepcal::app

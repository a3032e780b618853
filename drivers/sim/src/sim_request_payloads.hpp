#pragma once
// The requests a simulated device and a simulated bus master answer with the same bytes:
// which messages measurement state accepts, the identity replies, the output
// configuration and option flags on the wire. What each request does to its endpoint's
// state stays in its own switch (sim_device_messages.cpp, sim_bus.cpp): that differs.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stepcal/xbus/messages.hpp"

namespace stepcal::sim::device_detail {

// Measurement state answers these only; every other MID gets invalid_message.
[[nodiscard]] bool accepted_while_measuring(std::uint8_t mid) noexcept;

// ProductCode: `code` space-padded (or cut) to at least `size` bytes.
[[nodiscard]] std::vector<std::uint8_t> product_code_payload(const std::string& code, std::size_t size);
// FirmwareRev: 3 bytes, or 11 when build or svn is set.
[[nodiscard]] std::vector<std::uint8_t> firmware_payload(const xbus::FirmwareRevision& firmware);
// HardwareVersion: major, minor.
[[nodiscard]] std::vector<std::uint8_t> hardware_payload(const xbus::HardwareVersion& hardware);

// SetOutputConfiguration's entries (XDI, rate: 4 bytes each; a trailing partial entry is ignored).
[[nodiscard]] std::vector<xbus::OutputConfigEntry> read_output_configuration(std::span<const std::uint8_t> payload);
// The OutputConfiguration reply to a request without payload.
[[nodiscard]] std::vector<std::uint8_t> output_configuration_payload(std::span<const xbus::OutputConfigEntry> entries);

// The option flags after a SetOptionFlags with this payload: 8 bytes (flags to set, then
// flags to clear) change them, an empty one (a request) leaves them; nullopt for any other
// size (invalid_message).
[[nodiscard]] std::optional<std::uint32_t> option_flags_after(std::uint32_t flags,
                                                              std::span<const std::uint8_t> payload) noexcept;

}  // namespace stepcal::sim::device_detail

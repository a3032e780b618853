#include "sim_request_payloads.hpp"

#include <algorithm>

#include "sim_detail.hpp"

namespace stepcal::sim::device_detail {

namespace mid = xbus::mid;

bool accepted_while_measuring(std::uint8_t m) noexcept {
  switch (m) {
    case mid::go_to_config:
    case mid::go_to_measurement:
    case mid::reset:
    case mid::set_no_rotation:
    case mid::wake_up_ack: return true;
    default: return false;
  }
}

std::vector<std::uint8_t> product_code_payload(const std::string& code, std::size_t size) {
  std::vector<std::uint8_t> p;
  put_text(p, code, std::max(size, code.size()));
  return p;
}

std::vector<std::uint8_t> firmware_payload(const xbus::FirmwareRevision& firmware) {
  std::vector<std::uint8_t> p{firmware.major, firmware.minor, firmware.revision};
  if (firmware.build || firmware.svn) {
    put32(p, firmware.build.value_or(0));
    put32(p, firmware.svn.value_or(0));
  }
  return p;
}

std::vector<std::uint8_t> hardware_payload(const xbus::HardwareVersion& hardware) {
  return {hardware.major, hardware.minor};
}

std::vector<xbus::OutputConfigEntry> read_output_configuration(std::span<const std::uint8_t> pl) {
  std::vector<xbus::OutputConfigEntry> entries;
  for (std::size_t i = 0; i + 3 < pl.size(); i += 4) {
    entries.push_back({static_cast<std::uint16_t>((pl[i] << 8) | pl[i + 1]),
                       static_cast<std::uint16_t>((pl[i + 2] << 8) | pl[i + 3])});
  }
  return entries;
}

std::vector<std::uint8_t> output_configuration_payload(std::span<const xbus::OutputConfigEntry> entries) {
  std::vector<std::uint8_t> p;
  for (const auto& e : entries) {
    put16(p, e.xdi);
    put16(p, e.freq_hz);
  }
  return p;
}

std::optional<std::uint32_t> option_flags_after(std::uint32_t flags, std::span<const std::uint8_t> pl) noexcept {
  if (pl.empty()) return flags;
  if (pl.size() != 8) return std::nullopt;
  const std::uint32_t set =
      (std::uint32_t{pl[0]} << 24) | (std::uint32_t{pl[1]} << 16) | (std::uint32_t{pl[2]} << 8) | pl[3];
  const std::uint32_t clear =
      (std::uint32_t{pl[4]} << 24) | (std::uint32_t{pl[5]} << 16) | (std::uint32_t{pl[6]} << 8) | pl[7];
  return (flags | set) & ~clear;
}

}  // namespace stepcal::sim::device_detail

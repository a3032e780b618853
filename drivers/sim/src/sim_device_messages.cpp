// The simulated device's message handling: host bytes in, the request (MID) switch, its replies and self-description.
#include "stepcal/sim/sim_device.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "sim_detail.hpp"
#include "sim_request_payloads.hpp"

namespace stepcal::sim {

namespace {

namespace mid = xbus::mid;
namespace errc = xbus::device_errc;

}  // namespace

std::uint16_t sample_period_for_rate(std::uint32_t rate_hz) noexcept {
  if (rate_hz == 0) return 0;
  const auto p = (115200U + rate_hz / 2) / rate_hz;
  return static_cast<std::uint16_t>(std::min<std::uint32_t>(p, 0xFFFF));
}

std::vector<std::uint8_t> make_configuration_payload(std::uint32_t master_did, std::uint16_t sample_period,
                                                     std::uint16_t output_skip_factor,
                                                     std::span<const xbus::ConfiguredDevice> devices,
                                                     const std::string& date, const std::string& time) {
  using namespace device_detail;
  std::vector<std::uint8_t> p;
  p.reserve(xbus::kConfigurationHeaderSize + devices.size() * xbus::kConfigurationDeviceSize);
  put32(p, master_did);
  put16(p, sample_period);
  put16(p, output_skip_factor);
  put16(p, 0);  // syncInMode
  put16(p, 0);  // syncInSkipFactor
  put32(p, 0);  // syncInOffset
  put_text(p, date, 8);
  put_text(p, time, 8);
  p.resize(p.size() + 64, 0);  // reserved
  put16(p, static_cast<std::uint16_t>(devices.size()));
  for (const auto& d : devices) {
    put32(p, d.device_id);
    put16(p, d.data_length);
    put16(p, d.output_mode);
    put32(p, d.output_settings);
    p.resize(p.size() + 8, 0);  // reserved
  }
  return p;
}

// ---- input ----------------------------------------------------------------------

void SimDevice::receive(std::span<const std::uint8_t> host_bytes) {
  receive(host_bytes, now_ == std::numeric_limits<std::int64_t>::min() ? 0 : now_);
}

void SimDevice::receive(std::span<const std::uint8_t> host_bytes, std::int64_t now_ns) {
  const std::int64_t at = std::max(now_ns, now_);
  parser_.feed(host_bytes, [&](const xbus::MessageView& m) { deliver(m, at); });
}

void SimDevice::deliver(const xbus::MessageView& m, std::int64_t now_ns) {
  ++stats_.messages_received;
  if (state_ == DeviceState::off) {
    ++stats_.messages_ignored;
    return;
  }
  const std::int64_t at = std::max(now_ns, now_);
  inbox_.push_back({at + cfg_.reply_latency_ns, xbus::Message(m)});
}

// ---- replies --------------------------------------------------------------------

void SimDevice::reply(std::uint8_t m, std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& out) {
  emit_frame(m, payload, false, out);
}

void SimDevice::reply_error(std::uint8_t code, std::vector<std::uint8_t>& out) {
  const std::uint8_t p[1] = {code};
  emit_frame(mid::error, p, false, out);
}

std::vector<std::uint8_t> SimDevice::emts_payload() const {
  std::vector<std::uint8_t> p;
  const std::size_t n = std::min(cfg_.emts_size, xbus::kMaxPayload);
  p.reserve(n);
  device_detail::put32(p, cfg_.device_id);
  device_detail::put_text(p, cfg_.product_code, 20);
  std::uint64_t s = 0x454D5453ULL ^ (std::uint64_t{cfg_.device_id} << 32);  // "EMTS"
  while (p.size() < n) p.push_back(static_cast<std::uint8_t>(device_detail::next_random(s)));
  p.resize(n);
  return p;
}

std::vector<std::uint8_t> SimDevice::mtb_header() const {
  std::vector<std::uint8_t> out;
  (void)xbus::append_frame(out, cfg_.bid, mid::configuration, configuration_payload());
  (void)xbus::append_frame(out, cfg_.bid, mid::emts_data, emts_payload());
  return out;
}

xbus::ConfiguredDevice SimDevice::configured_device() const {
  return {cfg_.device_id, full_packet_payload_size(), 0, 0};
}

std::vector<std::uint8_t> SimDevice::configuration_payload() const {
  const xbus::ConfiguredDevice d = configured_device();
  return make_configuration_payload(cfg_.device_id, sample_period_for_rate(packet_rate_hz()), 0,
                                    std::span<const xbus::ConfiguredDevice>(&d, 1), cfg_.config_date,
                                    cfg_.config_time);
}

// ---- requests -------------------------------------------------------------------

void SimDevice::process(const xbus::Message& m, std::vector<std::uint8_t>& out) {
  if (state_ == DeviceState::rebooting || state_ == DeviceState::off) {
    ++stats_.messages_ignored;
    return;
  }
  const auto& pl = m.payload;
  const bool measuring = state_ == DeviceState::measurement;

  // Measurement state accepts a few messages only.
  if (measuring && !device_detail::accepted_while_measuring(m.mid)) {
    reply_error(errc::invalid_message, out);
    return;
  }

  switch (m.mid) {
    case mid::wake_up_ack:
      if (state_ == DeviceState::waking) {
        state_ = DeviceState::config;
        wake_deadline_ = kNever;
      } else {
        ++stats_.messages_ignored;
      }
      return;

    case mid::go_to_config:
      if (!pl.empty()) break;
      stats_.go_to_config_ns.push_back(now_);
      if (measuring && ignore_gtc_left_ > 0) {
        --ignore_gtc_left_;
        ++stats_.go_to_config_ignored;
        return;
      }
      state_ = DeviceState::config;
      wake_deadline_ = kNever;
      next_tick_ = kNever;
      reply(mid::go_to_config_ack, {}, out);
      return;

    case mid::go_to_measurement:
      if (!pl.empty()) break;
      if (!measuring) {
        if (output_bps_ + (bus_baud_ ? bus_other_load_ : 0.0) > link_capacity_bytes_per_s()) {
          reply_error(errc::output_exceeds_link_capacity, out);
          return;
        }
        reply(mid::go_to_measurement_ack, {}, out);
        start_measurement(out, false);
        host_period_ = true;
        host_period_packets_ = 0;
      } else {
        reply(mid::go_to_measurement_ack, {}, out);
      }
      return;

    case mid::reset:
      if (!pl.empty()) break;
      reply(mid::reset_ack, {}, out);
      stats_.messages_ignored += inbox_.size();
      inbox_.clear();
      parser_.reset();
      line_baud_ = baud_;
      state_ = DeviceState::rebooting;
      wake_send_at_ = wake_deadline_ = kNever;
      next_tick_ = kNever;
      reboot_until_ = now_ + cfg_.reboot_ns;
      return;

    case mid::req_did: {
      if (!pl.empty()) break;
      std::vector<std::uint8_t> p;
      device_detail::put32(p, cfg_.device_id);
      reply(mid::device_id, p, out);
      return;
    }

    case mid::req_product_code:
      if (!pl.empty()) break;
      reply(mid::product_code, device_detail::product_code_payload(cfg_.product_code, cfg_.product_code_size), out);
      return;

    case mid::req_fw_rev:
      if (!pl.empty()) break;
      reply(mid::firmware_rev, device_detail::firmware_payload(cfg_.firmware), out);
      return;

    case mid::req_hardware_version:
      if (!pl.empty()) break;
      reply(mid::hardware_version, device_detail::hardware_payload(cfg_.hardware), out);
      return;

    case mid::req_configuration: {
      if (!pl.empty()) break;
      reply(mid::configuration, configuration_payload(), out);
      return;
    }

    case mid::req_emts: {
      if (!pl.empty()) break;
      reply(mid::emts_data, emts_payload(), out);
      return;
    }

    case mid::set_output_configuration: {
      if (pl.empty()) {  // ReqOutputConfiguration
        reply(mid::output_configuration_ack, device_detail::output_configuration_payload(outputs_cfg_), out);
        return;
      }
      if (pl.size() % 4 != 0) break;
      const std::vector<xbus::OutputConfigEntry> entries = device_detail::read_output_configuration(pl);
      if (auto code = check_output_configuration(entries, bus_baud_ ? bus_other_load_ : 0.0)) {
        reply_error(*code, out);
        return;
      }
      apply_output_configuration(entries);
      reply(mid::output_configuration_ack, pl, out);
      return;
    }

    case mid::set_baudrate: {
      if (pl.empty()) {
        const std::uint8_t p[1] = {baud_code_};
        reply(mid::baudrate_ack, p, out);
        return;
      }
      if (pl.size() != 1) break;
      const auto b = xbus::baud_from_code(pl[0]);
      if (!b) {
        reply_error(errc::baudrate_out_of_range, out);
        return;
      }
      baud_ = *b;
      baud_code_ = pl[0];
      reply(mid::baudrate_ack, {}, out);
      return;
    }

    case mid::set_no_rotation:
      if (pl.size() != 2) break;
      reply(mid::set_no_rotation_ack, {}, out);
      return;

    case mid::set_option_flags: {
      const auto flags = device_detail::option_flags_after(option_flags_, pl);
      if (!flags) break;
      option_flags_ = *flags;
      std::vector<std::uint8_t> p;
      device_detail::put32(p, option_flags_);
      reply(mid::option_flags_ack, p, out);
      return;
    }

    default: break;
  }
  // Unknown MID, or a known one with a payload of the wrong size.
  reply_error(errc::invalid_message, out);
}

}  // namespace stepcal::sim

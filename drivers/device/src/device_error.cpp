// The device error category: stable names and one-line descriptions.
#include "stepcal/device/device_error.hpp"

#include "stepcal/transport/transport.hpp"

namespace stepcal::device {
namespace {

class DeviceCategory final : public std::error_category {
 public:
  [[nodiscard]] const char* name() const noexcept override { return "stepcal.device"; }
  [[nodiscard]] std::string message(int ev) const override {
    switch (static_cast<DeviceErrc>(ev)) {
      case DeviceErrc::ok: return "success";
      case DeviceErrc::bad_options: return "invalid session options";
      case DeviceErrc::open_failed: return "the port could not be opened";
      case DeviceErrc::no_response: return "the device does not respond";
      case DeviceErrc::baud_not_found: return "no baud rate of the list reaches the device";
      case DeviceErrc::go_to_config_refused: return "the device does not acknowledge GoToConfig";
      case DeviceErrc::request_timeout: return "a request got no reply in time";
      case DeviceErrc::bad_reply: return "the device sent a malformed reply";
      case DeviceErrc::device_error: return "the device answered with an error";
      case DeviceErrc::output_too_large: return "the output does not fit the link's baud rate";
      case DeviceErrc::config_mismatch: return "the device did not take the output configuration as sent";
      case DeviceErrc::stalled: return "no data from the device";
      case DeviceErrc::disconnected: return "the device disconnected";
      case DeviceErrc::reconnect_timeout: return "the device did not come back";
      case DeviceErrc::stop_timeout: return "the device did not acknowledge GoToConfig at stop";
      case DeviceErrc::transport_error: return "input/output error on the port";
      case DeviceErrc::other_device: return "another device answered at the port";
    }
    return "unknown device error";
  }
};

}  // namespace

const std::error_category& device_category() noexcept {
  static const DeviceCategory category;
  return category;
}

std::error_code make_error_code(DeviceErrc e) noexcept { return {static_cast<int>(e), device_category()}; }

std::string_view device_errc_name(DeviceErrc e) noexcept {
  switch (e) {
    case DeviceErrc::ok: return "ok";
    case DeviceErrc::bad_options: return "bad_options";
    case DeviceErrc::open_failed: return "open_failed";
    case DeviceErrc::no_response: return "no_response";
    case DeviceErrc::baud_not_found: return "baud_not_found";
    case DeviceErrc::go_to_config_refused: return "go_to_config_refused";
    case DeviceErrc::request_timeout: return "request_timeout";
    case DeviceErrc::bad_reply: return "bad_reply";
    case DeviceErrc::device_error: return "device_error";
    case DeviceErrc::output_too_large: return "output_too_large";
    case DeviceErrc::config_mismatch: return "config_mismatch";
    case DeviceErrc::stalled: return "stalled";
    case DeviceErrc::disconnected: return "disconnected";
    case DeviceErrc::reconnect_timeout: return "reconnect_timeout";
    case DeviceErrc::stop_timeout: return "stop_timeout";
    case DeviceErrc::transport_error: return "transport_error";
    case DeviceErrc::other_device: return "other_device";
  }
  return "unknown";
}

std::string error_code_name(const std::error_code& ec) {
  if (!ec) return "ok";
  if (ec.category() == device_category()) return std::string(device_errc_name(static_cast<DeviceErrc>(ec.value())));
  if (ec.category() == transport::transport_category()) {
    return std::string(transport::transport_errc_name(static_cast<transport::TransportErrc>(ec.value())));
  }
  return ec.message();
}

}  // namespace stepcal::device

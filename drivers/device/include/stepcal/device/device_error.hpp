#pragma once
// Error codes of a device session, libusb-style: a std::error_code of device_category()
// with a stable name ("no_response", "output_too_large", ...) and a one-line
// description, plus SessionError, which carries the concrete message (what failed, on
// which port, and what to do) and the device's own error when it sent one.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include "stepcal/xbus/messages.hpp"

namespace stepcal::device {

enum class DeviceErrc {
  ok = 0,
  bad_options,           // SessionOptions out of range (rate 0, no baud candidates, ...)
  open_failed,           // the port could not be opened (the transport's message says why)
  no_response,           // not one valid frame came back within the deadline (silent device)
  baud_not_found,        // autodetection: no valid frame at any candidate baud
  go_to_config_refused,  // frames arrive, but GoToConfig was never acknowledged, Reset did not help
  request_timeout,       // a configuration request got no reply in time (after its retries)
  bad_reply,             // a reply whose payload could not be parsed
  device_error,          // the device answered with Error (0x42)
  output_too_large,      // Error 0x29: the output does not fit the link at this baud
  config_mismatch,       // the SetOutputConfiguration ack differs from the request
  stalled,               // no measurement data for stall_timeout (the session keeps waiting)
  disconnected,          // the device went away (unplugged, port closed)
  reconnect_timeout,     // a disconnected device did not come back in time
  stop_timeout,          // GoToConfig at stop was not acknowledged in time
  transport_error,       // a read, write or baud change failed for another reason
  other_device,          // after a reconnect, another device answered at the port
};

const std::error_category& device_category() noexcept;
std::error_code make_error_code(DeviceErrc e) noexcept;
// "no_response", "output_too_large", ...
std::string_view device_errc_name(DeviceErrc e) noexcept;
// The name of any code: device codes by device_errc_name, transport codes by theirs,
// others by their message.
std::string error_code_name(const std::error_code& ec);

struct SessionError {
  std::error_code code;  // a DeviceErrc (or, for open_failed, still a DeviceErrc)
  std::string message;   // one line: what failed, where, and what to do
  // Set when the device answered with Error (0x42).
  std::optional<xbus::DeviceError> device;
  // output_too_large: the lowest standard baud at which the output would fit.
  std::optional<std::uint32_t> fitting_baud;
  // open_failed: the transport's own code (not_found, permission_denied, busy, ...).
  std::error_code transport_code;

  [[nodiscard]] bool is(DeviceErrc e) const noexcept { return code == make_error_code(e); }
};

}  // namespace stepcal::device

template <>
struct std::is_error_code_enum<stepcal::device::DeviceErrc> : std::true_type {};

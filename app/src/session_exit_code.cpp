#include "session_exit_code.hpp"

#include "exit_codes.hpp"
#include "stepcal/transport/transport.hpp"

namespace stepcal::app {

int exit_code_for(const device::SessionError& e) {
  if (e.is(device::DeviceErrc::bad_options)) return kExitUsage;
  if (e.is(device::DeviceErrc::open_failed)) {
    using transport::TransportErrc;
    const auto& t = e.transport_code;
    if (t == TransportErrc::not_found || t == TransportErrc::permission_denied || t == TransportErrc::busy) {
      return kExitBadInput;
    }
  }
  return kExitFailure;
}

}  // namespace stepcal::app

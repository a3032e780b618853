#pragma once
// The exit code (exit_codes.hpp) for a device session that failed, shared by the commands
// that talk to devices (stream, record, navigate, calibrate): a port that is missing, not
// permitted or busy is bad input (3), bad options are bad usage (2), anything else is a
// failure (1).
#include "stepcal/device/device_error.hpp"

namespace stepcal::app {

int exit_code_for(const device::SessionError& error);

}  // namespace stepcal::app

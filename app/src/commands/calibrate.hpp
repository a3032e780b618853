#pragma once
// `stepcal calibrate`: the full calibration of the user's step-length model s = a·Δθ + b
// (the paper's Eq. 4–5) from a walk with speed changes; prints the slope and offset with
// their quality and a plain verdict, and stores the profile only when the fit is
// trustworthy (exit 1 otherwise, nothing stored). The walk is a stored one (--walk), or
// recorded now (--foot, --pocket: `stepcal record` with guidance on the status line —
// "now walk faster" — until the speed variety is enough), then calibrated the same way.
//   stepcal calibrate --walk 12
//   stepcal calibrate --walk 12 --user anna --json
//   stepcal calibrate --user anna --foot /dev/ttyUSB0 --pocket /dev/ttyUSB1
#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace stepcal::app {

struct CalibrateOptions {
  std::string db;
  std::optional<std::int64_t> walk_id;  // a stored walk
  std::string user;                     // with --walk: optional, checked against the walk's user
  // Live: record the calibration walk now (serial ports), for up to duration_s of device
  // time (0: until Ctrl-C).
  std::string foot, pocket;
  double duration_s = 0.0;
  unsigned rate_hz = 100;
  std::string notes = "calibration walk";
  bool json = false;
};

CLI::App* add_calibrate_command(CLI::App& parent, CalibrateOptions& options);
int run_calibrate(const CalibrateOptions& options);

}  // namespace stepcal::app

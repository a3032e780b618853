#pragma once
// `stepcal calibrate --walk ID`: the full calibration of the user's step-length model
// s = a·Δθ + b (the paper's Eq. 4–5) from a stored walk with speed changes; prints the
// slope and offset with their quality and a plain verdict, and stores the profile only
// when the fit is trustworthy (exit 1 otherwise, nothing stored).
//   stepcal calibrate --walk 12
//   stepcal calibrate --walk 12 --user anna --json
#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace stepcal::app {

struct CalibrateOptions {
  std::string db;
  std::optional<std::int64_t> walk_id;  // a stored walk (the way to calibrate that exists so far)
  std::string user;                     // optional with --walk: checked against the walk's user
  bool json = false;
};

CLI::App* add_calibrate_command(CLI::App& parent, CalibrateOptions& options);
int run_calibrate(const CalibrateOptions& options);

}  // namespace stepcal::app

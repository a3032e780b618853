#pragma once
// `stepcal navigate`: live position from the pocket INS with the user's stored
// calibration; with a foot IMU too, the offset is calibrated on the way (hybrid) and
// re-calibrated on drift. Nothing is stored.
#include <string>

#include <CLI/CLI.hpp>

namespace stepcal::app {

struct NavigateOptions {
  std::string user;
  std::string pocket, foot;  // serial ports; foot optional
  double duration_s = 0.0;
  unsigned rate_hz = 100;
  double reconnect_s = 30.0;
  std::string db;
  bool json = false;
};

CLI::App* add_navigate_command(CLI::App& parent, NavigateOptions& options);
int run_navigate(const NavigateOptions& options);

}  // namespace stepcal::app

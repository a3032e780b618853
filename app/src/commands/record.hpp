#pragma once
// `stepcal record`: both IMUs at once into a stored walk, with the foot INS, the pocket
// INS and the offset calibration running live for the status line.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "live/live_navigator.hpp"

namespace stepcal::app {

struct RecordOptions {
  std::string user;
  std::string foot, pocket;  // serial ports
  double duration_s = 0.0;   // device time; 0: until Ctrl-C or the devices end
  std::string notes;
  std::string gt;            // ground-truth points CSV: its path is kept in the notes
  unsigned rate_hz = 100;
  double reconnect_s = 30.0;  // how long a disconnected device is waited for
  std::string db;
  bool json = false;
};

// What a caller of record_walk() (the live `calibrate` later) can add.
struct RecordHooks {
  // Extra text at the end of the status line (e.g. guidance: "now walk faster").
  std::function<std::string(const LiveNavStatus&)> status_text;
  // Print the recording's summary on stderr instead of stdout (the caller's output goes there).
  bool summary_to_stderr = false;
};

struct RecordOutcome {
  int exit_code = 0;
  std::optional<std::int64_t> walk_id;  // the stored walk (also when interrupted)
};

CLI::App* add_record_command(CLI::App& parent, RecordOptions& options);
// Records and prints the summary; the walk id for whoever goes on with the walk.
RecordOutcome record_walk(const RecordOptions& options, const RecordHooks& hooks = {});
int run_record(const RecordOptions& options);

}  // namespace stepcal::app

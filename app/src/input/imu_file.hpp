#pragma once
// One IMU recording, .mtb or CSV, read the way `stepcal foot` reads it (the same
// readers and the same CSV options), for commands that read two of them.

#include <cstdint>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>
#include <tl/expected.hpp>

#include "input/imu_csv_reader.hpp"
#include "stepcal/nav/imu_sample.hpp"

namespace stepcal::app {

// Whether `path` holds Xbus bytes: by its extension (.mtb/.bin yes, .csv/.txt no), else
// by its first byte (the preamble 0xFA).
bool looks_like_xbus(const std::string& path);

struct ImuFileOptions {
  std::string format = "auto";  // auto | xbus | csv (auto: .mtb/.bin or a first byte 0xFA is Xbus)
  ImuCsvOptions csv;            // columns, units, rate (CSV)
  double rate_hz = 0.0;         // .mtb without SampleTimeFine
};

struct ImuFileStats {
  bool xbus = false;
  std::uint64_t samples = 0;
  std::uint64_t lines = 0;  // CSV: lines read (for messages)
  std::string note;         // one line for the summary, e.g. "24000 MTData2 packets, 0 checksum errors"
};

// Calls on_sample per sample; it returns false to stop. Errors name the file.
tl::expected<ImuFileStats, std::string> read_imu_file(const std::string& path, const ImuFileOptions& options,
                                                      const std::function<bool(const nav::ImuSample&)>& on_sample);

// Declares --columns, --acc-unit and --gyr-unit on `cmd` (the CSV options every command
// that reads recordings shares; --rate stays with each command, whose range differs).
void add_csv_column_options(CLI::App* cmd, std::string& columns, std::string& acc_unit, std::string& gyr_unit);

// The CSV options of the command line ("t,gx,gy,gz,ax,ay,az", "g"/"mps2", "dps"/"radps").
tl::expected<ImuCsvOptions, std::string> csv_options(const std::string& columns, const std::string& acc_unit,
                                                     const std::string& gyr_unit, double rate_hz);

}  // namespace stepcal::app

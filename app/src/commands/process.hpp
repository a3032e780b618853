#pragma once
// `stepcal process`: both INS and the calibration modes on stored walks, results stored.
//   stepcal process --walk 12 --mode all                          # every mode, the report
//   stepcal process --walk 12 --mode hybrid --out walk12.geojson --origin 52.2297,21.0122,110
//   stepcal process --all --user anna --jobs 4                    # re-process every stored walk
// Hybrid takes the slope (and its start offset) from the user's current profile, full
// applies that profile; without a profile full calibrates on the walk itself and hybrid
// cannot run. See docs/storage.md for the result rows.
#include <cstdint>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

namespace stepcal::app {

struct ProcessOptions {
  std::string db;
  std::optional<std::int64_t> walk_id;
  bool all_walks = false;   // --all
  std::string user;         // --all: only this user's walks
  unsigned jobs = 0;        // --all: worker threads; 0 = the hardware's concurrency
  std::string mode = "all";
  std::optional<double> known_distance_m;
  bool json = false;
  std::string out;          // trajectory file: .csv, .geojson or .gpx
  std::string origin;       // LAT,LON[,H] of the local frame's origin (GeoJSON, GPX)
};

CLI::App* add_process_command(CLI::App& parent, ProcessOptions& options);
// With stderr a terminal, a progress bar there: samples read of one walk, walks done of --all.
int run_process(const ProcessOptions& options);

}  // namespace stepcal::app

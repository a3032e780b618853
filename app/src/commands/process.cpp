#include "commands/process.hpp"

#include <fmt/core.h>

#include "analysis/stored_walk_analysis.hpp"
#include "commands/progress_hooks.hpp"
#include "commands/process_all.hpp"
#include "exit_codes.hpp"
#include "format/stored_walk_report.hpp"
#include "output/atomic_file.hpp"
#include "output/track_files.hpp"
#include "storage_cli/storage_cli.hpp"
#include "ui/terminal.hpp"

namespace stepcal::app {

namespace cal = nav::calibration;

namespace {
constexpr std::string_view kCmdProcess = "process";
}

CLI::App* add_process_command(CLI::App& parent, ProcessOptions& o) {
  auto* cmd = parent.add_subcommand(
      "process", "Run the foot and pocket INS and the calibration modes on stored walks; store the results");
  auto* walk = cmd->add_option("--walk", o.walk_id, "The walk to process (see `stepcal walks list`)");
  auto* all = cmd->add_flag("--all", o.all_walks,
                            "Re-process every stored walk (complete or interrupted; walks being recorded are skipped)");
  walk->excludes(all);
  cmd->add_option("--mode", o.mode,
                  "universal, manual, offset, full, hybrid, or all. hybrid: the slope and start offset of the user's "
                  "profile (stepcal calibrate); full: that profile, or without one a fit on this walk")
      ->capture_default_str()
      ->check(CLI::IsMember({"universal", "manual", "offset", "full", "hybrid", "all"}));
  cmd->add_option("--known-distance", o.known_distance_m, "Manual mode: the horizontal distance walked [m]")
      ->check(CLI::Range(1.0, 1e6));
  cmd->add_flag("--json", o.json,
                "One JSON object as `stepcal pocket --json`, with walk, profile and per mode parameters and result_id "
                "(--all: one JSON line per walk, then a summary line)");
  cmd->add_option("--out", o.out,
                  "Write the trajectory of the mode (--mode all: hybrid if it ran, else full, else the last mode that "
                  "ran): .csv (t_s since the first sample, x_m,y_m,z_m in the local ENU frame, heading_deg ENU "
                  "counter-clockwise from east, distance_m cumulative), .geojson or .gpx (WGS-84; need --origin)");
  cmd->add_option("--origin", o.origin,
                  "WGS-84 position of the local frame's origin (where the walk started): LAT,LON[,H] [deg, deg, m "
                  "above the ellipsoid]");
  cmd->add_option("--user", o.user, "--all: only this user's walks");
  cmd->add_option("--jobs", o.jobs, "--all: worker threads (default: the number of cores)")->check(CLI::Range(1U, 256U));
  add_db_option(cmd, o.db);
  cmd->footer(
      "Examples:\n"
      "  stepcal process --walk 12 --mode all\n"
      "  stepcal process --walk 12 --mode hybrid --json\n"
      "  stepcal process --walk 12 --mode manual --known-distance 120\n"
      "  stepcal process --walk 12 --out walk12.gpx --origin 52.2297,21.0122,110\n"
      "  stepcal process --all --user anna --jobs 4\n"
      "Results: one row per mode that ran (mode, parameters, distance, the report as metrics), shown by stepcal "
      "walks show ID.\n"
      "Exit codes: 0 ok, 1 a walk could not be processed, 2 bad command line, 3 missing or damaged database.");
  return cmd;
}

namespace {

const ModeReport* track_mode(const PocketRun& run) {
  const ModeReport* chosen = nullptr;
  for (cal::Mode want : {cal::Mode::hybrid, cal::Mode::full}) {
    for (const auto& m : run.modes) {
      if (m.mode == want && m.run) return &m;
    }
  }
  for (const auto& m : run.modes) {
    if (m.run) chosen = &m;
  }
  return chosen;
}

tl::expected<void, std::string> write_track(const std::string& path, const std::optional<Geodetic>& origin,
                                            const StoredAnalysis& a) {
  const ModeReport* m = track_mode(a.run);
  if (m == nullptr) return tl::unexpected(std::string("no mode ran, so there is no trajectory to write"));
  TrackFileInfo info;
  info.name = fmt::format("walk {} ({}), {}", a.walk.id, a.walk.user_name, cal::mode_name(m->mode));
  info.first_ns = a.run.pocket_summary.first_ns;
  info.started_unix_ns = a.walk.started_unix_ns;
  info.origin = origin;
  const std::string text = track_text(m->run->track, *track_format_of(path), info);
  if (auto w = write_file_atomically(path, text); !w) return w;
  fmt::print(stderr, "stepcal {}: wrote the {} trajectory ({} points) to {}\n", kCmdProcess, cal::mode_name(m->mode),
             m->run->track.points().size(), path);
  return {};
}

}  // namespace

int run_process(const ProcessOptions& o) {
  if (!o.walk_id && !o.all_walks) return fail(kCmdProcess, kExitUsage, "give --walk ID (see stepcal walks list) or --all");
  if (o.all_walks && (!o.out.empty() || o.known_distance_m)) {
    return fail(kCmdProcess, kExitUsage, "--out and --known-distance are for one walk: use them with --walk ID, not --all");
  }
  if (!o.all_walks && (!o.user.empty() || o.jobs != 0)) {
    return fail(kCmdProcess, kExitUsage, "--user and --jobs are for --all; with --walk ID the walk says whose it is");
  }
  if (o.mode == "manual" && !o.known_distance_m) {
    return fail(kCmdProcess, kExitUsage, "manual mode needs the distance walked: --known-distance D [m]");
  }
  std::optional<Geodetic> origin;
  if (!o.origin.empty()) {
    auto g = parse_origin(o.origin);
    if (!g) return fail(kCmdProcess, kExitUsage, g.error());
    origin = *g;
  }
  if (!o.out.empty()) {
    auto f = track_format_of(o.out);
    if (!f) return fail(kCmdProcess, kExitUsage, f.error());
    if (track_format_needs_origin(*f) && !origin) {
      return fail(kCmdProcess, kExitUsage, fmt::format("--out {} places the track on the globe: give the start's position "
                                                "with --origin LAT,LON[,H]",
                                                o.out));
    }
  }

  int code = kExitOk;
  // Opening read-write also marks walks whose recorder died as interrupted (processable).
  storage::OpenOptions open;
  open.create = false;
  auto db = open_database(kCmdProcess, o.db, open, code);
  if (!db) return code;
  if (o.all_walks) {
    ui::ProgressBar bar("walks", 0);
    BatchProgress progress;
    if (bar.enabled()) {
      progress.walks = [&bar](std::size_t done, std::size_t total) {
        bar.set_total(total);
        bar.set(done);
      };
      progress.before_output = [&bar] { bar.finish(); };
    }
    return run_process_all(*db, o, modes_from_option(o.mode), progress);
  }

  StoredAnalysisRequest rq;
  rq.modes = modes_from_option(o.mode);
  rq.tolerate_skips = o.mode == "all";
  rq.known_distance_m = o.known_distance_m;
  ui::ProgressBar bar(fmt::format("walk {}: samples", *o.walk_id), 0);
  rq.on_progress = samples_progress(bar);
  auto a = analyse_stored_walk(*db, *o.walk_id, rq);
  bar.finish();
  if (!a) return fail(kCmdProcess, a.error().exit_code, a.error().message);
  // The file first: a failure to write it stores no results either, so running again is clean.
  if (!o.out.empty()) {
    if (auto w = write_track(o.out, origin, *a); !w) return fail(kCmdProcess, kExitFailure, w.error());
  }
  auto ids = store_mode_results(*db, *a, rq, "process");
  if (!ids) return fail(kCmdProcess, ids.error().exit_code, ids.error().message);
  if (o.json) {
    fmt::print("{}\n", stored_report_json(*a, rq, *ids, o.mode != "all").dump(2));
  } else {
    fmt::print("{}", stored_report_text(*a, *ids));
  }
  return kExitOk;
}

}  // namespace stepcal::app

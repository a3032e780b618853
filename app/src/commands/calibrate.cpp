#include "commands/calibrate.hpp"

#include <cmath>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "analysis/calibrate_walk.hpp"
#include "commands/record.hpp"
#include "live/calibration_guidance.hpp"
#include "commands/progress_hooks.hpp"
#include "exit_codes.hpp"
#include "format/number_text.hpp"
#include "format/stored_walk_report.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walks.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

namespace {

constexpr std::string_view kCmdCalibrate = "calibrate";

nlohmann::json num_or_null(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
nlohmann::json num_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json outcome_json(const CalibrationOutcome& c) {
  const auto& r = c.analysis.run.modes.front().run->result;
  const auto& q = r.quality;
  nlohmann::json j = {{"walk", walk_summary_json(c.analysis.walk)},
                      {"trustworthy", c.trustworthy},
                      {"slope_m_per_deg", num_or_null(c.slope_m_per_deg)},
                      {"offset_m", num_or_null(c.offset_m)},
                      {"n_strides", q.n},
                      {"dtheta_min_deg", num_or_null(q.amplitude_min_deg)},
                      {"dtheta_max_deg", num_or_null(q.amplitude_max_deg)},
                      {"dtheta_p10_deg", num_or_null(q.amplitude_p10_deg)},
                      {"dtheta_p90_deg", num_or_null(q.amplitude_p90_deg)},
                      {"r2", num_or_null(q.r2)},
                      {"slope_se", num_or_null(q.slope_se)},
                      {"offset_se", num_or_null(q.offset_se)},
                      {"residual_rms_m", num_or_null(q.residual_rms_m)},
                      {"foot_distance_m", num_or_null(c.analysis.run.foot_distance_m)},
                      {"verdict", c.verdict},
                      {"reasons", r.trust ? r.trust->reasons : std::vector<std::string>{}},
                      {"advice", r.trust ? r.trust->advice : std::string()},
                      {"profile", profile_json(c.stored)}};
  return j;
}

std::string outcome_text(const CalibrationOutcome& c) {
  const auto& w = c.analysis.walk;
  const auto& q = c.analysis.run.modes.front().run->result.quality;
  std::string out = fmt::format("walk {} of {} ({}, {})\n", w.id, w.user_name, storage::walk_status_name(w.status),
                                format_duration(w.duration_ns));
  out += "full calibration of the step (one gait cycle) length model s = a*dtheta + b\n";
  if (c.slope_m_per_deg) {
    out += fmt::format("  a = {:.5f} m/deg   SE {}\n", *c.slope_m_per_deg, fnum(q.slope_se, "{:.5f}"));
    out += fmt::format("  b = {:+.4f} m      SE {} m\n", *c.offset_m, fnum(q.offset_se, "{:.4f}"));
  } else {
    out += "  no fit\n";
  }
  out += fmt::format("  {} strides, delta-theta {} .. {} deg (10th-90th percentile {} .. {}), R2 {}, residual rms {} m\n",
                     q.n, fnum(q.amplitude_min_deg, "{:.1f}"), fnum(q.amplitude_max_deg, "{:.1f}"),
                     fnum(q.amplitude_p10_deg, "{:.1f}"), fnum(q.amplitude_p90_deg, "{:.1f}"), fnum(q.r2, "{:.3f}"),
                     fnum(q.residual_rms_m, "{:.4f}"));
  out += c.verdict + "\n";
  return out;
}

}  // namespace

CLI::App* add_calibrate_command(CLI::App& parent, CalibrateOptions& o) {
  auto* cmd = parent.add_subcommand(
      "calibrate", "Full calibration of the user's step-length model (s = a*dtheta + b) from a walk with speed changes; "
                   "stores the profile when it is trustworthy");
  cmd->add_option("--walk", o.walk_id,
                  "A stored walk with both sensors and speed changes (e.g. the calibration route: slower and faster "
                  "blocks)");
  cmd->add_option("--user", o.user,
                  "Whose calibration it is: required with --foot/--pocket; with --walk it must be the walk's user (a "
                  "check)");
  auto* foot = cmd->add_option("--foot", o.foot, "Live: the foot IMU's serial port; records the calibration walk now");
  auto* pocket = cmd->add_option("--pocket", o.pocket, "Live: the pocket (thigh) IMU's serial port");
  foot->needs(pocket);
  pocket->needs(foot);
  cmd->add_option("--duration", o.duration_s,
                  "Live: stop after this many seconds of data (default: when you press Ctrl-C; the status line says when "
                  "the walk is enough)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rate", o.rate_hz, "Live: output rate of both IMUs [Hz]")->capture_default_str()->check(
      CLI::Range(1U, 2000U));
  cmd->add_option("--notes", o.notes, "Live: notes stored with the walk")->capture_default_str();
  cmd->add_flag("--json", o.json,
                "One JSON object: trustworthy, slope_m_per_deg, offset_m, n_strides, dtheta_min/max_deg, r2, "
                "slope_se, offset_se, residual_rms_m, verdict, reasons, advice, profile (null when not stored)");
  add_db_option(cmd, o.db);
  cmd->footer(
      "Examples:\n"
      "  stepcal calibrate --walk 12\n"
      "  stepcal calibrate --walk 12 --user anna --json\n"
      "  stepcal calibrate --user anna --foot /dev/ttyUSB0 --pocket /dev/ttyUSB1   # walk, following the status line\n"
      "A trustworthy fit is stored as the user's profile (method full); stepcal process then uses its slope in "
      "hybrid mode. Exit codes: 0 stored, 1 not trustworthy (nothing stored) or the walk cannot be used, 2 bad "
      "command line, 3 missing or damaged database.");
  return cmd;
}

namespace {

// Records the calibration walk with guidance; its walk id, or the exit code to end with.
tl::expected<std::int64_t, int> record_calibration_walk(const CalibrateOptions& o) {
  RecordOptions ro;
  ro.user = o.user;
  ro.foot = o.foot;
  ro.pocket = o.pocket;
  ro.duration_s = o.duration_s;
  ro.rate_hz = o.rate_hz;
  ro.notes = o.notes;
  ro.db = o.db;
  RecordHooks hooks;
  hooks.summary_to_stderr = true;
  hooks.status_text = [](const LiveNavStatus& st) {
    const CalibrationGuidance g = calibration_guidance(st);
    return fmt::format("{} ({})", g.advice, g.progress);
  };
  fmt::print(stderr,
             "stepcal {}: walk with changing speed (slow, normal, fast blocks of a minute or two each); the status "
             "line says what to do next and when the walk is enough\n",
             kCmdCalibrate);
  const RecordOutcome r = record_walk(ro, hooks);
  // Ctrl-C is how a live calibration walk ends: the walk is saved, go on and calibrate it.
  const bool stopped_by_user = r.exit_code == kExitInterrupted;
  if (!r.walk_id || (r.exit_code != kExitOk && !stopped_by_user)) {
    return tl::unexpected(r.exit_code == kExitOk ? kExitFailure : r.exit_code);
  }
  return *r.walk_id;
}

}  // namespace

int run_calibrate(const CalibrateOptions& o) {
  const bool live = !o.foot.empty();
  if (live && o.walk_id) {
    return fail(kCmdCalibrate, kExitUsage, "give either --walk ID (a stored walk) or --foot/--pocket (record one now), not both");
  }
  if (live && o.user.empty()) return fail(kCmdCalibrate, kExitUsage, "a live calibration needs the user: --user NAME");
  if (!live && !o.walk_id) {
    return fail(kCmdCalibrate, kExitUsage,
                "give the calibration walk: --walk ID (see stepcal walks list), or record one now with --user NAME "
                "--foot PORT --pocket PORT");
  }
  std::optional<std::int64_t> walk_id = o.walk_id;
  if (live) {
    auto id = record_calibration_walk(o);
    if (!id) return id.error();
    walk_id = *id;
  }
  int code = kExitOk;
  storage::OpenOptions open;
  open.create = false;
  auto db = open_database(kCmdCalibrate, o.db, open, code);
  if (!db) return code;
  if (!o.user.empty() && !live) {
    auto u = storage::find_user(*db, o.user);
    if (!u) return fail(kCmdCalibrate, u.error());
    auto w = storage::find_walk(*db, *walk_id);
    if (w && w->user_id != u->id) {
      return fail(kCmdCalibrate, kExitUsage,
                  fmt::format("walk {} is {}'s, not {}'s: give the walk of {} or leave out --user", w->id, w->user_name,
                              u->name, u->name));
    }
  }
  ui::ProgressBar bar(fmt::format("walk {}: samples", *walk_id), 0);
  auto c = calibrate_stored_walk(*db, *walk_id, samples_progress(bar));
  bar.finish();
  if (!c) return fail(kCmdCalibrate, c.error().exit_code, c.error().message);
  if (o.json) {
    fmt::print("{}\n", outcome_json(*c).dump(2));
  } else {
    fmt::print("{}", outcome_text(*c));
  }
  return c->trustworthy ? kExitOk : kExitFailure;
}

}  // namespace stepcal::app

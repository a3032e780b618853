#include "commands/calibrate.hpp"

#include <cmath>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "analysis/calibrate_walk.hpp"
#include "commands/progress_hooks.hpp"
#include "exit_codes.hpp"
#include "format/stored_walk_report.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walks.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

namespace {

constexpr std::string_view kCmd = "calibrate";

nlohmann::json num_or_null(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
nlohmann::json num_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string fnum(double v, const char* f) { return std::isfinite(v) ? fmt::format(fmt::runtime(f), v) : "-"; }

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
  cmd->add_option("--user", o.user, "Whose calibration it is; with --walk it must be the walk's user (a check)");
  cmd->add_flag("--json", o.json,
                "One JSON object: trustworthy, slope_m_per_deg, offset_m, n_strides, dtheta_min/max_deg, r2, "
                "slope_se, offset_se, residual_rms_m, verdict, reasons, advice, profile (null when not stored)");
  add_db_option(cmd, o.db);
  cmd->footer(
      "Examples:\n"
      "  stepcal calibrate --walk 12\n"
      "  stepcal calibrate --walk 12 --user anna --json\n"
      "A trustworthy fit is stored as the user's profile (method full); stepcal process then uses its slope in "
      "hybrid mode. Exit codes: 0 stored, 1 not trustworthy (nothing stored) or the walk cannot be used, 2 bad "
      "command line, 3 missing or damaged database.");
  return cmd;
}

int run_calibrate(const CalibrateOptions& o) {
  if (!o.walk_id) return fail(kCmd, kExitUsage, "give the calibration walk: --walk ID (see stepcal walks list)");
  int code = kExitOk;
  storage::OpenOptions open;
  open.create = false;
  auto db = open_database(kCmd, o.db, open, code);
  if (!db) return code;
  if (!o.user.empty()) {
    auto u = storage::find_user(*db, o.user);
    if (!u) return fail(kCmd, u.error());
    auto w = storage::find_walk(*db, *o.walk_id);
    if (w && w->user_id != u->id) {
      return fail(kCmd, kExitUsage,
                  fmt::format("walk {} is {}'s, not {}'s: give the walk of {} or leave out --user", w->id, w->user_name,
                              u->name, u->name));
    }
  }
  ui::ProgressBar bar(fmt::format("walk {}: samples", *o.walk_id), 0);
  auto c = calibrate_stored_walk(*db, *o.walk_id, samples_progress(bar));
  bar.finish();
  if (!c) return fail(kCmd, c.error().exit_code, c.error().message);
  if (o.json) {
    fmt::print("{}\n", outcome_json(*c).dump(2));
  } else {
    fmt::print("{}", outcome_text(*c));
  }
  return c->trustworthy ? kExitOk : kExitFailure;
}

}  // namespace stepcal::app

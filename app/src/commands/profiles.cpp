#include "commands/profiles.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "exit_codes.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/users.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

CLI::App* add_profiles_command(CLI::App& parent, ProfilesOptions& o) {
  auto* cmd = parent.add_subcommand("profiles", "A user's calibration history with its quality (newest first; * = current)");
  cmd->add_option("USER", o.user, "The user's name")->required();
  cmd->add_flag("--json", o.json, "A JSON object instead of a table");
  add_db_option(cmd, o.db);
  cmd->footer(
      "Examples:\n"
      "  stepcal profiles alice          # every calibration of alice, newest first\n"
      "  stepcal profiles alice --json");
  return cmd;
}

namespace {

constexpr std::string_view kCmdProfiles = "profiles";

std::string opt(const std::optional<double>& v, const char* format) {
  return v ? fmt::format(fmt::runtime(format), *v) : std::string("-");
}

nlohmann::json profile_json(const storage::Profile& p, bool current) {
  return {{"id", p.id},
          {"current", current},
          {"method", storage::method_name(p.method)},
          {"slope_m_per_deg", p.slope_m_per_deg},
          {"offset_m", p.offset_m},
          {"n_strides", p.n_strides},
          {"dtheta_min_deg", json_or_null(p.dtheta_min_deg)},
          {"dtheta_max_deg", json_or_null(p.dtheta_max_deg)},
          {"r_squared", json_or_null(p.r_squared)},
          {"slope_se_m_per_deg", json_or_null(p.slope_se_m_per_deg)},
          {"offset_se_m", json_or_null(p.offset_se_m)},
          {"residual_rms_m", json_or_null(p.residual_rms_m)},
          {"trustworthy", p.trustworthy},
          {"source_walk_id", json_or_null(p.source_walk_id)},
          {"pocket_device_id", p.pocket_device_id ? nlohmann::json(format_device_id(*p.pocket_device_id)) : nullptr},
          {"created_unix_ns", p.created_unix_ns},
          {"created_utc", format_utc(p.created_unix_ns)}};
}

}  // namespace

int run_profiles(const ProfilesOptions& o) {
  int code = kExitOk;
  auto db = open_database(kCmdProfiles, o.db, {.create = false}, code);
  if (!db) return code;
  auto user = storage::find_user(*db, o.user);
  if (!user) return fail(kCmdProfiles, user.error());
  auto history = storage::profile_history(*db, user->id);
  if (!history) return fail(kCmdProfiles, history.error());
  auto current = storage::current_profile(*db, user->id);
  if (!current) return fail(kCmdProfiles, current.error());
  const std::int64_t current_id = *current ? (*current)->id : 0;

  if (o.json) {
    nlohmann::json j{{"user", user->name}, {"current_profile_id", *current ? nlohmann::json(current_id) : nullptr}};
    j["profiles"] = nlohmann::json::array();
    for (const auto& p : *history) j["profiles"].push_back(profile_json(p, p.id == current_id));
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  if (*current) {
    fmt::print("{}: slope {:.4f} m/deg, offset {:.3f} m (profile {}, full calibration of {})\n", user->name,
               (*current)->slope_m_per_deg, (*current)->offset_m, current_id, format_utc((*current)->created_unix_ns));
  } else {
    fmt::print("{}: no trustworthy full calibration yet\n", user->name);
  }
  if (history->empty()) {
    fmt::print("no calibration profiles\n");
    return kExitOk;
  }
  fmt::print("  {:>4}  {:<20}  {:<6} {:>9} {:>8} {:>7} {:>11} {:>6} {:>9} {:>8} {:>7} {:>5} {:>5}  {}\n", "id", "created",
             "method", "slope", "offset_m", "strides", "dtheta_deg", "R2", "se_slope", "se_off_m", "rms_m", "trust",
             "walk", "pocket");
  for (const auto& p : *history) {
    const std::string range = p.dtheta_min_deg && p.dtheta_max_deg
                                  ? fmt::format("{:.1f}-{:.1f}", *p.dtheta_min_deg, *p.dtheta_max_deg)
                                  : std::string("-");
    fmt::print("{} {:>4}  {:<20}  {:<6} {:>9.4f} {:>8.3f} {:>7} {:>11} {:>6} {:>9} {:>8} {:>7} {:>5} {:>5}  {}\n",
               p.id == current_id ? '*' : ' ', p.id, format_utc(p.created_unix_ns), storage::method_name(p.method),
               p.slope_m_per_deg, p.offset_m, p.n_strides, range, opt(p.r_squared, "{:.3f}"),
               opt(p.slope_se_m_per_deg, "{:.5f}"), opt(p.offset_se_m, "{:.3f}"), opt(p.residual_rms_m, "{:.3f}"),
               p.trustworthy ? "yes" : "no", p.source_walk_id ? std::to_string(*p.source_walk_id) : "-",
               p.pocket_device_id ? format_device_id(*p.pocket_device_id) : "-");
  }
  return kExitOk;
}

}  // namespace stepcal::app

#include "commands/users.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "exit_codes.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walks.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

CLI::App* add_users_command(CLI::App& parent, UsersOptions& o) {
  using A = UsersOptions::Action;
  auto* users = parent.add_subcommand("users", "The users whose calibration profiles and walks are stored");
  users->require_subcommand(1);

  auto* add = users->add_subcommand("add", "Add a user (creates the database on first use)");
  add->add_option("NAME", o.name, "Unique name, 1-64 characters")->required();
  add->add_option("--height", o.height_m, "Body height [m], e.g. 1.75");
  add->add_option("--notes", o.notes, "Free text");
  add->callback([&o] { o.action = A::add; });

  auto* list = users->add_subcommand("list", "List the users with their walk count and current slope");
  list->add_flag("--json", o.json, "A JSON array instead of a table");
  list->callback([&o] { o.action = A::list; });

  auto* show = users->add_subcommand("show", "Show one user, their current calibration and latest walks");
  show->add_option("NAME", o.name, "The user")->required();
  show->add_flag("--json", o.json, "A JSON object instead of text");
  show->callback([&o] { o.action = A::show; });

  auto* remove = users->add_subcommand("remove", "Remove a user; with walks or profiles only with --force");
  remove->add_option("NAME", o.name, "The user")->required();
  remove->add_flag("--force", o.force, "Also remove the user's walks (raw data) and calibration profiles");
  remove->callback([&o] { o.action = A::remove; });

  for (auto* c : {add, list, show, remove}) add_db_option(c, o.db);
  users->footer(
      "Examples:\n"
      "  stepcal users add alice --height 1.72\n"
      "  stepcal users list\n"
      "  stepcal users show alice --json\n"
      "  stepcal users remove alice --force   # also her walks and profiles");
  return users;
}

namespace {

constexpr std::string_view kCmdUsers = "users";

nlohmann::json user_json(const storage::User& u, const storage::UserUsage& usage,
                         const std::optional<storage::Profile>& current) {
  nlohmann::json j{{"id", u.id},
                   {"name", u.name},
                   {"height_m", json_or_null(u.height_m)},
                   {"notes", u.notes},
                   {"created_unix_ns", u.created_unix_ns},
                   {"created_utc", format_utc(u.created_unix_ns)},
                   {"walks", usage.walks},
                   {"profiles", usage.profiles},
                   {"slope_m_per_deg", nullptr},
                   {"offset_m", nullptr},
                   {"current_profile_id", nullptr}};
  if (current) {
    j["slope_m_per_deg"] = current->slope_m_per_deg;
    j["offset_m"] = current->offset_m;
    j["current_profile_id"] = current->id;
  }
  return j;
}

int run_add(storage::Database& db, const UsersOptions& o) {
  storage::User u;
  u.name = o.name;
  u.height_m = o.height_m;
  u.notes = o.notes;
  auto added = storage::add_user(db, u);
  if (!added) return fail(kCmdUsers, added.error());
  fmt::print("added user '{}' (id {}) to {}\n", added->name, added->id, db.path());
  return kExitOk;
}

int run_list(storage::Database& db, const UsersOptions& o) {
  auto users = storage::list_users(db);
  if (!users) return fail(kCmdUsers, users.error());
  nlohmann::json out = nlohmann::json::array();
  std::string table = fmt::format("{:>4}  {:<20} {:>8} {:>6} {:>8} {:>15}  {}\n", "id", "name", "height_m", "walks",
                                  "profiles", "slope_m_per_deg", "created");
  for (const auto& u : *users) {
    auto usage = storage::user_usage(db, u.id);
    if (!usage) return fail(kCmdUsers, usage.error());
    auto current = storage::current_profile(db, u.id);
    if (!current) return fail(kCmdUsers, current.error());
    out.push_back(user_json(u, *usage, *current));
    table += fmt::format("{:>4}  {:<20} {:>8} {:>6} {:>8} {:>15}  {}\n", u.id, u.name,
                         u.height_m ? fmt::format("{:.2f}", *u.height_m) : "-", usage->walks, usage->profiles,
                         *current ? fmt::format("{:.4f}", (*current)->slope_m_per_deg) : "-",
                         format_utc(u.created_unix_ns));
  }
  if (o.json) {
    fmt::print("{}\n", out.dump(2));
  } else if (users->empty()) {
    fmt::print("no users yet; add one with `stepcal users add NAME`\n");
  } else {
    fmt::print("{}", table);
  }
  return kExitOk;
}

int run_show(storage::Database& db, const UsersOptions& o) {
  auto u = storage::find_user(db, o.name);
  if (!u) return fail(kCmdUsers, u.error());
  auto usage = storage::user_usage(db, u->id);
  if (!usage) return fail(kCmdUsers, usage.error());
  auto current = storage::current_profile(db, u->id);
  if (!current) return fail(kCmdUsers, current.error());
  auto walks = storage::list_walks(db, {u->id});
  if (!walks) return fail(kCmdUsers, walks.error());
  if (o.json) {
    auto j = user_json(*u, *usage, *current);
    j["walk_ids"] = nlohmann::json::array();
    for (const auto& w : *walks) j["walk_ids"].push_back(w.id);
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("user      {} (id {})\n", u->name, u->id);
  fmt::print("height    {}\n", u->height_m ? fmt::format("{:.2f} m", *u->height_m) : "-");
  fmt::print("notes     {}\n", u->notes.empty() ? "-" : u->notes);
  fmt::print("created   {}\n", format_utc(u->created_unix_ns));
  if (*current) {
    const auto& p = **current;
    fmt::print("slope     {:.4f} m/deg, offset {:.3f} m (profile {}, {} strides, {})\n", p.slope_m_per_deg, p.offset_m,
               p.id, p.n_strides, format_utc(p.created_unix_ns));
  } else {
    fmt::print("slope     none yet (no trustworthy full calibration; `stepcal profiles {}` shows the history)\n", u->name);
  }
  fmt::print("profiles  {}\n", usage->profiles);
  fmt::print("walks     {}\n", usage->walks);
  std::size_t shown = 0;
  for (const auto& w : *walks) {
    if (++shown > 10) break;
    fmt::print("  walk {:>4}  {}  {:<11} {:>8}  {}\n", w.id, format_utc(w.started_unix_ns), storage::walk_status_name(w.status),
               format_duration(w.duration_ns), w.notes);
  }
  return kExitOk;
}

int run_remove(storage::Database& db, const UsersOptions& o) {
  auto removed = storage::remove_user(db, o.name, o.force);
  if (!removed) return fail(kCmdUsers, removed.error());
  fmt::print("removed user '{}' with {} walk(s) and {} calibration profile(s)\n", o.name, removed->walks,
             removed->profiles);
  return kExitOk;
}

}  // namespace

int run_users(const UsersOptions& o) {
  using A = UsersOptions::Action;
  storage::OpenOptions open;
  open.create = o.action == A::add;  // reading a database that is not there is an error, not a new file
  int code = kExitOk;
  auto db = open_database(kCmdUsers, o.db, open, code);
  if (!db) return code;
  switch (o.action) {
    case A::add: return run_add(*db, o);
    case A::list: return run_list(*db, o);
    case A::show: return run_show(*db, o);
    case A::remove: return run_remove(*db, o);
    case A::none: break;
  }
  return kExitUsage;
}

}  // namespace stepcal::app

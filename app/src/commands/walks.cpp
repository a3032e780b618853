#include "commands/walks.hpp"


#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "exit_codes.hpp"
#include "stepcal/storage/crc32.hpp"
#include "stepcal/storage/profiles.hpp"
#include "stepcal/storage/results.hpp"
#include "stepcal/storage/users.hpp"
#include "stepcal/storage/walks.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

CLI::App* add_walks_command(CLI::App& parent, WalksOptions& o) {
  using A = WalksOptions::Action;
  auto* walks = parent.add_subcommand("walks", "Recorded walks: list, show, export as .mtb files, remove");
  walks->require_subcommand(1);

  auto* list = walks->add_subcommand("list", "List walks, newest first");
  list->add_option("--user", o.user, "Only this user's walks");
  list->add_flag("--json", o.json, "A JSON array instead of a table");
  list->callback([&o] { o.action = A::list; });

  auto* show = walks->add_subcommand("show", "One walk: devices, data per role, results");
  show->add_option("ID", o.walk_id, "Walk id (see `stepcal walks list`)")->required();
  show->add_flag("--json", o.json, "A JSON object instead of text");
  show->callback([&o] { o.action = A::show; });

  auto* exp = walks->add_subcommand(
      "export", "Write the walk as DIR/foot.mtb, DIR/pocket.mtb (raw Xbus, for `stepcal decode`) and DIR/walk.json");
  exp->add_option("ID", o.walk_id, "Walk id")->required();
  exp->add_option("DIR", o.out_dir, "Folder to write to (created if missing)")->required();
  exp->add_flag("--force", o.force, "Replace files that exist already");
  exp->callback([&o] { o.action = A::export_; });

  auto* remove = walks->add_subcommand("remove", "Remove a walk with its raw data and results");
  remove->add_option("ID", o.walk_id, "Walk id")->required();
  remove->add_flag("--force", o.force, "Also when calibration profiles were computed from it (they stay, without it)");
  remove->callback([&o] { o.action = A::remove; });

  for (auto* c : {list, show, exp, remove}) add_db_option(c, o.db);
  walks->footer(
      "Examples:\n"
      "  stepcal walks list --user alice\n"
      "  stepcal walks show 12 --json\n"
      "  stepcal walks export 12 out/    # foot.mtb, pocket.mtb, walk.json\n"
      "  stepcal walks remove 12");
  return walks;
}

namespace {

constexpr std::string_view kCmdWalks = "walks";

nlohmann::json device_json(const std::optional<std::uint64_t>& id) {
  return id ? nlohmann::json(format_device_id(*id)) : nlohmann::json(nullptr);
}

nlohmann::json walk_json(const storage::Walk& w) {
  return {{"id", w.id},
          {"user", w.user_name},
          {"status", storage::walk_status_name(w.status)},
          {"source", storage::walk_source_name(w.source)},
          {"started_unix_ns", w.started_unix_ns},
          {"started_utc", format_utc(w.started_unix_ns)},
          {"ended_unix_ns", json_or_null(w.ended_unix_ns)},
          {"updated_unix_ns", w.updated_unix_ns},
          {"notes", w.notes},
          {"foot_device_id", device_json(w.foot_device_id)},
          {"pocket_device_id", device_json(w.pocket_device_id)},
          {"duration_ns", w.duration_ns},
          {"samples", w.samples},
          {"lost_samples", w.lost_samples},
          {"chunk_bytes", w.chunk_bytes}};
}

nlohmann::json role_json(const storage::RoleSummary& r) {
  return {{"role", storage::role_name(r.role)},
          {"chunks", r.chunks},
          {"samples", r.samples},
          {"lost_samples", r.lost_samples},
          {"bytes", r.bytes},
          {"first_device_ns", json_or_null(r.first_device_ns)},
          {"last_device_ns", json_or_null(r.last_device_ns)}};
}

nlohmann::json result_json(const storage::WalkResult& r) {
  return {{"id", r.id},
          {"mode", r.mode},
          {"parameters", r.parameters},
          {"distance_m", json_or_null(r.distance_m)},
          {"metrics", r.metrics},
          {"created_unix_ns", r.created_unix_ns}};
}

int run_list(storage::Database& db, const WalksOptions& o) {
  storage::WalkFilter filter;
  if (!o.user.empty()) {
    auto u = storage::find_user(db, o.user);
    if (!u) return fail(kCmdWalks, u.error());
    filter.user_id = u->id;
  }
  auto walks = storage::list_walks(db, filter);
  if (!walks) return fail(kCmdWalks, walks.error());
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& w : *walks) out.push_back(walk_json(w));
    fmt::print("{}\n", out.dump(2));
    return kExitOk;
  }
  if (walks->empty()) {
    fmt::print("no walks{}\n", o.user.empty() ? "" : " for " + o.user);
    return kExitOk;
  }
  fmt::print("{:>5}  {:<16} {:<11} {:<6}  {:<20} {:>8} {:>8} {:>6} {:>8}  {}\n", "id", "user", "status", "source",
             "started", "duration", "samples", "lost", "size", "notes");
  for (const auto& w : *walks) {
    fmt::print("{:>5}  {:<16} {:<11} {:<6}  {:<20} {:>8} {:>8} {:>6} {:>8}  {}\n", w.id, w.user_name,
               storage::walk_status_name(w.status), storage::walk_source_name(w.source), format_utc(w.started_unix_ns),
               format_duration(w.duration_ns), w.samples, w.lost_samples, format_bytes(w.chunk_bytes), w.notes);
  }
  return kExitOk;
}

int run_show(storage::Database& db, const WalksOptions& o) {
  auto w = storage::find_walk(db, o.walk_id);
  if (!w) return fail(kCmdWalks, w.error());
  auto roles = storage::walk_roles(db, w->id);
  if (!roles) return fail(kCmdWalks, roles.error());
  auto results = storage::list_results(db, w->id);
  if (!results) return fail(kCmdWalks, results.error());
  if (o.json) {
    auto j = walk_json(*w);
    j["roles"] = nlohmann::json::array();
    for (const auto& r : *roles) j["roles"].push_back(role_json(r));
    j["results"] = nlohmann::json::array();
    for (const auto& r : *results) j["results"].push_back(result_json(r));
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("walk      {} of {} ({}, {})\n", w->id, w->user_name, storage::walk_status_name(w->status),
             storage::walk_source_name(w->source));
  fmt::print("started   {}\n", format_utc(w->started_unix_ns));
  fmt::print("ended     {}\n", w->ended_unix_ns ? format_utc(*w->ended_unix_ns) : "-");
  fmt::print("duration  {} (device time)\n", format_duration(w->duration_ns));
  fmt::print("samples   {} ({} lost)\n", w->samples, w->lost_samples);
  fmt::print("notes     {}\n", w->notes.empty() ? "-" : w->notes);
  for (const auto& r : *roles) {
    const auto& dev = r.role == storage::Role::foot ? w->foot_device_id : w->pocket_device_id;
    fmt::print("{:<8}  device {}, {} chunks, {}, {} samples, {} lost\n", storage::role_name(r.role),
               dev ? format_device_id(*dev) : "unknown", r.chunks, format_bytes(r.bytes), r.samples, r.lost_samples);
  }
  for (const auto& r : *results) {
    fmt::print("result    {} {}: {} {}\n", r.id, r.mode, r.distance_m ? fmt::format("{:.2f} m", *r.distance_m) : "-",
               r.metrics.dump());
  }
  if (w->status == storage::WalkStatus::interrupted) {
    fmt::print("note      the recording was interrupted; the chunks stored before that are complete and usable\n");
  }
  return kExitOk;
}

int run_export(storage::Database& db, const WalksOptions& o) {
  auto w = storage::find_walk(db, o.walk_id);
  if (!w) return fail(kCmdWalks, w.error());
  auto roles = storage::walk_roles(db, w->id);
  if (!roles) return fail(kCmdWalks, roles.error());
  auto results = storage::list_results(db, w->id);
  if (!results) return fail(kCmdWalks, results.error());
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) return fail(kCmdWalks, kExitFailure, fmt::format("cannot create '{}': {}", o.out_dir, ec.message()));
  // Check every target first, so an export never stops half-way over an existing file.
  std::vector<std::string> targets;
  for (const auto& r : *roles) targets.push_back((fs::path(o.out_dir) / (std::string(storage::role_name(r.role)) + ".mtb")).string());
  const std::string meta_path = (fs::path(o.out_dir) / "walk.json").string();
  targets.push_back(meta_path);
  if (!o.force) {
    for (const auto& t : targets) {
      if (fs::exists(t, ec)) {
        return fail(kCmdWalks, kExitFailure, fmt::format("'{}' exists; choose another folder or add --force to replace it", t));
      }
    }
  }
  auto meta = walk_json(*w);
  meta["format"] = "stepcal walk export";
  meta["format_version"] = 1;
  meta["roles"] = nlohmann::json::array();
  for (std::size_t i = 0; i < roles->size(); ++i) {
    const auto& r = (*roles)[i];
    std::ofstream f(targets[i], std::ios::binary | std::ios::trunc);
    if (!f) return fail(kCmdWalks, kExitFailure, fmt::format("cannot write '{}': {}", targets[i], std::strerror(errno)));
    std::uint32_t crc = 0;
    std::int64_t bytes = 0;
    auto read = storage::for_each_chunk(db, w->id, r.role, [&](const storage::ChunkView& c) {
      f.write(reinterpret_cast<const char*>(c.bytes.data()), static_cast<std::streamsize>(c.bytes.size()));
      crc = storage::crc32(c.bytes, crc);
      bytes += static_cast<std::int64_t>(c.bytes.size());
      return static_cast<bool>(f);
    });
    if (!read) return fail(kCmdWalks, read.error());
    if (!f.flush()) return fail(kCmdWalks, kExitFailure, fmt::format("writing '{}' failed (disk full?)", targets[i]));
    auto rj = role_json(r);
    rj["file"] = fs::path(targets[i]).filename().string();
    rj["file_bytes"] = bytes;
    rj["file_crc32"] = crc;
    const auto& dev = r.role == storage::Role::foot ? w->foot_device_id : w->pocket_device_id;
    rj["device_id"] = device_json(dev);
    meta["roles"].push_back(rj);
    fmt::print(stderr, "wrote {} ({}, {} samples)\n", targets[i], format_bytes(bytes), r.samples);
  }
  meta["results"] = nlohmann::json::array();
  for (const auto& r : *results) meta["results"].push_back(result_json(r));
  std::ofstream m(meta_path, std::ios::trunc);
  m << meta.dump(2) << '\n';
  if (!m.flush()) return fail(kCmdWalks, kExitFailure, fmt::format("writing '{}' failed (disk full?)", meta_path));
  fmt::print(stderr, "wrote {}\n", meta_path);
  return kExitOk;
}

int run_remove(storage::Database& db, const WalksOptions& o) {
  auto r = storage::remove_walk(db, o.walk_id, o.force);
  if (!r) return fail(kCmdWalks, r.error());
  fmt::print("removed walk {} ({} chunks, {} results{})\n", o.walk_id, r->chunks, r->results,
             r->profiles_detached > 0 ? fmt::format("; {} profile(s) kept without their source walk", r->profiles_detached)
                                      : "");
  return kExitOk;
}

}  // namespace

int run_walks(const WalksOptions& o) {
  using A = WalksOptions::Action;
  int code = kExitOk;
  auto db = open_database(kCmdWalks, o.db, {.create = false}, code);
  if (!db) return code;
  switch (o.action) {
    case A::list: return run_list(*db, o);
    case A::show: return run_show(*db, o);
    case A::export_: return run_export(*db, o);
    case A::remove: return run_remove(*db, o);
    case A::none: break;
  }
  return kExitUsage;
}

}  // namespace stepcal::app

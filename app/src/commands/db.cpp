#include "commands/db.hpp"

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "exit_codes.hpp"
#include "stepcal/storage/maintenance.hpp"
#include "storage_cli/storage_cli.hpp"

namespace stepcal::app {

CLI::App* add_db_command(CLI::App& parent, DbOptions& o) {
  using A = DbOptions::Action;
  auto* db = parent.add_subcommand("db", "The database file: info, check, backup");
  db->require_subcommand(1);
  auto* info = db->add_subcommand("info", "Path, schema version, sizes and what the database holds");
  info->add_flag("--json", o.json, "A JSON object instead of text");
  info->callback([&o] { o.action = A::info; });
  auto* check = db->add_subcommand("check", "SQLite integrity check, references, CRC-32 of every raw chunk");
  check->callback([&o] { o.action = A::check; });
  auto* backup = db->add_subcommand("backup", "Copy the database to PATH (consistent, also during a recording)");
  backup->add_option("PATH", o.dest, "The copy to write")->required();
  backup->add_flag("--force", o.force, "Replace PATH if it exists");
  backup->callback([&o] { o.action = A::backup; });
  for (auto* c : {info, check, backup}) add_db_option(c, o.db);
  db->footer(
      "Examples:\n"
      "  stepcal db info                 # where the database is and what it holds\n"
      "  stepcal db check                # integrity, references, CRC of every raw chunk\n"
      "  stepcal db backup copy.db       # also while recording\n"
      "  STEPCAL_DB=lab.db stepcal users list   # another database (or --db PATH)");
  return db;
}

namespace {

constexpr std::string_view kCmdDb = "db";

int run_info(storage::Database& db, const DbOptions& o) {
  auto i = storage::database_info(db);
  if (!i) return fail(kCmdDb, i.error());
  if (o.json) {
    const nlohmann::json j{{"path", i->path},
                           {"schema_version", i->schema_version},
                           {"latest_schema_version", storage::latest_schema_version()},
                           {"application_id", i->application_id},
                           {"journal_mode", i->journal_mode},
                           {"page_size", i->page_size},
                           {"page_count", i->page_count},
                           {"freelist_pages", i->freelist_pages},
                           {"file_bytes", i->file_bytes},
                           {"wal_bytes", i->wal_bytes},
                           {"users", i->users},
                           {"devices", i->devices},
                           {"profiles", i->profiles},
                           {"results", i->results},
                           {"walks", i->walks},
                           {"walks_recording", i->walks_recording},
                           {"walks_interrupted", i->walks_interrupted},
                           {"chunks", i->chunks},
                           {"chunk_bytes", i->chunk_bytes}};
    fmt::print("{}\n", j.dump(2));
    return kExitOk;
  }
  fmt::print("path         {}\n", i->path);
  fmt::print("schema       v{} (this stepcal: v{})\n", i->schema_version, storage::latest_schema_version());
  fmt::print("journal      {}\n", i->journal_mode);
  fmt::print("size         {} ({} pages of {} B, {} free) + WAL {}\n", format_bytes(i->file_bytes), i->page_count,
             i->page_size, i->freelist_pages, format_bytes(i->wal_bytes));
  fmt::print("users        {}\n", i->users);
  fmt::print("profiles     {}\n", i->profiles);
  fmt::print("devices      {}\n", i->devices);
  fmt::print("walks        {} ({} recording, {} interrupted)\n", i->walks, i->walks_recording, i->walks_interrupted);
  fmt::print("raw chunks   {} ({})\n", i->chunks, format_bytes(i->chunk_bytes));
  fmt::print("results      {}\n", i->results);
  return kExitOk;
}

int run_check(storage::Database& db) {
  auto r = storage::check_database(db);
  if (!r) return fail(kCmdDb, r.error());
  for (const auto& p : r->problems) fmt::print("{}\n", p);
  if (!r->ok()) {
    return fail(kCmdDb, kExitFailure,
                fmt::format("{} problem(s) in '{}'; restore a backup, or export the walks that still read (`stepcal "
                            "walks export`)",
                            r->problems.size(), db.path()));
  }
  fmt::print("ok: integrity, references and {} raw chunks checked\n", r->chunks_checked);
  return kExitOk;
}

int run_backup(storage::Database& db, const DbOptions& o) {
  if (auto r = storage::backup_database(db, o.dest, o.force); !r) return fail(kCmdDb, r.error());
  fmt::print("backed up {} to {}\n", db.path(), o.dest);
  return kExitOk;
}

}  // namespace

int run_db(const DbOptions& o) {
  using A = DbOptions::Action;
  int code = kExitOk;
  // Not read-only: the open also marks walks whose recorder died, which info then reports.
  auto db = open_database(kCmdDb, o.db, {.create = false}, code);
  if (!db) return code;
  switch (o.action) {
    case A::info: return run_info(*db, o);
    case A::check: return run_check(*db);
    case A::backup: return run_backup(*db, o);
    case A::none: break;
  }
  return kExitUsage;
}

}  // namespace stepcal::app

#include "storage_cli/storage_cli.hpp"

#include <ctime>

#include <fmt/core.h>

#include "exit_codes.hpp"
#include "stepcal/storage/paths.hpp"

namespace stepcal::app {

void add_db_option(CLI::App* cmd, std::string& db_path) {
  cmd->add_option("--db", db_path,
                  "Database file (default: $STEPCAL_DB, else $XDG_DATA_HOME/stepcal/stepcal.db or "
                  "~/.local/share/stepcal/stepcal.db)");
}

int fail(std::string_view command, const storage::StorageError& error) {
  using storage::StorageErrc;
  const bool bad_file = error.code == StorageErrc::not_a_database || error.code == StorageErrc::corrupt ||
                        error.code == StorageErrc::too_new || error.code == StorageErrc::io;
  return fail(command, bad_file ? kExitBadInput : kExitFailure, error.to_string());
}

std::optional<storage::Database> open_database(std::string_view command, const std::string& db_path,
                                               const storage::OpenOptions& options, int& exit_code) {
  std::string path = db_path;
  if (path.empty()) {
    auto d = storage::default_database_path();
    if (!d) {
      exit_code = fail(command, kExitUsage, d.error().to_string());
      return std::nullopt;
    }
    path = *d;
  }
  auto db = storage::Database::open(path, options);
  if (!db) {
    exit_code = fail(command, db.error());
    if (db.error().code == storage::StorageErrc::not_found) exit_code = kExitBadInput;  // the file is missing
    return std::nullopt;
  }
  for (const auto id : db->interrupted_on_open()) {
    fmt::print(stderr, "stepcal: walk {} was left recording by a process that ended; marked interrupted "
                       "(its chunks are kept and can be processed)\n", id);
  }
  return std::move(*db);
}

std::string format_utc(std::int64_t unix_ns) {
  const std::time_t t = static_cast<std::time_t>(unix_ns / 1'000'000'000);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  return fmt::format("{:04}-{:02}-{:02} {:02}:{:02}:{:02}Z", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday, tm.tm_hour,
                     tm.tm_min, tm.tm_sec);
}

std::string format_device_id(std::uint64_t id) {
  return id > 0xFFFFFFFFULL ? fmt::format("{:016X}", id) : fmt::format("{:08X}", id);
}

std::string format_bytes(std::int64_t bytes) {
  const double b = static_cast<double>(bytes);
  if (bytes >= 1'000'000) return fmt::format("{:.1f} MB", b / 1e6);
  if (bytes >= 1'000) return fmt::format("{:.0f} kB", b / 1e3);
  return fmt::format("{} B", bytes);
}

std::string format_duration(std::int64_t ns) {
  const std::int64_t s = ns / 1'000'000'000;
  if (s >= 3600) return fmt::format("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace stepcal::app

#pragma once
// What the storage commands share: the --db option, opening the database with one clear
// line on failure, exit codes for storage errors, and the formatting of times, ids and sizes.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "command_error.hpp"
#include "stepcal/storage/database.hpp"
#include "stepcal/storage/error.hpp"

namespace stepcal::app {

// Adds `--db PATH` to a storage command. Empty = $STEPCAL_DB, else the XDG data folder
// (storage::default_database_path()).
void add_db_option(CLI::App* cmd, std::string& db_path);

// Opens the database named by --db (or the default); on failure prints
// "stepcal <command>: <error>" and returns nullopt with the exit code in `exit_code`.
std::optional<storage::Database> open_database(std::string_view command, const std::string& db_path,
                                               const storage::OpenOptions& options, int& exit_code);

// Prints "stepcal <command>: <error>" and returns the exit code for it: 3 when the
// database file itself is the problem (missing, not a database, damaged, too new), else 1.
// (The plain fail(command, exit_code, message) is in command_error.hpp.)
int fail(std::string_view command, const storage::StorageError& error);

// "2026-05-01 12:34:56Z" (UTC).
std::string format_utc(std::int64_t unix_ns);
// Xsens style: 8 upper-case hex digits (16 for ids above 32 bits).
std::string format_device_id(std::uint64_t id);
// "1.5 MB", "812 kB", "312 B".
std::string format_bytes(std::int64_t bytes);
// "20:03" (minutes:seconds) or "1:02:03".
std::string format_duration(std::int64_t ns);

// JSON null or the value.
template <class T>
nlohmann::json json_or_null(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace stepcal::app

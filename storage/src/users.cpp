#include "stepcal/storage/users.hpp"

#include <cmath>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <fmt/core.h>

#include "sqlite_util.hpp"
#include "stepcal/storage/transaction.hpp"
#include "stepcal/storage/walks.hpp"

namespace stepcal::storage {

namespace {

Result<void> validate(const User& u) {
  if (u.name.empty() || u.name.size() > 64) {
    return make_error(StorageErrc::invalid_argument, "a user name needs 1 to 64 characters");
  }
  for (const char c : u.name) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) {
      return make_error(StorageErrc::invalid_argument, "a user name cannot contain control characters");
    }
  }
  if (u.name.front() == ' ' || u.name.back() == ' ') {
    return make_error(StorageErrc::invalid_argument, fmt::format("user name '{}' begins or ends with a space", u.name));
  }
  if (u.height_m && !(std::isfinite(*u.height_m) && *u.height_m > 0.5 && *u.height_m < 2.8)) {
    return make_error(StorageErrc::invalid_argument,
                      fmt::format("height {} m is not a person's height; give it in metres, e.g. 1.75", *u.height_m));
  }
  return {};
}

User read_user(SQLite::Statement& s) {
  User u;
  u.id = s.getColumn(0).getInt64();
  u.name = detail::column_text(s, 1);
  u.height_m = detail::column_opt_double(s, 2);
  u.notes = detail::column_text(s, 3);
  u.created_unix_ns = s.getColumn(4).getInt64();
  return u;
}

constexpr const char* kSelectUsers = "SELECT id, name, height_m, notes, created_unix_ns FROM users";

}  // namespace

Result<User> add_user(Database& db, const User& user) {
  if (auto v = validate(user); !v) return tl::unexpected(v.error());
  return detail::guarded(fmt::format("adding user '{}'", user.name), [&]() -> Result<User> {
    User u = user;
    if (u.created_unix_ns == 0) u.created_unix_ns = detail::now_unix_ns();
    SQLite::Statement s(db.sqlite(), "INSERT INTO users (name, height_m, notes, created_unix_ns) VALUES (?, ?, ?, ?)");
    s.bind(1, u.name);
    detail::bind_opt(s, 2, u.height_m);
    s.bind(3, u.notes);
    s.bind(4, u.created_unix_ns);
    try {
      s.exec();
    } catch (const SQLite::Exception& e) {
      if (detail::errc_from_sqlite(e.getExtendedErrorCode()) == StorageErrc::duplicate) {
        return make_error(StorageErrc::duplicate, fmt::format("user '{}' (choose another name)", u.name));
      }
      throw;
    }
    u.id = db.sqlite().getLastInsertRowid();
    return u;
  });
}

Result<std::vector<User>> list_users(Database& db) {
  return detail::guarded("listing users", [&]() -> Result<std::vector<User>> {
    SQLite::Statement s(db.sqlite(), std::string(kSelectUsers) + " ORDER BY name");
    std::vector<User> out;
    while (s.executeStep()) out.push_back(read_user(s));
    return out;
  });
}

Result<User> find_user(Database& db, std::string_view name) {
  return detail::guarded(fmt::format("looking up user '{}'", name), [&]() -> Result<User> {
    SQLite::Statement s(db.sqlite(), std::string(kSelectUsers) + " WHERE name = ?");
    s.bind(1, std::string(name));
    if (!s.executeStep()) {
      return make_error(StorageErrc::not_found,
                        fmt::format("no user '{}' (`stepcal users list` shows them, `stepcal users add` adds one)", name));
    }
    return read_user(s);
  });
}

Result<UserUsage> user_usage(Database& db, std::int64_t user_id) {
  return detail::guarded("counting the user's walks and profiles", [&]() -> Result<UserUsage> {
    SQLite::Statement s(db.sqlite(),
                        "SELECT (SELECT count(*) FROM walks WHERE user_id = ?1), "
                        "(SELECT count(*) FROM profiles WHERE user_id = ?1)");
    s.bind(1, user_id);
    s.executeStep();
    return UserUsage{s.getColumn(0).getInt64(), s.getColumn(1).getInt64()};
  });
}

Result<UserUsage> remove_user(Database& db, std::string_view name, bool force) {
  auto tx = ImmediateTransaction::begin(db);
  if (!tx) return tl::unexpected(tx.error());
  auto user = find_user(db, name);
  if (!user) return tl::unexpected(user.error());
  auto usage = user_usage(db, user->id);
  if (!usage) return tl::unexpected(usage.error());
  if (!force && (usage->walks > 0 || usage->profiles > 0)) {
    return make_error(StorageErrc::in_use, fmt::format("user '{}' has {} walk(s) and {} calibration profile(s); "
                                                       "add --force to remove them with the user",
                                                       name, usage->walks, usage->profiles));
  }
  if (usage->walks > 0) {
    auto walks = list_walks(db, WalkFilter{user->id});
    if (!walks) return tl::unexpected(walks.error());
    for (const auto& w : *walks) {
      if (w.status != WalkStatus::recording) continue;
      auto live = walk_is_being_recorded(db, w.id);
      if (!live) return tl::unexpected(live.error());
      if (*live) {
        return make_error(StorageErrc::busy, fmt::format("walk {} of user '{}' is being recorded; stop the recording first",
                                                         w.id, name));
      }
    }
  }
  auto removed = detail::guarded(fmt::format("removing user '{}'", name), [&]() -> Result<void> {
    SQLite::Statement s(db.sqlite(), "DELETE FROM users WHERE id = ?");
    s.bind(1, user->id);
    s.exec();
    return {};
  });
  if (!removed) return tl::unexpected(removed.error());
  if (auto c = tx->commit(); !c) return tl::unexpected(c.error());
  return *usage;
}

}  // namespace stepcal::storage

#include "stepcal/storage/walks.hpp"

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <fmt/core.h>

#include "sqlite_util.hpp"
#include "stepcal/storage/transaction.hpp"
#include "walk_lock.hpp"
#include "walks_internal.hpp"

namespace stepcal::storage {

namespace {

constexpr const char* kSelectWalks =
    "SELECT w.id, w.user_id, u.name, w.status, w.source, w.started_unix_ns, w.updated_unix_ns, w.ended_unix_ns, "
    "w.notes, w.foot_device_id, w.pocket_device_id, w.duration_ns, w.samples, w.lost_samples, w.chunk_bytes "
    "FROM walks w JOIN users u ON u.id = w.user_id";

Walk read_walk(SQLite::Statement& s) {
  Walk w;
  w.id = s.getColumn(0).getInt64();
  w.user_id = s.getColumn(1).getInt64();
  w.user_name = detail::column_text(s, 2);
  w.status = parse_walk_status(s.getColumn(3).getString()).value_or(WalkStatus::interrupted);
  w.source = parse_walk_source(s.getColumn(4).getString()).value_or(WalkSource::live);
  w.started_unix_ns = s.getColumn(5).getInt64();
  w.updated_unix_ns = s.getColumn(6).getInt64();
  w.ended_unix_ns = detail::column_opt_int64(s, 7);
  w.notes = detail::column_text(s, 8);
  w.foot_device_id = detail::column_device_id(s, 9);
  w.pocket_device_id = detail::column_device_id(s, 10);
  w.duration_ns = s.getColumn(11).getInt64();
  w.samples = s.getColumn(12).getInt64();
  w.lost_samples = s.getColumn(13).getInt64();
  w.chunk_bytes = s.getColumn(14).getInt64();
  return w;
}

Result<Walk> find_walk_unguarded(Database& db, std::int64_t walk_id) {
  SQLite::Statement s(db.sqlite(), std::string(kSelectWalks) + " WHERE w.id = ?");
  s.bind(1, walk_id);
  if (!s.executeStep()) {
    return make_error(StorageErrc::not_found, fmt::format("no walk {} (`stepcal walks list` shows them)", walk_id));
  }
  return read_walk(s);
}

std::int64_t count_of(SQLite::Database& db, const char* sql, std::int64_t id) {
  SQLite::Statement s(db, sql);
  s.bind(1, id);
  s.executeStep();
  return s.getColumn(0).getInt64();
}

}  // namespace

Result<std::vector<Walk>> list_walks(Database& db, const WalkFilter& filter) {
  return detail::guarded("listing walks", [&]() -> Result<std::vector<Walk>> {
    std::string sql = kSelectWalks;
    if (filter.user_id) sql += " WHERE w.user_id = ?";
    sql += " ORDER BY w.started_unix_ns DESC, w.id DESC";
    SQLite::Statement s(db.sqlite(), sql);
    if (filter.user_id) s.bind(1, *filter.user_id);
    std::vector<Walk> out;
    while (s.executeStep()) out.push_back(read_walk(s));
    return out;
  });
}

Result<Walk> find_walk(Database& db, std::int64_t walk_id) {
  return detail::guarded("looking up a walk", [&] { return find_walk_unguarded(db, walk_id); });
}

Result<std::vector<RoleSummary>> walk_roles(Database& db, std::int64_t walk_id) {
  return detail::guarded("summarising a walk's chunks", [&]() -> Result<std::vector<RoleSummary>> {
    // length() of a BLOB comes from the record header: no overflow page is read.
    SQLite::Statement s(db.sqlite(),
                        "SELECT role, count(*), sum(samples), sum(lost_samples), sum(length(bytes)), "
                        "min(first_device_ns), max(last_device_ns) FROM chunks WHERE walk_id = ? "
                        "GROUP BY role ORDER BY role");
    s.bind(1, walk_id);
    std::vector<RoleSummary> out;
    while (s.executeStep()) {
      RoleSummary r;
      r.role = parse_role(s.getColumn(0).getString()).value_or(Role::foot);
      r.chunks = s.getColumn(1).getInt64();
      r.samples = s.getColumn(2).getInt64();
      r.lost_samples = s.getColumn(3).getInt64();
      r.bytes = s.getColumn(4).getInt64();
      r.first_device_ns = detail::column_opt_int64(s, 5);
      r.last_device_ns = detail::column_opt_int64(s, 6);
      out.push_back(r);
    }
    return out;
  });
}

Result<void> for_each_chunk(Database& db, std::int64_t walk_id, Role role,
                            const std::function<bool(const ChunkView&)>& on_chunk) {
  return detail::guarded("reading a walk's chunks", [&]() -> Result<void> {
    // One statement reads one snapshot from its first step to its reset, so a recorder
    // appending meanwhile is neither seen half-way nor blocked (WAL).
    SQLite::Statement s(db.sqlite(),
                        "SELECT seq, first_device_ns, last_device_ns, samples, lost_samples, crc32, bytes "
                        "FROM chunks WHERE walk_id = ? AND role = ? ORDER BY seq");
    s.bind(1, walk_id);
    s.bind(2, std::string(role_name(role)));
    while (s.executeStep()) {
      ChunkView c;
      c.role = role;
      c.seq = s.getColumn(0).getInt64();
      c.first_device_ns = detail::column_opt_int64(s, 1);
      c.last_device_ns = detail::column_opt_int64(s, 2);
      c.samples = s.getColumn(3).getInt64();
      c.lost_samples = s.getColumn(4).getInt64();
      c.crc32 = static_cast<std::uint32_t>(s.getColumn(5).getInt64());
      const auto blob = s.getColumn(6);
      c.bytes = {static_cast<const std::uint8_t*>(blob.getBlob()), static_cast<std::size_t>(blob.getBytes())};
      if (!on_chunk(c)) break;
    }
    return {};
  });
}

Result<bool> walk_is_being_recorded(Database& db, std::int64_t walk_id) {
  auto w = find_walk(db, walk_id);
  if (!w) return tl::unexpected(w.error());
  if (w->status != WalkStatus::recording) return false;
  return detail::WalkLock::is_held(db.path(), walk_id);
}

Result<RemovedWalk> remove_walk(Database& db, std::int64_t walk_id, bool force) {
  return detail::guarded(fmt::format("removing walk {}", walk_id), [&]() -> Result<RemovedWalk> {
    auto tx = ImmediateTransaction::begin(db);
    if (!tx) return tl::unexpected(tx.error());
    auto w = find_walk_unguarded(db, walk_id);
    if (!w) return tl::unexpected(w.error());
    if (w->status == WalkStatus::recording) {
      auto live = detail::WalkLock::is_held(db.path(), walk_id);
      if (!live) return tl::unexpected(live.error());
      if (*live) return make_error(StorageErrc::busy, fmt::format("walk {} is being recorded; stop the recording first", walk_id));
    }
    RemovedWalk r;
    auto& sql = db.sqlite();
    r.chunks = count_of(sql, "SELECT count(*) FROM chunks WHERE walk_id = ?", walk_id);
    r.profiles_detached = count_of(sql, "SELECT count(*) FROM profiles WHERE source_walk_id = ?", walk_id);
    if (db.schema_version() >= 2) r.results = count_of(sql, "SELECT count(*) FROM results WHERE walk_id = ?", walk_id);
    if (r.profiles_detached > 0 && !force) {
      return make_error(StorageErrc::in_use,
                        fmt::format("walk {} is the source of {} calibration profile(s); add --force to remove it "
                                    "anyway (the profiles stay, without their source walk)",
                                    walk_id, r.profiles_detached));
    }
    SQLite::Statement del(sql, "DELETE FROM walks WHERE id = ?");
    del.bind(1, walk_id);
    del.exec();
    if (auto c = tx->commit(); !c) return tl::unexpected(c.error());
    return r;
  });
}

namespace detail {

Result<std::vector<std::int64_t>> mark_dead_recordings(Database& db) {
  return guarded("marking interrupted walks", [&]() -> Result<std::vector<std::int64_t>> {
    std::vector<std::int64_t> dead;
    {
      SQLite::Statement s(db.sqlite(), "SELECT id FROM walks WHERE status = 'recording'");
      while (s.executeStep()) {
        const std::int64_t id = s.getColumn(0).getInt64();
        auto held = WalkLock::is_held(db.path(), id);
        if (!held) return tl::unexpected(held.error());
        if (!*held) dead.push_back(id);
      }
    }
    if (dead.empty()) return dead;
    auto tx = ImmediateTransaction::begin(db);
    if (!tx) return tl::unexpected(tx.error());
    // A recorder holds its lock from before its walk becomes visible until after it is
    // finished, so no lock means no recorder; `status = 'recording'` skips a walk that
    // finished since we looked.
    SQLite::Statement u(db.sqlite(),
                        "UPDATE walks SET status = 'interrupted', ended_unix_ns = updated_unix_ns "
                        "WHERE id = ? AND status = 'recording'");
    std::vector<std::int64_t> marked;
    for (const auto id : dead) {
      u.reset();
      u.bind(1, id);
      if (u.exec() > 0) marked.push_back(id);
    }
    if (auto c = tx->commit(); !c) return tl::unexpected(c.error());
    return marked;
  });
}

}  // namespace detail

}  // namespace stepcal::storage

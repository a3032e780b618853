#include "stepcal/storage/profiles.hpp"

#include <cmath>

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <fmt/core.h>

#include "sqlite_util.hpp"
#include "stepcal/storage/transaction.hpp"

namespace stepcal::storage {

std::string_view method_name(CalibrationMethod m) noexcept {
  switch (m) {
    case CalibrationMethod::full: return "full";
    case CalibrationMethod::offset: return "offset";
    case CalibrationMethod::manual: return "manual";
  }
  return "unknown";
}

std::optional<CalibrationMethod> parse_method(std::string_view s) noexcept {
  if (s == "full") return CalibrationMethod::full;
  if (s == "offset") return CalibrationMethod::offset;
  if (s == "manual") return CalibrationMethod::manual;
  return std::nullopt;
}

namespace {

Result<void> validate(const Profile& p) {
  auto bad = [](const char* what, double v) {
    return make_error(StorageErrc::invalid_argument, fmt::format("{} is {}; a profile needs finite numbers", what, v));
  };
  if (!std::isfinite(p.slope_m_per_deg)) return bad("the slope", p.slope_m_per_deg);
  if (!std::isfinite(p.offset_m)) return bad("the offset", p.offset_m);
  const std::pair<const char*, const std::optional<double>*> optional_values[] = {
      {"the smallest Δθ", &p.dtheta_min_deg}, {"the largest Δθ", &p.dtheta_max_deg},
      {"R²", &p.r_squared},                   {"the slope's standard error", &p.slope_se_m_per_deg},
      {"the offset's standard error", &p.offset_se_m}, {"the residual RMS", &p.residual_rms_m}};
  for (const auto& [what, v] : optional_values) {
    if (*v && !std::isfinite(**v)) return bad(what, **v);
  }
  if (p.n_strides < 0) return make_error(StorageErrc::invalid_argument, "a negative stride count");
  return {};
}

constexpr const char* kSelectProfiles =
    "SELECT id, user_id, method, slope_m_per_deg, offset_m, n_strides, dtheta_min_deg, dtheta_max_deg, r_squared, "
    "slope_se_m_per_deg, offset_se_m, residual_rms_m, trustworthy, source_walk_id, pocket_device_id, created_unix_ns "
    "FROM profiles";

Profile read_profile(SQLite::Statement& s) {
  Profile p;
  p.id = s.getColumn(0).getInt64();
  p.user_id = s.getColumn(1).getInt64();
  p.method = parse_method(s.getColumn(2).getString()).value_or(CalibrationMethod::full);
  p.slope_m_per_deg = s.getColumn(3).getDouble();
  p.offset_m = s.getColumn(4).getDouble();
  p.n_strides = s.getColumn(5).getInt64();
  p.dtheta_min_deg = detail::column_opt_double(s, 6);
  p.dtheta_max_deg = detail::column_opt_double(s, 7);
  p.r_squared = detail::column_opt_double(s, 8);
  p.slope_se_m_per_deg = detail::column_opt_double(s, 9);
  p.offset_se_m = detail::column_opt_double(s, 10);
  p.residual_rms_m = detail::column_opt_double(s, 11);
  p.trustworthy = s.getColumn(12).getInt() != 0;
  p.source_walk_id = detail::column_opt_int64(s, 13);
  p.pocket_device_id = detail::column_device_id(s, 14);
  p.created_unix_ns = s.getColumn(15).getInt64();
  return p;
}

bool exists(SQLite::Database& db, const char* sql, std::int64_t id) {
  SQLite::Statement s(db, sql);
  s.bind(1, id);
  return s.executeStep();
}

}  // namespace

Result<Profile> add_profile(Database& db, const Profile& profile) {
  if (auto v = validate(profile); !v) return tl::unexpected(v.error());
  return detail::guarded("adding a calibration profile", [&]() -> Result<Profile> {
    // FULL for this commit: a calibration is rare and costly to repeat (a dedicated walk).
    detail::SynchronousScope sync(db.sqlite(), "FULL");
    auto tx = ImmediateTransaction::begin(db);
    if (!tx) return tl::unexpected(tx.error());
    if (!exists(db.sqlite(), "SELECT 1 FROM users WHERE id = ?", profile.user_id)) {
      return make_error(StorageErrc::not_found, fmt::format("no user with id {}", profile.user_id));
    }
    if (profile.source_walk_id && !exists(db.sqlite(), "SELECT 1 FROM walks WHERE id = ?", *profile.source_walk_id)) {
      return make_error(StorageErrc::not_found, fmt::format("no walk {} to take the calibration from", *profile.source_walk_id));
    }
    Profile p = profile;
    if (p.created_unix_ns == 0) p.created_unix_ns = detail::now_unix_ns();
    SQLite::Statement s(db.sqlite(),
                        "INSERT INTO profiles (user_id, method, slope_m_per_deg, offset_m, n_strides, dtheta_min_deg, "
                        "dtheta_max_deg, r_squared, slope_se_m_per_deg, offset_se_m, residual_rms_m, trustworthy, "
                        "source_walk_id, pocket_device_id, created_unix_ns) "
                        "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    s.bind(1, p.user_id);
    s.bind(2, std::string(method_name(p.method)));
    s.bind(3, p.slope_m_per_deg);
    s.bind(4, p.offset_m);
    s.bind(5, p.n_strides);
    detail::bind_opt(s, 6, p.dtheta_min_deg);
    detail::bind_opt(s, 7, p.dtheta_max_deg);
    detail::bind_opt(s, 8, p.r_squared);
    detail::bind_opt(s, 9, p.slope_se_m_per_deg);
    detail::bind_opt(s, 10, p.offset_se_m);
    detail::bind_opt(s, 11, p.residual_rms_m);
    s.bind(12, p.trustworthy ? 1 : 0);
    detail::bind_opt(s, 13, p.source_walk_id);
    detail::bind_device_id(s, 14, p.pocket_device_id);
    s.bind(15, p.created_unix_ns);
    s.exec();
    p.id = db.sqlite().getLastInsertRowid();
    if (auto c = tx->commit(); !c) return tl::unexpected(c.error());
    return p;
  });
}

Result<std::vector<Profile>> profile_history(Database& db, std::int64_t user_id) {
  return detail::guarded("reading the calibration history", [&]() -> Result<std::vector<Profile>> {
    SQLite::Statement s(db.sqlite(), std::string(kSelectProfiles) + " WHERE user_id = ? ORDER BY created_unix_ns DESC, id DESC");
    s.bind(1, user_id);
    std::vector<Profile> out;
    while (s.executeStep()) out.push_back(read_profile(s));
    return out;
  });
}

Result<std::optional<Profile>> current_profile(Database& db, std::int64_t user_id) {
  return detail::guarded("reading the current calibration", [&]() -> Result<std::optional<Profile>> {
    SQLite::Statement s(db.sqlite(), std::string(kSelectProfiles) +
                                         " WHERE user_id = ? AND method = 'full' AND trustworthy = 1 "
                                         "ORDER BY created_unix_ns DESC, id DESC LIMIT 1");
    s.bind(1, user_id);
    if (!s.executeStep()) return std::optional<Profile>{};
    return std::optional<Profile>{read_profile(s)};
  });
}

}  // namespace stepcal::storage

#include "stepcal/storage/devices.hpp"

#include <SQLiteCpp/Database.h>
#include <SQLiteCpp/Statement.h>
#include <fmt/core.h>

#include "sqlite_util.hpp"

namespace stepcal::storage {

namespace {

constexpr const char* kSelectDevices = "SELECT device_id, product_code, firmware, role, last_seen_unix_ns FROM devices";

Device read_device(SQLite::Statement& s) {
  Device d;
  d.device_id = static_cast<std::uint64_t>(s.getColumn(0).getInt64());
  d.product_code = detail::column_text(s, 1);
  d.firmware = detail::column_text(s, 2);
  if (!s.getColumn(3).isNull()) d.role = parse_role(s.getColumn(3).getString());
  d.last_seen_unix_ns = s.getColumn(4).getInt64();
  return d;
}

}  // namespace

Result<void> record_device(Database& db, const Device& device) {
  return detail::guarded(fmt::format("recording device {:08X}", device.device_id), [&]() -> Result<void> {
    SQLite::Statement s(db.sqlite(),
                        "INSERT INTO devices (device_id, product_code, firmware, role, last_seen_unix_ns) "
                        "VALUES (?1, ?2, ?3, ?4, ?5) ON CONFLICT (device_id) DO UPDATE SET "
                        "product_code = coalesce(nullif(excluded.product_code, ''), product_code), "
                        "firmware = coalesce(nullif(excluded.firmware, ''), firmware), "
                        "role = coalesce(excluded.role, role), "
                        "last_seen_unix_ns = max(excluded.last_seen_unix_ns, last_seen_unix_ns)");
    s.bind(1, static_cast<std::int64_t>(device.device_id));
    s.bind(2, device.product_code);
    s.bind(3, device.firmware);
    if (device.role) s.bind(4, std::string(role_name(*device.role))); else s.bind(4);
    s.bind(5, device.last_seen_unix_ns == 0 ? detail::now_unix_ns() : device.last_seen_unix_ns);
    s.exec();
    return {};
  });
}

Result<std::vector<Device>> list_devices(Database& db) {
  return detail::guarded("listing devices", [&]() -> Result<std::vector<Device>> {
    SQLite::Statement s(db.sqlite(), std::string(kSelectDevices) + " ORDER BY last_seen_unix_ns DESC");
    std::vector<Device> out;
    while (s.executeStep()) out.push_back(read_device(s));
    return out;
  });
}

Result<Device> find_device(Database& db, std::uint64_t device_id) {
  return detail::guarded("looking up a device", [&]() -> Result<Device> {
    SQLite::Statement s(db.sqlite(), std::string(kSelectDevices) + " WHERE device_id = ?");
    s.bind(1, static_cast<std::int64_t>(device_id));
    if (!s.executeStep()) return make_error(StorageErrc::not_found, fmt::format("no device {:08X} was seen", device_id));
    return read_device(s);
  });
}

}  // namespace stepcal::storage

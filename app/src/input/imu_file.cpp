#include "input/imu_file.hpp"

#include <cstdio>
#include <memory>

#include <fmt/core.h>

#include "input/imu_mtb_reader.hpp"
#include "stepcal/nav/gravity.hpp"
#include "stepcal/nav/rotation.hpp"

namespace stepcal::app {

namespace {
bool starts_with_xbus_preamble(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  return f && std::fgetc(f.get()) == 0xFA;
}
}  // namespace

bool looks_like_xbus(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  if (ext == ".mtb" || ext == ".bin") return true;
  if (ext == ".csv" || ext == ".txt") return false;
  return starts_with_xbus_preamble(path);
}

void add_csv_column_options(CLI::App* cmd, std::string& columns, std::string& acc_unit, std::string& gyr_unit) {
  cmd->add_option("--acc-unit", acc_unit, "Unit of the CSV accelerometer columns")
      ->capture_default_str()
      ->check(CLI::IsMember({"mps2", "g"}));
  cmd->add_option("--gyr-unit", gyr_unit, "Unit of the CSV gyro columns")
      ->capture_default_str()
      ->check(CLI::IsMember({"radps", "dps"}));
  cmd->add_option("--columns", columns,
                  "CSV column roles in order: t (seconds), ax ay az, gx gy gz, mx my mz, - (skip); "
                  "e.g. t,gx,gy,gz,ax,ay,az");
}

tl::expected<ImuCsvOptions, std::string> csv_options(const std::string& columns, const std::string& acc_unit,
                                                     const std::string& gyr_unit, double rate_hz) {
  ImuCsvOptions csv;
  if (!columns.empty()) {
    auto cols = parse_column_map(columns);
    if (!cols) return tl::unexpected("--columns: " + cols.error());
    csv.columns = *cols;
  }
  csv.acc_scale = acc_unit == "g" ? nav::kStandardGravityMps2 : 1.0;
  csv.gyr_scale = gyr_unit == "dps" ? nav::kRadPerDeg : 1.0;
  csv.rate_hz = rate_hz;
  return csv;
}

tl::expected<ImuFileStats, std::string> read_imu_file(const std::string& path, const ImuFileOptions& o,
                                                      const std::function<bool(const nav::ImuSample&)>& on_sample) {
  ImuFileStats st;
  st.xbus = o.format == "xbus" || (o.format == "auto" && looks_like_xbus(path));
  if (st.xbus) {
    auto r = read_imu_mtb(path, o.rate_hz, on_sample);
    if (!r) return tl::unexpected(r.error());
    st.samples = r->samples;
    st.note = fmt::format("{} MTData2 packets, {} without acc/gyr, {} checksum errors", r->packets, r->without_imu,
                          r->checksum_errors);
    return st;
  }
  if (starts_with_xbus_preamble(path)) {
    // A binary Xbus recording read as CSV would give a header of raw bytes.
    return tl::unexpected(fmt::format("{}: this is a binary Xbus recording (.mtb), not CSV; use --format xbus or "
                                      "--format auto",
                                      path));
  }
  auto r = read_imu_csv(path, o.csv, on_sample);
  if (!r) return tl::unexpected(r.error());
  st.samples = r->rows;
  st.lines = r->lines;
  st.note = fmt::format("{} CSV rows", r->rows);
  return st;
}

}  // namespace stepcal::app

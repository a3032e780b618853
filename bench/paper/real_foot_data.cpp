#include "real_foot_data.hpp"

#include <cmath>
#include <optional>

#include <fmt/core.h>

#include "input/imu_csv_reader.hpp"
#include "stepcal/nav/foot/foot_ins.hpp"
#include "stepcal/nav/gravity.hpp"
#include "stepcal/nav/rotation.hpp"

namespace stepcal::bench {

namespace {

struct Dataset {
  std::string name, file, published;
  app::ImuCsvOptions csv;
  std::optional<double> published_closure_m;
};

std::vector<Dataset> datasets() {
  std::vector<Dataset> d;
  // OpenShoe: no header, no time column; specific force [m/s²], rate [rad/s]; 819.2 Hz clock.
  Dataset os{"OpenShoe figure-8", "foot-ins/openshoe/OpenShoeDataSet.txt",
             "returns to the start (within about 1 cm); about 75–80 m in 62 s", {}, {}};
  os.csv.columns = {"ax", "ay", "az", "gx", "gy", "gz"};
  os.csv.rate_hz = 819.2;
  d.push_back(os);
  // x-io NGIMU: header, time [s], gyro [deg/s], accelerometer [g].
  for (const auto& [walk, published] :
       {std::pair<std::string, std::string>{"short_walk", "closed loop of about 25 m; x-io's own method: final "
                                                          "displacement 82 mm"},
        std::pair<std::string, std::string>{"long_walk", "closed loop of about 60 m; x-io's own method: final "
                                                         "displacement 421 mm"}}) {
    Dataset x{fmt::format("x-io gait tracking, {}", walk == "short_walk" ? "short walk" : "long walk"),
              "foot-ins/xio-gait-tracking/" + walk + ".csv", published, {}, {}};
    x.csv.columns = {"t", "gx", "gy", "gz", "ax", "ay", "az"};
    x.csv.acc_scale = nav::kStandardGravityMps2;
    x.csv.gyr_scale = nav::kRadPerDeg;
    x.published_closure_m = walk == "short_walk" ? 0.082 : 0.421;
    d.push_back(x);
  }
  return d;
}

}  // namespace

tl::expected<std::vector<FootDatasetResult>, std::string> run_foot_datasets(const std::string& data_dir) {
  std::vector<FootDatasetResult> out;
  for (const Dataset& d : datasets()) {
    auto ins = nav::foot::FootIns::create({});
    if (!ins) return tl::unexpected(ins.error().message);
    std::optional<std::string> error;
    std::optional<std::int64_t> first_ns;
    std::int64_t last_ns = 0;
    auto r = app::read_imu_csv(data_dir + "/" + d.file, d.csv, [&](const nav::ImuSample& s) {
      if (!first_ns) first_ns = s.t_ns;
      last_ns = s.t_ns;
      auto p = ins->push(s);
      if (!p) error = p.error().message;
      return p.has_value();
    });
    if (!r) return tl::unexpected(r.error());
    if (error) return tl::unexpected(fmt::format("{}: {}", d.file, *error));
    if (auto f = ins->finish(); !f) return tl::unexpected(fmt::format("{}: {}", d.file, f.error().message));
    const auto s = ins->summary();
    FootDatasetResult res;
    res.name = d.name;
    res.file = d.file;
    res.published = d.published;
    res.published_closure_m = d.published_closure_m;
    res.rate_hz = s.nominal_rate_hz;
    res.strides = s.strides;
    res.path_m = s.distance_m;
    const Eigen::Vector3d dp = s.end_p_n - s.start_p_n;
    res.closure_m = std::hypot(dp.x(), dp.y());
    res.closure_3d_m = dp.norm();
    res.duration_s = static_cast<double>(last_ns - first_ns.value_or(0)) * 1e-9;
    out.push_back(std::move(res));
  }
  return out;
}

}  // namespace stepcal::bench

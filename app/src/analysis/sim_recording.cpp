#include "analysis/sim_recording.hpp"

#include <algorithm>
#include <memory>
#include <span>

#include <fmt/core.h>

#include "exit_codes.hpp"
#include "input/xbus_samples.hpp"
#include "simulated/simulated_pair.hpp"
#include "stepcal/sim/imu_model.hpp"
#include "stepcal/sim/sim_device.hpp"

namespace stepcal::app {

namespace {

constexpr std::uint16_t kRateHz = 100;

std::vector<std::uint8_t> record(const SimulatedRole& role, const sim::ImuTrajectory& trajectory, std::int64_t duration_ns,
                                 std::uint64_t seed) {
  sim::SimulatedImu imu(trajectory, sim::ImuErrorModel::mtw(), seed, role.stream);
  std::vector<std::uint8_t> bytes;
  write_mtb(simulated_device_config(role, &imu, seed, kRateHz), duration_ns,
            [&bytes](std::span<const std::uint8_t> b) { bytes.insert(bytes.end(), b.begin(), b.end()); });
  return bytes;
}

}  // namespace

tl::expected<SimRecording, std::string> simulate_recording(const std::string& route_name, int user_number,
                                                           std::uint64_t seed) {
  auto route = sim::builtin_route(route_name);
  if (!route) return tl::unexpected(route.error().message);
  auto user = sim::user_preset(user_number);
  if (!user) return tl::unexpected(user.error().message);
  sim::WalkOptions options;
  options.seed = seed;
  auto walk = sim::make_walk(*route, *user, options);
  if (!walk) return tl::unexpected(walk.error().message);

  SimRecording r;
  r.name = fmt::format("user {}, {}, seed {}", user_number, route_name, seed);
  r.duration_s = static_cast<double>(walk->duration_ns()) * 1e-9;
  for (const auto& s : walk->strides()) r.true_distance_m += s.length_m;
  r.true_strides = static_cast<int>(walk->strides().size());
  for (const auto& g : walk->gt_points()) {
    nav::eval::GtPoint p;
    p.id = g.id;
    p.p_n = g.position_m;
    p.stop_start_ns = g.stop_start_ns;
    p.stop_end_ns = g.stop_end_ns;
    r.points.push_back(std::move(p));
  }
  r.foot_mtb = record(kSimFoot, walk->foot(), walk->duration_ns(), seed);
  r.pocket_mtb = record(kSimPocket, walk->thigh(), walk->duration_ns(), seed);
  return r;
}

SampleSource mtb_source(const std::string& name, const std::vector<std::uint8_t>& mtb) {
  SampleSource src;
  src.name = name;
  src.read = [name, &mtb](const SampleSink& sink) -> tl::expected<SourceStats, AnalysisError> {
    XbusSampleDecoder decoder(0.0, sink);
    constexpr std::size_t kBlock = 1 << 16;  // as read_imu_mtb reads a file
    for (std::size_t at = 0; at < mtb.size() && !decoder.stopped(); at += kBlock) {
      decoder.feed(std::span(mtb).subspan(at, std::min(kBlock, mtb.size() - at)));
    }
    decoder.finish();
    if (decoder.error()) return tl::unexpected(AnalysisError{kExitBadInput, name + ": " + *decoder.error()});
    const auto stats = decoder.stats();
    return SourceStats{stats.samples, fmt::format("{} MTData2 packets", stats.packets), {}};
  };
  return src;
}

}  // namespace stepcal::app

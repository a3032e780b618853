#include "input/imu_mtb_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include <fmt/core.h>


namespace stepcal::app {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const noexcept {
    if (f != nullptr) std::fclose(f);
  }
};

}  // namespace

tl::expected<ImuMtbStats, std::string> read_imu_mtb(const std::string& path, double rate_hz,
                                                    const std::function<bool(const nav::ImuSample&)>& on_sample) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
  if (!f) return tl::unexpected(fmt::format("{}: cannot open: {}", path, std::strerror(errno)));
  XbusSampleDecoder decoder(rate_hz, on_sample);
  std::vector<std::uint8_t> block(1 << 16);
  while (!decoder.stopped()) {
    const std::size_t n = std::fread(block.data(), 1, block.size(), f.get());
    if (n > 0) decoder.feed(std::span(block).first(n));
    if (n < block.size()) {
      if (std::ferror(f.get()) != 0) return tl::unexpected(fmt::format("{}: read error: {}", path, std::strerror(errno)));
      break;
    }
  }
  decoder.finish();
  if (decoder.error()) return tl::unexpected(fmt::format("{}: {}", path, *decoder.error()));
  const ImuMtbStats stats = decoder.stats();
  if (stats.samples == 0 && !decoder.stopped()) {
    return tl::unexpected(fmt::format("{}: no MTData2 packet with Acceleration and RateOfTurn in {} bytes ({} messages); "
                                      "is it an Xbus log?",
                                      path, stats.bytes, stats.messages));
  }
  return stats;
}

}  // namespace stepcal::app

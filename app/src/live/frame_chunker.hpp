#pragma once
// Cuts one device's received bytes into what a walk stores (storage/walk_recorder.hpp):
// the header (the device's replies of the first handshake: DeviceID, ProductCode,
// FirmwareRev, Configuration, OutputConfiguration, ... up to GoToMeasurementAck), then
// chunks of about `chunk_ns` of device time cut at MTData2 frames.
//
// Feed it every byte read from the port (transport::TeeTransport) and call
// new_connection() whenever the port is (re)opened. MTData2 only counts as measurement
// after a GoToMeasurementAck on the current connection: packets of a device found still
// streaming, and those arriving during a reconnect's handshake, are dropped (counted in
// stale_packets) and never reach the walk. Replies after the header (a reconnect's
// handshake, the GoToConfigAck at the end) go into the chunk stream, as in an .mtb log.
//
// Frames are stored as re-encoded from the parser (byte-identical for valid frames);
// bytes that are not part of a valid frame are skipped, as the session skips them.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"
#include "stepcal/xbus/unwrap.hpp"

namespace stepcal::app {

struct RawChunk {
  std::int64_t first_device_ns = 0, last_device_ns = 0;  // unwrapped SampleTimeFine
  std::int64_t samples = 0;       // MTData2 frames in it
  std::int64_t lost_samples = 0;  // PacketCounter gaps before them (within a measurement period)
  std::vector<std::uint8_t> bytes;
};

struct FrameChunkerOptions {
  std::int64_t chunk_ns = 1'000'000'000;  // device time per chunk
  // > 0: MTData2 more than this after the first stored sample is not stored (--duration).
  std::int64_t max_span_ns = 0;
};

struct FrameChunkerStats {
  std::int64_t samples = 0, lost_samples = 0;  // stored
  std::int64_t stale_packets = 0;               // MTData2 outside a measurement period
  std::int64_t beyond_span = 0;                 // MTData2 after max_span_ns
  std::int64_t without_time = 0;                // MTData2 without SampleTimeFine (stored, untimed)
  std::optional<std::int64_t> first_device_ns, last_device_ns;
};

class FrameChunker {
 public:
  explicit FrameChunker(FrameChunkerOptions options = {});

  // A new connection: the parser starts afresh and MTData2 is stale until the next
  // GoToMeasurementAck.
  void new_connection();
  void feed(std::span<const std::uint8_t> bytes);

  // The header is complete once the first GoToMeasurementAck has been seen.
  [[nodiscard]] bool header_complete() const noexcept { return header_complete_; }
  [[nodiscard]] const std::vector<std::uint8_t>& header() const noexcept { return header_; }
  // Chunks that are closed (a later MTData2 began the next one), oldest first.
  std::vector<RawChunk> take_chunks();
  // Closes the chunk in progress (end of the walk, or a disconnect: what arrived is
  // then stored now rather than when the device comes back). Empty if none.
  std::optional<RawChunk> flush();
  // max_span_ns of data stored.
  [[nodiscard]] bool span_complete() const noexcept { return span_complete_; }
  [[nodiscard]] const FrameChunkerStats& stats() const noexcept { return stats_; }

 private:
  void on_message(const xbus::MessageView& m);
  void on_data(const xbus::MessageView& m);

  FrameChunkerOptions options_;
  xbus::Parser parser_;
  xbus::Packet packet_;
  xbus::SampleTimeUnwrapper time_;
  xbus::Unwrapper counter_{xbus::kPacketCounterWrap};
  std::optional<std::int64_t> last_counter_;
  bool measuring_ = false;
  bool header_complete_ = false;
  bool span_complete_ = false;
  std::vector<std::uint8_t> header_;
  std::vector<std::uint8_t> pending_;  // replies after the header while no chunk is open
  std::optional<RawChunk> open_;
  std::vector<RawChunk> closed_;
  FrameChunkerStats stats_;
};

}  // namespace stepcal::app

// FrameChunker: the header is the first handshake's replies, stale MTData2 (a device found
// streaming, a reconnect's handshake) never reaches the walk, chunks hold about a second
// of device time cut at frame starts, losses are counted per measurement period, and
// --duration's span limit stops storing.
#include <doctest/doctest.h>

#include <cstdint>
#include <vector>

#include "live/frame_chunker.hpp"
#include "stepcal/xbus/frame.hpp"
#include "stepcal/xbus/messages.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"

using namespace stepcal;
using Bytes = std::vector<std::uint8_t>;

namespace {

constexpr std::int64_t kTickNs = 100'000;  // SampleTimeFine: 10 kHz

void frame(Bytes& out, std::uint8_t mid, const Bytes& payload = {}) {
  REQUIRE(xbus::append_frame(out, xbus::kBidMaster, mid, payload));
}

// An MTData2 frame at 100 Hz: sample k has counter k and time k * 10 ms (+ start).
void data(Bytes& out, std::uint32_t k, std::uint32_t start_ticks = 0) {
  xbus::Packet p;
  p.packet_counter = static_cast<std::uint16_t>(k);
  p.sample_time_fine = start_ticks + k * 100;
  p.acc_mps2 = xbus::Floats<3>{{0.0, 0.0, 9.81}};
  Bytes payload;
  REQUIRE(xbus::encode_mtdata2(p, payload));
  frame(out, xbus::kMidMTData2, payload);
}

std::int64_t count_mid(const Bytes& bytes, std::uint8_t mid) {
  xbus::Parser parser;
  std::int64_t n = 0;
  parser.feed(bytes, [&](const xbus::MessageView& m) { n += m.mid == mid ? 1 : 0; });
  return n;
}

Bytes handshake() {
  Bytes b;
  frame(b, xbus::mid::go_to_config_ack);
  frame(b, xbus::mid::device_id, {0x00, 0xB4, 0x2A, 0x01});
  frame(b, xbus::mid::go_to_measurement_ack);
  return b;
}

}  // namespace

TEST_CASE("frame chunker: a device found streaming; header, one-second chunks, flush") {
  app::FrameChunker c;
  c.new_connection();
  Bytes stale;
  for (std::uint32_t k = 0; k < 50; ++k) data(stale, 60000 + k);  // streaming before the handshake
  c.feed(stale);
  CHECK_FALSE(c.header_complete());
  const Bytes hs = handshake();
  // Byte by byte through the handshake: frames split over reads.
  for (std::uint8_t byte : hs) c.feed(std::span(&byte, 1));
  REQUIRE(c.header_complete());
  CHECK(c.header() == hs);  // replies only, as received
  CHECK(count_mid(c.header(), xbus::kMidMTData2) == 0);
  CHECK(c.stats().stale_packets == 50);

  Bytes walk;
  for (std::uint32_t k = 0; k < 250; ++k) data(walk, k);  // 2.5 s
  c.feed(walk);
  auto closed = c.take_chunks();
  REQUIRE(closed.size() == 2);
  CHECK(closed[0].samples == 100);
  CHECK(closed[0].first_device_ns == 0);
  CHECK(closed[0].last_device_ns == 99 * 100 * kTickNs);
  CHECK(closed[1].first_device_ns == 100 * 100 * kTickNs);
  CHECK(c.take_chunks().empty());
  // The end: GoToConfigAck belongs to the last chunk.
  Bytes end;
  frame(end, xbus::mid::go_to_config_ack);
  c.feed(end);
  auto last = c.flush();
  REQUIRE(last);
  CHECK(last->samples == 50);
  CHECK(count_mid(last->bytes, xbus::mid::go_to_config_ack) == 1);
  CHECK_FALSE(c.flush());
  // The chunks are the walk's bytes exactly.
  Bytes joined;
  for (const auto& ch : closed) joined.insert(joined.end(), ch.bytes.begin(), ch.bytes.end());
  joined.insert(joined.end(), last->bytes.begin(), last->bytes.end() - static_cast<std::ptrdiff_t>(end.size()));
  CHECK(joined == walk);
  CHECK(c.stats().samples == 250);
  CHECK(c.stats().lost_samples == 0);
}

TEST_CASE("frame chunker: losses, a reconnect's stale packets, and the span limit") {
  app::FrameChunkerOptions o;
  o.max_span_ns = 3'000'000'000;
  app::FrameChunker c(o);
  c.new_connection();
  c.feed(handshake());
  Bytes b;
  for (std::uint32_t k = 0; k < 100; ++k) {
    if (k % 10 != 3) data(b, k);  // every tenth packet lost
  }
  c.feed(b);
  CHECK(c.stats().lost_samples == 10);
  CHECK(c.stats().samples == 90);

  // Disconnected: the partial chunk is stored now; then the port reopens and the device,
  // still streaming with its own counter, sends data before the new handshake ends.
  REQUIRE(c.flush());
  c.new_connection();
  Bytes again;
  data(again, 500, 20000);
  frame(again, xbus::mid::go_to_measurement_ack);
  for (std::uint32_t k = 0; k < 400; ++k) data(again, k, 20000);  // restarts at counter 0, 2 s on
  c.feed(again);
  CHECK(c.stats().stale_packets == 1);
  CHECK(c.stats().lost_samples == 10);  // a new period: the counter restart is no loss
  // 3 s from the first stored sample: 1 s before and 1 s after the reconnect (t 2..3 s).
  CHECK(c.span_complete());
  CHECK(c.stats().samples == 90 + 100);
  CHECK(c.stats().beyond_span == 300);
  auto chunks = c.take_chunks();
  auto last = c.flush();
  REQUIRE(last);
  CHECK(count_mid(last->bytes, xbus::mid::go_to_measurement_ack) + (chunks.empty() ? 0 : count_mid(chunks.front().bytes, xbus::mid::go_to_measurement_ack)) == 1);
}

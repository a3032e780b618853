// BytePipe: ordering, timeouts, EOF, close from another thread, back-pressure, a
// producer/consumer pair of threads; and SimServer serving simulated devices over it
// (as fast as the reader consumes, and in real time).
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <thread>
#include <vector>

#include "stepcal/sim/sim_bus.hpp"
#include "stepcal/sim/sim_device.hpp"
#include "stepcal/sim/sim_server.hpp"
#include "stepcal/transport/byte_pipe.hpp"
#include "stepcal/xbus/messages.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"

using namespace stepcal;
using namespace std::chrono_literals;
using transport::BytePipeEnd;
using transport::PipeError;
using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::int64_t s = 1'000'000'000;

std::pair<BytePipeEnd, BytePipeEnd> pipe_pair(std::size_t capacity = 64 * 1024) {
  auto p = transport::make_byte_pipe(capacity);
  REQUIRE(p.has_value());
  return std::move(*p);
}

Bytes read_exactly(BytePipeEnd& e, std::size_t n, std::chrono::milliseconds timeout = 2000ms) {
  Bytes out(n);
  std::size_t got = 0;
  const auto deadline = Clock::now() + timeout;
  while (got < n && Clock::now() < deadline) {
    auto r = e.read(std::span<std::uint8_t>(out.data() + got, n - got), 100ms);
    REQUIRE(r.has_value());
    got += *r;
  }
  out.resize(got);
  return out;
}

// Gravity plus a sinusoid (the real sensor model lives elsewhere).
class TestSource : public sim::ImuSource {
 public:
  explicit TestSource(std::int64_t duration_ns) : duration_(duration_ns) {}
  sim::ImuSample measure(std::int64_t t_ns, std::int64_t dt_ns) override {
    sim::ImuSample x;
    x.t_ns = t_ns;
    const double t = static_cast<double>(t_ns) * 1e-9;
    x.acc_mps2 = {0.3 * std::sin(6.0 * t), 0.0, 9.81};
    x.gyr_radps = {0.0, 0.1 * std::cos(6.0 * t), 0.0};
    x.mag_au = {0.0, 0.4, -0.3};
    x.delta_v_mps = x.acc_mps2 * static_cast<double>(dt_ns) * 1e-9;
    return x;
  }
  [[nodiscard]] std::int64_t duration_ns() const override { return duration_; }

 private:
  std::int64_t duration_;
};

Bytes frame_of(const xbus::Message& m) { return *xbus::encode_frame(m); }

// A host on a BytePipe end: sends requests, collects what comes back.
struct PipeHost {
  explicit PipeHost(BytePipeEnd& e) : end(e) {}
  BytePipeEnd& end;
  xbus::Parser parser;
  Bytes buf = Bytes(8192);
  std::vector<xbus::Message> seen;  // non-MTData2 messages
  std::vector<xbus::Packet> packets;
  std::vector<std::uint8_t> packet_bids;
  bool eof = false;

  void send(const xbus::Message& m) {
    const Bytes f = frame_of(m);
    REQUIRE(end.write(f, 1000ms).value() == f.size());
  }
  // Reads for up to `timeout`, stops early when `until` says so.
  template <class Pred>
  bool pump(std::chrono::milliseconds timeout, Pred until) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      auto r = end.read(buf, 20ms);
      if (!r) {
        eof = true;
        return until();
      }
      parser.feed(std::span<const std::uint8_t>(buf.data(), *r), [&](const xbus::MessageView& m) {
        if (m.mid == xbus::mid::mtdata2) {
          packets.push_back(*xbus::decode_mtdata2(m.payload));
          packet_bids.push_back(m.bid);
        } else {
          seen.emplace_back(m);
        }
      });
      if (until()) return true;
    }
    return until();
  }
  bool wait_for(std::uint8_t mid, std::chrono::milliseconds timeout = 2000ms) {
    const std::size_t from = seen.size();
    return pump(timeout, [&] {
      for (std::size_t i = from; i < seen.size(); ++i)
        if (seen[i].mid == mid) return true;
      return false;
    });
  }
};

}  // namespace

TEST_CASE("byte pipe: bytes arrive in order, both directions") {
  auto [a, b] = pipe_pair();
  Bytes sent;
  for (int i = 0; i < 1000; ++i) sent.push_back(static_cast<std::uint8_t>(i * 7));
  REQUIRE(a.write(std::span<const std::uint8_t>(sent.data(), 300)).value() == 300);
  REQUIRE(a.write(std::span<const std::uint8_t>(sent.data() + 300, 700)).value() == 700);
  CHECK(b.available() == 1000);
  CHECK(a.unread_by_peer() > 0);
  CHECK(read_exactly(b, 1000) == sent);
  CHECK(a.unread_by_peer() == 0);
  const Bytes back{1, 2, 3};
  REQUIRE(b.write(back).value() == 3);
  CHECK(read_exactly(a, 3) == back);
}

TEST_CASE("byte pipe: non-blocking read and read timeouts") {
  auto [a, b] = pipe_pair();
  Bytes buf(16);
  auto t0 = Clock::now();
  CHECK(b.try_read(buf).value() == 0);
  CHECK(Clock::now() - t0 < 20ms);
  t0 = Clock::now();
  CHECK(b.read(buf, 60ms).value() == 0);
  const auto waited = Clock::now() - t0;
  CHECK(waited >= 55ms);
  CHECK(waited < 1000ms);
  // Data that arrives during the wait ends it early.
  std::thread writer([&a_end = a] {
    std::this_thread::sleep_for(30ms);
    const Bytes x{42};
    (void)a_end.write(x);
  });
  t0 = Clock::now();
  auto r = b.read(buf, 2000ms);
  writer.join();
  CHECK(r.value() == 1);
  CHECK(buf[0] == 42);
  CHECK(Clock::now() - t0 < 1000ms);
}

TEST_CASE("byte pipe: close propagates EOF after the data, writes fail") {
  auto [a, b] = pipe_pair();
  const Bytes x{1, 2, 3, 4};
  REQUIRE(a.write(x).value() == 4);
  a.close();
  CHECK_FALSE(a.is_open());
  CHECK(read_exactly(b, 4) == x);  // what was sent before the close still arrives
  Bytes buf(8);
  auto r = b.read(buf, 100ms);
  REQUIRE_FALSE(r.has_value());
  CHECK(r.error().kind == PipeError::Kind::closed);
  auto w = b.write(x, 100ms);
  REQUIRE_FALSE(w.has_value());
  CHECK(w.error().kind == PipeError::Kind::closed);
  CHECK(a.read(buf, 0ms).error().kind == PipeError::Kind::closed);  // this end is closed too
  a.close();  // idempotent

  // Destroying an end is a close.
  auto [c, d] = pipe_pair();
  { BytePipeEnd gone = std::move(c); }
  CHECK(d.read(buf, 500ms).error().kind == PipeError::Kind::closed);
}

TEST_CASE("byte pipe: close from another thread wakes a blocked reader") {
  auto [a, b] = pipe_pair();
  std::atomic<bool> done{false};
  PipeError::Kind kind = PipeError::Kind::io;
  std::thread reader([&b_end = b, &done, &kind] {
    Bytes buf(8);
    auto r = b_end.read(buf);  // forever
    if (!r) kind = r.error().kind;
    done = true;
  });
  std::this_thread::sleep_for(50ms);
  CHECK_FALSE(done.load());
  b.close();
  reader.join();
  CHECK(done.load());
  CHECK(kind == PipeError::Kind::closed);
  (void)a;
}

TEST_CASE("byte pipe: bounded — a write times out when nobody reads") {
  auto [a, b] = pipe_pair(4096);
  const Bytes big(4 * 1024 * 1024, 0x55);
  const auto t0 = Clock::now();
  auto w = a.write(big, 100ms);
  REQUIRE(w.has_value());
  CHECK(*w < big.size());
  CHECK(*w >= 1024);
  CHECK(Clock::now() - t0 >= 90ms);
  CHECK(b.available() == *w);
  // Non-blocking write of more: nothing fits.
  CHECK(a.write(big, 0ms).value() == 0);
}

TEST_CASE("byte pipe: producer and consumer threads, 8 MiB through 4 KiB") {
  auto [a, b] = pipe_pair(4096);
  constexpr std::size_t total = 8 * 1024 * 1024;
  std::thread producer([&a_end = a] {
    Bytes chunk;
    std::size_t sent = 0;
    std::uint32_t x = 12345;
    while (sent < total) {
      x = x * 1103515245U + 12345U;
      const std::size_t n = std::min<std::size_t>(1 + (x >> 16) % 3000, total - sent);
      chunk.resize(n);
      for (std::size_t i = 0; i < n; ++i) chunk[i] = static_cast<std::uint8_t>((sent + i) * 31 + ((sent + i) >> 11));
      REQUIRE(a_end.write(chunk).value() == n);
      sent += n;
    }
    a_end.close();
  });
  std::size_t got = 0;
  bool ordered = true;
  Bytes buf(1500);
  const auto t0 = Clock::now();
  for (;;) {
    auto r = b.read(buf, 2000ms);
    if (!r) {
      CHECK(r.error().kind == PipeError::Kind::closed);
      break;
    }
    for (std::size_t i = 0; i < *r; ++i) {
      ordered = ordered && buf[i] == static_cast<std::uint8_t>((got + i) * 31 + ((got + i) >> 11));
    }
    got += *r;
  }
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  producer.join();
  CHECK(got == total);
  CHECK(ordered);
  MESSAGE("byte pipe throughput: " << static_cast<double>(total) / secs / 1e6 << " MB/s");
}

// ---------------------------------------------------------------------------------
// SimServer over BytePipe

TEST_CASE("sim server, as fast as read: handshake, 60 s of data, zero loss, walk end") {
  auto [dev_end, host_end] = pipe_pair(16 * 1024);
  TestSource src(60 * s);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.power_up = sim::PowerUp::measurement;  // found streaming
  c.baud = 921600;
  sim::SimDevice dev(c);
  sim::SimServerOptions opt;
  opt.pace = sim::Pace::as_fast_as_read;
  sim::SimServer server({sim::SimLink{dev_end.native_handle(), &dev, "foot", {}, [&e = dev_end] {
                           return e.unread_by_peer();
                         }, {}}},
                        opt);
  tl::expected<sim::SimServerReport, std::string> report;
  std::thread th([&] { report = server.run(); });

  PipeHost host{host_end};
  // Found streaming: data already flows.
  CHECK(host.pump(2000ms, [&] { return host.packets.size() >= 10; }));
  // Handshake: GoToConfig (retried), configuration, measurement.
  bool in_config = false;
  for (int i = 0; i < 20 && !in_config; ++i) {
    host.send(xbus::go_to_config());
    in_config = host.wait_for(xbus::mid::go_to_config_ack, 100ms);
  }
  REQUIRE(in_config);
  host.send(xbus::req_did());
  REQUIRE(host.wait_for(xbus::mid::device_id));
  const std::vector<xbus::OutputConfigEntry> cfg{{xbus::xdi::packet_counter, 0xFFFF},
                                                 {xbus::xdi::sample_time_fine, 0xFFFF},
                                                 {xbus::xdi::acceleration, 100},
                                                 {xbus::xdi::rate_of_turn, 100},
                                                 {xbus::xdi::magnetic_field, 100}};
  host.send(*xbus::set_output_configuration(cfg));
  REQUIRE(host.wait_for(xbus::mid::output_configuration_ack));
  host.packets.clear();
  const auto t0 = Clock::now();
  host.send(xbus::go_to_measurement());
  REQUIRE(host.wait_for(xbus::mid::go_to_measurement_ack));
  // Read to the end of the walk: the server stops and closes nothing, so wait for
  // the last packet (t = 60 s).
  host.pump(15000ms, [&] {
    return !host.packets.empty() && *host.packets.back().sample_time_fine == 600000;
  });
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  th.join();
  REQUIRE(report.has_value());
  CHECK(report->reason == sim::StopReason::walk_finished);
  CHECK(report->walk_ns >= 60 * s);
  REQUIRE(host.packets.size() > 5000);
  std::size_t gaps = 0;
  for (std::size_t i = 1; i < host.packets.size(); ++i) {
    gaps += static_cast<std::uint16_t>(*host.packets[i].packet_counter - *host.packets[i - 1].packet_counter) != 1;
    CHECK(*host.packets[i].sample_time_fine - *host.packets[i - 1].sample_time_fine == 100);
  }
  CHECK(gaps == 0);
  CHECK(host.parser.stats().checksum_errors == 0);
  CHECK(report->links[0].bytes_dropped == 0);
  const double walk_s = static_cast<double>(host.packets.size()) / 100.0;
  MESSAGE("as-fast-as-read: " << walk_s << " s of walk in " << secs << " s wall (" << walk_s / secs
                              << "x real time), " << static_cast<double>(report->links[0].bytes_out) / secs
                              << " B/s, max buffered " << report->links[0].max_buffered << " B");
  CHECK(secs < walk_s);  // faster than real time
}

TEST_CASE("sim server, as fast as read: a slow reader slows the walk, nothing is lost") {
  auto [dev_end, host_end] = pipe_pair(4096);
  TestSource src(600 * s);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.power_up = sim::PowerUp::measurement;
  sim::SimDevice dev(c);
  sim::SimServerOptions opt;
  opt.pace = sim::Pace::as_fast_as_read;
  opt.max_buffered_bytes = 2048;
  sim::SimServer server({sim::SimLink{dev_end.native_handle(), &dev, "foot", {}, {}, {}}}, opt);
  std::thread th([&] { (void)server.run(); });
  // Read nothing for 300 ms: the walk clock must stop after a bounded amount.
  std::this_thread::sleep_for(300ms);
  const std::int64_t walk_stalled = server.walk_ns();
  std::this_thread::sleep_for(200ms);
  CHECK(server.walk_ns() == walk_stalled);
  // 4 KiB of kernel buffer + 2 KiB in the server + one step: about 100 packets (69 B).
  CHECK(walk_stalled < 3 * s);
  PipeHost host{host_end};
  host.pump(300ms, [] { return false; });
  CHECK(server.walk_ns() > walk_stalled);
  server.request_stop();
  th.join();
  REQUIRE(host.packets.size() > 50);
  for (std::size_t i = 1; i < host.packets.size(); ++i) {
    CHECK(static_cast<std::uint16_t>(*host.packets[i].packet_counter - *host.packets[i - 1].packet_counter) == 1);
  }
}

TEST_CASE("sim server, real time: two devices on two pipes share one clock") {
  auto [foot_dev, foot_host] = pipe_pair();
  auto [pocket_dev, pocket_host] = pipe_pair();
  TestSource foot_src(1 * s), pocket_src(1 * s);
  sim::SimDeviceConfig fc;
  fc.source = &foot_src;
  fc.device_id = 0x00B40F00;
  sim::SimDeviceConfig pc = fc;
  pc.source = &pocket_src;
  pc.device_id = 0x00B40B00;
  sim::SimDevice foot(fc), pocket(pc);  // power-up: WakeUp, 500 ms, then streaming
  sim::SimServerOptions opt;  // real time
  sim::SimServer server({sim::SimLink{foot_dev.native_handle(), &foot, "foot", {}, {}, {}},
                         sim::SimLink{pocket_dev.native_handle(), &pocket, "pocket", {}, {}, {}}},
                        opt);
  tl::expected<sim::SimServerReport, std::string> report;
  const auto t0 = Clock::now();
  std::thread th([&] { report = server.run(); });
  th.join();  // the walk is 1 s; nobody reads (the pipes buffer it)
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  REQUIRE(report.has_value());
  CHECK(report->reason == sim::StopReason::walk_finished);
  CHECK(secs >= 0.95);
  CHECK(secs < 5.0);
  PipeHost fh{foot_host}, ph{pocket_host};
  fh.pump(300ms, [] { return false; });
  ph.pump(300ms, [] { return false; });
  REQUIRE(fh.seen.size() >= 3);
  CHECK(fh.seen[0].mid == xbus::mid::wake_up);
  CHECK(fh.seen[1].mid == xbus::mid::configuration);
  CHECK(fh.seen[2].mid == xbus::mid::emts_data);
  REQUIRE(fh.packets.size() == 50);  // 510 ms … 1000 ms at 100 Hz
  REQUIRE(ph.packets.size() == fh.packets.size());
  for (std::size_t i = 0; i < fh.packets.size(); ++i) {
    CHECK(*fh.packets[i].sample_time_fine == *ph.packets[i].sample_time_fine);
  }
}

TEST_CASE("sim server: a bus on one pipe; stop request; EOF ends the server") {
  auto [dev_end, host_end] = pipe_pair();
  TestSource foot_src(3600 * s), pocket_src(3600 * s);
  sim::SimDeviceConfig fc;
  fc.source = &foot_src;
  sim::SimDeviceConfig pc;
  pc.source = &pocket_src;
  sim::SimBus bus({}, {fc, pc});
  sim::SimServerOptions opt;
  opt.pace = sim::Pace::as_fast_as_read;
  sim::SimServer server({sim::SimLink{dev_end.native_handle(), &bus, "bus", {}, {}, {}}}, opt);
  tl::expected<sim::SimServerReport, std::string> report;
  std::thread th([&] { report = server.run(); });
  PipeHost host{host_end};
  REQUIRE(host.wait_for(xbus::mid::wake_up));
  host.send(xbus::wake_up_ack());
  host.send(xbus::req_did(xbus::kBidBroadcast));
  REQUIRE(host.pump(2000ms, [&] { return host.seen.size() >= 3; }));
  CHECK(host.seen[1].bid == 1);
  CHECK(host.seen[2].bid == 2);
  host.send(xbus::go_to_measurement());
  host.pump(500ms, [&] { return host.packets.size() >= 200; });
  CHECK(host.packets.size() >= 200);
  std::size_t ones = 0;
  for (auto b : host.packet_bids) ones += b == 1;
  CHECK(ones * 2 == doctest::Approx(static_cast<double>(host.packet_bids.size())).epsilon(0.02).scale(0));
  // Stop from another thread (the same call a signal handler makes).
  server.request_stop();
  th.join();
  REQUIRE(report.has_value());
  CHECK(report->reason == sim::StopReason::stopped);

  // EOF: the host closes its end → the server ends.
  auto [d2, h2] = pipe_pair();
  sim::SimDevice dev(fc);
  sim::SimServer server2({sim::SimLink{d2.native_handle(), &dev, "foot", {}, {}, {}}}, {});
  tl::expected<sim::SimServerReport, std::string> report2;
  std::thread th2([&] { report2 = server2.run(); });
  std::this_thread::sleep_for(100ms);
  h2.close();
  th2.join();
  REQUIRE(report2.has_value());
  CHECK(report2->reason == sim::StopReason::links_closed);
  CHECK(report2->links[0].closed);
}

TEST_CASE("sim server: request_stop before run, and the external stop flag") {
  auto [d, h] = pipe_pair();
  TestSource src(3600 * s);
  sim::SimDeviceConfig c;
  c.source = &src;
  sim::SimDevice dev(c);
  {
    sim::SimServer server({sim::SimLink{d.native_handle(), &dev, "foot", {}, {}, {}}}, {});
    server.request_stop();
    auto r = server.run();
    REQUIRE(r.has_value());
    CHECK(r->reason == sim::StopReason::stopped);
  }
  std::atomic<bool> flag{false};
  sim::SimServerOptions opt;
  opt.stop_flag = &flag;
  sim::SimServer server({sim::SimLink{d.native_handle(), &dev, "foot", {}, {}, {}}}, opt);
  tl::expected<sim::SimServerReport, std::string> r;
  std::thread th([&] { r = server.run(); });
  std::this_thread::sleep_for(100ms);
  const auto t0 = Clock::now();
  flag = true;
  th.join();
  CHECK(Clock::now() - t0 < 500ms);
  REQUIRE(r.has_value());
  CHECK(r->reason == sim::StopReason::stopped);
  (void)h;
}

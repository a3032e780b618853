// The raw log (writer, validating reader, plain raw files), RecordingTransport (pass-
// through with a tee, flushed on a timer, disk-full tolerant) and ReplayTransport
// (recorded chunks, recorded pace with a speed factor, EOF → disconnected, checked
// writes), and real captures replayed in random chunks into the Xbus parser.
#include <doctest/doctest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "asio_wait.hpp"
#include "run_command.hpp"
#include "stepcal/transport/byte_pipe.hpp"
#include "stepcal/transport/fd_transport.hpp"
#include "stepcal/transport/pty.hpp"
#include "stepcal/transport/raw_log.hpp"
#include "stepcal/transport/recording_transport.hpp"
#include "stepcal/transport/replay_transport.hpp"
#include "stepcal/transport/serial_transport.hpp"
#include "stepcal/xbus/parser.hpp"
#include "test_paths.hpp"

using namespace stepcal;
using namespace std::chrono_literals;
using stepcal::test::run_until;
using transport::RawLogReader;
using transport::RawLogReaderOptions;
using transport::RawLogWriter;
using transport::RawLogWriterOptions;
using transport::RawRecordKind;
using transport::ReplayOptions;
using transport::ReplayTransport;
using transport::TransportErrc;
using Bytes = std::vector<std::uint8_t>;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::int64_t kMs = 1'000'000;

// A temp file removed at the end of the test.
struct TempFile {
  std::string path = stepcal::test::make_temp_file(".rawlog");
  ~TempFile() { std::remove(path.c_str()); }
};

Bytes file_bytes(const std::string& path) { return stepcal::test::read_bytes(path); }
void write_file(const std::string& path, const Bytes& b) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes pattern(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Bytes b(n);
  for (auto& x : b) x = static_cast<std::uint8_t>(rng());
  return b;
}

struct Rec {
  std::int64_t t_ns;
  RawRecordKind kind;
  Bytes bytes;
};

// Writes a log with the given records (times absolute) and start time.
void write_log(const std::string& path, const std::vector<Rec>& recs, std::int64_t start_ns = 1000 * kMs) {
  RawLogWriterOptions o;
  o.name = "synthetic";
  o.start_monotonic_ns = start_ns;
  o.start_wall_ns = 1'700'000'000'000'000'000;
  auto w = RawLogWriter::create(path, o);
  REQUIRE_MESSAGE(w.has_value(), (w ? std::string() : w.error().message));
  for (const auto& r : recs) w->append(r.t_ns, r.kind, r.bytes);
  w->close();
  REQUIRE_FALSE(w->error().has_value());
}

std::unique_ptr<ReplayTransport> open_replay(boost::asio::io_context& io, const std::string& path,
                                             const ReplayOptions& o = {}) {
  auto t = ReplayTransport::open(io.get_executor(), path, o);
  REQUIRE_MESSAGE(t.has_value(), (t ? std::string() : t.error().message));
  return std::move(*t);
}

// Reads until an error; records each chunk and when it arrived.
struct Drain {
  transport::Transport& t;
  std::vector<Bytes> chunks;
  std::vector<Clock::time_point> at;
  std::error_code error;
  bool done = false;
  std::vector<std::uint8_t> buf;
  std::function<std::size_t()> next_size;

  Drain(transport::Transport& tr, std::size_t size, std::function<std::size_t()> sizes = {})
      : t(tr), buf(size), next_size(std::move(sizes)) {
    start();
  }
  void start() {
    const std::size_t n = next_size ? next_size() : buf.size();
    t.async_read_some(std::span<std::uint8_t>(buf.data(), n), [this](std::error_code ec, std::size_t got) {
      if (ec) {
        error = ec;
        done = true;
        return;
      }
      at.push_back(Clock::now());
      chunks.emplace_back(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(got));
      start();
    });
  }
  [[nodiscard]] Bytes all() const {
    Bytes b;
    for (const auto& c : chunks) b.insert(b.end(), c.begin(), c.end());
    return b;
  }
};

}  // namespace

// ---- the raw log format ---------------------------------------------------------------

TEST_CASE("raw log: header and records round-trip; the layout is the documented one") {
  TempFile f;
  RawLogWriterOptions o;
  o.name = "/dev/ttyUSB0";
  o.start_monotonic_ns = 5 * kMs;
  o.start_wall_ns = 1'700'000'000'123'456'789;
  const Bytes big = pattern(100'000, 1);
  {
    auto w = RawLogWriter::create(f.path, o);
    REQUIRE(w.has_value());
    w->append(6 * kMs, RawRecordKind::rx, Bytes{0xFA, 0xFF, 0x3E, 0x00, 0xC3});
    w->append(7 * kMs, RawRecordKind::tx, Bytes{0xFA, 0xFF, 0x3F, 0x00, 0xC2});
    w->append(7 * kMs, RawRecordKind::note, Bytes{'h', 'i'});
    w->append(8 * kMs, RawRecordKind::rx, big);  // past buffer_bytes: written at once
    CHECK(w->pending_bytes() == 0);
    w->append(4 * kMs, RawRecordKind::rx, Bytes{});  // an earlier time is clamped
    CHECK(w->pending_bytes() > 0);
    w->close();
    CHECK(w->records_written() == 5);
    CHECK_FALSE(w->error().has_value());
  }
  const Bytes raw = file_bytes(f.path);
  // docs/raw-log.md: magic, u16 version, u16 header size, u32 flags, i64 start times,
  // u16 name length, name, u32 CRC; then t_ns i64, kind u8, length u32, bytes.
  REQUIRE(raw.size() > 50);
  CHECK(std::equal(raw.begin(), raw.begin() + 8, std::begin(transport::kRawLogMagic)));
  CHECK(raw[8] == 1);
  CHECK(raw[9] == 0);
  const auto header_size = static_cast<std::size_t>(raw[10] | (raw[11] << 8));
  CHECK(header_size == 34 + o.name.size() + 4);
  CHECK(raw[12] == 1);  // writes recorded
  CHECK(raw[32] == o.name.size());
  CHECK(std::string(raw.begin() + 34, raw.begin() + 34 + static_cast<std::ptrdiff_t>(o.name.size())) == o.name);
  CHECK(raw[header_size] == static_cast<std::uint8_t>((6 * kMs) & 0xFF));  // t_ns, little-endian
  CHECK(raw[header_size + 8] == 0);                                         // kind rx
  CHECK(raw[header_size + 9] == 5);                                         // length
  CHECK(raw.size() == header_size + 5 * 13 + 5 + 5 + 2 + big.size());

  auto c = transport::read_raw_log(f.path);
  REQUIRE(c.has_value());
  CHECK(c->format == transport::RawLogFormat::log);
  CHECK_FALSE(c->error.has_value());
  CHECK(c->header.version == 1);
  CHECK(c->header.writes_recorded());
  CHECK(c->header.name == "/dev/ttyUSB0");
  CHECK(c->header.start_monotonic_ns == 5 * kMs);
  CHECK(c->header.start_wall_ns == 1'700'000'000'123'456'789);
  REQUIRE(c->records.size() == 5);
  CHECK(c->records[0].t_ns == 6 * kMs);
  CHECK(c->records[0].offset == header_size);
  CHECK(c->records[0].bytes == Bytes{0xFA, 0xFF, 0x3E, 0x00, 0xC3});
  CHECK(c->records[1].kind == RawRecordKind::tx);
  CHECK(c->records[2].kind == RawRecordKind::note);
  CHECK(c->records[3].bytes == big);
  CHECK(c->records[4].t_ns == 8 * kMs);  // clamped, never backwards
  CHECK(c->records[4].bytes.empty());
}

TEST_CASE("raw log: a damaged header is bad_log; a plain file is one untimed stream") {
  TempFile f;
  write_log(f.path, {{1001 * kMs, RawRecordKind::rx, {1, 2, 3}}});
  const Bytes good = file_bytes(f.path);

  auto expect_bad = [&](const Bytes& b, const std::string& what, RawLogReaderOptions o = {}) {
    write_file(f.path, b);
    auto r = RawLogReader::open(f.path, o);
    REQUIRE_FALSE(r.has_value());
    CHECK(r.error().code == TransportErrc::bad_log);
    CHECK_MESSAGE(r.error().message.find(what) != std::string::npos, r.error().message);
    CHECK(r.error().message.find(f.path) != std::string::npos);
  };
  Bytes b = good;
  b[20] ^= 0x01;  // a start-time bit
  expect_bad(b, "CRC");
  b = good;
  b[8] = 2;  // a version from the future
  expect_bad(b, "version 2");
  b = good;
  b[10] = 3;  // header size smaller than its fields
  expect_bad(b, "header size");
  expect_bad(Bytes(good.begin(), good.begin() + 20), "truncated");
  b = good;
  b[1] = 'X';  // a damaged magic, when a log is required
  RawLogReaderOptions need_log;
  need_log.expect = RawLogReaderOptions::Expect::log;
  expect_bad(b, "magic", need_log);

  // Without the magic the bytes are data: a plain capture, in plain_chunk_bytes pieces.
  const Bytes capture = pattern(10'000, 2);
  write_file(f.path, capture);
  RawLogReaderOptions o;
  o.plain_chunk_bytes = 4096;
  auto c = transport::read_raw_log(f.path, o);
  REQUIRE(c.has_value());
  CHECK(c->format == transport::RawLogFormat::plain);
  CHECK_FALSE(c->error.has_value());
  REQUIRE(c->records.size() == 3);
  Bytes joined;
  for (const auto& r : c->records) {
    CHECK_FALSE(r.t_ns.has_value());
    CHECK(r.kind == RawRecordKind::rx);
    joined.insert(joined.end(), r.bytes.begin(), r.bytes.end());
  }
  CHECK(joined == capture);
  CHECK(c->records[2].bytes.size() == 10'000 - 2 * 4096);
  // Expect::plain takes even a log as bytes.
  write_file(f.path, good);
  RawLogReaderOptions plain;
  plain.expect = RawLogReaderOptions::Expect::plain;
  auto p = transport::read_raw_log(f.path, plain);
  REQUIRE(p.has_value());
  REQUIRE(p->records.size() == 1);
  CHECK(p->records[0].bytes == good);
  // An empty file is an empty capture.
  write_file(f.path, {});
  auto e = transport::read_raw_log(f.path);
  REQUIRE(e.has_value());
  CHECK(e->records.empty());
  CHECK_FALSE(e->error.has_value());

  auto missing = RawLogReader::open("/nonexistent/stepcal.rawlog");
  REQUIRE_FALSE(missing.has_value());
  CHECK(missing.error().code == TransportErrc::not_found);
}

TEST_CASE("raw log: a truncated or damaged record is bad_log at its offset, after every intact record") {
  TempFile f;
  std::vector<Rec> recs;
  for (int i = 0; i < 10; ++i)
    recs.push_back({(1001 + i) * kMs, RawRecordKind::rx, pattern(50 + static_cast<std::size_t>(i), 10U + static_cast<unsigned>(i))});
  write_log(f.path, recs);
  const Bytes good = file_bytes(f.path);
  auto full = transport::read_raw_log(f.path);
  REQUIRE(full.has_value());
  REQUIRE(full->records.size() == 10);
  const std::uint64_t last_at = full->records[9].offset;

  for (const std::size_t cut : {good.size() - 1, static_cast<std::size_t>(last_at + 5), static_cast<std::size_t>(last_at + 13)}) {
    CAPTURE(cut);
    write_file(f.path, Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(cut)));
    auto c = transport::read_raw_log(f.path);
    REQUIRE(c.has_value());
    REQUIRE(c->records.size() == 9);
    for (std::size_t i = 0; i < 9; ++i) CHECK(c->records[i].bytes == recs[i].bytes);
    REQUIRE(c->error.has_value());
    CHECK(c->error->code == TransportErrc::bad_log);
    CHECK_MESSAGE(c->error->message.find("truncated") != std::string::npos, c->error->message);
    CHECK(c->error->message.find("offset " + std::to_string(last_at)) != std::string::npos);
  }
  // A cut exactly between records is a clean end.
  write_file(f.path, Bytes(good.begin(), good.begin() + static_cast<std::ptrdiff_t>(last_at)));
  auto clean = transport::read_raw_log(f.path);
  REQUIRE(clean.has_value());
  CHECK(clean->records.size() == 9);
  CHECK_FALSE(clean->error.has_value());

  // A damaged kind byte, a huge length and a time going backwards in record 4.
  const std::uint64_t at4 = full->records[4].offset;
  auto damaged = [&](std::size_t pos, std::uint8_t value, const std::string& what) {
    Bytes b = good;
    b[pos] = value;
    write_file(f.path, b);
    RawLogReader r = *RawLogReader::open(f.path);
    for (int i = 0; i < 4; ++i) {
      auto rec = r.next();
      REQUIRE(rec.has_value());
      REQUIRE(rec->has_value());
    }
    auto bad = r.next();
    REQUIRE_FALSE(bad.has_value());
    CHECK(bad.error().code == TransportErrc::bad_log);
    CHECK_MESSAGE(bad.error().message.find(what) != std::string::npos, bad.error().message);
    CHECK(bad.error().message.find("offset " + std::to_string(at4)) != std::string::npos);
    CHECK_FALSE(r.next().has_value());  // sticky
  };
  damaged(at4 + 8, 7, "kind 7");
  damaged(at4 + 12, 0x7F, "too large");
  damaged(at4 + 7, 0x80, "backwards");  // sign bit of t_ns: far in the past
}

TEST_CASE("raw log: a failing disk (/dev/full) is an error, later records are dropped and counted") {
  auto w = RawLogWriter::create("/dev/full");
  REQUIRE(w.has_value());
  w->append(transport::monotonic_now_ns(), RawRecordKind::rx, Bytes{1, 2, 3});
  CHECK_FALSE(w->flush());
  REQUIRE(w->error().has_value());
  CHECK(w->error()->message.find("No space left") != std::string::npos);
  CHECK(w->error()->message.find("free disk space") != std::string::npos);
  w->append(transport::monotonic_now_ns(), RawRecordKind::rx, Bytes{4});
  CHECK(w->records_dropped() == 2);
  w->close();

  auto nodir = RawLogWriter::create("/nonexistent-dir/x.rawlog");
  REQUIRE_FALSE(nodir.has_value());
  CHECK(nodir.error().code == TransportErrc::not_found);
  CHECK(nodir.error().message.find("/nonexistent-dir/x.rawlog") != std::string::npos);
}

// ---- recording --------------------------------------------------------------------------

TEST_CASE("recording: pass-through both ways, tee with times, flushed within the interval, notes") {
  boost::asio::io_context io;
  auto pipe = transport::make_byte_pipe();
  REQUIRE(pipe.has_value());
  auto& host_end = pipe->first;  // not a structured binding: clang 14 cannot capture those
  auto& device_end = pipe->second;
  auto inner = transport::FdTransport::dup_of(io.get_executor(), host_end.native_handle(), "pipe to sim");
  REQUIRE(inner.has_value());
  TempFile f;
  transport::RecordingOptions ro;
  ro.log_path = f.path;
  const std::int64_t before_ns = transport::monotonic_now_ns();
  const std::int64_t wall_before = transport::wall_now_ns();
  auto rec = transport::RecordingTransport::create(std::move(*inner), ro);
  REQUIRE_MESSAGE(rec.has_value(), (rec ? std::string() : rec.error().message));
  auto& t = **rec;
  CHECK(t.name() == "pipe to sim");
  CHECK(t.is_open());

  // The device sends 12 chunks 25 ms apart, then hangs up.
  std::vector<Bytes> sent;
  for (std::size_t i = 0; i < 12; ++i) sent.push_back(pattern(20 + 37 * i, static_cast<std::uint32_t>(100 + i)));
  std::vector<std::int64_t> sent_ns(sent.size());  // just before each write (the log's clock)
  std::thread device([&] {
    const auto t0 = Clock::now();
    for (std::size_t i = 0; i < sent.size(); ++i) {
      std::this_thread::sleep_until(t0 + std::chrono::milliseconds(25 * i));
      sent_ns[i] = transport::monotonic_now_ns();
      (void)device_end.write(sent[i], 2000ms);
    }
  });
  Drain d(t, 4096);
  // The first bytes reach the file by the flush timer, not only at close.
  const auto header_only = static_cast<std::uintmax_t>(34 + std::string("pipe to sim").size() + 4);
  CHECK(run_until(io, [&] {
    std::error_code ec;
    return std::filesystem::file_size(f.path, ec) > header_only;
  }, 2000ms));
  const Bytes cmd{0xFA, 0xFF, 0x30, 0x00, 0xD1};
  bool wrote = false;
  t.async_write(cmd, [&](std::error_code ec, std::size_t n) {
    CHECK_FALSE(ec);
    CHECK(n == cmd.size());
    wrote = true;
  });
  CHECK(t.set_baud(921600) == TransportErrc::unsupported);  // passed through: a pipe has no baud
  t.discard_input();
  device.join();
  Bytes all_sent;
  for (const auto& s : sent) all_sent.insert(all_sent.end(), s.begin(), s.end());
  REQUIRE(run_until(io, [&] { return wrote && d.all().size() >= all_sent.size(); }, 5000ms));
  Bytes at_device(cmd.size());
  REQUIRE(device_end.read(at_device, 1000ms) == cmd.size());
  CHECK(at_device == cmd);
  device_end.close();
  REQUIRE(run_until(io, [&] { return d.done; }, 2000ms));
  CHECK(d.error == TransportErrc::disconnected);
  CHECK(d.all() == all_sent);
  const auto st = t.stats();
  CHECK(st.rx_bytes == all_sent.size());
  CHECK(st.tx_bytes == cmd.size());
  CHECK_FALSE(t.log_error().has_value());
  t.close();
  CHECK_FALSE(t.is_open());
  const std::int64_t after_ns = transport::monotonic_now_ns();
  rec->reset();

  auto c = transport::read_raw_log(f.path);
  REQUIRE(c.has_value());
  CHECK_FALSE(c->error.has_value());
  CHECK(c->header.name == "pipe to sim");
  CHECK(c->header.writes_recorded());
  CHECK(c->header.start_monotonic_ns >= before_ns);
  CHECK(std::abs(c->header.start_wall_ns - wall_before) < 5'000 * kMs);
  Bytes rx, tx;
  std::vector<std::string> notes;
  for (const auto& r : c->records) {
    REQUIRE(r.t_ns.has_value());
    CHECK(*r.t_ns >= c->header.start_monotonic_ns);
    CHECK(*r.t_ns <= after_ns);
    if (r.kind == RawRecordKind::rx) rx.insert(rx.end(), r.bytes.begin(), r.bytes.end());
    if (r.kind == RawRecordKind::tx) tx.insert(tx.end(), r.bytes.begin(), r.bytes.end());
    if (r.kind == RawRecordKind::note) notes.emplace_back(r.bytes.begin(), r.bytes.end());
  }
  CHECK(rx == all_sent);
  CHECK(tx == cmd);
  REQUIRE(notes.size() == 3);
  CHECK(notes[0].find("set_baud 921600 failed") == 0);
  CHECK(notes[1] == "discard_input");
  CHECK(notes[2].find("read error") == 0);
  // Arrival times follow the device's 25 ms pacing: no record is stamped before the
  // device sent its last byte, nor after the reader got it. (Against the device's own
  // send times, not the nominal 25 ms: a reader the scheduler delays stamps later.)
  std::vector<std::int64_t> got_ns;
  for (const auto& at : d.at) {
    got_ns.push_back(std::chrono::duration_cast<std::chrono::nanoseconds>(at.time_since_epoch()).count());
  }
  std::size_t bytes = 0, reads = 0;
  std::int64_t first = -1, last = -1;
  for (const auto& r : c->records) {
    if (r.kind != RawRecordKind::rx) continue;
    bytes += r.bytes.size();
    std::size_t chunk = 0;  // the chunk holding the record's last byte
    for (std::size_t end = sent[0].size(); end < bytes && chunk + 1 < sent.size(); end += sent[++chunk].size()) {
    }
    CHECK(*r.t_ns >= sent_ns[chunk]);
    if (reads < got_ns.size()) CHECK(*r.t_ns <= got_ns[reads]);
    ++reads;
    if (first < 0) first = *r.t_ns;
    last = *r.t_ns;
  }
  CHECK(reads == got_ns.size());  // one record per read
  CHECK(last - first >= sent_ns.back() - got_ns.front());
}

TEST_CASE("recording a serial port: set_baud and discard_input reach the port and the log") {
  boost::asio::io_context io;
  auto pty = transport::PtyPair::open();
  REQUIRE(pty.has_value());
  auto serial = transport::SerialTransport::open(io.get_executor(), pty->slave_path());
  REQUIRE_MESSAGE(serial.has_value(), (serial ? std::string() : serial.error().message));
  TempFile f;
  transport::RecordingOptions ro;
  ro.log_path = f.path;
  auto rec = transport::RecordingTransport::create(std::move(*serial), ro);
  REQUIRE(rec.has_value());
  CHECK((*rec)->name() == pty->slave_path());
  CHECK_FALSE((*rec)->set_baud(2000000));
  CHECK(pty->line_baud() == 2000000u);
  CHECK((*rec)->set_baud(0) == TransportErrc::bad_argument);
  Drain d(**rec, 256);
  const Bytes b{0xFA, 0xFF, 0x31, 0x00, 0xD0};
  REQUIRE(stepcal::test::write_fd(pty->master_fd(), b, 1000ms) == b.size());
  REQUIRE(run_until(io, [&] { return d.all().size() == b.size(); }, 2000ms));
  (*rec)->discard_input();
  pty->hang_up();
  REQUIRE(run_until(io, [&] { return d.done; }, 1000ms));
  CHECK(d.error == TransportErrc::disconnected);
  rec->reset();
  auto c = transport::read_raw_log(f.path);
  REQUIRE(c.has_value());
  std::vector<std::string> notes;
  Bytes rx;
  for (const auto& r : c->records) {
    if (r.kind == RawRecordKind::note) notes.emplace_back(r.bytes.begin(), r.bytes.end());
    if (r.kind == RawRecordKind::rx) rx.insert(rx.end(), r.bytes.begin(), r.bytes.end());
  }
  CHECK(rx == b);
  REQUIRE(notes.size() == 4);
  CHECK(notes[0] == "set_baud 2000000");
  CHECK(notes[1] == "set_baud 0 failed: invalid argument");
  CHECK(notes[2] == "discard_input");
  CHECK(notes[3] == "read error: the device disconnected");
}

TEST_CASE("recording: a full disk is reported once and the pass-through goes on") {
  boost::asio::io_context io;
  auto pipe = transport::make_byte_pipe();
  REQUIRE(pipe.has_value());
  auto& host_end = pipe->first;  // not a structured binding: clang 14 cannot capture those
  auto& device_end = pipe->second;
  auto inner = transport::FdTransport::dup_of(io.get_executor(), host_end.native_handle(), "pipe");
  REQUIRE(inner.has_value());
  transport::RecordingOptions ro;
  ro.log_path = "/dev/full";
  ro.flush_interval = 10ms;
  int reported = 0;
  std::string message;
  ro.on_log_error = [&](const transport::TransportError& e) {
    ++reported;
    message = e.message;
  };
  auto rec = transport::RecordingTransport::create(std::move(*inner), ro);
  REQUIRE(rec.has_value());
  Drain d(**rec, 1024);
  Bytes sent;
  for (int i = 0; i < 20; ++i) {
    const Bytes b = pattern(100, static_cast<std::uint32_t>(i));
    REQUIRE(device_end.write(b, 1000ms) == b.size());
    sent.insert(sent.end(), b.begin(), b.end());
    run_until(io, [&] { return d.all().size() == sent.size(); }, 1000ms);
    std::this_thread::sleep_for(3ms);
  }
  REQUIRE(run_until(io, [&] { return reported > 0 && d.all().size() == sent.size(); }, 3000ms));
  CHECK(d.all() == sent);  // every byte still passed through
  CHECK(reported == 1);
  CHECK(message.find("No space left") != std::string::npos);
  REQUIRE((*rec)->log_error().has_value());
  CHECK((*rec)->stats().records_dropped > 0);
  CHECK((*rec)->stats().rx_bytes == sent.size());
  CHECK_FALSE((*rec)->flush_log());
  (*rec)->close();
  io.restart();
  io.poll();
  CHECK(reported == 1);
}

// ---- replay ---------------------------------------------------------------------------

TEST_CASE("recording → replay at the recorded pace: identical bytes and chunks, times within tolerance") {
  boost::asio::io_context io;
  TempFile f;
  std::vector<Bytes> sent;
  {
    auto pipe = transport::make_byte_pipe();
    REQUIRE(pipe.has_value());
    auto& host_end = pipe->first;  // not a structured binding: clang 14 cannot capture those
  auto& device_end = pipe->second;
    auto inner = transport::FdTransport::dup_of(io.get_executor(), host_end.native_handle(), "pipe");
    REQUIRE(inner.has_value());
    transport::RecordingOptions ro;
    ro.log_path = f.path;
    auto rec = transport::RecordingTransport::create(std::move(*inner), ro);
    REQUIRE(rec.has_value());
    // Irregular gaps 0..60 ms, irregular sizes.
    std::mt19937 rng(7);
    std::vector<int> gaps_ms;
    for (int i = 0; i < 15; ++i) {
      sent.push_back(pattern(1 + rng() % 300, static_cast<std::uint32_t>(rng())));
      gaps_ms.push_back(static_cast<int>(rng() % 61));
    }
    std::thread device([&] {
      for (std::size_t i = 0; i < sent.size(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(gaps_ms[i]));
        (void)device_end.write(sent[i], 2000ms);
      }
      device_end.close();
    });
    Drain d(**rec, 4096);
    const bool ended = run_until(io, [&] { return d.done; }, 10000ms);
    device.join();
    REQUIRE(ended);
  }
  auto c = transport::read_raw_log(f.path);
  REQUIRE(c.has_value());
  std::vector<Rec> recorded;
  for (auto& r : c->records)
    if (r.kind == RawRecordKind::rx) recorded.push_back({*r.t_ns, r.kind, r.bytes});
  REQUIRE(!recorded.empty());

  ReplayOptions o;
  o.pace = ReplayOptions::Pace::recorded;
  auto replay = open_replay(io, f.path, o);
  CHECK(replay->format() == transport::RawLogFormat::log);
  CHECK(replay->header().name == "pipe");
  Drain d(*replay, 4096);
  REQUIRE(run_until(io, [&] { return d.done; }, 10000ms));
  CHECK(d.error == TransportErrc::disconnected);  // end of the log
  CHECK(replay->last_error_message().find("end of the replayed log") != std::string::npos);
  REQUIRE(d.chunks.size() == recorded.size());
  Bytes all_sent;
  for (const auto& s : sent) all_sent.insert(all_sent.end(), s.begin(), s.end());
  CHECK(d.all() == all_sent);
  double worst_late_ms = 0;
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    CAPTURE(i);
    CHECK(d.chunks[i] == recorded[i].bytes);  // chunk sizes as recorded
    const double want_ms = static_cast<double>(recorded[i].t_ns - recorded[0].t_ns) / 1e6;
    const double got_ms = std::chrono::duration<double, std::milli>(d.at[i] - d.at[0]).count();
    CHECK(got_ms >= want_ms - 2.0);   // never early (timer granularity aside)
    CHECK(got_ms <= want_ms + 250.0);  // generous: a loaded 2-core machine
    worst_late_ms = std::max(worst_late_ms, got_ms - want_ms);
  }
  MESSAGE("replay at recorded pace: " << recorded.size() << " chunks, worst lateness " << worst_late_ms << " ms");
  CHECK(replay->stats().rx_records == recorded.size());
}

TEST_CASE("replay: speed factor, as fast as read, end of log is disconnected and sticky") {
  boost::asio::io_context io;
  TempFile f;
  // Four chunks 400 ms apart (1.2 s span), then one an hour later.
  write_log(f.path, {{1000 * kMs, RawRecordKind::rx, {1}},
                     {1400 * kMs, RawRecordKind::rx, {2}},
                     {1800 * kMs, RawRecordKind::tx, {9, 9}},
                     {1800 * kMs, RawRecordKind::rx, {3}},
                     {2200 * kMs, RawRecordKind::rx, {4}}});
  {
    ReplayOptions o;
    o.pace = ReplayOptions::Pace::recorded;
    o.speed = 4.0;
    auto r = open_replay(io, f.path, o);
    Drain d(*r, 64);
    REQUIRE(run_until(io, [&] { return d.done; }, 5000ms));
    REQUIRE(d.chunks.size() == 4);
    CHECK(d.all() == Bytes{1, 2, 3, 4});  // tx records are not served
    const double span_ms = std::chrono::duration<double, std::milli>(d.at[3] - d.at[0]).count();
    CHECK(span_ms >= 300.0 - 2.0);  // 1200 ms / 4
    CHECK(span_ms < 1000.0);        // well below the unscaled 1200 ms
  }
  write_log(f.path, {{1000 * kMs, RawRecordKind::rx, {1}}, {3'600'000 * kMs, RawRecordKind::rx, {2}}});
  {
    auto r = open_replay(io, f.path);  // as fast as read: the hour is not waited for
    Drain d(*r, 64);
    REQUIRE(run_until(io, [&] { return d.done; }, 5000ms));
    CHECK(d.all() == Bytes{1, 2});
    CHECK(d.error == TransportErrc::disconnected);
    std::error_code again;
    bool called = false;
    std::uint8_t b[4];
    r->async_read_some(b, [&](std::error_code ec, std::size_t) {
      again = ec;
      called = true;
    });
    REQUIRE(run_until(io, [&] { return called; }, 1000ms));
    CHECK(again == TransportErrc::disconnected);
  }
  {
    // At the recorded pace the second chunk waits; close() ends the wait with `closed`.
    ReplayOptions o;
    o.pace = ReplayOptions::Pace::recorded;
    auto r = open_replay(io, f.path, o);
    Drain d(*r, 64);
    REQUIRE(run_until(io, [&] { return d.chunks.size() == 1; }, 2000ms));
    run_until(io, [] { return false; }, 50ms);
    CHECK_FALSE(d.done);
    r->close();
    CHECK_FALSE(r->is_open());
    REQUIRE(run_until(io, [&] { return d.done; }, 1000ms));
    CHECK(d.error == TransportErrc::closed);
  }
  ReplayOptions bad;
  bad.speed = 0.0;
  auto z = ReplayTransport::open(io.get_executor(), f.path, bad);
  REQUIRE_FALSE(z.has_value());
  CHECK(z.error().code == TransportErrc::bad_argument);
  auto missing = ReplayTransport::open(io.get_executor(), "/nonexistent/x.rawlog");
  REQUIRE_FALSE(missing.has_value());
  CHECK(missing.error().code == TransportErrc::not_found);
}

TEST_CASE("replay: chunks split for small buffers but never merged; writes discarded or checked") {
  boost::asio::io_context io;
  TempFile f;
  write_log(f.path, {{1000 * kMs, RawRecordKind::rx, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}},
                     {1001 * kMs, RawRecordKind::tx, {0xFA, 0xFF, 0x30, 0x00, 0xD1}},
                     {1002 * kMs, RawRecordKind::rx, {11, 12, 13}},
                     {1003 * kMs, RawRecordKind::tx, {0xFA, 0xFF, 0x10, 0x00, 0xF1}}});
  {
    auto r = open_replay(io, f.path);
    Drain d(*r, 4);
    REQUIRE(run_until(io, [&] { return d.done; }, 2000ms));
    REQUIRE(d.chunks.size() == 4);
    CHECK(d.chunks[0] == Bytes{1, 2, 3, 4});
    CHECK(d.chunks[1] == Bytes{5, 6, 7, 8});
    CHECK(d.chunks[2] == Bytes{9, 10});  // the rest of the record, not merged with 11..13
    CHECK(d.chunks[3] == Bytes{11, 12, 13});
    // Unchecked writes are accepted and counted.
    const Bytes junk{1, 2, 3};
    bool ok = false;
    r->async_write(junk, [&](std::error_code ec, std::size_t n) { ok = !ec && n == 3; });
    REQUIRE(run_until(io, [&] { return ok; }, 1000ms));
    CHECK(r->stats().writes == 1);
    CHECK(r->stats().write_bytes == 3);
  }
  ReplayOptions o;
  o.check_writes = true;
  auto r = open_replay(io, f.path, o);
  auto write = [&](const Bytes& b) {
    std::optional<std::error_code> result;
    r->async_write(b, [&](std::error_code ec, std::size_t) { result = ec; });
    REQUIRE(run_until(io, [&] { return result.has_value(); }, 1000ms));
    return *result;
  };
  // The recorded tx bytes as one stream, written in other pieces.
  CHECK_FALSE(write({0xFA, 0xFF}));
  CHECK_FALSE(write({0x30, 0x00, 0xD1, 0xFA}));
  CHECK(write({0xFF, 0x11}) == TransportErrc::bad_argument);  // recorded 0x10
  CHECK(r->last_error_message().find("byte 7") != std::string::npos);
  CHECK(r->last_error_message().find("recorded 0x10, written 0x11") != std::string::npos);
  CHECK(write({0x00, 0xF1}) == std::error_code{});  // back in step after the wrong byte
  CHECK(write({0x00}) == TransportErrc::bad_argument);  // more than was recorded
  CHECK(r->last_error_message().find("beyond") != std::string::npos);
  CHECK(r->stats().write_mismatches == 2);
}

TEST_CASE("replay: a damaged log serves every intact record, then bad_log") {
  boost::asio::io_context io;
  TempFile f;
  write_log(f.path, {{1000 * kMs, RawRecordKind::rx, {1, 2}}, {1001 * kMs, RawRecordKind::rx, {3, 4, 5, 6}}});
  Bytes b = file_bytes(f.path);
  b.resize(b.size() - 2);  // cut into the last record
  write_file(f.path, b);
  auto r = open_replay(io, f.path);
  Drain d(*r, 64);
  REQUIRE(run_until(io, [&] { return d.done; }, 2000ms));
  CHECK(d.all() == Bytes{1, 2});
  CHECK(d.error == TransportErrc::bad_log);
  CHECK(r->last_error_message().find("truncated") != std::string::npos);
}

TEST_CASE("replay of real captures in random chunks gives the messages of a one-go decode") {
  std::mt19937 rng(20240611);
  for (int capture = 1; capture <= 5; ++capture) {
    CAPTURE(capture);
    const std::string path = stepcal::test::data_path("xbus/einride-xsens-go/" + std::to_string(capture) + "/output.bin");
    const Bytes bytes = stepcal::test::read_bytes(path);
    const std::vector<xbus::Message> expected = xbus::parse_all(bytes);
    REQUIRE(expected.size() > 10);

    auto decode = [](transport::Transport& t, boost::asio::io_context& io, std::function<std::size_t()> sizes) {
      Drain d(t, 1024, std::move(sizes));
      REQUIRE(run_until(io, [&] { return d.done; }, 10000ms));
      CHECK(d.error == TransportErrc::disconnected);
      xbus::Parser parser;
      std::vector<xbus::Message> got;
      for (const auto& c : d.chunks) parser.feed(c, [&](const xbus::MessageView& m) { got.emplace_back(m); });
      parser.finish([&](const xbus::MessageView& m) { got.emplace_back(m); });
      return std::make_pair(got, d.chunks);
    };

    // 1. The plain capture, read with random buffer sizes 1..1024.
    boost::asio::io_context io;
    auto plain = open_replay(io, path);
    CHECK(plain->format() == transport::RawLogFormat::plain);
    auto [got, chunks] = decode(*plain, io, [&] { return 1 + rng() % 1024; });
    CHECK(got == expected);

    // 2. A log whose records are random chunks of the capture: replayed chunk for chunk.
    TempFile f;
    std::vector<Rec> recs;
    std::vector<std::size_t> sizes;
    std::int64_t t = 1000 * kMs;
    for (std::size_t pos = 0; pos < bytes.size();) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 700, bytes.size() - pos);
      recs.push_back({t, RawRecordKind::rx, Bytes(bytes.begin() + static_cast<std::ptrdiff_t>(pos),
                                                  bytes.begin() + static_cast<std::ptrdiff_t>(pos + n))});
      sizes.push_back(n);
      pos += n;
      t += kMs;
    }
    write_log(f.path, recs);
    auto logged = open_replay(io, f.path);
    auto [got2, chunks2] = decode(*logged, io, {});
    CHECK(got2 == expected);
    REQUIRE(chunks2.size() == sizes.size());
    bool same_sizes = true;
    for (std::size_t i = 0; i < sizes.size(); ++i) same_sizes = same_sizes && chunks2[i].size() == sizes[i];
    CHECK(same_sizes);
  }
}

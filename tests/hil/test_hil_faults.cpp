// Hardware in the loop, faults: a device found streaming that ignores GoToConfig for
// a while (and one that only a Reset brings back); corrupted bytes and dropped
// packets (counted, recovered, no crash); the device unplugged mid-stream (the pty
// hung up) → a clean event within 1 s, and reconnection when a new pty appears at
// the same symlink path.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>

#include "hil_support.hpp"

using namespace stepcal;
using namespace stepcal::test;
using device::DeviceErrc;
using device::SessionEventKind;
using Clock = std::chrono::steady_clock;

TEST_CASE("hil: a device found streaming ignores GoToConfig for a while") {
  SUBCASE("15 times: acknowledged on the 16th try, no Reset") {
    WaveSource src(3600 * kSecond);
    sim::SimDeviceConfig c;
    c.source = &src;
    c.baud = 921600;
    c.power_up = sim::PowerUp::measurement;
    c.faults.ignore_go_to_config = 15;
    sim::SimDevice dev(c);
    transport::PtyPair pty = open_pty();
    boost::asio::io_context io;
    SessionLog log;
    device::SessionOptions o;  // defaults: GoToConfig every 100 ms for up to 3 s
    o.baud = 921600;
    ServerThread server({pty_link(pty, dev, "dev")}, {});
    device::Session s(io.get_executor(), serial_opener(pty.path(), 921600), pty.path(), o, log.handlers());
    s.start();
    REQUIRE(device::run_until(io, 20000ms, [&] { return log.has(SessionEventKind::connected) || log.done(); }));
    REQUIRE(log.has(SessionEventKind::connected));
    CHECK(s.stats().resets_sent == 0);  // acknowledged within the 3 s before a Reset
    CHECK(s.stats().go_to_config_sent >= 16);
    REQUIRE(device::run_until(io, 2000ms, [&] { return log.packets.size() >= 20; }));
    s.stop();
    REQUIRE(device::run_until(io, 3000ms, [&] { return log.done(); }));
    server.stop();
    CHECK(dev.stats().go_to_config_ignored == 15);
    CHECK(dev.state() == sim::DeviceState::config);
    // 15 ignored tries, 100 ms apart, on the device's clock (real-time pace): the 16th
    // (acknowledged) came at least 15 periods after the first, less a little delivery
    // jitter, and the period is about 100 ms, not a multiple of it. Measured where the
    // device receives them, not around the whole handshake on the test's scheduler.
    const auto& at = dev.stats().go_to_config_ns;
    REQUIRE(at.size() >= 16);  // and the one of the stop
    const double span_s = static_cast<double>(at[15] - at[0]) * 1e-9;
    const double period_s = span_s / 15.0;
    MESSAGE("16 GoToConfig over " << span_s << " s: every " << period_s * 1e3 << " ms");
    CHECK(span_s >= 1.4);
    CHECK(period_s >= 0.095);
    CHECK(period_s < 0.2);
  }
  SUBCASE("longer than the GoToConfig deadline: the Reset brings it back") {
    WaveSource src(3600 * kSecond);
    sim::SimDeviceConfig c;
    c.source = &src;
    c.baud = 921600;
    c.power_up = sim::PowerUp::measurement;
    // About 8 tries fit in the 800 ms before the Reset; the rest are ignored at stop.
    c.faults.ignore_go_to_config = 12;
    // After its reboot the device waits this long for the WakeUpAck, else it measures on
    // its own (counter not restarted by the handshake). 500 ms is a real device's window,
    // but whether a loaded machine's scheduler answers within it is not what this test
    // is about: the Reset fallback is.
    c.wake_window_ns = 5 * kSecond;
    sim::SimDevice dev(c);
    transport::PtyPair pty = open_pty();
    boost::asio::io_context io;
    SessionLog log;
    device::SessionOptions o = quick_options();
    o.baud = 921600;
    o.go_to_config_timeout = 800ms;
    ServerThread server({pty_link(pty, dev, "dev")}, {});
    device::Session s(io.get_executor(), serial_opener(pty.path(), 921600), pty.path(), o, log.handlers());
    s.start();
    REQUIRE(device::run_until(io, 6000ms, [&] { return log.has(SessionEventKind::connected) || log.done(); }));
    REQUIRE(log.has(SessionEventKind::connected));
    CHECK(s.stats().resets_sent == 1);
    CHECK(s.stats().wake_up_acks_sent == 1);  // the WakeUp after the reboot
    REQUIRE(device::run_until(io, 2000ms, [&] { return log.packets.size() >= 20; }));
    CHECK(log.packets.front().packet_counter == 0);  // the device rebooted
    s.stop();
    REQUIRE(device::run_until(io, 3000ms, [&] { return log.done(); }));
    CHECK_FALSE(log.last(SessionEventKind::stopped)->error.code);
    server.stop();
    CHECK(dev.state() == sim::DeviceState::config);
    CHECK(dev.stats().go_to_config_ignored == 12);
  }
}

TEST_CASE("hil: corrupted bytes and dropped packets are counted and survived") {
  WaveSource src(120 * kSecond);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.baud = 921600;
  c.faults.drop_probability = 0.01;
  c.faults.corrupt_byte_probability = 2e-4;  // about one packet in 80
  c.faults.seed = 99;
  sim::SimDevice dev(c);
  transport::PtyPair pty = open_pty();
  boost::asio::io_context io;
  SessionLog log;
  log.keep_packets = false;
  std::vector<Sample> samples;
  log.also = [&](const device::DevicePacket& p) { samples.push_back(sample_of(p)); };
  device::SessionOptions o;
  o.baud = 921600;
  device::Session s(open_serial(io, pty.slave_path(), 921600), o, log.handlers());
  sim::SimServerOptions so;
  so.pace = sim::Pace::as_fast_as_read;
  so.stop_at_walk_end = false;
  ServerThread server({pty_link(pty, dev, "dev")}, so);
  s.start();
  REQUIRE(device::run_until(io, 10000ms, [&] { return log.has(SessionEventKind::connected) || log.done(); }));
  REQUIRE(log.has(SessionEventKind::connected));
  const std::int64_t last_tick = 120 * kSecond;
  REQUIRE(device::run_until(io, 60000ms, [&] {
    return (!samples.empty() && samples.back().t_device_ns >= last_tick - 50'000'000) || log.done();
  }));
  s.stop();
  REQUIRE(device::run_until(io, 5000ms, [&] { return log.done(); }));
  server.stop();

  const auto st = s.stats();
  const auto& ds = dev.stats();
  MESSAGE("device: " << ds.packets_sent << " sent, " << ds.packets_dropped << " dropped, " << ds.bytes_corrupted
                     << " bytes corrupted; session: " << st.packets() << " packets, " << st.lost() << " lost, "
                     << st.checksum_errors << " checksum errors, " << st.skipped_bytes << " bytes skipped");
  CHECK(ds.packets_dropped > 50);
  CHECK(ds.bytes_corrupted > 50);
  CHECK(st.checksum_errors > 0);
  CHECK(st.skipped_bytes > 0);
  REQUIRE(samples.size() > 1000);
  const auto& d = st.devices.at(0);
  CHECK(d.out_of_order == 0);
  // Every packet between the first and the last delivered one is delivered or lost.
  CHECK(samples.size() + d.lost == static_cast<std::size_t>(samples.back().counter - samples.front().counter) + 1);
  // Lost = dropped by the device + damaged on the line: each lost packet was dropped
  // or had a corrupted byte (a few drops may fall after the last packet delivered).
  CHECK(d.lost + 5 >= ds.packets_dropped);
  CHECK(d.lost > ds.packets_dropped);
  CHECK(d.lost <= ds.packets_dropped + ds.bytes_corrupted);
  // Whatever arrived is what the device sent: the values match an independent
  // generation. The device powered up in Config, so its counter started at 0 with
  // Measurement, one tick (10 ms) per count.
  WaveSource ref_src(120 * kSecond);
  const std::int64_t start_ns = samples.front().t_device_ns - std::int64_t{samples.front().counter} * 10'000'000;
  const auto ref = reference_samples(c, ref_src, dev.output_configuration(), start_ns);
  std::size_t mismatched = 0;
  for (const Sample& x : samples) {
    if (x.counter >= ref.size() || !(ref[x.counter] == x)) ++mismatched;
  }
  CHECK(mismatched == 0);
  CHECK_FALSE(log.has(SessionEventKind::failed));
}

TEST_CASE("hil: unplugged mid-stream → disconnected within 1 s, then reconnected at the same path") {
  namespace fs = std::filesystem;
  std::string tmpl = (fs::temp_directory_path() / "stepcal-hil-XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  const std::string link = tmpl + "/foot";

  WaveSource src(3600 * kSecond);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.baud = 921600;
  c.power_up = sim::PowerUp::measurement;
  // After 100 packets of the measurement the session started, however long its handshake
  // took on a busy machine.
  c.faults.disconnect_after_packets = 100;
  sim::SimDevice dev1(c);
  c.faults.disconnect_after_packets = 0;
  sim::SimDevice dev2(c);
  transport::PtyPair pty1 = open_pty({link});
  transport::PtyPair pty2;
  std::atomic<std::int64_t> hung_up_ns{0};
  sim::SimLink link1 = pty_link(pty1, dev1, "foot");
  link1.hang_up = [&] {
    hung_up_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
    pty1.hang_up();
  };

  boost::asio::io_context io;
  SessionLog log;
  device::SessionOptions o = quick_options();
  o.baud = 921600;
  o.reconnect = true;
  o.reconnect_period = 100ms;
  o.reconnect_timeout = 10000ms;
  device::Session s(io.get_executor(), serial_opener(link, 921600), link, o, log.handlers());
  auto server1 = std::make_unique<ServerThread>(std::vector<sim::SimLink>{link1}, sim::SimServerOptions{});
  s.start();
  REQUIRE(device::run_until(io, 5000ms, [&] { return log.has(SessionEventKind::connected) || log.done(); }));
  REQUIRE(log.has(SessionEventKind::connected));
  REQUIRE(device::run_until(io, 5000ms, [&] { return log.has(SessionEventKind::disconnected) || log.done(); }));
  REQUIRE(log.has(SessionEventKind::disconnected));
  const auto* d = log.last(SessionEventKind::disconnected);
  REQUIRE(hung_up_ns.load() != 0);
  const double after_s = static_cast<double>(d->t_host_ns - hung_up_ns.load()) * 1e-9;
  MESSAGE("disconnect seen " << after_s * 1000 << " ms after the hang-up");
  CHECK(after_s >= 0.0);
  CHECK(after_s < 1.0);
  // Noticed through the port (the read failed), not by a timeout: no stall came first.
  CHECK_FALSE(log.has(SessionEventKind::stalled));
  CHECK(d->error.is(DeviceErrc::disconnected));
  CHECK(d->error.message.find(link) != std::string::npos);
  CHECK(d->error.message.find("waiting for it to come back") != std::string::npos);
  CHECK(s.state() == device::SessionState::reconnecting);
  const std::size_t before = log.packets.size();
  CHECK(before > 50);

  // Nothing at the path for a while: the session keeps trying quietly.
  device::run_for(io, 500ms);
  CHECK(s.state() == device::SessionState::reconnecting);
  CHECK_FALSE(log.done());
  server1->join();  // it ended by itself (the link hung up)

  // "Replugged": a new pty takes over the path.
  pty2 = open_pty({link});
  ServerThread server2({pty_link(pty2, dev2, "foot")}, {});
  REQUIRE(device::run_until(io, 5000ms, [&] { return log.count(SessionEventKind::connected) == 2 || log.done(); }));
  REQUIRE(log.count(SessionEventKind::connected) == 2);
  REQUIRE(device::run_until(io, 3000ms, [&] { return log.packets.size() >= before + 50; }));
  CHECK(s.stats().reconnects == 1);
  CHECK(s.stats().disconnects == 1);
  CHECK(s.stats().lost() == 0);  // the gap is a new measurement period, not a loss
  s.stop();
  REQUIRE(device::run_until(io, 3000ms, [&] { return log.done(); }));
  CHECK_FALSE(log.last(SessionEventKind::stopped)->error.code);
  server2.stop();
  CHECK(dev2.state() == sim::DeviceState::config);
  fs::remove_all(tmpl);
}

TEST_CASE("hil: unplugged and never back → failed with reconnect_timeout") {
  namespace fs = std::filesystem;
  // By a private name that goes away with the port: the freed /dev/pts/N may be handed to
  // another test's pty while this session keeps trying to reopen its path.
  std::string tmpl = (fs::temp_directory_path() / "stepcal-hil-XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  WaveSource src(3600 * kSecond);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.baud = 921600;
  c.power_up = sim::PowerUp::measurement;
  c.faults.disconnect_at_ns = 1 * kSecond;
  sim::SimDevice dev(c);
  transport::PtyPair pty = open_pty({tmpl + "/dev"});
  const std::string path = pty.path();
  boost::asio::io_context io;
  SessionLog log;
  device::SessionOptions o = quick_options();
  o.baud = 921600;
  o.reconnect = true;
  o.reconnect_timeout = 1000ms;
  ServerThread server({pty_link(pty, dev, "dev")}, {});
  device::Session s(io.get_executor(), serial_opener(path, 921600), path, o, log.handlers());
  s.start();
  REQUIRE(device::run_until(io, 8000ms, [&] { return log.done(); }));
  REQUIRE(log.has(SessionEventKind::disconnected));
  const auto* f = log.last(SessionEventKind::failed);
  REQUIRE(f != nullptr);
  CHECK(f->error.is(DeviceErrc::reconnect_timeout));
  CHECK(f->error.message.find(path) != std::string::npos);
  MESSAGE(f->error.message);
  fs::remove_all(tmpl);
}

TEST_CASE("hil: after an unplug, another device at the same path is not taken for the one that went away") {
  namespace fs = std::filesystem;
  std::string tmpl = (fs::temp_directory_path() / "stepcal-hil-XXXXXX").string();
  REQUIRE(::mkdtemp(tmpl.data()) != nullptr);
  const std::string link = tmpl + "/foot";
  WaveSource src(3600 * kSecond);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.baud = 921600;
  c.power_up = sim::PowerUp::measurement;
  c.device_id = 0x00B42A01;
  c.faults.disconnect_at_ns = 1 * kSecond;
  sim::SimDevice dev1(c);
  c.faults.disconnect_at_ns = sim::kNever;
  sim::SimDevice back(c);  // the same device, replugged
  c.device_id = 0x00B42A77;
  sim::SimDevice other(c);  // another one that got the port name meanwhile
  transport::PtyPair pty1 = open_pty({link});

  boost::asio::io_context io;
  SessionLog log;
  device::SessionOptions o = quick_options();
  o.baud = 921600;
  o.reconnect = true;
  o.reconnect_period = 100ms;
  o.reconnect_timeout = 60000ms;  // the test ends it (stop); only a hang would reach it
  device::Session s(io.get_executor(), serial_opener(link, 921600), link, o, log.handlers());
  auto server1 = std::make_unique<ServerThread>(std::vector<sim::SimLink>{pty_link(pty1, dev1, "foot")},
                                                sim::SimServerOptions{});
  s.start();
  REQUIRE(device::run_until(io, 20000ms, [&] { return log.has(SessionEventKind::disconnected) || log.done(); }));
  REQUIRE(log.count(SessionEventKind::connected) == 1);
  REQUIRE(log.has(SessionEventKind::disconnected));
  server1->join();
  const std::size_t before = log.packets.size();

  // Another device at the path: the session talks to it, sees its id and lets go.
  transport::PtyPair pty2 = open_pty({link});
  auto server2 = std::make_unique<ServerThread>(std::vector<sim::SimLink>{pty_link(pty2, other, "other")},
                                                sim::SimServerOptions{});
  REQUIRE(device::run_until(io, 20000ms, [&] { return s.last_error().is(DeviceErrc::other_device) || log.done(); }));
  CHECK(s.last_error().message.find("00B42A77") != std::string::npos);
  CHECK(s.last_error().message.find("00B42A01") != std::string::npos);
  CHECK(log.count(SessionEventKind::connected) == 1);
  CHECK(log.packets.size() == before);  // nothing of the other device's stream
  CHECK(s.state() != device::SessionState::measuring);
  server2->stop();
  pty2.hang_up();

  // The right device comes back: connected again, its packets carry its id.
  transport::PtyPair pty3 = open_pty({link});
  ServerThread server3({pty_link(pty3, back, "foot")}, {});
  REQUIRE(device::run_until(io, 20000ms, [&] { return log.count(SessionEventKind::connected) == 2 || log.done(); }));
  REQUIRE(device::run_until(io, 20000ms, [&] { return log.packets.size() >= before + 20 || log.done(); }));
  CHECK(std::all_of(log.packets.begin(), log.packets.end(),
                    [](const device::DevicePacket& p) { return p.device_id == 0x00B42A01U; }));
  CHECK(s.stats().reconnects == 1);
  s.stop();
  REQUIRE(device::run_until(io, 20000ms, [&] { return log.done(); }));
  server3.stop();
  fs::remove_all(tmpl);
}

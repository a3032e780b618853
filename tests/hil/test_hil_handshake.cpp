// Hardware in the loop, through a pseudo-terminal and the serial transport against
// the simulated device: the full handshake and configuration of a device that just
// powered up; autodetection of a wrong baud (the simulator garbles everything at a
// speed other than the device's); a silent port.
#include <doctest/doctest.h>

#include "hil_support.hpp"
#include "stepcal/device/output_config.hpp"

using namespace stepcal;
using namespace stepcal::test;
using device::DeviceErrc;
using device::SessionEventKind;
using Clock = std::chrono::steady_clock;
namespace xdi = xbus::xdi;

TEST_CASE("hil: full handshake and configuration of a device that just powered up") {
  WaveSource src(3600 * kSecond);
  sim::SimDeviceConfig c;
  c.source = &src;
  c.baud = 921600;
  c.device_id = 0x00B40123;
  c.firmware = {4, 6, 2, 57, 12345};
  sim::SimDevice dev(c);
  transport::PtyPair pty = open_pty();
  boost::asio::io_context io;
  SessionLog log;
  device::SessionOptions o;
  o.baud = 921600;
  o.rate_hz = 200;
  o.precision = xbus::Precision::fp1632;
  o.quaternion = o.delta_q = o.delta_v = o.status_word = true;
  device::Session s(open_serial(io, pty.slave_path(), 115200), o, log.handlers());  // set to 921600 by the session
  ServerThread server({pty_link(pty, dev, "dev")}, {});  // real time: WakeUp at once
  s.start();
  REQUIRE(device::run_until(io, 5000ms, [&] { return log.has(SessionEventKind::connected) || log.done(); }));
  REQUIRE(log.has(SessionEventKind::connected));
  CHECK(pty.line_baud() == 921600u);
  const auto& info = s.info();
  CHECK(info.port == pty.slave_path());
  CHECK(info.baud == 921600u);
  CHECK_FALSE(info.baud_detected);
  CHECK(info.master.device_id.to_string() == "00B40123");
  CHECK(info.master.product_code == "MTw2-3A7G6");
  CHECK(info.master.firmware.to_string() == "4.6.2 build 57 rev 12345");
  CHECK(info.master.hardware == xbus::HardwareVersion{2, 0});
  CHECK(info.configuration.master_did == 0x00B40123u);
  REQUIRE(info.configuration.devices.size() == 1);
  CHECK(info.configuration.devices[0].device_id == 0x00B40123u);
  CHECK(info.output_configuration == device::output_configuration_for(o));
  CHECK(s.stats().wake_up_acks_sent == 1);

  REQUIRE(device::run_until(io, 3000ms, [&] { return log.packets.size() >= 200; }));
  for (const auto& p : log.packets) {
    REQUIRE(p.quaternion.has_value());
    REQUIRE(p.delta_q.has_value());
    REQUIRE(p.delta_v_mps.has_value());
    REQUIRE(p.status_word.has_value());
    CHECK(std::abs((*p.quaternion)[0] * (*p.quaternion)[0] + (*p.quaternion)[1] * (*p.quaternion)[1] +
                   (*p.quaternion)[2] * (*p.quaternion)[2] + (*p.quaternion)[3] * (*p.quaternion)[3] - 1.0) < 1e-6);
    CHECK(std::abs((*p.delta_v_mps)[2] - 9.81 / 200) < 0.01);
  }
  // Real-time pace: 200 Hz on the device clock, arriving at about that rate.
  const auto& a = log.packets.front();
  const auto& b = log.packets.back();
  const double device_s = static_cast<double>(*b.t_device_ns - *a.t_device_ns) * 1e-9;
  const double host_s = static_cast<double>(b.t_host_ns - a.t_host_ns) * 1e-9;
  CHECK(device_s == doctest::Approx(static_cast<double>(log.packets.size() - 1) / 200.0));
  CHECK(host_s == doctest::Approx(device_s).epsilon(0.2).scale(0));
  s.stop();
  REQUIRE(device::run_until(io, 3000ms, [&] { return log.done(); }));
  CHECK_FALSE(log.last(SessionEventKind::stopped)->error.code);
  CHECK(s.stats().lost() == 0);
  server.stop();
  CHECK(dev.state() == sim::DeviceState::config);
  CHECK(dev.output_configuration() == device::output_configuration_for(o));
  CHECK(dev.stats().measurement_periods == 1);  // it never started on its own
  CHECK(dev.stats().errors_sent == 0);
}

TEST_CASE("hil: wrong baud → autodetection finds the device's") {
  for (const sim::PowerUp power_up : {sim::PowerUp::wake_up, sim::PowerUp::config}) {
    CAPTURE(static_cast<int>(power_up));
    WaveSource src(3600 * kSecond);
    sim::SimDeviceConfig c;
    c.source = &src;
    c.baud = 460800;  // the fourth candidate
    c.power_up = power_up;
    sim::SimDevice dev(c);
    transport::PtyPair pty = open_pty();
    boost::asio::io_context io;
    SessionLog log;
    device::SessionOptions o;  // baud 0: autodetect
    sim::SimServerOptions so;
    so.emulate_baud_mismatch = true;
    device::Session s(io.get_executor(), serial_opener(pty.path(), 115200), pty.path(), o, log.handlers());
    ServerThread server({pty_link(pty, dev, "dev")}, so);
    const auto t0 = Clock::now();
    s.start();
    REQUIRE(device::run_until(io, 10000ms, [&] { return log.has(SessionEventKind::connected) || log.done(); }));
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    REQUIRE(log.has(SessionEventKind::connected));
    CHECK(s.info().baud == 460800u);
    CHECK(s.info().baud_detected);
    CHECK(pty.line_baud() == 460800u);
    CHECK(secs < 5.0);
    MESSAGE("baud found in " << secs << " s");
    REQUIRE(device::run_until(io, 3000ms, [&] { return log.packets.size() >= 20; }));
    s.stop();
    REQUIRE(device::run_until(io, 3000ms, [&] { return log.done(); }));
    CHECK_FALSE(log.last(SessionEventKind::stopped)->error.code);
    server.stop();
    REQUIRE(server.report().has_value());
    CHECK(server.report()->links[0].garbled_in > 0);  // the probes at the wrong rates
    CHECK(s.stats().lost() == 0);
  }
}

TEST_CASE("hil: a silent port → no_response (fixed baud) or baud_not_found (autodetect), with a clear message") {
  transport::PtyPair pty = open_pty();  // nobody serves it
  SUBCASE("fixed baud") {
    boost::asio::io_context io;
    SessionLog log;
    device::SessionOptions o = quick_options();
    o.baud = 921600;
    o.go_to_config_timeout = 500ms;
    o.reset_timeout = 500ms;
    device::Session s(io.get_executor(), serial_opener(pty.path()), pty.path(), o, log.handlers());
    const auto t0 = Clock::now();
    s.start();
    REQUIRE(device::run_until(io, 5000ms, [&] { return log.done(); }));
    const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
    const auto* f = log.last(SessionEventKind::failed);
    REQUIRE(f != nullptr);
    CHECK(f->error.is(DeviceErrc::no_response));
    CHECK(f->error.message.find(pty.path()) != std::string::npos);
    CHECK(f->error.message.find("921600 baud") != std::string::npos);
    CHECK(f->error.message.find("powered") != std::string::npos);
    CHECK(f->error.message.find('\n') == std::string::npos);
    CHECK(secs >= 1.4);
    CHECK(secs < 3.5);
    MESSAGE(f->error.message);
  }
  SUBCASE("autodetect") {
    boost::asio::io_context io;
    SessionLog log;
    device::SessionOptions o = quick_options();
    o.baud_candidates = {115200, 921600, 460800};
    device::Session s(io.get_executor(), serial_opener(pty.path()), pty.path(), o, log.handlers());
    s.start();
    REQUIRE(device::run_until(io, 5000ms, [&] { return log.done(); }));
    const auto* f = log.last(SessionEventKind::failed);
    REQUIRE(f != nullptr);
    CHECK(f->error.is(DeviceErrc::baud_not_found));
    CHECK(f->error.message.find("115200, 921600, 460800") != std::string::npos);
    MESSAGE(f->error.message);
  }
}

// The simulated Xsens device (SimDevice) and bus (SimBus): every reply byte-exact
// against frames built with the xbus builders and encoders, the power-up rule both
// ways, state rules, output configuration honoured (decoded back with the Parser and
// decode_mtdata2), errors 0x04 / 0x21 / 0x29, faults, bus routing, determinism.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "stepcal/sim/sim_bus.hpp"
#include "stepcal/sim/sim_device.hpp"
#include "stepcal/xbus/messages.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"

using namespace stepcal;
using namespace stepcal::sim;
using Bytes = std::vector<std::uint8_t>;
namespace xdi = xbus::xdi;
namespace mid = xbus::mid;

namespace {

constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t s = 1'000'000'000;
constexpr double kPi = 3.14159265358979323846;

// Gravity plus a sinusoid: acc x swings, the body turns about z at a sinusoidal rate;
// delta_q / delta_v consistent with them (midpoint rule).
class TestSource : public ImuSource {
 public:
  explicit TestSource(std::int64_t duration_ns = 60 * s) : duration_(duration_ns) {}
  static Eigen::Vector3d acc(double t) { return {0.5 * std::sin(2 * kPi * t), 0.0, 9.81}; }
  static Eigen::Vector3d gyr(double t) { return {0.0, 0.0, 0.3 + 0.2 * std::sin(2 * kPi * 0.5 * t)}; }
  ImuSample measure(std::int64_t t_ns, std::int64_t dt_ns) override {
    calls.emplace_back(t_ns, dt_ns);
    const double t = static_cast<double>(t_ns) * 1e-9;
    const double dt = static_cast<double>(dt_ns) * 1e-9;
    const double tm = t - dt / 2;
    ImuSample x;
    x.t_ns = t_ns;
    x.acc_mps2 = acc(tm);
    x.gyr_radps = gyr(tm);
    x.mag_au = Eigen::Vector3d(0.0, 0.4, -0.3);  // north and down, sensor aligned with ENU at rest
    const Eigen::Vector3d angle = x.gyr_radps * dt;
    x.delta_q = Eigen::Quaterniond(Eigen::AngleAxisd(angle.norm(), angle.norm() > 0 ? angle.normalized()
                                                                                  : Eigen::Vector3d::UnitZ()));
    x.delta_v_mps = x.acc_mps2 * dt;
    x.acc_clipped = clip_from_ns <= t_ns && t_ns < clip_until_ns;
    if (x.acc_clipped) x.acc_mps2 = {0.0, 0.0, 156.9};
    return x;
  }
  [[nodiscard]] std::int64_t duration_ns() const override { return duration_; }

  std::vector<std::pair<std::int64_t, std::int64_t>> calls;
  std::int64_t clip_from_ns = kNever, clip_until_ns = kNever;

 private:
  std::int64_t duration_;
};

Bytes frame_of(const xbus::Message& m) {
  auto f = xbus::encode_frame(m);
  REQUIRE(f.has_value());
  return *f;
}
Bytes frame_of(std::uint8_t bid, std::uint8_t m, const Bytes& payload = {}) {
  return frame_of(xbus::Message{bid, m, payload});
}
Bytes hex(std::initializer_list<int> v) {
  Bytes b;
  for (int x : v) b.push_back(static_cast<std::uint8_t>(x));
  return b;
}

struct Timed {
  std::int64_t t_ns;
  xbus::Message msg;
};

// Advances `ep` from its current time to `to` in `step` increments, parsing what comes
// out; each message is stamped with the advance() time that produced it.
template <class Endpoint>
std::vector<Timed> run(Endpoint& ep, std::int64_t from, std::int64_t to, std::int64_t step = ms,
                       Bytes* raw = nullptr, xbus::Parser* parser = nullptr) {
  std::vector<Timed> got;
  xbus::Parser local;
  xbus::Parser& p = parser ? *parser : local;
  Bytes out;
  for (std::int64_t t = from; t <= to; t += step) {
    out.clear();
    ep.advance(t, out);
    if (raw) raw->insert(raw->end(), out.begin(), out.end());
    p.feed(out, [&](const xbus::MessageView& m) { got.push_back({t, xbus::Message(m)}); });
  }
  return got;
}

// Everything the device sends from now to `to`, as bytes.
template <class Endpoint>
Bytes bytes_until(Endpoint& ep, std::int64_t to) {
  Bytes out;
  ep.advance(to, out);
  return out;
}

template <class Endpoint>
void send(Endpoint& ep, const xbus::Message& m, std::int64_t at) {
  const Bytes f = frame_of(m);
  ep.receive(f, at);
}

// A device already in Config: powered up, acked.
SimDeviceConfig base_config(ImuSource* src) {
  SimDeviceConfig c;
  c.source = src;
  return c;
}

void to_config(SimDevice& dev) {
  Bytes out;
  dev.advance(0, out);
  send(dev, xbus::wake_up_ack(), 0);
  dev.advance(10 * ms, out);
  REQUIRE(dev.state() == DeviceState::config);
}

// The one reply to `request` sent at `at`, advancing 10 ms.
xbus::Message ask(SimDevice& dev, const xbus::Message& request, Bytes* raw = nullptr) {
  const std::int64_t at = dev.now_ns();
  send(dev, request, at);
  const Bytes out = bytes_until(dev, at + 10 * ms);
  if (raw) *raw = out;
  auto msgs = xbus::parse_all(out);
  REQUIRE(msgs.size() == 1);
  return msgs.front();
}

std::vector<xbus::Packet> packets_of(const std::vector<Timed>& msgs, std::uint8_t bid = xbus::kBidMaster) {
  std::vector<xbus::Packet> out;
  for (const auto& m : msgs) {
    if (m.msg.mid != mid::mtdata2 || m.msg.bid != bid) continue;
    auto p = xbus::decode_mtdata2(m.msg.payload);
    REQUIRE(p.has_value());
    out.push_back(*p);
  }
  return out;
}

}  // namespace

TEST_CASE("power-up: WakeUp first, byte-exact") {
  TestSource src;
  SimDevice dev(base_config(&src));
  CHECK(dev.state() == DeviceState::rebooting);  // not powered yet
  const Bytes out = bytes_until(dev, 0);
  CHECK(out == hex({0xFA, 0xFF, 0x3E, 0x00, 0xC3}));
  CHECK(out == frame_of(0xFF, mid::wake_up));
  CHECK(dev.state() == DeviceState::waking);
}

TEST_CASE("power-up: WakeUpAck within 500 ms keeps Config") {
  TestSource src;
  SimDevice dev(base_config(&src));
  auto msgs = run(dev, 0, 400 * ms);
  REQUIRE(msgs.size() == 1);
  send(dev, xbus::wake_up_ack(), 400 * ms);
  msgs = run(dev, 401 * ms, 3 * s);
  CHECK(msgs.empty());  // no Configuration, no data
  CHECK(dev.state() == DeviceState::config);
}

TEST_CASE("power-up: GoToConfig within the window is acked and keeps Config") {
  TestSource src;
  SimDevice dev(base_config(&src));
  bytes_until(dev, 100 * ms);
  send(dev, xbus::go_to_config(), 100 * ms);
  const Bytes out = bytes_until(dev, 2 * s);
  CHECK(out == hex({0xFA, 0xFF, 0x31, 0x00, 0xD0}));
  CHECK(dev.state() == DeviceState::config);
}

TEST_CASE("power-up: no WakeUpAck → Configuration, eMTS, then Measurement") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.device_id = 0x00B4217A;
  SimDevice dev(c);
  auto msgs = run(dev, 0, 600 * ms);
  REQUIRE(msgs.size() >= 4);
  CHECK(msgs[0].msg.mid == mid::wake_up);
  CHECK(msgs[0].t_ns == 0);
  CHECK(msgs[1].msg.mid == mid::configuration);
  CHECK(msgs[1].t_ns == 500 * ms);
  CHECK(msgs[1].msg.payload.size() == 118);
  CHECK(msgs[2].msg.mid == mid::emts_data);
  CHECK(msgs[2].msg.payload.size() == 1320);
  CHECK(msgs[3].msg.mid == mid::mtdata2);
  CHECK(msgs[3].t_ns == 510 * ms);  // first 100 Hz tick after 500 ms
  CHECK(dev.state() == DeviceState::measurement);

  // The Configuration parses back to the device's values.
  auto conf = xbus::parse_configuration(msgs[1].msg.view());
  REQUIRE(conf.has_value());
  CHECK(conf->master_did == 0x00B4217A);
  CHECK(conf->sample_period == 1152);  // 115200 / 100 Hz
  CHECK(conf->output_skip_factor == 0);
  CHECK(conf->date == "20240101");
  CHECK(conf->time == "12000000");
  REQUIRE(conf->devices.size() == 1);
  CHECK(conf->devices[0].device_id == 0x00B4217A);
  // PC 2+3, STF 4+3, Acc/RoT/Mag 12+3 each, StatusWord 4+3.
  CHECK(conf->devices[0].data_length == 5 + 7 + 15 * 3 + 7);
  CHECK(conf->devices[0].data_length == msgs[3].msg.payload.size());

  // The eMTS went out as an extended-length frame.
  Bytes raw;
  SimDevice dev2(c);
  run(dev2, 0, 500 * ms, ms, &raw);
  const Bytes emts_frame = frame_of(0xFF, mid::emts_data, dev2.emts_payload());
  CHECK(emts_frame[3] == 0xFF);
  CHECK(std::search(raw.begin(), raw.end(), emts_frame.begin(), emts_frame.end()) != raw.end());
  // ... and is what an .mtb starts with: WakeUp, then exactly mtb_header().
  const Bytes header = dev2.mtb_header();
  REQUIRE(raw.size() >= 5 + header.size());
  CHECK(Bytes(raw.begin() + 5, raw.begin() + 5 + static_cast<std::ptrdiff_t>(header.size())) == header);
}

TEST_CASE("power-up: a late WakeUpAck is ignored, the device keeps streaming") {
  TestSource src;
  SimDevice dev(base_config(&src));
  run(dev, 0, 600 * ms);
  send(dev, xbus::wake_up_ack(), 600 * ms);
  auto msgs = run(dev, 601 * ms, 1 * s);
  CHECK(dev.state() == DeviceState::measurement);
  CHECK(packets_of(msgs).size() == 40);
  CHECK(dev.stats().messages_ignored == 1);
}

TEST_CASE("power-up at a later walk time, and found streaming") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.power_on_ns = 2 * s;
  SimDevice dev(c);
  CHECK(bytes_until(dev, 2 * s - 1).empty());
  CHECK(bytes_until(dev, 2 * s) == frame_of(0xFF, mid::wake_up));

  SimDeviceConfig c2 = base_config(&src);
  c2.power_up = PowerUp::measurement;
  SimDevice streaming(c2);
  auto msgs = run(streaming, 0, 100 * ms);
  REQUIRE(!msgs.empty());
  CHECK(msgs.front().msg.mid == mid::mtdata2);  // no WakeUp, no Configuration
  CHECK(packets_of(msgs).size() == 10);
}

TEST_CASE("replies are byte-exact") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.device_id = 0x00B41234;
  c.firmware = {4, 6, 0, std::nullopt, std::nullopt};
  c.hardware = {2, 1};
  SimDevice dev(c);
  to_config(dev);
  Bytes raw;

  ask(dev, xbus::req_did(), &raw);
  CHECK(raw == frame_of(0xFF, mid::device_id, hex({0x00, 0xB4, 0x12, 0x34})));
  CHECK(xbus::parse_device_id(xbus::parse_all(raw)[0].view())->id == 0x00B41234);

  ask(dev, xbus::req_product_code(), &raw);
  Bytes code{'M', 'T', 'w', '2', '-', '3', 'A', '7', 'G', '6'};
  code.resize(20, ' ');
  CHECK(raw == frame_of(0xFF, mid::product_code, code));
  CHECK(*xbus::parse_product_code(xbus::parse_all(raw)[0].view()) == "MTw2-3A7G6");

  ask(dev, xbus::req_fw_rev(), &raw);
  CHECK(raw == frame_of(0xFF, mid::firmware_rev, hex({4, 6, 0})));

  ask(dev, xbus::req_hardware_version(), &raw);
  CHECK(raw == frame_of(0xFF, mid::hardware_version, hex({2, 1})));

  ask(dev, xbus::req_configuration(), &raw);
  CHECK(raw == frame_of(0xFF, mid::configuration, dev.configuration_payload()));

  ask(dev, xbus::Message{0xFF, mid::req_emts}, &raw);
  CHECK(raw == frame_of(0xFF, mid::emts_data, dev.emts_payload()));

  ask(dev, xbus::req_baudrate(), &raw);
  CHECK(raw == frame_of(0xFF, mid::baudrate_ack, hex({0x02})));  // 115200

  ask(dev, *xbus::set_baudrate(921600), &raw);
  CHECK(raw == hex({0xFA, 0xFF, 0x19, 0x00, 0xE8}));  // the golden ack
  CHECK(dev.baud() == 921600);
  CHECK(dev.line_baud() == 115200);  // switches at the next Reset
  ask(dev, xbus::req_baudrate(), &raw);
  CHECK(*xbus::parse_baudrate(xbus::parse_all(raw)[0].view()) == 921600);

  ask(dev, xbus::set_no_rotation(5), &raw);
  CHECK(raw == frame_of(0xFF, mid::set_no_rotation_ack));

  ask(dev, xbus::req_option_flags(), &raw);
  CHECK(raw == frame_of(0xFF, mid::option_flags_ack, hex({0, 0, 0, 0})));
  ask(dev, xbus::set_option_flags(0x00000081, 0), &raw);
  CHECK(raw == frame_of(0xFF, mid::option_flags_ack, hex({0, 0, 0, 0x81})));
  ask(dev, xbus::set_option_flags(0, 0x00000001), &raw);
  CHECK(*xbus::parse_option_flags(xbus::parse_all(raw)[0].view()) == 0x80);

  // The output configuration: Req answers the current list; Set echoes.
  ask(dev, xbus::req_output_configuration(), &raw);
  auto cur = xbus::parse_output_configuration(xbus::parse_all(raw)[0].view());
  REQUIRE(cur.has_value());
  CHECK(*cur == SimDeviceConfig::default_output_configuration(100));
  const std::vector<xbus::OutputConfigEntry> want{
      {xdi::packet_counter, 0xFFFF}, {xdi::sample_time_fine, 0xFFFF}, {0x4021, 100}, {0x8021, 100}};
  const auto set = *xbus::set_output_configuration(want);
  ask(dev, set, &raw);
  CHECK(raw == frame_of(0xFF, mid::output_configuration_ack, set.payload));
  CHECK(*xbus::parse_output_configuration(xbus::parse_all(raw)[0].view()) == want);
  CHECK(dev.output_configuration() == want);

  ask(dev, xbus::go_to_config(), &raw);
  CHECK(raw == hex({0xFA, 0xFF, 0x31, 0x00, 0xD0}));

  // Unknown MID and a wrong payload size: Error 0x04.
  ask(dev, xbus::Message{0xFF, 0x5A}, &raw);
  CHECK(raw == frame_of(0xFF, mid::error, hex({0x04})));
  CHECK(raw == hex({0xFA, 0xFF, 0x42, 0x01, 0x04, 0xBA}));
  ask(dev, xbus::Message{0xFF, mid::req_did, hex({1})}, &raw);
  CHECK(raw == frame_of(0xFF, mid::error, hex({0x04})));
  auto e = xbus::parse_error(xbus::parse_all(raw)[0].view());
  CHECK(e->code == xbus::device_errc::invalid_message);
  ask(dev, xbus::Message{0xFF, mid::set_baudrate, hex({0x55})}, &raw);
  CHECK(raw == frame_of(0xFF, mid::error, hex({0x20})));

  // GoToMeasurement ack, byte-exact, then data.
  send(dev, xbus::go_to_measurement(), dev.now_ns());
  raw = bytes_until(dev, dev.now_ns() + 2 * ms);
  CHECK(raw == frame_of(0xFF, mid::go_to_measurement_ack));
  CHECK(dev.state() == DeviceState::measurement);
}

TEST_CASE("firmware revision in the 11-byte form") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.firmware = {4, 6, 0, 1234u, 56789u};
  SimDevice dev(c);
  to_config(dev);
  Bytes raw;
  ask(dev, xbus::req_fw_rev(), &raw);
  CHECK(raw == frame_of(0xFF, mid::firmware_rev, hex({4, 6, 0, 0, 0, 0x04, 0xD2, 0, 0, 0xDD, 0xD5})));
  CHECK(*xbus::parse_firmware_rev(xbus::parse_all(raw)[0].view()) == c.firmware);
}

TEST_CASE("replies come after the latency, state changes with them") {
  TestSource src;
  SimDevice dev(base_config(&src));
  to_config(dev);
  bytes_until(dev, 1 * s);
  send(dev, xbus::req_did(), 1 * s);
  CHECK(bytes_until(dev, 1 * s + 2 * ms - 1).empty());
  CHECK(xbus::parse_all(bytes_until(dev, 1 * s + 2 * ms)).size() == 1);

  // GoToMeasurement: packets only after the ack; GoToConfig: packets due before the
  // ack still go out, none after.
  send(dev, xbus::go_to_measurement(), dev.now_ns());
  auto msgs = run(dev, dev.now_ns(), 2 * s + 5 * ms);
  REQUIRE(!msgs.empty());
  CHECK(msgs.front().msg.mid == mid::go_to_measurement_ack);
  send(dev, xbus::go_to_config(), 2 * s + 5 * ms);
  msgs = run(dev, 2 * s + 5 * ms, 3 * s);
  REQUIRE(msgs.size() == 1);  // no packet due in (2.005, 2.007]
  CHECK(msgs[0].msg.mid == mid::go_to_config_ack);
  CHECK(msgs[0].t_ns == 2 * s + 7 * ms);
  CHECK(dev.state() == DeviceState::config);
}

TEST_CASE("Measurement state: only GoToConfig, GoToMeasurement, Reset, SetNoRotation") {
  TestSource src;
  SimDevice dev(base_config(&src));
  run(dev, 0, 600 * ms);
  REQUIRE(dev.state() == DeviceState::measurement);
  send(dev, xbus::req_did(), 600 * ms);
  auto msgs = run(dev, 601 * ms, 605 * ms);
  std::vector<xbus::Message> replies;
  for (auto& m : msgs)
    if (m.msg.mid != mid::mtdata2) replies.push_back(m.msg);
  REQUIRE(replies.size() == 1);
  CHECK(replies[0] == xbus::Message{0xFF, mid::error, hex({0x04})});
  send(dev, xbus::set_no_rotation(3), 605 * ms);
  msgs = run(dev, 606 * ms, 610 * ms);
  bool acked = false;
  for (auto& m : msgs) acked = acked || m.msg.mid == mid::set_no_rotation_ack;
  CHECK(acked);
  CHECK(dev.state() == DeviceState::measurement);
}

TEST_CASE("GoToConfig while streaming, and ignored N times by the fault knob") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.faults.ignore_go_to_config = 3;
  SimDevice dev(c);
  run(dev, 0, 1 * s);
  REQUIRE(dev.state() == DeviceState::measurement);
  int acks = 0;
  int tries = 0;
  for (std::int64_t t = 1 * s; t < 2 * s && acks == 0; t += 100 * ms) {
    send(dev, xbus::go_to_config(), t);
    ++tries;
    auto msgs = run(dev, t + ms, t + 100 * ms);
    for (auto& m : msgs) acks += m.msg.mid == mid::go_to_config_ack;
    if (acks == 0) {
      CHECK(packets_of(msgs).size() == 10);  // still streaming
    }
  }
  CHECK(tries == 4);
  CHECK(acks == 1);
  CHECK(dev.stats().go_to_config_ignored == 3);
  CHECK(dev.state() == DeviceState::config);
  // Once in Config, GoToConfig is acked every time.
  Bytes raw;
  ask(dev, xbus::go_to_config(), &raw);
  CHECK(raw == frame_of(0xFF, mid::go_to_config_ack));
}

TEST_CASE("SetOutputConfiguration honoured: items, rates, precision and frame bits") {
  TestSource src;
  SimDevice dev(base_config(&src));
  to_config(dev);
  const std::vector<xbus::OutputConfigEntry> cfg{
      {xdi::packet_counter, 0xFFFF},
      {xdi::sample_time_fine, 0xFFFF},
      {xdi::delta_q | 0x1, 500},           // fp12.20
      {xdi::acceleration | 0x4 | 0x1, 250},  // NED, fp12.20
      {xdi::rate_of_turn | 0x3, 100},      // float64
      {xdi::quaternion | 0x4, 50},         // NED, float32
      {xdi::delta_v | 0x2, 500},           // fp16.32
      {xdi::magnetic_field, 100},
      {xdi::status_word, 0xFFFF},
  };
  Bytes raw;
  // 500 packets/s need more than 115200 baud.
  CHECK(dev.output_bytes_per_s(cfg) > 11520);
  CHECK(ask(dev, *xbus::set_output_configuration(cfg)) == xbus::Message{0xFF, mid::error, hex({0x29})});
  ask(dev, *xbus::set_baudrate(921600), &raw);
  ask(dev, *xbus::set_output_configuration(cfg), &raw);
  REQUIRE(xbus::parse_all(raw)[0].mid == mid::output_configuration_ack);
  CHECK(dev.packet_rate_hz() == 500);
  ask(dev, xbus::req_configuration(), &raw);
  CHECK(xbus::parse_configuration(xbus::parse_all(raw)[0].view())->sample_period == 230);  // round(115200/500)

  const std::int64_t t0 = dev.now_ns();
  send(dev, xbus::go_to_measurement(), t0);
  auto msgs = run(dev, t0, t0 + 2 * s + 100 * ms, 5 * ms);
  auto pk = packets_of(msgs);
  REQUIRE(pk.size() > 1000);

  std::map<std::uint16_t, int> count;
  for (std::size_t i = 0; i < pk.size(); ++i) {
    const auto& p = pk[i];
    for (auto x : p.item_order) ++count[x];
    REQUIRE(p.packet_counter.has_value());
    REQUIRE(p.sample_time_fine.has_value());
    REQUIRE(p.delta_q.has_value());
    REQUIRE(p.delta_v_mps.has_value());
    REQUIRE(p.status_word.has_value());
    if (i > 0) {
      CHECK(static_cast<std::uint16_t>(*p.packet_counter - *pk[i - 1].packet_counter) == 1);
      CHECK(*p.sample_time_fine - *pk[i - 1].sample_time_fine == 20);  // 10000 / 500 Hz
    }
    // SampleTimeFine is the walk clock: the acc item is present exactly on 4 ms ticks.
    CHECK(p.acc_mps2.has_value() == (*p.sample_time_fine % 40 == 0));
    CHECK(p.gyr_radps.has_value() == (*p.sample_time_fine % 100 == 0));
    CHECK(p.quaternion.has_value() == (*p.sample_time_fine % 200 == 0));
    CHECK(p.delta_q->precision == xbus::Precision::fp1220);
    CHECK(p.delta_v_mps->precision == xbus::Precision::fp1632);
    if (p.acc_mps2) {
      CHECK(p.acc_mps2->precision == xbus::Precision::fp1220);
      CHECK(p.acc_mps2->frame == xbus::CoordinateFrame::ned);
      // The mean over its 4 ms interval of the two 2 ms samples (each the source's
      // midpoint value).
      const double t = static_cast<double>(*p.sample_time_fine) * 1e-4;
      const double mean = (TestSource::acc(t - 0.001)[0] + TestSource::acc(t - 0.003)[0]) / 2;
      CHECK(p.acc_mps2->v[0] == doctest::Approx(mean).epsilon(1e-4).scale(0));
      CHECK(p.acc_mps2->v[2] == doctest::Approx(9.81).epsilon(1e-5).scale(0));
    }
    if (p.gyr_radps) CHECK(p.gyr_radps->precision == xbus::Precision::float64);
    if (p.quaternion) {
      CHECK(p.quaternion->frame == xbus::CoordinateFrame::ned);
      CHECK(p.quaternion->precision == xbus::Precision::float32);
    }
  }
  // Per second: 500 packets, acc 250, gyr 100, quaternion 50 (about 2.1 s streamed).
  const double secs = static_cast<double>(pk.size()) / 500.0;
  CHECK(count[xdi::acceleration | 0x5] == doctest::Approx(250 * secs).epsilon(0.01).scale(0));
  CHECK(count[xdi::rate_of_turn | 0x3] == doctest::Approx(100 * secs).epsilon(0.02).scale(0));
  CHECK(count[xdi::quaternion | 0x4] == doctest::Approx(50 * secs).epsilon(0.03).scale(0));
  // Items keep the order of the output configuration.
  for (const auto& p : pk) {
    std::vector<std::uint16_t> order;
    for (const auto& e : cfg)
      if (std::find(p.item_order.begin(), p.item_order.end(), e.xdi) != p.item_order.end()) order.push_back(e.xdi);
    CHECK(order == p.item_order);
  }
  // Every packet is valid MTData2 that re-encodes to the same bytes.
  for (const auto& m : msgs) {
    if (m.msg.mid != mid::mtdata2) continue;
    auto p = xbus::decode_mtdata2(m.msg.payload);
    CHECK(*xbus::encode_mtdata2(*p) == m.msg.payload);
  }
}

TEST_CASE("lower-rate DeltaQ/DeltaV compose the per-packet increments") {
  TestSource src;
  SimDevice dev(base_config(&src));
  to_config(dev);
  const std::vector<xbus::OutputConfigEntry> cfg{
      {xdi::sample_time_fine, 0xFFFF}, {xdi::rate_of_turn | 0x3, 100}, {xdi::delta_q | 0x3, 20}};
  Bytes raw;
  ask(dev, *xbus::set_output_configuration(cfg), &raw);
  REQUIRE(xbus::parse_all(raw)[0].mid == mid::output_configuration_ack);
  send(dev, xbus::go_to_measurement(), dev.now_ns());
  auto pk = packets_of(run(dev, dev.now_ns(), dev.now_ns() + 1 * s, 10 * ms));
  // DeltaQ at 20 Hz: rotation angle ≈ ∫ω dt over 50 ms ≈ Σ of the five 10 ms gyro means.
  double sum = 0;
  int checked = 0;
  for (const auto& p : pk) {
    sum += p.gyr_radps->v[2] * 0.01;
    if (p.delta_q) {
      const Eigen::Quaterniond q(p.delta_q->v[0], p.delta_q->v[1], p.delta_q->v[2], p.delta_q->v[3]);
      if (checked++ > 0) CHECK(2 * std::atan2(q.z(), q.w()) == doctest::Approx(sum).epsilon(1e-9).scale(0));
      sum = 0;
    }
  }
  CHECK(checked >= 19);
}

TEST_CASE("Quaternion: aligned from gravity and field, then integrated; frames") {
  TestSource src;
  SimDevice dev(base_config(&src));
  to_config(dev);
  const std::vector<xbus::OutputConfigEntry> cfg{{xdi::sample_time_fine, 0xFFFF},
                                                 {xdi::quaternion | 0x3, 100},
                                                 {xdi::quaternion | 0x4, 100}};
  // Two quaternion items is a duplicate type: refused.
  Bytes raw;
  ask(dev, *xbus::set_output_configuration(cfg), &raw);
  CHECK(xbus::parse_all(raw)[0] == xbus::Message{0xFF, mid::error, hex({0x21})});

  const std::vector<xbus::OutputConfigEntry> enu{{xdi::sample_time_fine, 0xFFFF},
                                                 {xdi::quaternion | 0x3, 100},
                                                 {xdi::euler_angles | 0x3, 100}};
  ask(dev, *xbus::set_output_configuration(enu), &raw);
  send(dev, xbus::go_to_measurement(), dev.now_ns());
  const std::int64_t t0 = dev.now_ns();
  auto pk = packets_of(run(dev, t0, t0 + 1 * s, 10 * ms));
  REQUIRE(pk.size() >= 99);
  // First sample: TRIAD on (0.5 sin, 0, 9.81) and a north-down field → a tilt of at
  // most 3°, yaw near 0 (x east).
  CHECK(std::fabs(pk[0].euler_deg->v[2]) < 1.0);
  CHECK(std::fabs(pk[0].euler_deg->v[1]) < 3.0);
  // Yaw then follows the integral of the z rate (the small tilt aside).
  double turned = 0;
  for (std::size_t i = 1; i < pk.size(); ++i) {
    const double t = static_cast<double>(*pk[i].sample_time_fine) * 1e-4;
    turned += TestSource::gyr(t - 0.005)[2] * 0.01 * 57.29577951308232;
  }
  CHECK(pk.back().euler_deg->v[2] - pk[0].euler_deg->v[2] == doctest::Approx(turned).epsilon(2e-3).scale(0));
  const auto& q = pk.back().quaternion->v;
  CHECK(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] == doctest::Approx(1.0));
}

TEST_CASE("invalid output configuration → Error 0x21") {
  TestSource src;
  SimDevice dev(base_config(&src));
  to_config(dev);
  const auto err21 = xbus::Message{0xFF, mid::error, hex({0x21})};
  auto try_cfg = [&](std::vector<xbus::OutputConfigEntry> e) {
    Bytes payload;
    for (auto x : e) {
      payload.push_back(static_cast<std::uint8_t>(x.xdi >> 8));
      payload.push_back(static_cast<std::uint8_t>(x.xdi));
      payload.push_back(static_cast<std::uint8_t>(x.freq_hz >> 8));
      payload.push_back(static_cast<std::uint8_t>(x.freq_hz));
    }
    return ask(dev, xbus::Message{0xFF, mid::set_output_configuration, payload});
  };
  CHECK(try_cfg({{xdi::acceleration, 300}}) == err21);    // 1000 % 300 != 0
  CHECK(try_cfg({{xdi::acceleration, 2000}}) == err21);   // above the base rate
  CHECK(try_cfg({{xdi::acceleration, 0}}) == err21);
  CHECK(try_cfg({{xdi::gnss_pvt_data, 4}}) == err21);     // no GNSS on an MTw
  CHECK(try_cfg({{0x9990, 100}}) == err21);               // unknown XDI
  CHECK(try_cfg({{xdi::acceleration | 0xC, 100}}) == err21);  // reserved frame
  std::vector<xbus::OutputConfigEntry> many(33, {xdi::acceleration, 100});
  CHECK(try_cfg(many) == err21);
  // A payload that is not whole entries: 0x04.
  CHECK(ask(dev, xbus::Message{0xFF, mid::set_output_configuration, hex({0x40, 0x20, 0x00})}) ==
        xbus::Message{0xFF, mid::error, hex({0x04})});
  // Unchanged after the failures.
  CHECK(dev.output_configuration() == SimDeviceConfig::default_output_configuration(100));
  // Valid rates dividing 1000: accepted.
  for (int rate : {1, 2, 4, 5, 8, 10, 20, 25, 40, 50, 100, 125, 200}) {
    const auto r = static_cast<std::uint16_t>(rate);
    CHECK(try_cfg({{xdi::packet_counter, 0xFFFF}, {xdi::acceleration, r}}).mid == mid::output_configuration_ack);
  }
}

TEST_CASE("output exceeding the baud's capacity → Error 0x29") {
  TestSource src;
  SimDevice dev(base_config(&src));
  to_config(dev);
  const auto err29 = xbus::Message{0xFF, mid::error, hex({0x29})};
  // 1 kHz of float64 acc + gyr + mag + counters: ~90 kB/s.
  const std::vector<xbus::OutputConfigEntry> heavy{{xdi::packet_counter, 0xFFFF},
                                                   {xdi::sample_time_fine, 0xFFFF},
                                                   {xdi::acceleration | 0x3, 1000},
                                                   {xdi::rate_of_turn | 0x3, 1000},
                                                   {xdi::magnetic_field | 0x3, 1000}};
  CHECK(dev.output_bytes_per_s(heavy) == doctest::Approx(1000.0 * (4 + 5 + 7 + 3 * 27 + 1)));
  CHECK(ask(dev, *xbus::set_output_configuration(heavy)) == err29);
  CHECK(ask(dev, *xbus::set_baudrate(460800)) == xbus::Message{0xFF, mid::baudrate_ack});
  CHECK(ask(dev, *xbus::set_output_configuration(heavy)) == err29);  // 98 kB/s > 46 kB/s
  CHECK(ask(dev, *xbus::set_baudrate(2000000)) == xbus::Message{0xFF, mid::baudrate_ack});
  CHECK(ask(dev, *xbus::set_output_configuration(heavy)).mid == mid::output_configuration_ack);
  // Lowering the baud afterwards: GoToMeasurement refuses.
  CHECK(ask(dev, *xbus::set_baudrate(115200)) == xbus::Message{0xFF, mid::baudrate_ack});
  CHECK(ask(dev, xbus::go_to_measurement()) == err29);
  CHECK(dev.state() == DeviceState::config);
}

TEST_CASE("Reset: ResetAck, then WakeUp again; PacketCounter restarts; baud switches") {
  TestSource src;
  SimDevice dev(base_config(&src));
  run(dev, 0, 1 * s);  // streaming
  send(dev, xbus::go_to_config(), 1 * s);
  run(dev, 1 * s, 1 * s + 10 * ms);
  CHECK(ask(dev, *xbus::set_baudrate(921600)) == xbus::Message{0xFF, mid::baudrate_ack});
  const std::int64_t t = dev.now_ns();
  send(dev, xbus::reset(), t);
  auto msgs = run(dev, t, t + 800 * ms);
  REQUIRE(msgs.size() >= 5);
  CHECK(msgs[0].msg == xbus::Message{0xFF, mid::reset_ack});
  CHECK(msgs[0].t_ns == t + 2 * ms);
  CHECK(msgs[1].msg == xbus::Message{0xFF, mid::wake_up});
  CHECK(msgs[1].t_ns == t + 102 * ms);
  CHECK(msgs[2].msg.mid == mid::configuration);
  CHECK(msgs[2].t_ns == t + 602 * ms);
  CHECK(msgs[3].msg.mid == mid::emts_data);
  auto pk = packets_of(msgs);
  REQUIRE(!pk.empty());
  CHECK(*pk[0].packet_counter == 0);
  CHECK(dev.line_baud() == 921600);
}

TEST_CASE("SampleTimeFine follows the walk clock and wraps at 2^32; PacketCounter wraps") {
  TestSource src(10000 * s);
  SimDeviceConfig c = base_config(&src);
  c.sample_time_offset = 4294967296ULL - 500;  // 50 ms before the wrap
  c.power_up = PowerUp::measurement;
  SimDevice dev(c);
  auto pk = packets_of(run(dev, 0, 100 * ms));
  REQUIRE(pk.size() == 10);
  CHECK(*pk[0].sample_time_fine == 4294967296ULL - 500 + 100);  // first tick: 10 ms
  CHECK(*pk[4].sample_time_fine == 0);
  CHECK(*pk[9].sample_time_fine == 500);

  // Products whose SampleTimeFine wraps at one day.
  SimDeviceConfig cd = c;
  cd.sample_time_wrap = 864'000'000;
  cd.sample_time_offset = 864'000'000 - 300;
  SimDevice day(cd);
  auto pd = packets_of(run(day, 0, 50 * ms));
  REQUIRE(pd.size() == 5);
  CHECK(*pd[1].sample_time_fine == 864'000'000 - 100);
  CHECK(*pd[3].sample_time_fine == 100);

  // 65536 packets later the counter is back at the start.
  Bytes out;
  dev.advance(100 * ms + 65536LL * 10 * ms, out);
  CHECK(dev.packet_counter() == static_cast<std::uint16_t>(10 + 65536));
  auto last = packets_of(run(dev, dev.now_ns() + 10 * ms, dev.now_ns() + 10 * ms));
  REQUIRE(last.size() == 1);
  CHECK(*last[0].packet_counter == 10);
}

TEST_CASE("measure() is called once per packet with the interval since the last one") {
  TestSource src(2 * s);
  SimDevice dev(base_config(&src));
  run(dev, 0, 3 * s, 7 * ms);
  REQUIRE(!src.calls.empty());
  CHECK(src.calls[0] == std::pair<std::int64_t, std::int64_t>{510 * ms, 10 * ms});
  for (std::size_t i = 1; i < src.calls.size(); ++i) {
    CHECK(src.calls[i].first == src.calls[i - 1].first + 10 * ms);
    CHECK(src.calls[i].second == 10 * ms);
  }
  // The walk ends at 2 s: no packet after it, the device is finished.
  CHECK(src.calls.back().first == 2 * s);
  CHECK(dev.finished(2 * s));
  CHECK_FALSE(dev.finished(2 * s - 1));
  CHECK_FALSE(dev.streaming());
}

TEST_CASE("StatusWord clipping bits") {
  TestSource src;
  src.clip_from_ns = 700 * ms;
  src.clip_until_ns = 720 * ms;
  SimDevice dev(base_config(&src));
  auto pk = packets_of(run(dev, 0, 800 * ms));
  int clipped = 0;
  for (const auto& p : pk) {
    const std::uint32_t sw = *p.status_word;
    CHECK((sw & 0x1) != 0);  // self-test ok
    CHECK((sw & 0x2) != 0);  // orientation valid
    const double t = static_cast<double>(*p.sample_time_fine) * 1e-4;
    if (t > 0.7 - 1e-9 && t < 0.72 - 1e-9) {
      CHECK(sw == (0x3U | (1U << 10) | (1U << 19)));  // acc z clipped
      ++clipped;
    } else {
      CHECK(sw == 0x3U);
    }
  }
  CHECK(clipped == 2);
}

TEST_CASE("faults: dropped packets are PacketCounter gaps") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.power_up = PowerUp::measurement;
  c.faults.drop_every_nth = 10;
  SimDevice dev(c);
  auto pk = packets_of(run(dev, 0, 10 * s, 50 * ms));
  CHECK(pk.size() == 900);
  CHECK(dev.stats().packets_dropped == 100);
  int gaps = 0;
  for (std::size_t i = 1; i < pk.size(); ++i) {
    const auto d = static_cast<std::uint16_t>(*pk[i].packet_counter - *pk[i - 1].packet_counter);
    CHECK((d == 1 || d == 2));
    gaps += d == 2;
    CHECK(*pk[i].sample_time_fine - *pk[i - 1].sample_time_fine == 100U * d);
  }
  CHECK(gaps == 99);  // the 100th drop is the last packet

  SimDeviceConfig c2 = base_config(&src);
  c2.power_up = PowerUp::measurement;
  c2.faults.drop_probability = 0.1;
  SimDevice dev2(c2);
  auto pk2 = packets_of(run(dev2, 0, 20 * s, 50 * ms));
  const auto dropped = dev2.stats().packets_dropped;
  CHECK(pk2.size() + dropped == 2000);
  CHECK(dropped > 150);
  CHECK(dropped < 250);
}

TEST_CASE("faults: corrupted bytes show as checksum errors the Parser counts") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.power_up = PowerUp::measurement;
  c.faults.corrupt_byte_probability = 0.001;
  SimDevice dev(c);
  xbus::Parser parser;
  Bytes raw;
  auto msgs = run(dev, 0, 20 * s, 50 * ms, &raw, &parser);
  const auto corrupted = dev.stats().bytes_corrupted;
  CHECK(corrupted > 0);
  CHECK(parser.stats().checksum_errors > 0);
  // Every corrupted packet is lost (or found as garbage), intact ones come through.
  CHECK(msgs.size() < 2000);
  CHECK(msgs.size() + corrupted >= 2000);
  for (const auto& m : msgs) CHECK(m.msg.mid == mid::mtdata2);
}

TEST_CASE("faults: stall and disconnect") {
  TestSource src;
  SimDeviceConfig c = base_config(&src);
  c.power_up = PowerUp::measurement;
  c.faults.stall_from_ns = 1 * s;
  c.faults.stall_until_ns = 2 * s;
  c.faults.disconnect_at_ns = 3 * s;
  SimDevice dev(c);
  auto msgs = run(dev, 0, 4 * s);
  auto pk = packets_of(msgs);
  for (const auto& m : msgs) {
    CHECK_FALSE((m.t_ns >= 1 * s && m.t_ns < 2 * s));
    CHECK(m.t_ns < 3 * s);
  }
  CHECK(dev.stats().packets_lost_stalled == 100);
  // The gap in the counter is the stall.
  std::size_t gap_at = 0;
  for (std::size_t i = 1; i < pk.size(); ++i)
    if (static_cast<std::uint16_t>(*pk[i].packet_counter - *pk[i - 1].packet_counter) != 1) gap_at = i;
  REQUIRE(gap_at > 0);
  CHECK(static_cast<std::uint16_t>(*pk[gap_at].packet_counter - *pk[gap_at - 1].packet_counter) == 101);
  CHECK(dev.disconnected());
  CHECK(dev.state() == DeviceState::off);
  CHECK(dev.finished(3 * s));
  // Deaf and silent for good.
  send(dev, xbus::go_to_config(), 4 * s);
  CHECK(bytes_until(dev, 5 * s).empty());

  // Disconnect on request; a stall set at run time.
  SimDeviceConfig c2 = base_config(&src);
  c2.power_up = PowerUp::measurement;
  SimDevice dev2(c2);
  run(dev2, 0, 1 * s);
  dev2.stall(1 * s, 1 * s + 500 * ms);
  CHECK(packets_of(run(dev2, 1 * s + 1, 1 * s + 500 * ms - 1)).empty());
  CHECK(!packets_of(run(dev2, 1 * s + 500 * ms, 1 * s + 600 * ms)).empty());
  dev2.disconnect(dev2.now_ns());
  CHECK(bytes_until(dev2, 3 * s).empty());
  CHECK(dev2.disconnected());
}

TEST_CASE("determinism: same seed, same bytes, however advance() is called") {
  auto make = [](std::uint64_t seed, ImuSource* src) {
    SimDeviceConfig c;
    c.source = src;
    c.faults.drop_probability = 0.05;
    c.faults.corrupt_byte_probability = 0.002;
    c.faults.seed = seed;
    return SimDevice(c);
  };
  auto session = [&](std::uint64_t seed, std::int64_t step) {
    TestSource src;
    SimDevice dev = make(seed, &src);
    Bytes all;
    Bytes out;
    for (std::int64_t t = 0; t <= 5 * s; t += step) {
      if (t == 3 * s) send(dev, xbus::go_to_config(), t);
      if (t == 4 * s) send(dev, xbus::go_to_measurement(), t);
      out.clear();
      dev.advance(t, out);
      all.insert(all.end(), out.begin(), out.end());
    }
    return all;
  };
  const Bytes a = session(7, 1 * ms);
  const Bytes b = session(7, 1 * ms);
  const Bytes c = session(7, 250 * ms);  // coarser advance() calls: same bytes
  const Bytes d = session(8, 1 * ms);
  CHECK(a.size() > 10000);
  CHECK(a == b);
  CHECK(a == c);
  CHECK(a != d);
}

TEST_CASE("two stand-alone devices on one walk clock sample the same instants") {
  TestSource foot, pocket;
  SimDeviceConfig f = base_config(&foot);
  f.device_id = 0x00B40F00;
  SimDeviceConfig p = base_config(&pocket);
  p.device_id = 0x00B40B00;
  SimDevice a(f), b(p);
  std::vector<Timed> ma, mb;
  for (std::int64_t t = 0; t <= 2 * s; t += 3 * ms) {  // one clock drives both
    auto x = run(a, t, t);
    auto y = run(b, t, t);
    ma.insert(ma.end(), x.begin(), x.end());
    mb.insert(mb.end(), y.begin(), y.end());
  }
  auto pa = packets_of(ma), pb = packets_of(mb);
  REQUIRE(pa.size() == pb.size());
  REQUIRE(pa.size() == 149);  // ticks 510 ms … 1990 ms
  for (std::size_t i = 0; i < pa.size(); ++i) CHECK(*pa[i].sample_time_fine == *pb[i].sample_time_fine);
}

// ---------------------------------------------------------------------------------
// Bus mode

namespace {

SimBus make_bus(TestSource& foot, TestSource& pocket, SimBusConfig bc = {}) {
  SimDeviceConfig f;
  f.device_id = 0x00B40F00;
  f.source = &foot;
  SimDeviceConfig p;
  p.device_id = 0x00B40B00;
  p.source = &pocket;
  return SimBus(bc, {f, p});
}

// Sends `m` at `t`, returns everything sent in the following 10 ms; t moves on.
struct BusHost {
  SimBus& bus;
  std::int64_t t;
  std::vector<xbus::Message> ask(const xbus::Message& m, Bytes* raw = nullptr) {
    send(bus, m, t);
    const Bytes out = bytes_until(bus, t + 10 * ms);
    t += 10 * ms;
    if (raw) *raw = out;
    return xbus::parse_all(out);
  }
};

}  // namespace

TEST_CASE("bus: master wakes, routes by BID, devices answer with their own BID") {
  TestSource foot, pocket;
  SimBus bus = make_bus(foot, pocket);
  CHECK(bytes_until(bus, 0) == frame_of(0xFF, mid::wake_up));
  send(bus, xbus::wake_up_ack(), 0);
  CHECK(bytes_until(bus, 1 * s).empty());
  CHECK(bus.state() == DeviceState::config);
  CHECK(bus.device(0).config().bid == 1);
  CHECK(bus.device(1).config().bid == 2);

  BusHost host{bus, 1 * s};
  Bytes raw;
  host.ask(xbus::req_did(), &raw);
  CHECK(raw == frame_of(0xFF, mid::device_id, hex({0x0B, 0x40, 0x00, 0x01})));
  host.ask(xbus::req_did(1), &raw);
  CHECK(raw == frame_of(0x01, mid::device_id, hex({0x00, 0xB4, 0x0F, 0x00})));
  host.ask(xbus::req_did(2), &raw);
  CHECK(raw == frame_of(0x02, mid::device_id, hex({0x00, 0xB4, 0x0B, 0x00})));

  // Broadcast: every device answers with its BID.
  auto all = host.ask(xbus::req_did(xbus::kBidBroadcast));
  REQUIRE(all.size() == 2);
  CHECK(all[0] == xbus::Message{0x01, mid::device_id, hex({0x00, 0xB4, 0x0F, 0x00})});
  CHECK(all[1] == xbus::Message{0x02, mid::device_id, hex({0x00, 0xB4, 0x0B, 0x00})});
  // Nobody at BID 5.
  CHECK(host.ask(xbus::req_did(5)).empty());
  CHECK(bus.stats().unrouted_messages == 1);

  auto pc = host.ask(xbus::req_product_code());
  CHECK(*xbus::parse_product_code(pc.at(0).view()) == "SIM-XBUS-MASTER");
  pc = host.ask(xbus::req_product_code(2));
  CHECK(pc.at(0).bid == 2);
  CHECK(*xbus::parse_product_code(pc.at(0).view()) == "MTw2-3A7G6");
  CHECK(host.ask(xbus::Message{0xFF, 0x5A}).at(0) == xbus::Message{0xFF, mid::error, hex({0x04})});
  CHECK(host.ask(xbus::Message{0x01, 0x5A}).at(0) == xbus::Message{0x01, mid::error, hex({0x04})});

  // The master's Configuration lists both devices.
  auto conf_msg = host.ask(xbus::req_configuration(), &raw);
  CHECK(raw == frame_of(0xFF, mid::configuration, bus.configuration_payload()));
  CHECK(conf_msg.at(0).payload.size() == 98 + 2 * 20);
  auto conf = xbus::parse_configuration(conf_msg.at(0).view());
  REQUIRE(conf.has_value());
  CHECK(conf->master_did == 0x0B400001);
  REQUIRE(conf->devices.size() == 2);
  CHECK(conf->devices[0].device_id == 0x00B40F00);
  CHECK(conf->devices[1].device_id == 0x00B40B00);
  CHECK(conf->devices[0].data_length == 64);

  // SetOutputConfiguration through the master reaches both devices.
  const std::vector<xbus::OutputConfigEntry> cfg{
      {xdi::packet_counter, 0xFFFF}, {xdi::sample_time_fine, 0xFFFF}, {0x4020, 100}, {0x8020, 100}};
  const auto set = *xbus::set_output_configuration(cfg);
  host.ask(set, &raw);
  CHECK(raw == frame_of(0xFF, mid::output_configuration_ack, set.payload));
  CHECK(bus.device(0).output_configuration() == cfg);
  CHECK(bus.device(1).output_configuration() == cfg);

  // Measurement: one ack from the master, data from both BIDs on one clock.
  auto r = host.ask(xbus::go_to_measurement());
  REQUIRE(!r.empty());
  CHECK(r[0] == xbus::Message{0xFF, mid::go_to_measurement_ack});
  auto msgs = run(bus, host.t, host.t + 1 * s, 4 * ms);
  host.t += 1 * s + 4 * ms;
  auto p1 = packets_of(msgs, 1), p2 = packets_of(msgs, 2);
  CHECK(p1.size() >= 100);
  REQUIRE(p1.size() == p2.size());
  for (std::size_t i = 0; i < p1.size(); ++i) {
    CHECK(*p1[i].sample_time_fine == *p2[i].sample_time_fine);
    CHECK(*p1[i].packet_counter == *p2[i].packet_counter);
  }
  // Frames alternate foot, pocket at each instant.
  std::vector<std::uint8_t> bids;
  for (const auto& m : msgs)
    if (m.msg.mid == mid::mtdata2) bids.push_back(m.msg.bid);
  for (std::size_t i = 0; i < bids.size(); ++i) CHECK(bids[i] == (i % 2 == 0 ? 1 : 2));

  // Requests other than the allowed ones are refused by the master while measuring.
  auto refused = host.ask(xbus::req_did());
  bool err = false;
  for (auto& m : refused) err = err || m == xbus::Message{0xFF, mid::error, hex({0x04})};
  CHECK(err);

  // GoToConfig via the master stops both.
  auto stop = host.ask(xbus::go_to_config());
  CHECK(stop.back() == xbus::Message{0xFF, mid::go_to_config_ack});
  CHECK(bus.device(0).state() == DeviceState::config);
  CHECK(bus.device(1).state() == DeviceState::config);
  CHECK(host.ask(xbus::req_did()).size() == 1);  // silent otherwise

  // One device alone: GoToMeasurement to BID 2.
  r = host.ask(xbus::go_to_measurement(2));
  CHECK(r.at(0) == xbus::Message{0x02, mid::go_to_measurement_ack});
  msgs = run(bus, host.t, host.t + 200 * ms, 5 * ms);
  CHECK(packets_of(msgs, 1).empty());
  CHECK(packets_of(msgs, 2).size() >= 19);
}

TEST_CASE("bus: no WakeUpAck → master Configuration, eMTS of each BID, both stream") {
  TestSource foot, pocket;
  SimBus bus = make_bus(foot, pocket);
  auto msgs = run(bus, 0, 600 * ms);
  REQUIRE(msgs.size() >= 6);
  CHECK(msgs[0].msg == xbus::Message{0xFF, mid::wake_up});
  CHECK(msgs[1].msg.bid == 0xFF);
  CHECK(msgs[1].msg.mid == mid::configuration);
  CHECK(msgs[1].msg.payload.size() == 138);
  CHECK(msgs[2].msg == xbus::Message{0x01, mid::emts_data, bus.device(0).emts_payload()});
  CHECK(msgs[3].msg == xbus::Message{0x02, mid::emts_data, bus.device(1).emts_payload()});
  Bytes header;
  for (int i = 1; i <= 3; ++i) {
    const Bytes f = frame_of(msgs[static_cast<std::size_t>(i)].msg);
    header.insert(header.end(), f.begin(), f.end());
  }
  CHECK(header == bus.mtb_header());
  CHECK(packets_of(msgs, 1).size() == 10);
  CHECK(packets_of(msgs, 2).size() == 10);
  CHECK(bus.streaming());
}

TEST_CASE("bus: the link's capacity is shared by the devices") {
  TestSource foot, pocket;
  SimBusConfig bc;
  bc.baud = 115200;  // 11520 B/s; one device at the default 100 Hz needs 6900
  SimBus bus = make_bus(foot, pocket, bc);
  send(bus, xbus::wake_up_ack(), 0);
  bytes_until(bus, 100 * ms);
  BusHost host{bus, 100 * ms};
  CHECK(host.ask(xbus::go_to_measurement()).at(0) == xbus::Message{0xFF, mid::error, hex({0x29})});
  CHECK(host.ask(xbus::go_to_measurement(1)).at(0) == xbus::Message{0x01, mid::error, hex({0x29})});
  const std::vector<xbus::OutputConfigEntry> light{{xdi::packet_counter, 0xFFFF}, {0x4020, 50}};
  // Through the master: both devices at 50 Hz fit.
  CHECK(host.ask(*xbus::set_output_configuration(light)).at(0).mid == mid::output_configuration_ack);
  // A heavier config for device 1 alone does not fit beside device 2's.
  const std::vector<xbus::OutputConfigEntry> heavy{{xdi::packet_counter, 0xFFFF}, {0x4023, 200}, {0x8023, 200}};
  CHECK(host.ask(*xbus::set_output_configuration(heavy, 1)).at(0) == xbus::Message{0x01, mid::error, hex({0x29})});
  CHECK(host.ask(*xbus::set_baudrate(921600)).at(0) == xbus::Message{0xFF, mid::baudrate_ack});
  CHECK(host.ask(*xbus::set_output_configuration(heavy, 1)).at(0).mid == mid::output_configuration_ack);
  CHECK(host.ask(xbus::go_to_measurement()).at(0) == xbus::Message{0xFF, mid::go_to_measurement_ack});
}

TEST_CASE("bus: Reset and the master's GoToConfig fault") {
  TestSource foot, pocket;
  SimBusConfig bc;
  bc.ignore_go_to_config = 2;
  SimBus bus = make_bus(foot, pocket, bc);
  run(bus, 0, 1 * s);
  REQUIRE(bus.streaming());
  BusHost host{bus, 1 * s};
  int acks = 0;
  int tries = 0;
  while (acks == 0 && tries < 10) {
    ++tries;
    for (auto& m : host.ask(xbus::go_to_config())) acks += m.mid == mid::go_to_config_ack;
  }
  CHECK(tries == 3);
  CHECK(!bus.streaming());
  auto r = host.ask(xbus::reset());
  CHECK(r.at(0) == xbus::Message{0xFF, mid::reset_ack});
  auto msgs = run(bus, host.t, host.t + 800 * ms);
  REQUIRE(msgs.size() > 3);
  CHECK(msgs[0].msg == xbus::Message{0xFF, mid::wake_up});
  CHECK(msgs[1].msg.mid == mid::configuration);
  auto p1 = packets_of(msgs, 1);
  REQUIRE(!p1.empty());
  CHECK(*p1[0].packet_counter == 0);
}

TEST_CASE("bus: determinism") {
  auto session = [](std::int64_t step) {
    TestSource foot, pocket;
    SimBus bus = make_bus(foot, pocket);
    Bytes all, out;
    for (std::int64_t t = 0; t <= 3 * s; t += step) {
      if (t == 2 * s) send(bus, xbus::go_to_config(), t);
      out.clear();
      bus.advance(t, out);
      all.insert(all.end(), out.begin(), out.end());
    }
    return all;
  };
  const Bytes a = session(ms);
  CHECK(a.size() > 10000);
  CHECK(a == session(ms));
  CHECK(a == session(100 * ms));
}

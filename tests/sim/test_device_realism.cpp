// Sensor realism knobs on the simulated device (SimDevice): the device's own clock
// (offset, drift; SampleTimeFine counts its ticks, the source is measured at true walk
// time), bursty packet loss (loss rate, mean burst length), the Temperature output
// following the warm-up; apply(SensorRealism, SimDeviceConfig, index); determinism of the
// bytes however advance() is spaced. No wall-clock time: walk time is handed in.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "stepcal/sim/sensor_realism.hpp"
#include "stepcal/sim/sim_device.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"

using namespace stepcal;
using namespace stepcal::sim;
using Bytes = std::vector<std::uint8_t>;
namespace xdi = xbus::xdi;

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kS = 1'000'000'000;

// Records the walk time of every measure() call; measures still gravity.
class RecordingSource : public ImuSource {
 public:
  explicit RecordingSource(std::int64_t duration_ns) : duration_(duration_ns) {}
  ImuSample measure(std::int64_t t_ns, std::int64_t dt_ns) override {
    times.push_back(t_ns);
    ImuSample x;
    x.t_ns = t_ns;
    x.acc_mps2 = {0.0, 0.0, 9.81};
    x.mag_au = {0.0, 0.4, -0.3};
    (void)dt_ns;
    return x;
  }
  [[nodiscard]] std::int64_t duration_ns() const override { return duration_; }
  std::vector<std::int64_t> times;

 private:
  std::int64_t duration_;
};

SimDeviceConfig streaming(ImuSource* src, std::vector<xbus::OutputConfigEntry> outputs = {}) {
  SimDeviceConfig c;
  c.source = src;
  c.power_up = PowerUp::measurement;
  if (!outputs.empty()) c.output_configuration = std::move(outputs);
  return c;
}

// Bytes of a whole walk, advance() every `step` of walk time.
Bytes walk_bytes(const SimDeviceConfig& c, std::int64_t until, std::int64_t step) {
  SimDevice dev(c);
  Bytes all;
  for (std::int64_t t = 0;; t += step) {
    const std::int64_t now = std::min(t, until);
    dev.advance(now, all);
    if (now >= until) break;
  }
  return all;
}

std::vector<xbus::Packet> packets(const Bytes& bytes) {
  std::vector<xbus::Packet> out;
  xbus::Parser p;
  p.feed(bytes, [&](const xbus::MessageView& m) {
    if (m.mid != xbus::mid::mtdata2) return;
    auto d = xbus::decode_mtdata2(xbus::Message(m).payload);
    REQUIRE(d.has_value());
    out.push_back(*d);
  });
  return out;
}

// Lost packets from PacketCounter gaps: total and the lengths of the bursts.
struct Losses {
  std::uint64_t sent = 0, lost = 0, bursts = 0;
};
Losses losses_of(const std::vector<xbus::Packet>& pk) {
  Losses l;
  l.sent = pk.size();
  for (std::size_t i = 1; i < pk.size(); ++i) {
    const auto gap = static_cast<std::uint16_t>(*pk[i].packet_counter - *pk[i - 1].packet_counter - 1U);
    if (gap > 0) {
      l.lost += gap;
      ++l.bursts;
    }
  }
  return l;
}

}  // namespace

TEST_CASE("device clock: its own tick grid, SampleTimeFine counts its ticks, source at true walk time") {
  const std::int64_t until = 200 * kS;
  RecordingSource src(until + kS);
  SimDeviceConfig c = streaming(&src);
  c.clock_offset_ns = -3'250'000'000;  // powered 3.25 s before the walk
  c.clock_drift_ppm = 20.0;            // fast
  const std::vector<xbus::Packet> pk = packets(walk_bytes(c, until, kS));
  REQUIRE(pk.size() == src.times.size());
  REQUIRE(pk.size() > 19000);
  // The first packet after walk time 0: device time 3.25 s is walk time −65 µs, so the
  // next 100 Hz device tick, 3.26 s.
  CHECK(*pk.front().sample_time_fine == 32'600);
  for (std::size_t i = 0; i < pk.size(); i += 997) {
    const auto fine = static_cast<std::int64_t>(*pk[i].sample_time_fine);
    const std::int64_t device_ns = fine * 100'000;
    // walk = offset + device / (1 + 20e-6), to the ns
    const double expect = -3.25e9 + static_cast<double>(device_ns) / (1.0 + 20e-6);
    CHECK(std::abs(static_cast<double>(src.times[i]) - expect) <= 1.0);  // rounded down to the ns
  }
  // Over 200 s of walk time the device counted 200 s·(1 + 20 ppm): 4 ms (40 ticks) more.
  const auto first = static_cast<std::int64_t>(*pk.front().sample_time_fine);
  const auto last = static_cast<std::int64_t>(*pk.back().sample_time_fine);
  const double walk_span_s = static_cast<double>(src.times.back() - src.times.front()) * 1e-9;
  CHECK(static_cast<double>(last - first) * 1e-4 - walk_span_s == doctest::Approx(walk_span_s * 20e-6).epsilon(1e-3).scale(0));
}

TEST_CASE("two devices with their own clocks disagree about time as two real units do") {
  const std::int64_t until = 1000 * kS;
  RecordingSource sa(until + kS), sb(until + kS);
  const std::vector<xbus::OutputConfigEntry> minimal = {{xdi::packet_counter, xbus::kEveryPacket},
                                                        {xdi::sample_time_fine, 100}};
  SimDeviceConfig a = streaming(&sa, minimal);
  SimDeviceConfig b = streaming(&sb, minimal);
  a.clock_offset_ns = -5 * kS;
  a.clock_drift_ppm = 15.0;
  b.clock_offset_ns = -2 * kS;
  b.clock_drift_ppm = -15.0;
  const auto pa = packets(walk_bytes(a, until, kS));
  const auto pb = packets(walk_bytes(b, until, kS));
  // Device time each reports for the packet closest to walk time T: offset and drift.
  auto device_time_at = [](const std::vector<xbus::Packet>& pk, const std::vector<std::int64_t>& t, std::int64_t T) {
    std::size_t best = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (std::llabs(t[i] - T) < std::llabs(t[best] - T)) best = i;
    }
    return static_cast<double>(*pk[best].sample_time_fine) * 1e-4 - static_cast<double>(t[best] - T) * 1e-9;
  };
  const double d0 = device_time_at(pa, sa.times, 10 * kS) - device_time_at(pb, sb.times, 10 * kS);
  const double d1 = device_time_at(pa, sa.times, 990 * kS) - device_time_at(pb, sb.times, 990 * kS);
  MESSAGE("clock disagreement: ", d0, " s at 10 s, ", d1, " s at 990 s");
  CHECK(d0 == doctest::Approx(3.0 + 30e-6 * 10.0).epsilon(1e-4).scale(0));
  // 30 ppm apart: 29.7 ms more after 980 s.
  CHECK(d1 - d0 == doctest::Approx(30e-6 * 980.0).epsilon(0.02).scale(0));
  // Both packet streams keep their nominal count of packets per device second.
  CHECK(std::abs(static_cast<double>(pa.size()) - 100.0 * 1000.0 * (1 + 15e-6)) <= 2.0);
  CHECK(std::abs(static_cast<double>(pb.size()) - 100.0 * 1000.0 * (1 - 15e-6)) <= 2.0);
}

TEST_CASE("bursty loss: the documented loss rate and mean burst length") {
  const std::int64_t until = 4000 * kS;
  const std::vector<xbus::OutputConfigEntry> minimal = {{xdi::packet_counter, 100}};
  SimDeviceConfig c = streaming(nullptr, minimal);
  c.faults.seed = 3;
  SUBCASE("typical: 1 %, bursts of 3") {
    apply(SensorRealism::typical(), c, 0);
  }
  SUBCASE("harsh: 5 %, bursts of 10") {
    apply(SensorRealism::harsh(), c, 0);
  }
  const Losses l = losses_of(packets(walk_bytes(c, until, 10 * kS)));
  const double rate = static_cast<double>(l.lost) / static_cast<double>(l.lost + l.sent);
  const double burst = static_cast<double>(l.lost) / static_cast<double>(l.bursts);
  MESSAGE("loss rate ", rate, ", mean burst ", burst, " packets over ", l.lost + l.sent, " packets");
  CHECK(rate == doctest::Approx(c.faults.drop_probability).epsilon(0.15).scale(0));
  CHECK(burst == doctest::Approx(c.faults.drop_burst_mean_packets).epsilon(0.12).scale(0));

  // Independent losses (mean burst 1) are the drop_probability fault as before: bursts of
  // 1/(1 − p) on average.
  SimDeviceConfig ind = streaming(nullptr, minimal);
  SensorRealism r;
  r.loss_rate = 0.05;
  apply(r, ind, 0);
  CHECK(ind.faults.drop_burst_mean_packets == 0.0);
  SimDeviceConfig plain = streaming(nullptr, minimal);
  plain.faults.drop_probability = 0.05;
  CHECK(walk_bytes(ind, 200 * kS, kS) == walk_bytes(plain, 200 * kS, kS));
}

TEST_CASE("Temperature output follows the warm-up; constant when it is off") {
  RecordingSource src(1300 * kS);
  std::vector<xbus::OutputConfigEntry> out = {{xdi::packet_counter, xbus::kEveryPacket},
                                              {xdi::temperature, 1}};
  SimDeviceConfig c = streaming(&src, out);
  SimDeviceConfig off = c;
  const SensorRealism r = SensorRealism::typical();
  apply(r, c, 1);
  c.faults.drop_probability = 0.0;  // every packet, so that packet i is measure() call i
  const auto pk = packets(walk_bytes(c, 1200 * kS, 100 * kS));
  REQUIRE(pk.size() >= 1199);  // one per device second; the clock shifts the grid
  // Packet i is at walk time ≈ i + 1 s (the clock offset moves it by less than a second).
  for (std::size_t i : {std::size_t{0}, std::size_t{599}, std::size_t{1198}}) {
    const double t = static_cast<double>(src.times[i]) * 1e-9;
    const double expect = r.temp_start_c + r.temp_rise_k * (1.0 - std::exp(-t / r.temp_tau_s));
    CHECK(pk[i].temperature_c->v[0] == doctest::Approx(expect).epsilon(1e-6).scale(0));  // float32
  }
  // After two time constants the sensor has warmed by ΔT·(1 − e⁻²) = 7.8 K.
  CHECK(pk[1198].temperature_c->v[0] - pk[0].temperature_c->v[0] > 7.5);
  const auto po = packets(walk_bytes(off, 100 * kS, 100 * kS));
  for (const auto& p : po) CHECK(p.temperature_c->v[0] == 24.5);
}

TEST_CASE("apply(): off changes nothing, each device its own clock, knobs independent") {
  SimDeviceConfig base;
  SimDeviceConfig c0 = base;
  apply(SensorRealism::off(), c0, 0);
  CHECK(c0.clock_offset_ns == base.clock_offset_ns);
  CHECK(c0.clock_drift_ppm == base.clock_drift_ppm);
  CHECK(c0.faults.drop_probability == base.faults.drop_probability);
  CHECK(c0.temperature_c == base.temperature_c);
  CHECK(c0.temperature_rise_c == 0.0);

  const SensorRealism t = SensorRealism::typical();
  SimDeviceConfig a = base, b = base;
  apply(t, a, 0);
  apply(t, b, 1);
  CHECK(a.clock_drift_ppm != b.clock_drift_ppm);
  CHECK(a.clock_offset_ns != b.clock_offset_ns);
  for (const SimDeviceConfig* x : {&a, &b}) {
    CHECK(std::abs(x->clock_drift_ppm) < 5.0 * t.clock_drift_sigma_ppm);
    CHECK(x->clock_offset_ns <= 0);
    CHECK(x->clock_offset_ns >= -static_cast<std::int64_t>(t.clock_offset_max_s * 1e9));
  }
  // Drift σ over many devices.
  double s2 = 0.0;
  for (int i = 0; i < 2000; ++i) {
    SimDeviceConfig x;
    apply(t, x, i);
    s2 += x.clock_drift_ppm * x.clock_drift_ppm;
  }
  CHECK(std::sqrt(s2 / 2000.0) == doctest::Approx(t.clock_drift_sigma_ppm).epsilon(0.06).scale(0));

  // Switching the offset off leaves the drift draw (and the loss settings) as they were.
  SensorRealism no_offset = t;
  no_offset.clock_offset_max_s = 0.0;
  SimDeviceConfig d = base;
  apply(no_offset, d, 0);
  CHECK(d.clock_drift_ppm == a.clock_drift_ppm);
  CHECK(d.clock_offset_ns == 0);
  CHECK(d.faults.drop_probability == a.faults.drop_probability);
  // ... and switching the clocks off leaves the pattern of lost packets as it was.
  SensorRealism no_clock = t;
  no_clock.clock_offset_max_s = 0.0;
  no_clock.clock_drift_sigma_ppm = 0.0;
  SimDeviceConfig e = streaming(nullptr, {{xdi::packet_counter, 100}});
  SimDeviceConfig f = e;
  apply(t, e, 0);
  apply(no_clock, f, 0);
  std::vector<std::uint16_t> ce, cf;
  for (const auto& p : packets(walk_bytes(e, 300 * kS, kS))) ce.push_back(*p.packet_counter);
  for (const auto& p : packets(walk_bytes(f, 300 * kS, kS))) cf.push_back(*p.packet_counter);
  const std::size_t n = std::min(ce.size(), cf.size()) - 10;
  REQUIRE(n > 29000);
  CHECK(std::vector<std::uint16_t>(ce.begin(), ce.begin() + static_cast<std::ptrdiff_t>(n)) ==
        std::vector<std::uint16_t>(cf.begin(), cf.begin() + static_cast<std::ptrdiff_t>(n)));
}

TEST_CASE("determinism: same seed and settings, same bytes, however advance() is spaced") {
  RecordingSource s1(100 * kS), s2(100 * kS), s3(100 * kS), s4(100 * kS);
  auto make = [](ImuSource* src, std::uint64_t seed) {
    SimDeviceConfig c = streaming(src);
    SensorRealism r = SensorRealism::harsh();
    r.seed = seed;
    apply(r, c, 1);
    c.faults.seed = seed;
    return c;
  };
  const Bytes a = walk_bytes(make(&s1, 7), 60 * kS, 1 * kMs);
  const Bytes b = walk_bytes(make(&s2, 7), 60 * kS, 333 * kMs);
  const Bytes c = walk_bytes(make(&s3, 7), 60 * kS, kS);  // as write_mtb: one walk second at a time
  const Bytes d = walk_bytes(make(&s4, 8), 60 * kS, kS);
  CHECK(a.size() > 50000);
  CHECK(a == b);
  CHECK(a == c);
  CHECK(a != d);
  CHECK(s1.times == s3.times);
}

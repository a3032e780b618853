#include "input/xbus_samples.hpp"

#include <cmath>
#include <utility>

#include "stepcal/xbus/mtdata2.hpp"

namespace stepcal::app {

namespace {

constexpr std::uint32_t kAccClipBits = 0x7U << 8;   // StatusWord bits 8–10
constexpr std::uint32_t kGyrClipBits = 0x7U << 11;  // StatusWord bits 11–13

Eigen::Vector3d vec(const xbus::Floats<3>& f) { return {f.v[0], f.v[1], f.v[2]}; }

}  // namespace

XbusSampleDecoder::XbusSampleDecoder(double rate_hz, Sink on_sample, DeviceClockOptions clock)
    : rate_hz_(rate_hz), on_sample_(std::move(on_sample)), clock_(clock) {}

bool XbusSampleDecoder::feed(std::span<const std::uint8_t> bytes) {
  if (!stop_) parser_.feed(bytes, [this](const xbus::MessageView& m) { on_message(m); });
  return !stop_;
}

void XbusSampleDecoder::finish() {
  if (!stop_) parser_.finish([this](const xbus::MessageView& m) { on_message(m); });
}

XbusSampleStats XbusSampleDecoder::stats() const {
  XbusSampleStats s = stats_;
  s.bytes = parser_.stats().bytes_in;
  s.checksum_errors = parser_.stats().checksum_errors;
  s.skipped_bytes = parser_.stats().skipped_bytes;
  s.duplicates = clock_.duplicates();
  s.clock_restarts = clock_.restarts();
  return s;
}

void XbusSampleDecoder::on_message(const xbus::MessageView& m) {
  ++stats_.messages;
  if (stop_ || m.mid != xbus::kMidMTData2) return;
  ++stats_.packets;
  if (!xbus::decode_mtdata2(m.payload, packet_)) {
    ++stats_.undecodable;
    return;
  }
  if (!packet_.acc_mps2 || !packet_.gyr_radps) {
    ++stats_.without_imu;
    return;
  }
  std::int64_t device_ns = 0;
  if (packet_.sample_time_fine) {
    device_ns = xbus::SampleTimeUnwrapper::to_ns(time_.unwrap(*packet_.sample_time_fine));
  } else if (packet_.packet_counter && rate_hz_ > 0.0) {
    device_ns = std::llround(static_cast<double>(counter_.unwrap(*packet_.packet_counter)) * 1e9 / rate_hz_);
  } else {
    error_ = "MTData2 packets without SampleTimeFine: give the sample rate (--rate HZ) to time them by their "
             "PacketCounter";
    stop_ = true;
    return;
  }
  const auto t_ns = clock_.map(device_ns);
  if (!t_ns) return;
  nav::ImuSample s;
  s.t_ns = *t_ns;
  s.acc_mps2 = vec(*packet_.acc_mps2);
  s.gyr_radps = vec(*packet_.gyr_radps);
  if (packet_.mag) s.mag_b = vec(*packet_.mag);
  if (packet_.status_word) {
    s.acc_clipped = (*packet_.status_word & kAccClipBits) != 0U;
    s.gyr_clipped = (*packet_.status_word & kGyrClipBits) != 0U;
  }
  ++stats_.samples;
  if (!on_sample_(s)) stop_ = true;
}

}  // namespace stepcal::app

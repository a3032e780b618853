#pragma once
// Raw Xbus bytes → nav::ImuSample, in pieces as they come (a file read in blocks, a
// stored walk's chunks): every MTData2 message with Acceleration and RateOfTurn becomes
// one sample. One conversion for every reader, so an .mtb file and the same bytes
// stored as a walk give identical samples.
//   - time: SampleTimeFine (10 kHz ticks, unwrapped); without it PacketCounter / rate
//     (unwrapped) when a rate is given; otherwise an error. Then through DeviceClock,
//     so a device that restarted mid-recording still gives increasing time.
//   - MagneticField when present; the StatusWord clipping bits (8–10 accelerometer,
//     11–13 gyro) set the sample's clipping flags.
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>

#include "input/device_clock.hpp"
#include "stepcal/nav/imu_sample.hpp"
#include "stepcal/xbus/mtdata2.hpp"
#include "stepcal/xbus/parser.hpp"
#include "stepcal/xbus/unwrap.hpp"

namespace stepcal::app {

struct XbusSampleStats {
  std::uint64_t bytes = 0;
  std::uint64_t messages = 0;
  std::uint64_t packets = 0;          // MTData2
  std::uint64_t samples = 0;          // delivered
  std::uint64_t without_imu = 0;      // MTData2 without Acceleration or RateOfTurn
  std::uint64_t undecodable = 0;      // MTData2 the decoder refused
  std::uint64_t duplicates = 0;       // the same time stamp twice in a row (dropped)
  int clock_restarts = 0;             // device time stepped back (bridged by DeviceClock)
  std::uint64_t checksum_errors = 0;
  std::uint64_t skipped_bytes = 0;
};

class XbusSampleDecoder {
 public:
  using Sink = std::function<bool(const nav::ImuSample&)>;  // false: stop

  // `rate_hz` (> 0) is only used for packets without SampleTimeFine.
  XbusSampleDecoder(double rate_hz, Sink on_sample, DeviceClockOptions clock = {});

  // Feeds the next bytes; returns false once stopped (by the sink or an error).
  bool feed(std::span<const std::uint8_t> bytes);
  // End of the bytes: a frame still waiting is completed or counted.
  void finish();

  [[nodiscard]] bool stopped() const noexcept { return stop_; }
  // Why decoding had to stop (packets that cannot be timed), if it did.
  [[nodiscard]] const std::optional<std::string>& error() const noexcept { return error_; }
  [[nodiscard]] XbusSampleStats stats() const;

 private:
  void on_message(const xbus::MessageView& m);

  double rate_hz_;
  Sink on_sample_;
  xbus::Parser parser_;
  xbus::Packet packet_;
  xbus::SampleTimeUnwrapper time_;
  xbus::Unwrapper counter_{xbus::kPacketCounterWrap};
  DeviceClock clock_;
  XbusSampleStats stats_;
  std::optional<std::string> error_;
  bool stop_ = false;
};

}  // namespace stepcal::app

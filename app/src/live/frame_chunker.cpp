#include "live/frame_chunker.hpp"

#include <algorithm>
#include <utility>

#include "stepcal/xbus/frame.hpp"
#include "stepcal/xbus/messages.hpp"

namespace stepcal::app {

FrameChunker::FrameChunker(FrameChunkerOptions options) : options_(options) {}

void FrameChunker::new_connection() {
  parser_.reset();
  measuring_ = false;
}

void FrameChunker::feed(std::span<const std::uint8_t> bytes) {
  parser_.feed(bytes, [this](const xbus::MessageView& m) { on_message(m); });
}

void FrameChunker::on_message(const xbus::MessageView& m) {
  if (m.mid == xbus::kMidMTData2) {
    on_data(m);
    return;
  }
  std::vector<std::uint8_t>& out = !header_complete_ ? header_ : open_ ? open_->bytes : pending_;
  (void)xbus::append_frame(out, m.bid, m.mid, m.payload);  // a parsed payload always fits
  if (m.mid == xbus::mid::go_to_measurement_ack) {
    // A new measurement period: the device restarts its counters, as the session does.
    measuring_ = true;
    header_complete_ = true;
    time_ = xbus::SampleTimeUnwrapper{};
    counter_.reset();
    last_counter_.reset();
  } else if (m.mid == xbus::mid::go_to_config_ack) {
    measuring_ = false;
  }
}

void FrameChunker::on_data(const xbus::MessageView& m) {
  if (!measuring_) {
    ++stats_.stale_packets;
    return;
  }
  std::optional<std::int64_t> t_ns;
  std::int64_t lost = 0;
  if (xbus::decode_mtdata2(m.payload, packet_)) {
    if (packet_.sample_time_fine) t_ns = xbus::SampleTimeUnwrapper::to_ns(time_.unwrap(*packet_.sample_time_fine));
    if (packet_.packet_counter) {
      const std::int64_t c = counter_.unwrap(*packet_.packet_counter);
      if (last_counter_ && c > *last_counter_ + 1) lost = c - *last_counter_ - 1;
      if (!last_counter_ || c > *last_counter_) last_counter_ = c;
    }
  }
  if (!t_ns) ++stats_.without_time;
  if (t_ns && options_.max_span_ns > 0 && stats_.first_device_ns && *t_ns - *stats_.first_device_ns >= options_.max_span_ns) {
    span_complete_ = true;
    ++stats_.beyond_span;
    return;
  }
  const bool start_new = !open_ || (t_ns && open_->samples > 0 && *t_ns - open_->first_device_ns >= options_.chunk_ns);
  if (start_new) {
    if (open_) closed_.push_back(std::move(*open_));
    open_ = RawChunk{};
    open_->bytes = std::move(pending_);
    pending_.clear();
  }
  RawChunk& c = *open_;
  (void)xbus::append_frame(c.bytes, m.bid, m.mid, m.payload);
  if (t_ns) {
    if (c.samples == 0) c.first_device_ns = *t_ns;
    c.last_device_ns = c.samples == 0 ? *t_ns : std::max(c.last_device_ns, *t_ns);
    if (!stats_.first_device_ns) stats_.first_device_ns = *t_ns;
    stats_.last_device_ns = std::max(stats_.last_device_ns.value_or(*t_ns), *t_ns);
  }
  ++c.samples;
  c.lost_samples += lost;
  ++stats_.samples;
  stats_.lost_samples += lost;
}

std::vector<RawChunk> FrameChunker::take_chunks() { return std::exchange(closed_, {}); }

std::optional<RawChunk> FrameChunker::flush() {
  std::optional<RawChunk> out = std::move(open_);
  open_.reset();
  return out;
}

}  // namespace stepcal::app

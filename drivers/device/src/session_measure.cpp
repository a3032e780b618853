// Session measurement phase: packets per device, stall detection, stop, disconnects
// and reconnection.
#include <algorithm>

#include <boost/asio/post.hpp>
#include <fmt/core.h>

#include "session_impl.hpp"

namespace stepcal::device {

namespace {
Millis to_millis(std::int64_t ns) { return Millis{std::max<std::int64_t>(1, (ns + 999'999) / 1'000'000)}; }
}  // namespace

// ---- measuring ----------------------------------------------------------------------------

void Session::Impl::enter_measuring() {
  disarm(handshake_timer_);
  disarm(step_timer_);
  disarm(retry_timer_);
  // One stream per device; a device seen before (same BID and id, e.g. after a
  // reconnect) keeps its counters.
  std::vector<PacketStream> streams;
  for (const DeviceInfo& d : info_.devices) {
    auto old = std::find_if(streams_.begin(), streams_.end(), [&](const PacketStream& s) {
      return s.bid() == d.bid && s.device_id() == d.device_id.id;
    });
    if (old != streams_.end()) {
      streams.push_back(std::move(*old));
    } else {
      streams.emplace_back(d.bid, d.device_id.id);
    }
  }
  streams_ = std::move(streams);
  for (auto& s : streams_) s.restart();
  state_ = SessionState::measuring;
  measured_id_ = info_.master.device_id;
  last_data_ns_ = steady_now_ns();
  stalled_ = false;
  arm(stall_timer_, opt_.stall_timeout, &Impl::on_stall_check);
  if (reconnecting_) {
    reconnecting_ = false;
    ++stats_.reconnects;
    disarm(reconnect_timer_);
    disarm(reconnect_deadline_);
  }
  emit(SessionEventKind::connected);
}

PacketStream* Session::Impl::stream_for(std::uint8_t bid) {
  for (auto& s : streams_) {
    if (s.bid() == bid) return &s;
  }
  return nullptr;
}

void Session::Impl::on_mtdata2(const xbus::MessageView& m, std::int64_t t_host_ns) {
  last_data_ns_ = t_host_ns;
  if (stalled_ && state_ == SessionState::measuring) {
    stalled_ = false;
    emit(SessionEventKind::resumed);
    if (!alive()) return;
  }
  PacketStream* s = stream_for(m.bid);
  if (s == nullptr) {
    ++stats_.unknown_bid_packets;
    return;
  }
  if (!xbus::decode_mtdata2(m.payload, packet_)) {
    s->count_decode_error();
    return;
  }
  const DevicePacket p = s->convert(packet_, t_host_ns);
  if (handlers_.on_packet && !dead_) handlers_.on_packet(p);
}

void Session::Impl::on_stall_check() {
  if (state_ != SessionState::measuring) return;
  const std::int64_t now = steady_now_ns();
  const std::int64_t limit_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(opt_.stall_timeout).count();
  const std::int64_t quiet = now - last_data_ns_;
  if (quiet < limit_ns) {
    arm(stall_timer_, to_millis(limit_ns - quiet), &Impl::on_stall_check);
    return;
  }
  arm(stall_timer_, opt_.stall_timeout, &Impl::on_stall_check);
  if (stalled_) return;
  stalled_ = true;
  stalled_since_ns_ = last_data_ns_;
  ++stats_.stalls;
  emit(SessionEventKind::stalled,
       {make_error_code(DeviceErrc::stalled),
        fmt::format("no data from {} for {} s: the device stopped sending (out of range, battery, cable?); waiting "
                    "for it",
                    name_, seconds_text(quiet)),
        {},
        {},
        {}});
}

// ---- stop ------------------------------------------------------------------------------------

void Session::Impl::stop() {
  if (!alive() || state_ == SessionState::stopping) return;
  stop_requested_ = true;
  if (!transport_ || state_ == SessionState::idle || state_ == SessionState::opening ||
      state_ == SessionState::reconnecting) {
    // Nothing to tell a device: done (posted, so that stop() never calls back into
    // the caller).
    state_ = SessionState::stopping;
    disarm_all();
    boost::asio::post(executor_, [self = shared_from_this()] { self->finish(SessionEventKind::stopped, {}); });
    return;
  }
  state_ = SessionState::stopping;
  disarm(stall_timer_);
  disarm(handshake_timer_);
  disarm(reconnect_timer_);
  disarm(reconnect_deadline_);
  requests_.clear();
  send(xbus::go_to_config());
  ++stats_.go_to_config_sent;
  arm(retry_timer_, opt_.go_to_config_retry, &Impl::on_go_to_config_retry);
  arm(step_timer_, opt_.stop_timeout, &Impl::on_stop_timeout);
}

void Session::Impl::on_stop_timeout() {
  finish(SessionEventKind::stopped,
         {make_error_code(DeviceErrc::stop_timeout),
          fmt::format("the device on {} did not acknowledge GoToConfig within {} ms at stop: it may still be "
                      "measuring; the next session will stop it",
                      name_, opt_.stop_timeout.count()),
          {},
          {},
          {}});
}

// ---- disconnects and reconnection -------------------------------------------------------------

void Session::Impl::on_disconnected(std::error_code ec, const char* what) {
  ++stats_.disconnects;
  const bool will_reconnect = opt_.reconnect && opener_ && !stop_requested_;
  SessionError err{make_error_code(DeviceErrc::disconnected),
                   fmt::format("{} disconnected ({} failed: {}): the device was unplugged or the port went away; {}",
                               name_, what, ec.message(),
                               will_reconnect ? "waiting for it to come back" : "plug it back in and start again"),
                   {},
                   {},
                   ec};
  if (state_ == SessionState::stopping) {
    finish(SessionEventKind::stopped, std::move(err));
    return;
  }
  disarm(retry_timer_);
  disarm(step_timer_);
  disarm(handshake_timer_);
  disarm(stall_timer_);
  close_link();
  requests_.clear();
  if (!will_reconnect) {
    state_ = SessionState::reconnecting;  // no link any more; `failed` follows the event
    emit(SessionEventKind::disconnected, err);
    finish(SessionEventKind::failed, std::move(err));
    return;
  }
  state_ = SessionState::reconnecting;
  if (!reconnecting_) {
    reconnecting_ = true;
    arm(reconnect_deadline_, opt_.reconnect_timeout, &Impl::on_reconnect_deadline);
  }
  arm(reconnect_timer_, opt_.reconnect_period, &Impl::on_reconnect_tick);
  emit(SessionEventKind::disconnected, std::move(err));
}

void Session::Impl::on_reconnect_tick() {
  if (state_ != SessionState::reconnecting) return;
  if (!open_link()) {
    arm(reconnect_timer_, opt_.reconnect_period, &Impl::on_reconnect_tick);
    return;
  }
  begin_handshake();
}

void Session::Impl::on_reconnect_deadline() {
  finish(SessionEventKind::failed,
         {make_error_code(DeviceErrc::reconnect_timeout),
          fmt::format("{} did not come back within {} s after it disconnected (last: {}); plug it in and start again",
                      name_, seconds_text(std::chrono::duration_cast<std::chrono::nanoseconds>(opt_.reconnect_timeout).count()),
                      last_error_.message),
          {},
          {},
          {}});
}

}  // namespace stepcal::device

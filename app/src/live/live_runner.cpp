#include "live/live_runner.hpp"

#include <csignal>
#include <utility>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "exit_codes.hpp"
#include "stepcal/transport/serial_transport.hpp"
#include "stepcal/transport/tee_transport.hpp"

namespace stepcal::app {

using device::SessionEventKind;

struct LiveRunner::State {
  LiveRunnerOptions options;
  LiveHandlers handlers;
  boost::asio::io_context io;
  boost::asio::signal_set signals{io, SIGINT, SIGTERM};
  boost::asio::steady_timer tick{io};
  boost::asio::steady_timer wall_limit{io};
  std::vector<std::unique_ptr<device::Session>> sessions;
  std::vector<std::optional<std::int64_t>> first_t_ns;
  LiveResult result;
  std::vector<bool> ended;
  bool stopping = false;
  bool give_up = false;
  bool wall_armed = false;

  State(LiveRunnerOptions o, LiveHandlers h) : options(std::move(o)), handlers(std::move(h)) {}

  [[nodiscard]] bool all_ended() const {
    for (bool e : ended) {
      if (!e) return false;
    }
    return true;
  }

  void stop_all() {
    stopping = true;
    for (std::size_t r = 0; r < sessions.size(); ++r) {
      if (!ended[r]) sessions[r]->stop();
    }
  }

  void on_packet(std::size_t r, const device::DevicePacket& p) {
    auto& out = result.roles[r];
    if (out.complete) return;
    const std::int64_t duration_ns = static_cast<std::int64_t>(options.duration_s * 1e9);
    const std::int64_t t = p.t_device_ns.value_or(p.t_host_ns);
    if (!first_t_ns[r]) first_t_ns[r] = t;
    if (duration_ns > 0 && t - *first_t_ns[r] >= duration_ns) {
      out.complete = true;
      bool all = true;
      for (std::size_t k = 0; k < sessions.size(); ++k) all = all && (result.roles[k].complete || ended[k]);
      if (all && !stopping) {
        result.end = LiveEnd::duration;
        stop_all();
      }
      return;
    }
    ++out.packets;
    if (handlers.on_packet) handlers.on_packet(r, p);
  }

  void arm_wall_limit() {
    if (options.duration_s <= 0.0 || wall_armed) return;
    for (const auto& r : result.roles) {
      if (!r.connected) return;
    }
    wall_armed = true;
    wall_limit.expires_after(std::chrono::milliseconds(static_cast<std::int64_t>((options.duration_s + options.wall_grace_s) * 1e3)));
    wall_limit.async_wait([this](const boost::system::error_code& ec) {
      if (ec || stopping) return;
      result.wall_limited = true;
      result.end = LiveEnd::duration;
      stop_all();
    });
  }

  void on_event(std::size_t r, const device::SessionEvent& e) {
    auto& out = result.roles[r];
    switch (e.kind) {
      case SessionEventKind::connected:
        out.connected = true;
        arm_wall_limit();
        break;
      case SessionEventKind::failed:
        ended[r] = true;
        out.error = e.error;
        if (!out.connected && !stopping && !result.failed_role) {
          // This port never worked: the recording cannot be what was asked for.
          result.failed_role = r;
          result.end = LiveEnd::failed;
          stop_all();
        }
        break;
      case SessionEventKind::stopped:
        ended[r] = true;
        if (e.error.code) {
          out.error = e.error;
        } else {
          out.ended_clean = true;
        }
        break;
      default: break;
    }
    if (handlers.on_event) handlers.on_event(r, e);
    if (all_ended() && !stopping) {
      result.end = LiveEnd::devices_ended;
      stopping = true;
    }
  }

  void schedule_tick() {
    tick.expires_after(options.tick);
    tick.async_wait([this](const boost::system::error_code& ec) {
      if (ec) return;
      if (handlers.on_tick) handlers.on_tick();
      schedule_tick();
    });
  }

  void wait_signal() {
    signals.async_wait([this](const boost::system::error_code& ec, int signo) {
      if (ec) return;
      if (stopping) {
        give_up = true;  // a second signal (or one while ending anyway): stop waiting for the devices
        return;
      }
      result.end = signo == SIGTERM ? LiveEnd::terminated : LiveEnd::interrupted;
      stop_all();
      wait_signal();
    });
  }
};

LiveRunner::LiveRunner(LiveRunnerOptions options, LiveHandlers handlers)
    : s_(std::make_unique<State>(std::move(options), std::move(handlers))) {
  State& s = *s_;
  const std::size_t n = s.options.roles.size();
  s.result.roles.resize(n);
  s.first_t_ns.resize(n);
  s.ended.assign(n, false);
  device::SessionOptions so = s.options.session;
  so.reconnect = true;
  const std::uint32_t open_baud = so.baud != 0 ? so.baud : 115200;
  for (std::size_t r = 0; r < n; ++r) {
    const std::string port = s.options.roles[r].port;
    device::TransportOpener opener = [&s, r, port, open_baud](boost::asio::any_io_executor ex)
        -> transport::TransportResult<std::unique_ptr<transport::Transport>> {
      transport::SerialOptions serial;
      serial.baud = open_baud;
      auto t = transport::SerialTransport::open(std::move(ex), port, serial);
      if (!t) return tl::unexpected(t.error());
      if (s.handlers.on_new_connection) s.handlers.on_new_connection(r);
      return std::unique_ptr<transport::Transport>(std::make_unique<transport::TeeTransport>(
          std::move(*t), [&s, r](std::span<const std::uint8_t> bytes) {
            if (s.handlers.on_bytes) s.handlers.on_bytes(r, bytes);
          }));
    };
    device::SessionHandlers h;
    h.on_packet = [&s, r](const device::DevicePacket& p) { s.on_packet(r, p); };
    h.on_event = [&s, r](const device::SessionEvent& e) { s.on_event(r, e); };
    s.sessions.push_back(std::make_unique<device::Session>(s.io.get_executor(), std::move(opener), port, so, h));
  }
}

LiveRunner::~LiveRunner() = default;

LiveResult LiveRunner::run() {
  State& s = *s_;
  s.wait_signal();
  s.schedule_tick();
  for (auto& session : s.sessions) session->start();
  while (!(s.all_ended() || s.give_up) && s.io.run_one() > 0) {
  }
  s.signals.cancel();
  s.tick.cancel();
  s.wall_limit.cancel();
  // Handlers cancelled above must not run after run() returned.
  s.io.poll();
  if (s.result.end == LiveEnd::stopped && s.give_up) s.result.end = LiveEnd::interrupted;
  return s.result;
}

void LiveRunner::stop() {
  if (s_->stopping) return;
  s_->result.end = LiveEnd::stopped;
  s_->stop_all();
}

const device::PortInfo& LiveRunner::info(std::size_t r) const { return s_->sessions.at(r)->info(); }
device::SessionStats LiveRunner::stats(std::size_t r) const { return s_->sessions.at(r)->stats(); }
device::SessionState LiveRunner::state(std::size_t r) const { return s_->sessions.at(r)->state(); }
std::size_t LiveRunner::roles() const noexcept { return s_->sessions.size(); }

}  // namespace stepcal::app

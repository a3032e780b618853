#include "commands/stream.hpp"

#include <csignal>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <fmt/core.h>

#include "exit_codes.hpp"
#include "format/device_packet_format.hpp"
#include "session_exit_code.hpp"
#include "stepcal/device/session.hpp"
#include "stepcal/transport/serial_transport.hpp"
#include "stepcal/xbus/messages.hpp"

namespace stepcal::app {

namespace {

using device::SessionEventKind;

// After the requested duration of data, the wall clock may run this much longer
// before streaming stops anyway (a device that stalls must not keep us forever).
constexpr double kWallGraceS = 5.0;

struct DeviceProgress {
  std::optional<std::int64_t> first_t_ns;
  std::uint64_t printed = 0;
  bool complete = false;
};

std::string baud_list() {
  std::string s;
  for (const std::uint32_t b : xbus::supported_baud_rates()) s += (s.empty() ? "" : ", ") + std::to_string(b);
  return s;
}

void print_connected(const device::PortInfo& info) {
  const std::string baud =
      info.baud != 0 ? fmt::format(" at {} baud{}", info.baud, info.baud_detected ? " (detected)" : "") : "";
  fmt::print(stderr, "stepcal stream: {}{}: {} {} firmware {}\n", info.port, baud,
             info.is_bus() ? "bus master" : "device", info.master.device_id.to_string(), info.master.firmware.to_string());
  if (info.is_bus()) {
    for (const auto& d : info.devices) {
      fmt::print(stderr, "  BID {}: device {} {} firmware {}\n", d.bid, d.device_id.to_string(), d.product_code,
                 d.firmware.to_string());
    }
  } else if (!info.master.product_code.empty()) {
    fmt::print(stderr, "  product {}\n", info.master.product_code);
  }
}

void print_summary(const device::SessionStats& st, const std::map<std::uint8_t, DeviceProgress>& progress,
                   const std::string& port) {
  for (const auto& d : st.devices) {
    const auto it = progress.find(d.bid);
    const std::uint64_t printed = it != progress.end() ? it->second.printed : 0;
    const double expected = static_cast<double>(d.packets + d.lost);
    const double loss_pct = expected > 0 ? 100.0 * static_cast<double>(d.lost) / expected : 0.0;
    std::string rate = "rate n/a";
    if (d.first_t_device_ns && d.last_t_device_ns && *d.last_t_device_ns > *d.first_t_device_ns) {
      const double span_s = static_cast<double>(*d.last_t_device_ns - *d.first_t_device_ns) * 1e-9;
      rate = fmt::format("rate {:.1f} Hz on the device clock", static_cast<double>(d.packets + d.lost - 1) / span_s);
    }
    std::string received;
    if (d.first_t_host_ns && d.last_t_host_ns && *d.last_t_host_ns > *d.first_t_host_ns) {
      const double span_s = static_cast<double>(*d.last_t_host_ns - *d.first_t_host_ns) * 1e-9;
      received = fmt::format(", {:.1f} samples/s received", static_cast<double>(d.packets - 1) / span_s);
    }
    fmt::print(stderr, "summary {:08X}: {} samples, {} lost ({:.2f} %), {}{}\n", d.device_id, printed, d.lost, loss_pct,
               rate, received);
  }
  fmt::print(stderr, "summary {}: {} checksum errors, {} bytes skipped, {} stalls\n", port, st.checksum_errors,
             st.skipped_bytes, st.stalls);
}

}  // namespace

CLI::App* add_stream_command(CLI::App& parent, StreamOptions& o) {
  auto* cmd = parent.add_subcommand(
      "stream", "Connect to an Xsens device (or a bus master) on a serial port and print its samples");
  cmd->add_option("--port", o.port, "Serial port, e.g. /dev/ttyUSB0 (or a path printed by `stepcal sim --pty`)")
      ->required();
  cmd->add_option("--baud", o.baud, "Line speed; leave it out to autodetect")
      ->check([](const std::string& v) -> std::string {
        for (const std::uint32_t b : xbus::supported_baud_rates()) {
          if (v == std::to_string(b)) return {};
        }
        return "--baud " + v + ": not an Xsens baud rate; use one of " + baud_list() + " or leave it out to autodetect";
      });
  cmd->add_option("--rate", o.rate_hz, "Output rate [Hz]; the device must support it (e.g. 50, 100, 200, 400)")
      ->capture_default_str()
      ->check(CLI::Range(1U, 2000U));
  cmd->add_option("--duration", o.duration_s, "Seconds of data (device clock), then stop; default: until Ctrl-C")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", o.json, "One JSON object per sample instead of a table");
  cmd->footer(
      "Examples:\n"
      "  stepcal stream --port /dev/ttyUSB0 --duration 5\n"
      "  stepcal stream --port /dev/ttyUSB0 --rate 200 --json > samples.jsonl   # Ctrl-C stops");
  return cmd;
}

int run_stream(const StreamOptions& o) {
  boost::asio::io_context io;
  device::SessionOptions so;
  so.rate_hz = static_cast<std::uint16_t>(o.rate_hz);
  so.baud = o.baud;
  const std::string port = o.port;
  const std::uint32_t open_baud = o.baud != 0 ? o.baud : 115200;
  device::TransportOpener opener =
      [port, open_baud](boost::asio::any_io_executor ex) -> transport::TransportResult<std::unique_ptr<transport::Transport>> {
    transport::SerialOptions s;
    s.baud = open_baud;
    auto t = transport::SerialTransport::open(std::move(ex), port, s);
    if (!t) return tl::unexpected(t.error());
    return std::unique_ptr<transport::Transport>(std::move(*t));
  };

  const std::int64_t duration_ns = static_cast<std::int64_t>(o.duration_s * 1e9);
  std::map<std::uint8_t, DeviceProgress> progress;
  std::unique_ptr<device::Session> session;
  boost::asio::steady_timer wall_limit(io);
  bool connected = false;
  bool done = false;
  bool interrupted = false;
  bool wall_limited = false;
  bool header_printed = false;
  bool stopped_clean = false;
  std::optional<device::SessionError> failure;
  std::optional<device::SessionError> stop_error;

  device::SessionHandlers h;
  h.on_packet = [&](const device::DevicePacket& p) {
    DeviceProgress& d = progress[p.bid];
    const std::int64_t t = p.t_device_ns.value_or(p.t_host_ns);
    if (!d.first_t_ns) d.first_t_ns = t;
    if (duration_ns > 0 && t - *d.first_t_ns >= duration_ns) {
      if (!d.complete) {
        d.complete = true;
        bool all = true;
        for (const auto& dev : session->info().devices) all = all && progress[dev.bid].complete;
        if (all) session->stop();
      }
      return;
    }
    if (d.complete) return;
    ++d.printed;
    const bool bus = session->info().is_bus();
    if (o.json) {
      std::string line = packet_json(p);
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), stdout);
    } else {
      if (!header_printed) {
        fmt::print("{}\n", packet_table_header(bus));
        header_printed = true;
      }
      fmt::print("{}\n", packet_table_row(p, *d.first_t_ns, bus));
    }
  };
  h.on_event = [&](const device::SessionEvent& e) {
    switch (e.kind) {
      case SessionEventKind::connected:
        connected = true;
        print_connected(session->info());
        if (duration_ns > 0) {
          wall_limit.expires_after(std::chrono::milliseconds(static_cast<std::int64_t>((o.duration_s + kWallGraceS) * 1e3)));
          wall_limit.async_wait([&](const boost::system::error_code& ec) {
            if (ec || done) return;
            wall_limited = true;
            session->stop();
          });
        }
        return;
      case SessionEventKind::warning:
      case SessionEventKind::stalled:
      case SessionEventKind::disconnected:
        fmt::print(stderr, "stepcal stream: warning: {}\n", e.error.message);
        return;
      case SessionEventKind::resumed: fmt::print(stderr, "stepcal stream: data again from {}\n", port); return;
      case SessionEventKind::failed:
        failure = e.error;
        done = true;
        return;
      case SessionEventKind::stopped:
        if (e.error.code) {
          stop_error = e.error;
        } else {
          stopped_clean = true;
        }
        done = true;
        return;
    }
  };

  session = std::make_unique<device::Session>(io.get_executor(), opener, port, so, h);
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  std::function<void(const boost::system::error_code&, int)> on_signal = [&](const boost::system::error_code& ec, int) {
    if (ec || done) return;
    if (interrupted) {
      // A second Ctrl-C: do not wait for the device any longer.
      fmt::print(stderr, "stepcal stream: interrupted again; the device may still be measuring\n");
      done = true;
      return;
    }
    interrupted = true;
    session->stop();
    signals.async_wait(on_signal);
  };
  signals.async_wait(on_signal);
  session->start();
  while (!done && io.run_one() > 0) {
  }
  std::fflush(stdout);
  signals.cancel();
  wall_limit.cancel();

  if (connected) print_summary(session->stats(), progress, port);
  if (failure) {
    fmt::print(stderr, "stepcal stream: {}\n", failure->message);
    return exit_code_for(*failure);
  }
  if (stop_error) {
    fmt::print(stderr, "stepcal stream: {}\n", stop_error->message);
    return kExitFailure;
  }
  if (stopped_clean) fmt::print(stderr, "stepcal stream: stopped; the device is back in Config\n");
  if (wall_limited) {
    fmt::print(stderr, "stepcal stream: stopped by the wall clock after {:.1f} s: the device sent less than {} s of data "
                       "(see the losses and stalls above)\n",
               o.duration_s + kWallGraceS, o.duration_s);
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace stepcal::app

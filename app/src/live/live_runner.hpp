#pragma once
// Runs one or more device sessions (e.g. foot + pocket) at once on one io_context until
// they end: the patterns of `stepcal stream` for several ports. Each port is opened
// through a TeeTransport, so the caller sees every byte read (to store it) as well as the
// decoded packets (to navigate), and reconnects after a disconnect (Session reconnect)
// within the reconnect window. One role's trouble never stops another's.
//
// It ends when
//   - SIGINT / SIGTERM arrive: every session is stopped (back to Config) → interrupted
//     / terminated (a second signal: give up waiting for the devices);
//   - every role has `duration_s` of data on its device clock: stopped → duration;
//   - every role has ended on its own (failed after the reconnect window, e.g. the
//     devices were unplugged or the simulator ended) → devices_ended;
//   - a role fails before it ever connected (wrong port, permission, no device):
//     the others are stopped → failed, with that error;
//   - stop() is called (from a handler).
// A periodic tick (e.g. a status line) runs meanwhile; on_tick may call stop().
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "stepcal/device/session.hpp"

namespace stepcal::app {

struct LiveRole {
  std::string name;  // "foot", "pocket": for messages
  std::string port;  // serial port path
};

struct LiveRunnerOptions {
  std::vector<LiveRole> roles;
  device::SessionOptions session;  // reconnect is switched on by the runner
  double duration_s = 0.0;         // 0: until a signal or the devices end
  std::chrono::milliseconds tick{250};
  // After the requested duration of data, the wall clock may run this much longer before
  // the sessions are stopped anyway (a stalled device must not keep us forever).
  double wall_grace_s = 5.0;
};

enum class LiveEnd { duration, interrupted, terminated, devices_ended, failed, stopped };

struct LiveRoleOutcome {
  bool connected = false;     // at least once
  bool ended_clean = false;   // stopped by us, device back in Config
  std::optional<device::SessionError> error;  // why it ended otherwise (or the stop's error)
  std::uint64_t packets = 0;  // delivered to on_packet
  bool complete = false;      // had duration_s of data
};

struct LiveResult {
  LiveEnd end = LiveEnd::stopped;
  std::vector<LiveRoleOutcome> roles;
  std::optional<std::size_t> failed_role;  // end == failed
  bool wall_limited = false;               // the wall clock ended a --duration run
};

struct LiveHandlers {
  // Every byte read from role `r`'s port (valid during the call).
  std::function<void(std::size_t r, std::span<const std::uint8_t>)> on_bytes;
  // Role r's port was (re)opened: bytes that follow come from a new connection.
  std::function<void(std::size_t r)> on_new_connection;
  // Packets within the duration.
  std::function<void(std::size_t r, const device::DevicePacket&)> on_packet;
  // Every session event (connected, stalled, disconnected, failed, ...), after the
  // runner's own bookkeeping. The runner prints nothing itself.
  std::function<void(std::size_t r, const device::SessionEvent&)> on_event;
  std::function<void()> on_tick;
};

class LiveRunner {
 public:
  LiveRunner(LiveRunnerOptions options, LiveHandlers handlers);
  ~LiveRunner();
  LiveRunner(const LiveRunner&) = delete;
  LiveRunner& operator=(const LiveRunner&) = delete;

  // Runs until the end (see above). Call once.
  LiveResult run();
  // Stops every session (back to Config); run() returns once they have stopped.
  void stop();

  // Valid after role r's `connected` (kept afterwards).
  [[nodiscard]] const device::PortInfo& info(std::size_t r) const;
  [[nodiscard]] device::SessionStats stats(std::size_t r) const;
  [[nodiscard]] device::SessionState state(std::size_t r) const;
  [[nodiscard]] std::size_t roles() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> s_;
};


}  // namespace stepcal::app

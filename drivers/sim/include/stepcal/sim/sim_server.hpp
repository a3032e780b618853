#pragma once
// Runs simulated devices over byte streams: reads what the host sends, advances the
// devices on one shared walk clock, writes what they send. One thread (the caller of
// run()), poll()-driven; any number of links (e.g. two pty ports, foot first, each
// with a stand-alone SimDevice; or one port with a SimBus).
//
// A link is a file descriptor — the device side of a pseudo-terminal
// (transport::PtyPair::master_fd()) or one end of a transport::BytePipe
// (native_handle()) — plus optional callbacks. The server does not own the fd; it
// sets it non-blocking. drivers/sim does not depend on drivers/transport: the caller
// wires the two together (see tests/transport/test_pty.cpp).
//
// Pacing (the walk clock):
//   - realtime: walk time follows the monotonic clock (times `speed`). When a link
//     cannot take the bytes (nobody reads), up to max_buffered_bytes wait in the
//     server, beyond that whole chunks of frames are dropped (counted) — like a
//     device whose transmit buffer overflows; the walk does not wait.
//   - as_fast_as_read: while some device streams, the clock advances by
//     fast_step_ns at a time as long as every link has less than
//     max_buffered_bytes waiting in the server (the kernel's buffer of the pty or
//     pipe comes on top); it stops when a reader falls behind, so nothing is lost
//     and the walk runs as fast as the slowest reader drains it. While no device
//     streams (handshake, Config state, the 500 ms wake window), or one that a host
//     has talked to does not (its handshake; a port the host closed does not count),
//     the clock runs at real time (× speed), so the host's timeouts and the device's
//     timers keep their meaning and a slow handshake costs no more walk than it would
//     at real time. Before a disconnect fault is due, the clock waits until the host
//     has read what was sent (so an unplug loses nothing that depends on the load;
//     no progress for fast_drain_timeout_ms: unplugged anyway).
// The walk clock is shared by all links; both devices of a walk stay in step.
//
// Stopping: when every endpoint has finished (the walk is over) and its bytes are
// written and read by the host (or the host made no progress reading them for
// drain_timeout_ms, fast_drain_timeout_ms as fast as read: a slow host on a busy
// machine still gets everything) — unless
// stop_at_walk_end is false; when request_stop() is called (async-signal-safe: it
// sets an atomic flag and writes one byte to a self-pipe) or *stop_flag becomes
// true (checked at least every 50 ms); or when every link is closed (the other end
// of a pipe closed, or a hang-up).
//
// Host absent: a pty master whose slave nobody holds open reads EIO (PtyPair with
// hold_slave = false after the host closed the port). The device keeps running, its
// bytes wait in the kernel or the server (bounded as above), and the link is looked at
// again every 20 ms until a host reopens the port. EOF on a pipe (the other end
// closed) ends the link for good.
//
// Disconnect fault: when an endpoint reports disconnected() and the link has a
// hang_up callback, it is called once (e.g. PtyPair::hang_up — the host sees the
// device unplugged) and the link is dropped.
//
// Baud mismatch (emulate_baud_mismatch): when the link's host_baud() differs from
// the endpoint's line_baud(), host bytes are discarded and every byte sent is
// replaced by noise that never contains 0xFA (no frame can be found in it), as a
// UART at the wrong speed sees framing garbage. Off by default.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "stepcal/sim/sim_device.hpp"

namespace stepcal::sim {

struct SimLink {
  int fd = -1;                      // device side of the stream, not owned
  SimEndpoint* endpoint = nullptr;  // not owned
  std::string name;                 // for messages, e.g. "foot"
  // Optional: the line speed the host opened the port with (PtyPair::line_baud).
  std::function<std::optional<std::uint32_t>()> host_baud;
  // Optional: bytes written that the host has not read yet (PtyPair::unread_by_host,
  // BytePipeEnd::unread_by_peer); used to wait for the host at the end of the walk.
  std::function<std::size_t()> unread;
  // Optional: "unplug" when the endpoint disconnects (PtyPair::hang_up).
  std::function<void()> hang_up;
};

enum class Pace : std::uint8_t { realtime, as_fast_as_read };

struct SimServerOptions {
  Pace pace = Pace::realtime;
  double speed = 1.0;                          // walk seconds per wall second (real-time parts)
  std::int64_t start_ns = 0;                   // walk time when run() starts
  bool start_on_host_input = false;            // hold the clock at start_ns until a host byte arrives
  std::size_t max_buffered_bytes = 16 * 1024;  // per link, waiting in the server
  std::int64_t fast_step_ns = 10'000'000;      // as_fast_as_read: walk time per step
  bool stop_at_walk_end = true;
  int drain_timeout_ms = 2000;                 // at the end: wait this long for the host's next read
  // as_fast_as_read: the same, before an unplug and at the end. Long: in this mode the walk
  // waits for its reader anyway, and a host held up by a busy machine (a commit waiting
  // for the disk while a build runs) must not lose data to a short timeout.
  int fast_drain_timeout_ms = 30000;
  bool emulate_baud_mismatch = false;
  const std::atomic<bool>* stop_flag = nullptr;  // optional external stop flag
};

enum class StopReason : std::uint8_t { walk_finished, stopped, links_closed };
const char* stop_reason_name(StopReason r) noexcept;  // "walk finished", …

struct SimLinkStats {
  std::string name;
  std::uint64_t bytes_in = 0;        // host bytes handed to the endpoint
  std::uint64_t bytes_out = 0;       // bytes written to the fd
  std::uint64_t bytes_dropped = 0;   // realtime: not written because the host did not read
  std::uint64_t garbled_in = 0;      // discarded because of a baud mismatch
  std::uint64_t garbled_out = 0;     // sent as noise because of a baud mismatch
  std::size_t max_buffered = 0;      // high-water mark of the server's buffer
  bool closed = false;               // EOF / hang-up
};

struct SimServerReport {
  StopReason reason = StopReason::stopped;
  std::int64_t walk_ns = 0;  // walk time reached
  double wall_s = 0.0;       // wall time spent in run()
  std::vector<SimLinkStats> links;
};

class SimServer {
 public:
  SimServer(std::vector<SimLink> links, SimServerOptions options = {});
  ~SimServer();
  SimServer(const SimServer&) = delete;
  SimServer& operator=(const SimServer&) = delete;

  // Serves until a stop condition (see above). Fails on a system error (poll,
  // read or write other than EOF/hang-up), naming the link and the call.
  tl::expected<SimServerReport, std::string> run();

  // Async-signal-safe; callable from any thread, before or during run().
  void request_stop() noexcept;
  // The walk time reached so far (any thread).
  [[nodiscard]] std::int64_t walk_ns() const noexcept { return walk_ns_.load(std::memory_order_relaxed); }

 private:
  std::vector<SimLink> links_;
  SimServerOptions opt_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> walk_ns_{0};
  int wake_pipe_[2] = {-1, -1};
};

}  // namespace stepcal::sim

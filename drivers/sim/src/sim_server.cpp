#include "stepcal/sim/sim_server.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>

#include "sim_detail.hpp"

namespace stepcal::sim {

namespace {

using Clock = std::chrono::steady_clock;

std::string sys_text(const std::string& what, int err) { return what + ": " + std::strerror(err); }

struct LinkState {
  SimLink link;
  SimLinkStats stats;
  std::vector<std::uint8_t> pending;  // produced, not yet written
  std::size_t pending_off = 0;
  bool is_socket = false;
  bool dead = false;  // closed or hung up: no more I/O
  bool hung_up = false;
  bool host_absent = false;  // pty master with no slave open (EIO): look again later
  bool mismatch = false;
  std::uint64_t noise = 0x5EED;
  [[nodiscard]] std::size_t buffered() const { return pending.size() - pending_off; }
};

bool baud_mismatch(const LinkState& l) {
  if (!l.link.host_baud) return false;
  const auto b = l.link.host_baud();
  return b.has_value() && *b != l.link.endpoint->line_baud();
}

}  // namespace

const char* stop_reason_name(StopReason r) noexcept {
  switch (r) {
    case StopReason::walk_finished: return "walk finished";
    case StopReason::stopped: return "stopped";
    case StopReason::links_closed: return "all links closed";
  }
  return "?";
}

SimServer::SimServer(std::vector<SimLink> links, SimServerOptions options)
    : links_(std::move(links)), opt_(options) {
  if (::pipe2(wake_pipe_, O_NONBLOCK | O_CLOEXEC) != 0) wake_pipe_[0] = wake_pipe_[1] = -1;
  walk_ns_.store(opt_.start_ns);
}

SimServer::~SimServer() {
  for (int fd : wake_pipe_)
    if (fd >= 0) ::close(fd);
}

void SimServer::request_stop() noexcept {
  stop_.store(true);
  if (wake_pipe_[1] >= 0) {
    const char c = 1;
    [[maybe_unused]] const ssize_t r = ::write(wake_pipe_[1], &c, 1);
  }
}

tl::expected<SimServerReport, std::string> SimServer::run() {
  if (wake_pipe_[0] < 0) return tl::unexpected(std::string("sim server: cannot create its wake-up pipe"));
  std::vector<LinkState> ls;
  ls.reserve(links_.size());
  for (const auto& l : links_) {
    if (l.fd < 0 || l.endpoint == nullptr) {
      return tl::unexpected("sim server: link '" + l.name + "' has no fd or no endpoint");
    }
    LinkState s;
    s.link = l;
    s.stats.name = l.name;
    const int fl = ::fcntl(l.fd, F_GETFL);
    if (fl < 0 || ::fcntl(l.fd, F_SETFL, fl | O_NONBLOCK) != 0) {
      return tl::unexpected(sys_text("sim server: fcntl on link '" + l.name + "'", errno));
    }
    int type = 0;
    socklen_t len = sizeof type;
    s.is_socket = ::getsockopt(l.fd, SOL_SOCKET, SO_TYPE, &type, &len) == 0;
    s.noise ^= static_cast<std::uint64_t>(ls.size() + 1) * 0x9E3779B97F4A7C15ULL;
    ls.push_back(std::move(s));
  }

  const bool fast = opt_.pace == Pace::as_fast_as_read;
  const double speed = opt_.speed > 0.0 ? opt_.speed : 1.0;
  const auto wall_start = Clock::now();
  auto last_wall = wall_start;
  double walk = static_cast<double>(opt_.start_ns);  // ns, fractional for the real-time parts
  bool started = !opt_.start_on_host_input;
  SimServerReport report;
  std::vector<std::uint8_t> buf(16 * 1024);
  std::vector<std::uint8_t> chunk;
  std::optional<Clock::time_point> drain_deadline;
  Clock::time_point drain_progress{};  // the host's last progress while draining
  std::size_t drain_unread = 0;
  Clock::time_point unplug_deadline{};  // holding the clock before an unplug (when armed)
  bool unplug_armed = false;
  std::size_t unplug_unread = 0;
  auto last_write = wall_start;
  // Has the host read everything? A tty moves written bytes to the reader's queue (what
  // unread() sees) asynchronously, in pieces as the reader makes room, so one empty look
  // proves nothing on a busy machine: the queue must have looked empty, at every look,
  // for kQuiet, with nothing written meanwhile.
  constexpr auto kQuiet = std::chrono::milliseconds(20);
  std::optional<Clock::time_point> unread_zero_since;
  auto read_by_host = [&](std::size_t unread, Clock::time_point now) {
    if (unread != 0 || last_write > unread_zero_since.value_or(now)) {
      unread_zero_since.reset();
      if (unread != 0) return false;
    }
    if (!unread_zero_since) unread_zero_since = now;
    return now - *unread_zero_since >= kQuiet && now - last_write >= kQuiet;
  };

  auto finish = [&](StopReason r) {
    report.reason = r;
    report.walk_ns = static_cast<std::int64_t>(walk);
    report.wall_s = std::chrono::duration<double>(Clock::now() - wall_start).count();
    for (const auto& l : ls) report.links.push_back(l.stats);
    return report;
  };

  for (;;) {
    if (stop_.load() || (opt_.stop_flag != nullptr && opt_.stop_flag->load())) return finish(StopReason::stopped);

    // 1. Host bytes.
    for (auto& l : ls) {
      if (l.dead) continue;
      if (opt_.emulate_baud_mismatch) l.mismatch = baud_mismatch(l);
      for (;;) {
        const ssize_t n = ::read(l.link.fd, buf.data(), buf.size());
        if (n > 0) {
          l.host_absent = false;
          const auto now = Clock::now();
          if (!started) {
            started = true;
            last_wall = now;
          }
          const auto un = static_cast<std::size_t>(n);
          if (l.mismatch) {
            l.stats.garbled_in += un;
          } else {
            l.stats.bytes_in += un;
            l.link.endpoint->receive(std::span<const std::uint8_t>(buf.data(), un),
                                     static_cast<std::int64_t>(walk));
          }
          continue;
        }
        if (n == 0) {  // EOF: the other end of a pipe closed
          l.dead = l.stats.closed = true;
          break;
        }
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) {
          l.host_absent = false;
          break;
        }
        if (errno == EIO && !l.is_socket) {  // a pty with no slave open: the host closed the port
          l.host_absent = true;
          break;
        }
        if (errno == ECONNRESET) {
          l.dead = l.stats.closed = true;
          break;
        }
        return tl::unexpected(sys_text("sim server: read on link '" + l.link.name + "'", errno));
      }
    }
    if (std::all_of(ls.begin(), ls.end(), [](const LinkState& l) { return l.dead; }) && !ls.empty()) {
      return finish(StopReason::links_closed);
    }

    // 2. The walk clock.
    const auto wall_now = Clock::now();
    const double wall_dt_ns = std::chrono::duration<double, std::nano>(wall_now - last_wall).count();
    last_wall = wall_now;
    const bool streaming =
        std::any_of(ls.begin(), ls.end(), [](const LinkState& l) { return !l.dead && l.link.endpoint->streaming(); });
    // A device whose host is talking to it but which does not stream (yet): its host is
    // in a handshake (or stopped it). Running ahead then would let walk time pass for it
    // as fast as the other links are read, and how much walk a slow handshake costs would
    // depend on the machine's load; at real time it costs what it would cost a walker.
    const auto prev_walk = static_cast<std::int64_t>(walk);
    const bool handshaking = std::any_of(ls.begin(), ls.end(), [prev_walk](const LinkState& l) {
      const SimEndpoint& e = *l.link.endpoint;
      return !l.dead && !l.host_absent && l.stats.bytes_in > 0 && !e.streaming() && !e.disconnected() &&
             !e.finished(prev_walk);
    });
    bool room = true;
    for (const auto& l : ls)
      if (!l.dead && l.buffered() >= opt_.max_buffered_bytes) room = false;
    bool holding = false;  // as fast as read: waiting for the host before an unplug
    if (started) {
      if (!fast || !streaming || handshaking) {
        walk += wall_dt_ns * speed;
      } else if (room) {
        double next = walk + static_cast<double>(opt_.fast_step_ns);
        // An unplug loses what the host has not read yet. At real-time pace that is the
        // little a real cable takes with it; here it would be whatever the host lags
        // behind the clock, i.e. depend on how busy the machine is. So the clock stops
        // short of a due disconnect until the host has read everything sent before it
        // (or stopped making progress for fast_drain_timeout_ms).
        for (const auto& l : ls) {
          if (l.dead) continue;
          const std::int64_t d = l.link.endpoint->disconnect_at_ns();
          if (d == kNever || static_cast<double>(d) > next) continue;
          const std::size_t unread = l.buffered() + (l.link.unread ? l.link.unread() : 0);
          const auto now = Clock::now();
          if (unread != unplug_unread || !unplug_armed) {
            unplug_unread = unread;
            unplug_armed = true;
            unplug_deadline = now + std::chrono::milliseconds(opt_.fast_drain_timeout_ms);
          }
          if (!read_by_host(unread, now) && now < unplug_deadline) {
            next = std::min(next, std::max(walk, static_cast<double>(d - 1)));
            holding = true;
          }
        }
        if (!holding) unplug_armed = false;
        walk = next;
      }
    }
    const auto walk_i = static_cast<std::int64_t>(walk);
    walk_ns_.store(walk_i, std::memory_order_relaxed);

    // 3. Advance the devices.
    for (auto& l : ls) {
      chunk.clear();
      l.link.endpoint->advance(walk_i, chunk);
      if (l.dead || chunk.empty()) continue;
      if (!fast && l.buffered() + chunk.size() > opt_.max_buffered_bytes) {
        l.stats.bytes_dropped += chunk.size();  // whole frames: the stream stays parseable
        continue;
      }
      if (l.mismatch) {
        for (auto& b : chunk) {
          auto v = static_cast<std::uint8_t>(device_detail::next_random(l.noise) % 255);
          if (v >= 0xFA) ++v;  // never a preamble
          b = v;
        }
        l.stats.garbled_out += chunk.size();
      }
      if (l.pending_off > 0 && l.pending_off == l.pending.size()) {
        l.pending.clear();
        l.pending_off = 0;
      }
      l.pending.insert(l.pending.end(), chunk.begin(), chunk.end());
      l.stats.max_buffered = std::max(l.stats.max_buffered, l.buffered());
    }

    // 4. Write.
    for (auto& l : ls) {
      while (!l.dead && l.buffered() > 0) {
        const std::uint8_t* p = l.pending.data() + l.pending_off;
        const std::size_t n = l.buffered();
        const ssize_t w = l.is_socket ? ::send(l.link.fd, p, n, MSG_NOSIGNAL | MSG_DONTWAIT) : ::write(l.link.fd, p, n);
        if (w > 0) {
          last_write = Clock::now();
          l.pending_off += static_cast<std::size_t>(w);
          l.stats.bytes_out += static_cast<std::uint64_t>(w);
          continue;
        }
        if (w < 0 && errno == EINTR) continue;
        if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
        if (w < 0 && errno == EIO && !l.is_socket) {
          l.host_absent = true;
          break;
        }
        if (w < 0 && (errno == EPIPE || errno == EIO || errno == ECONNRESET)) {
          l.dead = l.stats.closed = true;
          break;
        }
        return tl::unexpected(sys_text("sim server: write on link '" + l.link.name + "'", errno));
      }
      if (l.pending_off == l.pending.size()) {
        l.pending.clear();
        l.pending_off = 0;
      }
    }

    // 5. Disconnect fault: unplug.
    for (auto& l : ls) {
      if (!l.hung_up && l.link.hang_up && l.link.endpoint->disconnected()) {
        l.hung_up = true;
        l.dead = true;
        l.link.hang_up();
      }
    }
    if (!ls.empty() && std::all_of(ls.begin(), ls.end(), [](const LinkState& l) { return l.dead; })) {
      return finish(StopReason::links_closed);
    }

    // 6. End of the walk: everything written and read (or the drain timeout).
    if (opt_.stop_at_walk_end) {
      const bool all_done = std::all_of(ls.begin(), ls.end(), [&](const LinkState& l) {
        return l.dead || (l.link.endpoint->finished(walk_i) && l.buffered() == 0);
      });
      if (all_done) {
        // The drain timeout counts from the host's last progress (bytes written, or
        // fewer bytes unread), not from the walk's end: a host that is slow because the
        // machine is busy still gets every byte; only one that stopped reading is left.
        std::size_t unread = 0;
        for (const auto& l : ls)
          if (!l.dead && l.link.unread) unread += l.link.unread();
        const auto now = Clock::now();
        if (!drain_deadline || unread != drain_unread || last_write > drain_progress) {
          drain_progress = now;
          drain_deadline = now + std::chrono::milliseconds(fast ? opt_.fast_drain_timeout_ms : opt_.drain_timeout_ms);
        }
        drain_unread = unread;
        if (read_by_host(unread, now) || now >= *drain_deadline) return finish(StopReason::walk_finished);
      }
    }

    // 7. Wait for input, room to write, the next device event or a stop request.
    std::vector<pollfd> fds;
    fds.push_back({wake_pipe_[0], POLLIN, 0});
    std::int64_t wait_ns = 50'000'000;  // the stop flag is looked at this often
    for (const auto& l : ls) {
      if (l.dead) continue;
      if (l.host_absent) {  // poll() would report POLLHUP at once: look again in 20 ms
        wait_ns = std::min<std::int64_t>(wait_ns, 20'000'000);
        continue;
      }
      fds.push_back({l.link.fd, static_cast<short>(POLLIN | (l.buffered() > 0 ? POLLOUT : 0)), 0});
    }
    if (started) {
      bool fast_running = fast && streaming && !handshaking;
      if (fast_running) {
        room = true;
        for (const auto& l : ls)
          if (!l.dead && l.buffered() >= opt_.max_buffered_bytes) room = false;
        // Holding before an unplug: the host's reads cannot be polled for, look again soon.
        if (room) wait_ns = holding ? 1'000'000 : 0;
      } else {
        std::int64_t next = kNever;
        for (const auto& l : ls)
          if (!l.dead) next = std::min(next, l.link.endpoint->next_event_ns());
        if (next != kNever) {
          const double until = (static_cast<double>(next) - walk) / speed;
          wait_ns = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(until)), 0, wait_ns);
        }
      }
    }
    if (drain_deadline) wait_ns = std::min<std::int64_t>(wait_ns, 5'000'000);
    timespec ts{static_cast<time_t>(wait_ns / 1'000'000'000), static_cast<long>(wait_ns % 1'000'000'000)};
    const int r = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
    if (r < 0 && errno != EINTR) return tl::unexpected(sys_text("sim server: ppoll", errno));
    if (r > 0 && (fds[0].revents & POLLIN) != 0) {
      char drain[64];
      while (::read(wake_pipe_[0], drain, sizeof drain) > 0) {
      }
    }
  }
}

}  // namespace stepcal::sim

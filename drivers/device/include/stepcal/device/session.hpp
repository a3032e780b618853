#pragma once
// A device session: one per device port (a stand-alone IMU, or a bus master with
// several IMUs behind it). Event-driven on the transport's Boost.Asio executor: no
// threads of its own, no blocking calls, no I/O except through the Transport; every
// step has a deadline, so a session always ends in `failed` or `stopped`.
//
//   device::Session s(std::move(transport), options, {
//       .on_packet = [](const device::DevicePacket& p) { ... },
//       .on_event = [](const device::SessionEvent& e) { ... }});
//   s.start();        // handshake, configuration, measurement
//   io.run();         // ... packets and events arrive ...
//   s.stop();         // from a handler or a signal: back to Config, then `stopped`
//
// Handshake (start()):
//   1. line speed: options.baud, or autodetection over options.baud_candidates
//      (set_baud, discard_input, GoToConfig every go_to_config_retry; a valid frame
//      of a known message id accepts the baud);
//   2. GoToConfig every go_to_config_retry until acknowledged, for
//      go_to_config_timeout, even while the device keeps streaming (its MTData2 is
//      parsed and ignored); a WakeUp is answered with WakeUpAck at once (which keeps a
//      device that just powered up in Config); then Reset as a last resort and the
//      same again after its WakeUp;
//   3. ReqDID, ReqProductCode, ReqFWRev, ReqHardwareVersion (optional: an Error reply
//      leaves it empty), ReqConfiguration; behind a bus master (Configuration lists
//      several devices) also ReqDID / ReqProductCode / ReqFWRev of every device by its
//      BID (k + 1 for the k-th device block);
//   4. SetOutputConfiguration (output_configuration_for(options)), the ack compared
//      with the request; Error 0x29 reported with the lowest baud that would fit;
//   5. GoToMeasurement → `connected`.
// Every request is answered within request_timeout or sent again (request_attempts
// in all); an Error (0x42) reply fails the step with its device_error name.
//
// Measurement: every MTData2 becomes a DevicePacket of its BID's PacketStream (loss
// from PacketCounter gaps). No data for stall_timeout → `stalled` (the session
// waits on) and `resumed` when data is back. An Error from the device → `warning`.
// A WakeUp (the device restarted) → WakeUpAck and the handshake again (`connected`).
//
// Disconnect (a read or write fails with `disconnected`, e.g. the device was
// unplugged) → `disconnected` at once. Sessions built with a TransportOpener and
// options.reconnect reopen the port every reconnect_period and repeat the handshake
// (`connected` again), for up to reconnect_timeout; others end with `failed`. Only the
// device that was measuring counts as back: when another one answers ReqDID at the path
// (a port name reused for another device, e.g. a freed /dev/pts/N), the session lets
// go of it (other_device, kept as the last error) and keeps waiting, so a stream never
// mixes two devices' data.
//
// stop(): GoToConfig until acknowledged or stop_timeout, then `stopped` (its error is
// stop_timeout when the ack never came) and the port is closed.
//
// Lifetime: the Session may be destroyed at any time (also from inside one of its
// handlers); that closes the port without talking to the device, and no handler is
// called afterwards. Handlers run on the executor; they may call stop().

#include <functional>
#include <memory>
#include <string>

#include <boost/asio/any_io_executor.hpp>

#include "stepcal/device/device_error.hpp"
#include "stepcal/device/device_packet.hpp"
#include "stepcal/device/session_options.hpp"
#include "stepcal/transport/transport.hpp"

namespace stepcal::device {

enum class SessionState : std::uint8_t {
  idle,          // constructed, start() not called
  opening,       // waiting to (re)open the port
  detecting,     // trying baud rates
  going_to_config,
  resetting,     // Reset sent as the last resort
  identifying,   // ReqDID ... ReqConfiguration
  configuring,   // SetOutputConfiguration, GoToMeasurement
  measuring,
  reconnecting,  // disconnected, reopening the port
  stopping,      // GoToConfig sent by stop()
  done,          // `failed` or `stopped` was sent
};
const char* session_state_name(SessionState s) noexcept;  // "idle", "measuring", ...

enum class SessionEventKind : std::uint8_t {
  connected,     // handshake done, measuring (again, after a reconnect or restart)
  warning,       // something went wrong, the session goes on (device Error, restart)
  stalled,       // no data for stall_timeout (error: stalled)
  resumed,       // data again after a stall
  disconnected,  // the device went away (error: disconnected); reconnect or `failed` follows
  failed,        // the session gave up (error says why); final
  stopped,       // stop() finished (error: stop_timeout if the ack never came); final
};
const char* session_event_name(SessionEventKind k) noexcept;  // "connected", ...

struct SessionEvent {
  SessionEventKind kind = SessionEventKind::warning;
  SessionError error;          // code empty for connected / resumed / a clean stop
  std::int64_t t_host_ns = 0;  // steady clock
};

struct SessionHandlers {
  std::function<void(const DevicePacket&)> on_packet;
  std::function<void(const SessionEvent&)> on_event;
};

// Opens (or reopens) the port on the given executor, e.g.
//   [path](auto ex) { return transport::SerialTransport::open(ex, path, {}); }
using TransportOpener =
    std::function<transport::TransportResult<std::unique_ptr<transport::Transport>>(boost::asio::any_io_executor)>;

class Session {
 public:
  // Over an open transport (runs on its executor). No reconnection.
  Session(std::unique_ptr<transport::Transport> transport, SessionOptions options, SessionHandlers handlers);
  // Opens the port itself at start() (and again after a disconnect when
  // options.reconnect). `name` is the port for messages, e.g. the path.
  Session(boost::asio::any_io_executor executor, TransportOpener opener, std::string name, SessionOptions options,
          SessionHandlers handlers);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Starts the handshake. Bad options fail at once (a `failed` event, posted).
  void start();
  // Back to Config and close (see above). Idempotent; no-op once done.
  void stop();

  [[nodiscard]] SessionState state() const noexcept;
  [[nodiscard]] const std::string& name() const noexcept;
  // Valid after `connected` (and kept after the session ended).
  [[nodiscard]] const PortInfo& info() const noexcept;
  [[nodiscard]] SessionStats stats() const;
  // The error of the `failed` / `stopped` event, or of the last stall / disconnect.
  [[nodiscard]] const SessionError& last_error() const noexcept;

  class Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace stepcal::device

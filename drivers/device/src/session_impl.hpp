#pragma once
// Session internals, shared by session.cpp (lifecycle, I/O, timers, dispatch),
// session_handshake.cpp (baud, GoToConfig, Reset, requests, configuration) and
// session_measure.cpp (packets, stalls, stop, disconnect and reconnection).
//
// Every asynchronous handler holds a shared_ptr to the Impl, so the Impl outlives
// whatever is still queued on the executor; `dead_` (set when the Session object is
// destroyed) silences it. Timers carry a generation number: re-arming or disarming
// bumps it, and a handler whose generation is stale does nothing (a timer that had
// already fired when it was re-armed completes with success, not with an abort).

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/steady_timer.hpp>
#include <fmt/core.h>

#include "stepcal/device/packet_stream.hpp"
#include "stepcal/device/session.hpp"
#include "stepcal/xbus/parser.hpp"

namespace stepcal::device {

// "1.5": a duration in seconds with one decimal, for messages.
inline std::string seconds_text(std::int64_t ns) { return fmt::format("{:.1f}", static_cast<double>(ns) * 1e-9); }

std::int64_t steady_now_ns() noexcept;

class Session::Impl : public std::enable_shared_from_this<Session::Impl> {
 public:
  Impl(boost::asio::any_io_executor executor, std::unique_ptr<transport::Transport> transport, TransportOpener opener,
       std::string name, SessionOptions options, SessionHandlers handlers);
  ~Impl();

  void start();
  void stop();
  void shutdown() noexcept;  // the Session is gone: close, no more handlers

  SessionState state_ = SessionState::idle;
  std::string name_;
  PortInfo info_;
  SessionError last_error_;
  [[nodiscard]] SessionStats stats() const;

 private:
  friend class Session;
  struct Timer {
    explicit Timer(const boost::asio::any_io_executor& ex) : timer(ex) {}
    boost::asio::steady_timer timer;
    std::uint64_t gen = 0;
  };
  struct Request {
    xbus::Message msg;
    std::uint8_t reply_mid = 0;
    std::string what;       // "ReqFWRev", "ReqDID of the device at BID 2"
    bool optional = false;  // an Error reply or no reply skips it instead of failing
    // Called with the reply (or an Error reply); returns an error to fail the session.
    std::function<std::optional<SessionError>(const xbus::MessageView&)> on_reply;
  };

  // ---- session.cpp: timers, I/O, dispatch, events ----
  void arm(Timer& t, Millis after, void (Impl::*fn)());
  static void disarm(Timer& t);
  void disarm_all();
  bool open_link();  // via the opener; false (and last_error_) on failure
  void close_link() noexcept;
  void read_more();
  void on_read(std::uint64_t gen, std::error_code ec, std::size_t n);
  void send(const xbus::Message& m);
  void write_next();
  void on_link_error(std::error_code ec, const char* what);
  void on_message(const xbus::MessageView& m, std::int64_t t_host_ns);
  void emit(SessionEventKind kind, SessionError error = {});
  void fail(SessionError error);  // ends the session (or goes on reconnecting)
  void finish(SessionEventKind kind, SessionError error);
  void reset_parser();
  [[nodiscard]] bool alive() const noexcept { return !dead_ && state_ != SessionState::done; }
  [[nodiscard]] std::string at_baud() const;  // " at 921600 baud" or ""

  // ---- session_handshake.cpp ----
  void begin_handshake();
  void detect_next();
  void on_detect_timeout();
  void on_baud_found(const xbus::MessageView& m);
  void begin_go_to_config();
  void on_go_to_config_retry();
  void on_go_to_config_timeout();
  void on_handshake_timeout();
  void on_go_to_config_ack();
  void on_wake_up(const xbus::MessageView& m);
  void queue_requests();
  void queue_bus_requests();
  void queue_configuration();
  void send_request();
  void on_request_timeout();
  void on_request_reply(const xbus::MessageView& m);
  void request_done();
  [[nodiscard]] SessionError silent_error(DeviceErrc code, const std::string& what) const;
  [[nodiscard]] SessionError reply_error(const Request& r, const xbus::Error& e, const xbus::MessageView& m) const;
  [[nodiscard]] SessionError too_large_error(const xbus::DeviceError& e, const std::string& when) const;

  // ---- session_measure.cpp ----
  void enter_measuring();
  void on_mtdata2(const xbus::MessageView& m, std::int64_t t_host_ns);
  void on_stall_check();
  void on_stop_timeout();
  void on_disconnected(std::error_code ec, const char* what);
  void on_reconnect_tick();
  void on_reconnect_deadline();
  PacketStream* stream_for(std::uint8_t bid);

  boost::asio::any_io_executor executor_;
  std::unique_ptr<transport::Transport> transport_;
  std::vector<std::unique_ptr<transport::Transport>> retired_;  // closed; kept until their handlers ran
  TransportOpener opener_;
  SessionOptions opt_;
  SessionHandlers handlers_;
  bool dead_ = false;

  // Link.
  std::uint64_t link_gen_ = 0;
  bool reading_ = false;
  bool writing_ = false;
  bool drop_inflight_read_ = false;  // the pending read began before a baud switch
  std::deque<std::shared_ptr<std::vector<std::uint8_t>>> tx_;
  std::vector<std::uint8_t> rx_ = std::vector<std::uint8_t>(16 * 1024);
  xbus::Parser parser_;
  xbus::ParserStats parser_before_;  // stats of parsers reset earlier
  SessionStats stats_;

  // Handshake.
  std::uint32_t baud_ = 0;          // line speed in use; 0: the transport has none
  bool baud_detected_ = false;
  std::vector<std::uint32_t> detect_list_;
  std::size_t detect_index_ = 0;
  int go_to_config_round_ = 0;      // 0 before the Reset, 1 after it
  std::uint64_t frames_this_round_ = 0;  // valid frames since this GoToConfig round began
  std::uint64_t packets_this_round_ = 0;
  std::uint64_t go_to_config_this_round_ = 0;
  std::uint64_t go_to_config_this_baud_ = 0;  // autodetection: tries at the baud being probed
  std::int64_t handshake_started_ns_ = 0;
  std::deque<Request> requests_;
  int attempts_ = 0;
  std::vector<xbus::OutputConfigEntry> requested_output_;
  bool reconnecting_ = false;       // a disconnect happened; handshakes may be retried
  // The master's id when the session last entered measurement: a reconnect must find
  // that device again.
  std::optional<xbus::DeviceId> measured_id_;
  bool stop_requested_ = false;

  // Measurement.
  std::vector<PacketStream> streams_;
  xbus::Packet packet_;             // reused for decoding
  std::int64_t last_data_ns_ = 0;
  bool stalled_ = false;
  std::int64_t stalled_since_ns_ = 0;

  Timer retry_timer_;       // GoToConfig resend
  Timer step_timer_;        // deadline of the current step (probe, GoToConfig round, request, stop)
  Timer handshake_timer_;   // the whole handshake
  Timer stall_timer_;
  Timer reconnect_timer_;   // next reopen attempt
  Timer reconnect_deadline_;
};

}  // namespace stepcal::device

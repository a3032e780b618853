// Session handshake: line speed (fixed or detected), GoToConfig with retries and the
// Reset fallback, WakeUp, the identification requests and the output configuration.
#include <algorithm>

#include <fmt/core.h>
#include <fmt/format.h>

#include "session_impl.hpp"
#include "stepcal/device/output_config.hpp"

namespace stepcal::device {

namespace mid = xbus::mid;
using transport::TransportErrc;

namespace {

std::string bid_text(std::uint8_t bid) {
  return bid == xbus::kBidMaster ? std::string() : fmt::format(" of the device at BID {}", bid);
}

std::string entries_text(std::span<const xbus::OutputConfigEntry> entries) {
  std::string s;
  for (const auto& e : entries) {
    if (!s.empty()) s += ", ";
    s += fmt::format("{:04X}@{}", e.xdi, e.freq_hz == xbus::kEveryPacket ? std::string("all") : std::to_string(e.freq_hz));
  }
  return s;
}

}  // namespace

// ---- start and line speed ----------------------------------------------------------------

void Session::Impl::begin_handshake() {
  handshake_started_ns_ = steady_now_ns();
  arm(handshake_timer_, opt_.handshake_timeout, &Impl::on_handshake_timeout);
  reset_parser();
  read_more();
  if (opt_.baud != 0) {
    const std::error_code ec = transport_->set_baud(opt_.baud);
    if (ec && ec != make_error_code(TransportErrc::unsupported)) {
      fail({make_error_code(DeviceErrc::transport_error),
            fmt::format("cannot set {} to {} baud: {} ({}); choose a rate the port supports", name_, opt_.baud,
                        ec.message(), error_code_name(ec)),
            {},
            {},
            ec});
      return;
    }
    baud_ = ec ? 0 : opt_.baud;
    baud_detected_ = false;
    begin_go_to_config();
    return;
  }
  // Autodetection; after a reconnect the baud found before is tried first.
  detect_list_.clear();
  if (baud_ != 0) detect_list_.push_back(baud_);
  for (const std::uint32_t b : opt_.baud_candidates) {
    if (std::find(detect_list_.begin(), detect_list_.end(), b) == detect_list_.end()) detect_list_.push_back(b);
  }
  detect_index_ = 0;
  frames_this_round_ = packets_this_round_ = go_to_config_this_round_ = 0;
  detect_next();
}

void Session::Impl::detect_next() {
  while (detect_index_ < detect_list_.size()) {
    const std::uint32_t b = detect_list_[detect_index_++];
    const std::error_code ec = transport_->set_baud(b);
    if (ec == make_error_code(TransportErrc::unsupported)) {
      baud_ = 0;  // a pipe or another link without a line speed: nothing to detect
      baud_detected_ = false;
      begin_go_to_config();
      return;
    }
    if (ec) continue;  // this port cannot do the rate
    baud_ = b;
    transport_->discard_input();
    reset_parser();
    if (reading_) drop_inflight_read_ = true;
    state_ = SessionState::detecting;
    send(xbus::go_to_config());
    ++stats_.go_to_config_sent;
    ++go_to_config_this_round_;
    go_to_config_this_baud_ = 1;
    arm(retry_timer_, opt_.go_to_config_retry, &Impl::on_go_to_config_retry);
    arm(step_timer_, opt_.autobaud_probe, &Impl::on_detect_timeout);
    return;
  }
  std::string list;
  for (const std::uint32_t b : detect_list_) list += (list.empty() ? "" : ", ") + std::to_string(b);
  baud_ = 0;
  fail({make_error_code(DeviceErrc::baud_not_found),
        fmt::format("no valid Xbus frame from {} at any of {} baud ({} GoToConfig sent): check that the device is "
                    "powered and connected to this port, or give its baud rate",
                    name_, list, go_to_config_this_round_),
        {},
        {},
        {}});
}

void Session::Impl::on_detect_timeout() {
  // A baud is given up only after its probe window AND three GoToConfig at it: on a busy
  // host the timers fire late and together, and one try (whose reply may land in the
  // read that the baud change discards) is no test of a baud.
  constexpr std::uint64_t kMinTriesPerBaud = 3;
  if (go_to_config_this_baud_ < kMinTriesPerBaud) {
    arm(step_timer_, opt_.go_to_config_retry, &Impl::on_detect_timeout);
    return;
  }
  detect_next();
}

void Session::Impl::on_baud_found(const xbus::MessageView& m) {
  // A checksum-valid frame of a known message id: the line speed is right (noise at
  // a wrong speed practically never forms one).
  if (xbus::mid_name(m.mid) == nullptr) return;
  baud_detected_ = true;
  if (m.mid == mid::go_to_config_ack) {
    on_go_to_config_ack();
    return;
  }
  begin_go_to_config();
}

// ---- GoToConfig, Reset, WakeUp ---------------------------------------------------------------

void Session::Impl::begin_go_to_config() {
  state_ = SessionState::going_to_config;
  go_to_config_round_ = 0;
  send(xbus::go_to_config());
  ++stats_.go_to_config_sent;
  ++go_to_config_this_round_;
  arm(retry_timer_, opt_.go_to_config_retry, &Impl::on_go_to_config_retry);
  arm(step_timer_, opt_.go_to_config_timeout, &Impl::on_go_to_config_timeout);
}

void Session::Impl::on_go_to_config_retry() {
  switch (state_) {
    case SessionState::detecting:
    case SessionState::going_to_config:
    case SessionState::resetting:
    case SessionState::stopping:
      send(xbus::go_to_config());
      ++stats_.go_to_config_sent;
      ++go_to_config_this_round_;
      if (state_ == SessionState::detecting) ++go_to_config_this_baud_;
      arm(retry_timer_, opt_.go_to_config_retry, &Impl::on_go_to_config_retry);
      return;
    default: return;
  }
}

SessionError Session::Impl::silent_error(DeviceErrc code, const std::string& what) const {
  const std::string reset = stats_.resets_sent > 0 ? " and a Reset" : "";
  if (frames_this_round_ == 0) {
    return {make_error_code(DeviceErrc::no_response),
            fmt::format("no reply from {}{} within {} s ({} GoToConfig{} sent){}: check that the device is powered "
                        "and connected to this port{}",
                        name_, at_baud(), seconds_text(steady_now_ns() - handshake_started_ns_),
                        go_to_config_this_round_, reset, what,
                        opt_.baud != 0 ? ", and its baud rate (leave the baud out to autodetect it)" : ""),
            {},
            {},
            {}};
  }
  const std::string seen = packets_this_round_ > 0 ? fmt::format("keeps streaming ({} packets seen)", packets_this_round_)
                                                   : fmt::format("sends frames ({} seen)", frames_this_round_);
  return {make_error_code(code),
          fmt::format("the device on {} {} but did not acknowledge {} GoToConfig{} in {} s{}: power-cycle the device "
                      "and try again",
                      name_, seen, go_to_config_this_round_, reset,
                      seconds_text(steady_now_ns() - handshake_started_ns_), what),
          {},
          {},
          {}};
}

void Session::Impl::on_go_to_config_timeout() {
  if (go_to_config_round_ == 0 && opt_.reset_as_last_resort) {
    // Last resort: reboot the device. GoToConfig keeps going out meanwhile; after its
    // WakeUp (answered with WakeUpAck) the device stays in Config and acknowledges.
    go_to_config_round_ = 1;
    state_ = SessionState::resetting;
    send(xbus::reset());
    ++stats_.resets_sent;
    arm(step_timer_, opt_.reset_timeout + opt_.go_to_config_timeout, &Impl::on_go_to_config_timeout);
    return;
  }
  fail(silent_error(DeviceErrc::go_to_config_refused, ""));
}

void Session::Impl::on_handshake_timeout() {
  const std::string what = fmt::format(" (handshake limit {} ms, stuck while {})", opt_.handshake_timeout.count(),
                                       session_state_name(state_));
  if (state_ == SessionState::identifying || state_ == SessionState::configuring) {
    fail({make_error_code(DeviceErrc::request_timeout),
          fmt::format("the handshake with {} did not complete within {} ms (stuck while {}): the device answers too "
                      "slowly or not at all; check the connection",
                      name_, opt_.handshake_timeout.count(), session_state_name(state_)),
          {},
          {},
          {}});
    return;
  }
  fail(silent_error(DeviceErrc::go_to_config_refused, what));
}

void Session::Impl::on_wake_up(const xbus::MessageView& m) {
  // Answer at once: a WakeUpAck within 500 ms keeps a device that just powered up in
  // Config (otherwise it starts measuring on its own).
  send(xbus::wake_up_ack(m.bid));
  ++stats_.wake_up_acks_sent;
  switch (state_) {
    case SessionState::detecting:
      baud_detected_ = true;
      begin_go_to_config();
      return;
    case SessionState::going_to_config:
    case SessionState::resetting:
    case SessionState::stopping:
      send(xbus::go_to_config());
      ++stats_.go_to_config_sent;
      ++go_to_config_this_round_;
      return;
    case SessionState::identifying:
    case SessionState::configuring:
    case SessionState::measuring: {
      // The device restarted (power glitch, watchdog): it lost its state, so the
      // handshake starts over.
      SessionError w{make_error_code(DeviceErrc::device_error),
                     fmt::format("the device on {} restarted (WakeUp while {}): configuring it again", name_,
                                 session_state_name(state_)),
                     {},
                     {},
                     {}};
      const bool was_measuring = state_ == SessionState::measuring;
      disarm(stall_timer_);
      handshake_started_ns_ = steady_now_ns();
      arm(handshake_timer_, opt_.handshake_timeout, &Impl::on_handshake_timeout);
      frames_this_round_ = packets_this_round_ = go_to_config_this_round_ = 0;
      begin_go_to_config();
      if (was_measuring) emit(SessionEventKind::warning, std::move(w));
      return;
    }
    default: return;
  }
}

// ---- identification and configuration ---------------------------------------------------------

void Session::Impl::on_go_to_config_ack() {
  disarm(retry_timer_);
  disarm(step_timer_);
  info_ = PortInfo{};
  info_.port = name_;
  info_.baud = baud_;
  info_.baud_detected = baud_detected_;
  queue_requests();
  send_request();
}

SessionError Session::Impl::reply_error(const Request& r, const xbus::Error& e, const xbus::MessageView& m) const {
  if (e.code == xbus::Errc::device_error) {
    SessionError err{make_error_code(DeviceErrc::device_error), "", {}, {}, {}};
    auto d = xbus::parse_error(m);
    if (d) err.device = *d;
    err.message = fmt::format("{} to {} failed: the device answered {}", r.what, name_,
                              d ? d->to_string() : std::string("an Error without a code"));
    return err;
  }
  return {make_error_code(DeviceErrc::bad_reply),
          fmt::format("{}: malformed reply from {}: {}; the device may not be an Xsens MTi/MTw, or the line is noisy",
                      r.what, name_, e.to_string()),
          {},
          {},
          {}};
}

void Session::Impl::queue_requests() {
  requests_.clear();
  attempts_ = 0;
  auto add = [this](xbus::Message msg, std::uint8_t reply, std::string what, bool optional, auto handle) {
    Request r;
    r.msg = std::move(msg);
    r.reply_mid = reply;
    r.what = std::move(what);
    r.optional = optional;
    r.on_reply = handle;
    requests_.push_back(std::move(r));
  };
  auto fails = [this](const char* what, const xbus::Error& e, const xbus::MessageView& m) {
    Request r;
    r.what = what;
    return std::optional<SessionError>(reply_error(r, e, m));
  };
  add(xbus::req_did(), mid::device_id, "ReqDID", false, [this, fails](const xbus::MessageView& m) {
    auto id = xbus::parse_device_id(m);
    if (!id) return fails("ReqDID", id.error(), m);
    if (reconnecting_ && measured_id_ && *id != *measured_id_) {
      // Not the device that went away: its data must not continue that device's stream.
      return std::optional<SessionError>(SessionError{
          make_error_code(DeviceErrc::other_device),
          fmt::format("after the disconnect, {} answers as device {}, not {}: another device has the port; waiting "
                      "for {}",
                      name_, id->to_string(), measured_id_->to_string(), measured_id_->to_string()),
          {},
          {},
          {}});
    }
    info_.master.device_id = *id;
    return std::optional<SessionError>();
  });
  add(xbus::req_product_code(), mid::product_code, "ReqProductCode", false, [this, fails](const xbus::MessageView& m) {
    auto pc = xbus::parse_product_code(m);
    if (!pc) return fails("ReqProductCode", pc.error(), m);
    info_.master.product_code = *pc;
    return std::optional<SessionError>();
  });
  add(xbus::req_fw_rev(), mid::firmware_rev, "ReqFWRev", false, [this, fails](const xbus::MessageView& m) {
    auto fw = xbus::parse_firmware_rev(m);
    if (!fw) return fails("ReqFWRev", fw.error(), m);
    info_.master.firmware = *fw;
    return std::optional<SessionError>();
  });
  add(xbus::req_hardware_version(), mid::hardware_version, "ReqHardwareVersion", true,
      [this, fails](const xbus::MessageView& m) {
        auto hw = xbus::parse_hardware_version(m);
        if (!hw) return fails("ReqHardwareVersion", hw.error(), m);
        info_.master.hardware = *hw;
        return std::optional<SessionError>();
      });
  add(xbus::req_configuration(), mid::configuration, "ReqConfiguration", false,
      [this, fails](const xbus::MessageView& m) {
        auto c = xbus::parse_configuration(m);
        if (!c) return fails("ReqConfiguration", c.error(), m);
        info_.configuration = *c;
        info_.devices.clear();
        if (c->devices.size() <= 1) {
          info_.devices.push_back(info_.master);  // a stand-alone device sends with BID 0xFF
        } else {
          queue_bus_requests();
        }
        queue_configuration();
        return std::optional<SessionError>();
      });
}

void Session::Impl::queue_bus_requests() {
  // Behind a bus master the k-th device block of the Configuration answers on BID k+1.
  for (std::size_t k = 0; k < info_.configuration.devices.size(); ++k) {
    const auto bid = static_cast<std::uint8_t>(k + 1);
    DeviceInfo d;
    d.bid = bid;
    d.device_id = xbus::DeviceId{info_.configuration.devices[k].device_id, 4};
    info_.devices.push_back(d);
    auto device = [this, k]() -> DeviceInfo& { return info_.devices[k]; };
    const std::string of = bid_text(bid);
    auto push = [&](xbus::Message msg, std::uint8_t reply, std::string what, bool optional,
                    std::function<std::optional<SessionError>(const xbus::MessageView&, const std::string&)> h) {
      Request r;
      r.msg = std::move(msg);
      r.reply_mid = reply;
      r.what = what;
      r.optional = optional;
      r.on_reply = [h, what](const xbus::MessageView& m) { return h(m, what); };
      requests_.push_back(std::move(r));
    };
    auto fails = [this](const std::string& what, const xbus::Error& e, const xbus::MessageView& m) {
      Request r;
      r.what = what;
      return std::optional<SessionError>(reply_error(r, e, m));
    };
    push(xbus::req_did(bid), mid::device_id, "ReqDID" + of, false,
         [device, fails](const xbus::MessageView& m, const std::string& what) {
           auto id = xbus::parse_device_id(m);
           if (!id) return fails(what, id.error(), m);
           device().device_id = *id;
           return std::optional<SessionError>();
         });
    push(xbus::req_product_code(bid), mid::product_code, "ReqProductCode" + of, false,
         [device, fails](const xbus::MessageView& m, const std::string& what) {
           auto pc = xbus::parse_product_code(m);
           if (!pc) return fails(what, pc.error(), m);
           device().product_code = *pc;
           return std::optional<SessionError>();
         });
    push(xbus::req_fw_rev(bid), mid::firmware_rev, "ReqFWRev" + of, false,
         [device, fails](const xbus::MessageView& m, const std::string& what) {
           auto fw = xbus::parse_firmware_rev(m);
           if (!fw) return fails(what, fw.error(), m);
           device().firmware = *fw;
           return std::optional<SessionError>();
         });
    push(xbus::req_hardware_version(bid), mid::hardware_version, "ReqHardwareVersion" + of, true,
         [device, fails](const xbus::MessageView& m, const std::string& what) {
           auto hw = xbus::parse_hardware_version(m);
           if (!hw) return fails(what, hw.error(), m);
           device().hardware = *hw;
           return std::optional<SessionError>();
         });
  }
}

SessionError Session::Impl::too_large_error(const xbus::DeviceError& e, const std::string& when) const {
  const auto& entries = requested_output_.empty() ? info_.output_configuration : requested_output_;
  const std::size_t n = std::max<std::size_t>(1, info_.devices.size());
  const double load = output_bytes_per_s(entries).value_or(0.0) * static_cast<double>(n);
  const auto fit = lowest_fitting_baud(load);
  std::string fix;
  if (!fit) {
    fix = "no standard baud carries it: lower the rate or the number of items";
  } else if (baud_ != 0 && *fit <= baud_) {
    fix = "raise the device's baud rate (SetBaudrate, then Reset) or lower the rate or the number of items";
  } else {
    fix = fmt::format("switch the device to {} baud or more (SetBaudrate, then Reset), or lower the rate or the number "
                      "of items",
                      *fit);
  }
  SessionError err{make_error_code(DeviceErrc::output_too_large),
                   fmt::format("{}: the device on {} refused the output ({} device{} x {} Hz, {:.0f} B/s) as more than "
                               "the link{} carries ({}): {}",
                               when, name_, n, n == 1 ? "" : "s", packet_rate_hz(entries), load, at_baud(),
                               e.to_string().substr(0, e.to_string().find(':')), fix),
                   e,
                   fit,
                   {}};
  return err;
}

void Session::Impl::queue_configuration() {
  requested_output_.clear();
  if (opt_.configure_output && !opt_.identify_only) {
    requested_output_ = output_configuration_for(opt_);
    auto msg = xbus::set_output_configuration(requested_output_);
    if (!msg) return;  // at most 9 entries: cannot fail
    Request r;
    r.msg = std::move(*msg);
    r.reply_mid = mid::output_configuration_ack;
    r.what = "SetOutputConfiguration";
    r.on_reply = [this](const xbus::MessageView& m) -> std::optional<SessionError> {
      if (m.mid == mid::error) {
        auto e = xbus::parse_error(m);
        if (e && e->code == xbus::device_errc::output_exceeds_link_capacity) {
          return too_large_error(*e, "SetOutputConfiguration");
        }
      }
      auto echo = xbus::parse_output_configuration(m);
      if (!echo) {
        Request q;
        q.what = "SetOutputConfiguration";
        SessionError err = reply_error(q, echo.error(), m);
        if (err.device && err.device->code == xbus::device_errc::invalid_parameter) {
          err.message += fmt::format(" (asked for {} Hz: choose a rate that divides the device's internal rate, e.g. "
                                     "50, 100, 200 or 400 Hz)",
                                     opt_.rate_hz);
        }
        return err;
      }
      if (*echo != requested_output_) {
        return SessionError{make_error_code(DeviceErrc::config_mismatch),
                            fmt::format("the device on {} acknowledged another output configuration than was sent "
                                        "(sent {}; got {}): it does not support an item or the rate; try another rate",
                                        name_, entries_text(requested_output_), entries_text(*echo)),
                            {},
                            {},
                            {}};
      }
      info_.output_configuration = *echo;
      return std::nullopt;
    };
    requests_.push_back(std::move(r));
  } else {
    Request r;
    r.msg = xbus::req_output_configuration();
    r.reply_mid = mid::output_configuration_ack;
    r.what = "ReqOutputConfiguration";
    r.on_reply = [this](const xbus::MessageView& m) -> std::optional<SessionError> {
      auto cfg = xbus::parse_output_configuration(m);
      if (!cfg) {
        Request q;
        q.what = "ReqOutputConfiguration";
        return reply_error(q, cfg.error(), m);
      }
      info_.output_configuration = *cfg;
      return std::nullopt;
    };
    requests_.push_back(std::move(r));
  }
  if (opt_.identify_only) return;
  Request go;
  go.msg = xbus::go_to_measurement();
  go.reply_mid = mid::go_to_measurement_ack;
  go.what = "GoToMeasurement";
  go.on_reply = [this](const xbus::MessageView& m) -> std::optional<SessionError> {
    auto ok = xbus::check_reply(m, mid::go_to_measurement_ack);
    if (ok) return std::nullopt;
    auto e = xbus::parse_error(m);
    if (e && e->code == xbus::device_errc::output_exceeds_link_capacity) return too_large_error(*e, "GoToMeasurement");
    Request q;
    q.what = "GoToMeasurement";
    return reply_error(q, ok.error(), m);
  };
  requests_.push_back(std::move(go));
}

// ---- the request queue --------------------------------------------------------------------

void Session::Impl::send_request() {
  if (requests_.empty()) return;
  const Request& r = requests_.front();
  const bool configuring = r.msg.mid == mid::set_output_configuration || r.msg.mid == mid::go_to_measurement;
  state_ = configuring ? SessionState::configuring : SessionState::identifying;
  send(r.msg);
  arm(step_timer_, opt_.request_timeout, &Impl::on_request_timeout);
}

void Session::Impl::on_request_timeout() {
  if (requests_.empty()) return;
  const Request& r = requests_.front();
  if (++attempts_ < opt_.request_attempts) {
    ++stats_.request_retries;
    send_request();
    return;
  }
  if (r.optional) {
    request_done();
    return;
  }
  fail({make_error_code(DeviceErrc::request_timeout),
        fmt::format("no reply to {} from {}{} within {} ms ({} tries): the device stopped answering; check the "
                    "connection and power",
                    r.what, name_, at_baud(), opt_.request_timeout.count(), attempts_),
        {},
        {},
        {}});
}

void Session::Impl::on_request_reply(const xbus::MessageView& m) {
  if (requests_.empty()) return;
  const Request& r = requests_.front();
  if (m.bid != r.msg.bid) return;
  if (m.mid != r.reply_mid && m.mid != mid::error) return;  // MTData2, late acks, ...
  disarm(step_timer_);
  if (m.mid == mid::error && r.optional) {
    request_done();
    return;
  }
  if (auto err = r.on_reply(m)) {
    fail(std::move(*err));
    return;
  }
  request_done();
}

void Session::Impl::request_done() {
  const bool last = requests_.size() == 1;
  requests_.pop_front();
  attempts_ = 0;
  if (last) {
    if (opt_.identify_only) {
      finish(SessionEventKind::stopped, {});  // a probe: identified, left in Config
      return;
    }
    enter_measuring();
    return;
  }
  send_request();
}

}  // namespace stepcal::device

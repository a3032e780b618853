#include "stepcal/sim/sim_bus.hpp"

#include <algorithm>
#include <utility>

#include "sim_detail.hpp"
#include "sim_request_payloads.hpp"

namespace stepcal::sim {

namespace {
namespace mid = xbus::mid;
namespace errc = xbus::device_errc;
}  // namespace

SimBus::SimBus(SimBusConfig config, std::vector<SimDeviceConfig> devices) : cfg_(std::move(config)) {
  std::uint8_t next_bid = 1;
  for (auto& d : devices) {
    if (d.bid == xbus::kBidMaster || d.bid == xbus::kBidBroadcast) d.bid = next_bid;
    next_bid = static_cast<std::uint8_t>(d.bid + 1);
    d.power_up = PowerUp::config;
    d.power_on_ns = cfg_.power_on_ns;
    devices_.push_back(std::make_unique<SimDevice>(std::move(d)));
  }
  baud_ = cfg_.baud;
  line_baud_ = cfg_.baud;
  baud_code_ = xbus::code_for_baud(cfg_.baud).value_or(0x0A);
  option_flags_ = cfg_.option_flags;
  ignore_gtc_left_ = cfg_.ignore_go_to_config;
  disconnect_at_ = cfg_.disconnect_at_ns;
  state_ = DeviceState::rebooting;
  reboot_until_ = cfg_.power_on_ns;
  update_budgets();
}

SimDevice* SimBus::device_by_bid(std::uint8_t bid) {
  for (auto& d : devices_)
    if (d->config().bid == bid) return d.get();
  return nullptr;
}

double SimBus::total_load() const {
  double sum = 0.0;
  for (const auto& d : devices_) sum += d->output_bytes_per_s();
  return sum;
}

void SimBus::update_budgets() {
  const double total = total_load();
  for (auto& d : devices_) d->set_link_budget(baud_, total - d->output_bytes_per_s());
}

// ---- input ----------------------------------------------------------------------

void SimBus::receive(std::span<const std::uint8_t> host_bytes) {
  receive(host_bytes, now_ == std::numeric_limits<std::int64_t>::min() ? 0 : now_);
}

void SimBus::receive(std::span<const std::uint8_t> host_bytes, std::int64_t now_ns) {
  const std::int64_t at = std::max(now_ns, now_);
  parser_.feed(host_bytes, [&](const xbus::MessageView& m) {
    ++stats_.messages_received;
    if (m.bid == xbus::kBidMaster) {
      ++stats_.master_messages;
      if (state_ != DeviceState::off) inbox_.push_back({at + cfg_.reply_latency_ns, xbus::Message(m)});
    } else if (m.bid == xbus::kBidBroadcast) {
      ++stats_.broadcast_messages;
      for (auto& d : devices_) d->deliver(m, at);
    } else if (SimDevice* d = device_by_bid(m.bid)) {
      d->deliver(m, at);
    } else {
      ++stats_.unrouted_messages;
    }
  });
}

// ---- time -----------------------------------------------------------------------

std::pair<std::int64_t, SimBus::Event> SimBus::next_master_event() const {
  std::pair<std::int64_t, Event> best{kNever, Event::none};
  auto consider = [&](std::int64_t t, Event e) {
    if (t != kNever && (best.second == Event::none || t < best.first)) best = {t, e};
  };
  if (state_ == DeviceState::off) return best;
  consider(disconnect_at_, Event::disconnect);
  if (state_ == DeviceState::rebooting) consider(reboot_until_, Event::reboot_done);
  consider(wake_send_at_, Event::wake_send);
  if (!inbox_.empty()) consider(inbox_.front().due_ns, Event::message);
  if (state_ == DeviceState::waking) consider(wake_deadline_, Event::wake_timeout);
  return best;
}

std::int64_t SimBus::next_event_ns() const {
  std::int64_t t = next_master_event().first;
  for (const auto& d : devices_) t = std::min(t, d->next_event_ns());
  return t;
}

bool SimBus::streaming() const {
  return std::any_of(devices_.begin(), devices_.end(), [](const auto& d) { return d->streaming(); });
}

bool SimBus::finished(std::int64_t now_ns) const {
  if (state_ == DeviceState::off) return true;
  return std::all_of(devices_.begin(), devices_.end(), [&](const auto& d) { return d->finished(now_ns); });
}

void SimBus::advance(std::int64_t now_ns, std::vector<std::uint8_t>& out) {
  if (now_ns < now_) return;
  const std::size_t start = out.size();
  for (;;) {
    const auto [tm, ev] = next_master_event();
    std::int64_t tc = kNever;
    SimDevice* first = nullptr;
    for (auto& d : devices_) {
      const std::int64_t t = d->next_event_ns();
      if (t < tc) {
        tc = t;
        first = d.get();
      }
    }
    const bool master_due = ev != Event::none && tm <= now_ns;
    const bool device_due = first != nullptr && tc <= now_ns;
    if (!master_due && !device_due) break;
    if (device_due && (!master_due || tc <= tm)) {
      update_budgets();
      first->advance(tc, out);  // devices first at equal times
      continue;
    }
    now_ = std::max(now_, tm);
    for (auto& d : devices_) d->advance(now_, out);  // bring every device to the master's time
    handle_master(ev, out);
  }
  for (auto& d : devices_) d->advance(now_ns, out);
  now_ = now_ns;
  stats_.bytes_sent += out.size() - start;
}

void SimBus::handle_master(Event ev, std::vector<std::uint8_t>& out) {
  switch (ev) {
    case Event::none: break;
    case Event::disconnect:
      state_ = DeviceState::off;
      disconnect_at_ = wake_send_at_ = wake_deadline_ = reboot_until_ = kNever;
      inbox_.clear();
      for (auto& d : devices_) d->disconnect(now_);
      for (auto& d : devices_) d->advance(now_, out);  // takes effect now (nothing is sent)
      break;
    case Event::reboot_done:
      reboot_until_ = kNever;
      if (cfg_.power_up == PowerUp::config) {
        state_ = DeviceState::config;
      } else if (cfg_.power_up == PowerUp::measurement && !booted_) {
        start_measurement(out, false);
      } else {
        state_ = DeviceState::waking;
        wake_send_at_ = now_;
        wake_deadline_ = now_ + cfg_.wake_window_ns;
      }
      booted_ = true;
      break;
    case Event::wake_send:
      wake_send_at_ = kNever;
      reply(mid::wake_up, {}, out);
      break;
    case Event::wake_timeout:
      wake_deadline_ = kNever;
      start_measurement(out, true);
      break;
    case Event::message: {
      const xbus::Message m = std::move(inbox_.front().msg);
      inbox_.pop_front();
      process_master(m, out);
      break;
    }
  }
}

// ---- output ---------------------------------------------------------------------

void SimBus::reply(std::uint8_t m, std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& out) {
  if (state_ == DeviceState::off) return;
  if (!xbus::append_frame(out, xbus::kBidMaster, m, payload)) return;
  ++stats_.master_replies;
  if (m == mid::error) ++stats_.master_errors;
}

void SimBus::reply_error(std::uint8_t code, std::vector<std::uint8_t>& out) {
  const std::uint8_t p[1] = {code};
  reply(mid::error, p, out);
}

std::vector<std::uint8_t> SimBus::configuration_payload() const {
  std::vector<xbus::ConfiguredDevice> blocks;
  for (const auto& d : devices_) blocks.push_back(d->configured_device());
  const std::uint32_t rate = devices_.empty() ? 0 : devices_.front()->packet_rate_hz();
  return make_configuration_payload(cfg_.master_id, sample_period_for_rate(rate), 0, blocks, cfg_.config_date,
                                    cfg_.config_time);
}

std::vector<std::uint8_t> SimBus::mtb_header() const {
  std::vector<std::uint8_t> out;
  (void)xbus::append_frame(out, xbus::kBidMaster, mid::configuration, configuration_payload());
  for (const auto& d : devices_) (void)xbus::append_frame(out, d->config().bid, mid::emts_data, d->emts_payload());
  return out;
}

void SimBus::all_devices(DeviceState s, std::vector<std::uint8_t>& out) {
  for (auto& d : devices_) {
    d->advance(now_, out);
    d->enter_state(s);
  }
}

void SimBus::start_measurement(std::vector<std::uint8_t>& out, bool announce) {
  if (announce) {
    reply(mid::configuration, configuration_payload(), out);
    for (auto& d : devices_) {
      const auto emts = d->emts_payload();
      if (state_ != DeviceState::off) xbus::append_frame(out, d->config().bid, mid::emts_data, emts);
    }
  }
  state_ = DeviceState::measurement;
  wake_deadline_ = kNever;
  all_devices(DeviceState::measurement, out);
}

// ---- master requests ------------------------------------------------------------

void SimBus::process_master(const xbus::Message& m, std::vector<std::uint8_t>& out) {
  if (state_ == DeviceState::rebooting || state_ == DeviceState::off) return;
  const auto& pl = m.payload;
  const bool measuring = state_ == DeviceState::measurement;
  if (measuring && !device_detail::accepted_while_measuring(m.mid)) {
    reply_error(errc::invalid_message, out);
    return;
  }

  switch (m.mid) {
    case mid::wake_up_ack:
      if (state_ == DeviceState::waking) {
        state_ = DeviceState::config;
        wake_deadline_ = kNever;
      }
      return;

    case mid::go_to_config:
      if (!pl.empty()) break;
      if (measuring && ignore_gtc_left_ > 0) {
        --ignore_gtc_left_;
        ++stats_.go_to_config_ignored;
        return;
      }
      state_ = DeviceState::config;
      wake_deadline_ = kNever;
      all_devices(DeviceState::config, out);
      reply(mid::go_to_config_ack, {}, out);
      return;

    case mid::go_to_measurement:
      if (!pl.empty()) break;
      if (!measuring && total_load() > static_cast<double>(baud_) / 10.0) {
        reply_error(errc::output_exceeds_link_capacity, out);
        return;
      }
      reply(mid::go_to_measurement_ack, {}, out);
      if (!measuring) start_measurement(out, false);
      return;

    case mid::reset:
      if (!pl.empty()) break;
      reply(mid::reset_ack, {}, out);
      inbox_.clear();
      parser_.reset();
      for (auto& d : devices_) {
        d->advance(now_, out);
        d->silent_reset();
      }
      line_baud_ = baud_;
      state_ = DeviceState::rebooting;
      wake_send_at_ = wake_deadline_ = kNever;
      reboot_until_ = now_ + cfg_.reboot_ns;
      return;

    case mid::req_did: {
      if (!pl.empty()) break;
      std::vector<std::uint8_t> p;
      device_detail::put32(p, cfg_.master_id);
      reply(mid::device_id, p, out);
      return;
    }
    case mid::req_product_code:
      if (!pl.empty()) break;
      reply(mid::product_code, device_detail::product_code_payload(cfg_.product_code, cfg_.product_code_size), out);
      return;
    case mid::req_fw_rev:
      if (!pl.empty()) break;
      reply(mid::firmware_rev, device_detail::firmware_payload(cfg_.firmware), out);
      return;
    case mid::req_hardware_version:
      if (!pl.empty()) break;
      reply(mid::hardware_version, device_detail::hardware_payload(cfg_.hardware), out);
      return;
    case mid::req_configuration:
      if (!pl.empty()) break;
      reply(mid::configuration, configuration_payload(), out);
      return;

    case mid::set_output_configuration: {
      if (pl.empty()) {  // ReqOutputConfiguration: the devices share one, the first's answers
        const std::vector<std::uint8_t> p =
            devices_.empty() ? std::vector<std::uint8_t>{}
                             : device_detail::output_configuration_payload(devices_.front()->output_configuration());
        reply(mid::output_configuration_ack, p, out);
        return;
      }
      if (pl.size() % 4 != 0) break;
      const std::vector<xbus::OutputConfigEntry> entries = device_detail::read_output_configuration(pl);
      double load = 0.0;
      for (const auto& d : devices_) {
        // Validity only here (a load of -inf disables the capacity test); the
        // capacity is checked for the sum below.
        if (auto code = d->check_output_configuration(entries, -std::numeric_limits<double>::infinity())) {
          reply_error(*code, out);
          return;
        }
        load += d->output_bytes_per_s(entries);
      }
      if (load > static_cast<double>(baud_) / 10.0) {
        reply_error(errc::output_exceeds_link_capacity, out);
        return;
      }
      for (auto& d : devices_) d->set_output_configuration(entries);
      update_budgets();
      reply(mid::output_configuration_ack, pl, out);
      return;
    }

    case mid::set_baudrate: {
      if (pl.empty()) {
        const std::uint8_t p[1] = {baud_code_};
        reply(mid::baudrate_ack, p, out);
        return;
      }
      if (pl.size() != 1) break;
      const auto b = xbus::baud_from_code(pl[0]);
      if (!b) {
        reply_error(errc::baudrate_out_of_range, out);
        return;
      }
      baud_ = *b;
      baud_code_ = pl[0];
      update_budgets();
      reply(mid::baudrate_ack, {}, out);
      return;
    }

    case mid::set_no_rotation:
      if (pl.size() != 2) break;
      reply(mid::set_no_rotation_ack, {}, out);
      return;

    case mid::set_option_flags: {
      const auto flags = device_detail::option_flags_after(option_flags_, pl);
      if (!flags) break;
      option_flags_ = *flags;
      std::vector<std::uint8_t> p;
      device_detail::put32(p, option_flags_);
      reply(mid::option_flags_ack, p, out);
      return;
    }

    default: break;
  }
  reply_error(errc::invalid_message, out);
}

}  // namespace stepcal::sim

#pragma once
// Several simulated devices behind one master on one port, told apart by BID (the
// MTw / Xbus Master way): the foot device at BID 1, the pocket device at BID 2.
//
// Routing of host messages:
//   - BID 0xFF: the master. It answers with BID 0xFF: DeviceID / ProductCode /
//     FirmwareRev / HardwareVersion of the master; Configuration with one device
//     block per device (98 + 20·N bytes, masterDID = the master's id); GoToConfig,
//     GoToMeasurement and Reset act on the master and every device (one ack, from the
//     master); SetOutputConfiguration is applied to every device (capacity checked
//     for their sum) and acked with the echo; ReqOutputConfiguration answers with
//     device 1's list; Req/SetBaudrate and Req/SetOptionFlags are the master's
//     (the master's baud is the link's); ReqEmts and unknown MIDs → Error 0x04.
//     The same Config/Measurement rules as a stand-alone device apply.
//   - BID 1..N: that device; it answers with its own BID (every request of
//     SimDevice, including its own GoToConfig/GoToMeasurement). Its output
//     capacity is checked against the master's baud minus the other devices' load.
//   - BID 0x00 (broadcast): every device processes the message and answers with its
//     own BID (e.g. a broadcast ReqDID lists the devices on the bus).
//   - any other BID: nobody answers (counted in unrouted_messages).
// Power-up: the master sends WakeUp (BID 0xFF); a WakeUpAck within 500 ms keeps the
// bus in Config, otherwise the master sends Configuration, every device's eMTS (with
// its BID) and all devices start measuring. Devices never send WakeUp themselves.
// MTData2 from each device carries its BID; frames of all devices come out in time
// order (ties: lower BID first, the master's replies after the devices' packets).
// All devices sample on the same walk-time grid, so packets of one instant carry the
// same SampleTimeFine.

#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "stepcal/sim/sim_device.hpp"

namespace stepcal::sim {

struct SimBusConfig {
  std::uint32_t master_id = 0x0B400001;       // stand-in id
  std::string product_code = "SIM-XBUS-MASTER";
  std::size_t product_code_size = 20;
  xbus::FirmwareRevision firmware{4, 6, 0, std::nullopt, std::nullopt};
  xbus::HardwareVersion hardware{1, 0};
  PowerUp power_up = PowerUp::wake_up;        // config: silent in Config; measurement: found streaming
  std::int64_t power_on_ns = 0;
  std::uint32_t baud = 921600;                // two devices at 100 Hz need more than 115200
  std::uint32_t option_flags = 0;
  std::int64_t reply_latency_ns = 2'000'000;
  std::int64_t wake_window_ns = 500'000'000;
  std::int64_t reboot_ns = 100'000'000;
  std::string config_date = "20240101";
  std::string config_time = "12000000";
  // Master-level faults; per-device faults (drop, corrupt, stall) are in each
  // device's SimDeviceConfig.
  std::uint32_t ignore_go_to_config = 0;      // GoToConfig to the master ignored N times while measuring
  std::int64_t disconnect_at_ns = kNever;     // the whole bus goes silent
};

struct SimBusStats {
  std::uint64_t messages_received = 0;  // frames from the host, all BIDs
  std::uint64_t master_messages = 0;
  std::uint64_t broadcast_messages = 0;
  std::uint64_t unrouted_messages = 0;  // BID of no device
  std::uint64_t master_replies = 0;
  std::uint64_t master_errors = 0;
  std::uint64_t go_to_config_ignored = 0;
  std::uint64_t bytes_sent = 0;         // everything on the port
};

class SimBus : public SimEndpoint {
 public:
  // Devices get BIDs 1..N in the order given (a device whose config has a BID
  // other than 0xFF keeps it); their power_up is forced to PowerUp::config and their
  // power_on_ns to the bus's.
  SimBus(SimBusConfig config, std::vector<SimDeviceConfig> devices);

  void receive(std::span<const std::uint8_t> host_bytes);  // at the last advance() time
  void receive(std::span<const std::uint8_t> host_bytes, std::int64_t now_ns) override;
  void advance(std::int64_t now_ns, std::vector<std::uint8_t>& out) override;
  [[nodiscard]] std::int64_t next_event_ns() const override;
  [[nodiscard]] bool streaming() const override;
  [[nodiscard]] bool finished(std::int64_t now_ns) const override;
  [[nodiscard]] bool disconnected() const override { return state_ == DeviceState::off; }
  [[nodiscard]] std::int64_t disconnect_at_ns() const override { return disconnect_at_; }
  [[nodiscard]] std::uint32_t line_baud() const override { return line_baud_; }

  [[nodiscard]] DeviceState state() const noexcept { return state_; }  // the master's
  [[nodiscard]] std::size_t size() const noexcept { return devices_.size(); }
  [[nodiscard]] SimDevice& device(std::size_t index) { return *devices_.at(index); }  // 0-based
  [[nodiscard]] const SimDevice& device(std::size_t index) const { return *devices_.at(index); }
  [[nodiscard]] SimDevice* device_by_bid(std::uint8_t bid);
  [[nodiscard]] const SimBusStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const xbus::ParserStats& parser_stats() const noexcept { return parser_.stats(); }
  [[nodiscard]] std::uint32_t baud() const noexcept { return baud_; }
  [[nodiscard]] const SimBusConfig& config() const noexcept { return cfg_; }

  // The master's Configuration payload (98 + 20·N bytes).
  [[nodiscard]] std::vector<std::uint8_t> configuration_payload() const;
  // The master's Configuration frame and every device's eMTS frame (with its BID):
  // what the bus sends when it starts measuring on its own, and an .mtb's start.
  [[nodiscard]] std::vector<std::uint8_t> mtb_header() const;
  void disconnect(std::int64_t at_ns) { disconnect_at_ = std::min(disconnect_at_, at_ns); }

 private:
  struct Pending {
    std::int64_t due_ns;
    xbus::Message msg;
  };
  enum class Event : std::uint8_t { none, disconnect, reboot_done, wake_send, message, wake_timeout };

  [[nodiscard]] std::pair<std::int64_t, Event> next_master_event() const;
  void handle_master(Event ev, std::vector<std::uint8_t>& out);
  void process_master(const xbus::Message& m, std::vector<std::uint8_t>& out);
  void reply(std::uint8_t mid, std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& out);
  void reply_error(std::uint8_t code, std::vector<std::uint8_t>& out);
  void update_budgets();
  void all_devices(DeviceState s, std::vector<std::uint8_t>& out);
  void start_measurement(std::vector<std::uint8_t>& out, bool announce);
  [[nodiscard]] double total_load() const;

  SimBusConfig cfg_;
  std::vector<std::unique_ptr<SimDevice>> devices_;
  xbus::Parser parser_;
  std::deque<Pending> inbox_;
  SimBusStats stats_;
  DeviceState state_ = DeviceState::rebooting;
  std::int64_t now_ = std::numeric_limits<std::int64_t>::min();
  std::int64_t wake_send_at_ = kNever;
  std::int64_t wake_deadline_ = kNever;
  std::int64_t reboot_until_ = kNever;
  std::int64_t disconnect_at_ = kNever;
  std::uint32_t baud_ = 921600;
  std::uint8_t baud_code_ = 0x0A;
  std::uint32_t line_baud_ = 921600;
  std::uint32_t option_flags_ = 0;
  std::uint32_t ignore_gtc_left_ = 0;
  bool booted_ = false;
};

}  // namespace stepcal::sim

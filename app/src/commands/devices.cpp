#include "commands/devices.hpp"

#include <algorithm>
#include <cstdio>

#include <fmt/core.h>

#include "commands/device_probe.hpp"
#include "exit_codes.hpp"
#include "stepcal/xbus/messages.hpp"

namespace stepcal::app {

using transport::PortCandidate;

CLI::App* add_devices_command(CLI::App& parent, DevicesOptions& o) {
  auto* cmd = parent.add_subcommand(
      "devices", "List candidate serial ports and Xsens USB devices, and whether you may open them");
  cmd->add_flag("--json", o.json, "One JSON object per line instead of a table");
  cmd->add_option("--root", o.root, "Look for dev/, sys/ and etc/group under this directory (default /)")
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--no-usb", o.no_usb, "Do not enumerate USB devices (libusb)");
  cmd->add_flag("--probe", o.probe,
                "Ask each port who it is (device id, product code, firmware); nothing is written to the device");
  cmd->add_option("--port", o.ports, "Probe this port instead of the discovered ones (repeatable; implies --probe)");
  cmd->add_option("--baud", o.baud, "Probe at this baud only; leave it out to autodetect")
      ->check([](const std::string& v) -> std::string {
        for (const std::uint32_t b : xbus::supported_baud_rates()) {
          if (v == std::to_string(b)) return {};
        }
        return "--baud " + v + ": not an Xsens baud rate; leave it out to autodetect";
      });
  cmd->add_option("--timeout", o.timeout_s, "Seconds each probe may take")->capture_default_str()->check(
      CLI::Range(0.5, 120.0));
  cmd->footer(
      "Examples:\n"
      "  stepcal devices                          # ports and Xsens USB devices, and access rights\n"
      "  stepcal devices --probe                  # ask each one for its id, product code and firmware\n"
      "  stepcal devices --port /dev/ttyUSB0 --json");
  return cmd;
}

namespace {

std::string hex4(std::uint16_t v) { return fmt::format("{:04x}", v); }

using Json = nlohmann::ordered_json;

Json str_or_null(const std::string& s) { return s.empty() ? Json(nullptr) : Json(s); }

std::string id_text(const PortCandidate& c) {
  return c.vid && c.pid ? transport::format_usb_id(*c.vid, *c.pid) : "-";
}

// The Xsens product name when the id is known, else what the device calls itself.
std::string product_text(const PortCandidate& c) {
  if (const auto* id = c.xsens_id(); id != nullptr) return std::string("Xsens ") + id->product;
  return c.product.empty() ? "-" : c.product;
}

std::string access_text(const PortCandidate& c) { return c.access.ok ? "ok" : "denied: " + c.access.reason; }

}  // namespace

nlohmann::ordered_json candidate_json(const PortCandidate& c) {
  Json j;
  j["port"] = c.port;
  j["kind"] = transport::port_kind_name(c.kind);
  j["vid"] = c.vid ? Json(hex4(*c.vid)) : Json(nullptr);
  j["pid"] = c.pid ? Json(hex4(*c.pid)) : Json(nullptr);
  const auto* id = c.xsens_id();
  j["xsens_product"] = id != nullptr ? Json(id->product) : Json(nullptr);
  j["product"] = str_or_null(c.product);
  j["manufacturer"] = str_or_null(c.manufacturer);
  j["serial_number"] = str_or_null(c.serial_number);
  j["driver"] = str_or_null(c.driver);
  j["usb_path"] = str_or_null(c.usb_path);
  j["links"] = c.links;
  j["accessible"] = c.access.ok;
  j["reason"] = str_or_null(c.access.reason);
  j["fix"] = str_or_null(c.access.fix);
  j["note"] = str_or_null(c.note);
  return j;
}

std::string candidates_table(const std::vector<PortCandidate>& cs) {
  struct Row {
    std::string port, kind, id, product, serial, driver, access;
  };
  std::vector<Row> rows{{"PORT", "KIND", "VID:PID", "PRODUCT", "SERIAL", "DRIVER", "ACCESS"}};
  for (const auto& c : cs)
    rows.push_back(Row{c.port, transport::port_kind_name(c.kind), id_text(c), product_text(c),
                       c.serial_number.empty() ? "-" : c.serial_number, c.driver.empty() ? "-" : c.driver,
                       access_text(c)});
  std::size_t w[6] = {};
  for (const auto& r : rows) {
    const std::string* f[6] = {&r.port, &r.kind, &r.id, &r.product, &r.serial, &r.driver};
    for (std::size_t i = 0; i < 6; ++i) w[i] = std::max(w[i], f[i]->size());
  }
  std::string out;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    out += fmt::format("{:<{}}  {:<{}}  {:<{}}  {:<{}}  {:<{}}  {:<{}}  {}\n", r.port, w[0], r.kind, w[1], r.id, w[2],
                       r.product, w[3], r.serial, w[4], r.driver, w[5], r.access);
    if (k == 0) continue;
    const PortCandidate& c = cs[k - 1];
    const std::string indent(w[0] + 2, ' ');
    if (!c.links.empty()) {
      std::string links;
      for (const auto& l : c.links) links += (links.empty() ? "" : ", ") + l;
      out += indent + "links: " + links + "\n";
    }
    if (!c.access.ok && !c.access.fix.empty()) out += indent + "fix: " + c.access.fix + "\n";
    if (!c.note.empty()) out += indent + "note: " + c.note + "\n";
  }
  return out;
}

namespace {

Json device_json(const device::DeviceInfo& d) {
  Json j;
  j["bid"] = d.bid;
  j["device_id"] = d.device_id.to_string();
  j["product_code"] = str_or_null(d.product_code);
  j["firmware"] = d.firmware.to_string();
  j["hardware"] = d.hardware ? Json(d.hardware->to_string()) : Json(nullptr);
  return j;
}

Json probe_json(const ProbeResult& r) {
  Json j;
  j["ok"] = r.ok;
  if (r.ok) {
    j["device_id"] = r.info.master.device_id.to_string();
    j["product_code"] = str_or_null(r.info.master.product_code);
    j["firmware"] = r.info.master.firmware.to_string();
    j["hardware"] = r.info.master.hardware ? Json(r.info.master.hardware->to_string()) : Json(nullptr);
    j["baud"] = r.info.baud != 0 ? Json(r.info.baud) : Json(nullptr);
    j["baud_detected"] = r.info.baud_detected;
    j["bus"] = r.info.is_bus();
    Json devs = Json::array();
    for (const auto& d : r.info.devices) devs.push_back(device_json(d));
    j["devices"] = devs;
  } else {
    j["error"] = r.error_code;
    j["message"] = r.error;
    j["fix"] = str_or_null(r.fix);
  }
  return j;
}

std::string probe_text(const ProbeResult& r, const std::string& indent) {
  if (!r.ok) {
    std::string out = indent + "probe: " + r.error + "\n";
    if (!r.fix.empty()) out += indent + "fix: " + r.fix + "\n";
    return out;
  }
  const auto& m = r.info.master;
  const std::string baud =
      r.info.baud != 0 ? fmt::format(" at {} baud{}", r.info.baud, r.info.baud_detected ? " (detected)" : "") : "";
  std::string out = fmt::format("{}{}: {} {} firmware {}{}{}\n", indent, r.info.is_bus() ? "bus master" : "device",
                                m.device_id.to_string(), m.product_code.empty() ? "-" : m.product_code,
                                m.firmware.to_string(), m.hardware ? " hardware " + m.hardware->to_string() : "", baud);
  if (r.info.is_bus()) {
    for (const auto& d : r.info.devices) {
      out += fmt::format("{}  BID {}: {} {} firmware {}\n", indent, d.bid, d.device_id.to_string(),
                         d.product_code.empty() ? "-" : d.product_code, d.firmware.to_string());
    }
  }
  return out;
}

// A port named with --port: what discovery would say about it, as far as the path
// tells (USB ids only for discovered ports).
PortCandidate explicit_candidate(const std::string& port) {
  PortCandidate c;
  c.port = port;
  if (port.rfind("usb:", 0) == 0) {
    c.kind = transport::PortKind::usb;
    c.access.ok = true;  // libusb says at open
  } else {
    c.kind = transport::PortKind::serial;
    c.access = transport::check_port_access("/", port);
  }
  return c;
}

// explicit_ports: the user named them, so each is opened and the open says what is
// wrong; discovered ports this user may not open are not tried (the access check
// already knows why, and the fix).
int run_probe(const DevicesOptions& o, std::vector<PortCandidate> candidates, bool explicit_ports) {
  std::vector<ProbeTarget> targets;
  std::vector<std::size_t> target_of(candidates.size(), SIZE_MAX);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!candidates[i].access.ok && !explicit_ports) continue;
    target_of[i] = targets.size();
    targets.push_back({candidates[i].port, candidates[i].kind});
  }
  ProbeOptions po;
  po.baud = o.baud;
  po.timeout = std::chrono::milliseconds(static_cast<std::int64_t>(o.timeout_s * 1000.0));
  if (!targets.empty() && !o.json) {
    fmt::print(stderr, "stepcal devices: probing {} port{} (up to {:.0f} s) ...\n", targets.size(),
               targets.size() == 1 ? "" : "s", o.timeout_s);
  }
  const auto probed = probe_ports(targets, po);

  std::vector<ProbeResult> results(candidates.size());
  std::size_t answered = 0;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (target_of[i] != SIZE_MAX) {
      results[i] = probed[target_of[i]];
    } else {
      results[i].port = candidates[i].port;
      results[i].kind = candidates[i].kind;
      results[i].error = "not probed: " + candidates[i].access.reason;
      results[i].error_code = "not_accessible";
      results[i].fix = candidates[i].access.fix;
    }
    if (results[i].ok) ++answered;
  }

  if (o.json) {
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      Json j = candidate_json(candidates[i]);
      j["probe"] = probe_json(results[i]);
      fmt::print("{}\n", j.dump());
    }
  } else {
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      std::string one = candidates_table({candidates[i]});
      if (i > 0) one.erase(0, one.find('\n') + 1);  // the header once
      fmt::print("{}{}", one, probe_text(results[i], "    "));
    }
  }
  std::fflush(stdout);
  if (candidates.empty()) return kExitOk;
  fmt::print(stderr, "stepcal devices: {} of {} port{} answered as an Xsens device\n", answered, candidates.size(),
             candidates.size() == 1 ? "" : "s");
  return answered == candidates.size() ? kExitOk : kExitFailure;
}

}  // namespace

int run_devices(const DevicesOptions& o) {
  transport::DiscoveryOptions d;
  d.root = o.root;
  d.usb = !o.no_usb;
  if (!o.ports.empty()) {
    std::vector<PortCandidate> cs;
    for (const auto& p : o.ports) cs.push_back(explicit_candidate(p));
    return run_probe(o, std::move(cs), true);
  }
  const auto result = transport::discover_ports(d);
  for (const auto& w : result.warnings) fmt::print(stderr, "stepcal devices: {}\n", w);

  if (o.probe && !result.candidates.empty()) return run_probe(o, result.candidates, false);
  if (o.json) {
    for (const auto& c : result.candidates) fmt::print("{}\n", candidate_json(c).dump());
  } else if (!result.candidates.empty()) {
    fmt::print("{}", candidates_table(result.candidates));
  }
  std::fflush(stdout);

  if (result.candidates.empty()) {
    fmt::print(stderr,
               "no Xsens devices found: plug one in and look for 'xsens_mt' or 'ftdi_sio' and a ttyUSB line in "
               "`dmesg`; for a simulated pair run `stepcal sim --pty`\n");
  } else if (std::none_of(result.candidates.begin(), result.candidates.end(),
                          [](const PortCandidate& c) { return c.is_xsens(); })) {
    fmt::print(stderr,
               "no candidate has an Xsens USB id; an Xsens device behind another USB-serial converter may still be "
               "one of them\n");
  }
  return kExitOk;
}

}  // namespace stepcal::app

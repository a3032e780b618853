#pragma once
// What a Session asks of the device and how long it waits for each step. A plain
// struct: every default is documented where it is set.

#include <chrono>
#include <cstdint>
#include <vector>

#include "stepcal/xbus/mtdata2.hpp"

namespace stepcal::device {

using Millis = std::chrono::milliseconds;

struct SessionOptions {
  // ---- output -------------------------------------------------------------------
  // Output rate of the inertial items [Hz]. The device refuses rates it cannot make
  // (Error 0x21); MTw/MTi devices take divisors of their internal rate (e.g. 1000 Hz:
  // 1, 2, 4, 5, ..., 100, 200, 500, 1000). Default 100 Hz.
  std::uint16_t rate_hz = 100;
  // Wire precision of the floating-point items. float32 (default) is exact in a
  // double; fp1632 is finer, float64 the largest.
  xbus::Precision precision = xbus::Precision::float32;
  // Always configured: PacketCounter and SampleTimeFine with every packet, and
  // Acceleration, RateOfTurn and MagneticField at rate_hz. Optional items, also at
  // rate_hz (orientation items in ENU):
  bool quaternion = false;
  bool delta_q = false;
  bool delta_v = false;
  bool status_word = false;
  // false: leave the device's stored output configuration as it is (only read it).
  bool configure_output = true;
  // true: a probe. The handshake stops after identification (step 3 and
  // ReqOutputConfiguration; no SetOutputConfiguration, no GoToMeasurement) and the
  // session ends with `stopped`, the device left in Config; info() holds what was
  // read. Nothing is written to the device. Default off.
  bool identify_only = false;

  // ---- line speed -----------------------------------------------------------------
  // 0 (default): autodetect by trying baud_candidates in order. Otherwise the port is
  // set to this baud (transports without a baud, e.g. pipes, ignore it).
  std::uint32_t baud = 0;
  // The rates tried by autodetection, most likely first: 115200 (factory default),
  // 921600 (MTw / Awinda), 2000000, 460800, 230400, then the slow ones.
  std::vector<std::uint32_t> baud_candidates = {115200, 921600, 2000000, 460800, 230400, 57600, 38400, 19200, 9600};
  // How long one candidate is probed (GoToConfig sent every go_to_config_retry);
  // a valid frame of a known message id accepts the baud. Default 350 ms: three or four
  // GoToConfig per baud, and long enough for a 100 Hz stream to show a frame. A baud is
  // left only after this window and three GoToConfig at it (on a busy host the window
  // can pass before the tries are sent).
  Millis autobaud_probe{350};

  // ---- handshake --------------------------------------------------------------------
  // GoToConfig is sent again this often until it is acknowledged (a device found
  // streaming may ignore the first few). Default 100 ms.
  Millis go_to_config_retry{100};
  // How long GoToConfig is retried before Reset is tried (or, after a Reset, before
  // the session gives up). Default 3 s.
  Millis go_to_config_timeout{3000};
  // Send Reset when GoToConfig was not acknowledged in go_to_config_timeout, then try
  // again (the device reboots, sends WakeUp and is kept in Config). Default on.
  bool reset_as_last_resort = true;
  // How long a Reset may take until the device talks again (its reboot). Default 2 s.
  Millis reset_timeout{2000};
  // Per request (ReqDID, ReqProductCode, ..., SetOutputConfiguration,
  // GoToMeasurement): the reply must come within this time; the request is sent
  // request_attempts times in all before the session gives up. Default 500 ms, 3.
  Millis request_timeout{500};
  int request_attempts = 3;
  // Upper bound for the whole handshake (open → measuring), whatever the steps
  // above add up to. Default 20 s.
  Millis handshake_timeout{20000};

  // ---- measurement -----------------------------------------------------------------
  // No MTData2 for this long → a `stalled` event; the session keeps waiting and sends
  // `resumed` when data comes back. Default 1 s (100 samples at 100 Hz).
  Millis stall_timeout{1000};
  // stop(): GoToConfig is retried every go_to_config_retry until acknowledged or this
  // deadline passed; then `stopped`. Default 1 s.
  Millis stop_timeout{1000};

  // ---- reconnection (only for sessions built with a TransportOpener) -----------------
  // After a disconnect, reopen the port every reconnect_period until it opens and
  // the handshake succeeds, for at most reconnect_timeout. Default off.
  bool reconnect = false;
  Millis reconnect_period{200};
  Millis reconnect_timeout{30000};
};

}  // namespace stepcal::device

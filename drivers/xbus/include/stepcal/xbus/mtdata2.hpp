#pragma once
// MTData2 (MID 0x36): a payload of items `XDI u16 | size u8 | data`.
//
// Every XDI of ../shared/reference/xbus.md (plus GnssSatInfo, seen in real captures)
// is decoded into an optional field of Packet, in SI units where the device sends
// SI. Values stay in the coordinate frame the device reported them in; the frame and
// the wire precision are kept beside each value. Items not in the table are kept as
// raw bytes, never an error; fields that were not in the packet stay empty.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "stepcal/xbus/error.hpp"

namespace stepcal::xbus {

inline constexpr std::uint8_t kMidMTData2 = 0x36;

// XDI = data type (high 12 bits) | format (low nibble). These are the type codes.
namespace xdi {
inline constexpr std::uint16_t temperature = 0x0810;
inline constexpr std::uint16_t utc_time = 0x1010;
inline constexpr std::uint16_t packet_counter = 0x1020;
inline constexpr std::uint16_t sample_time_fine = 0x1060;
inline constexpr std::uint16_t sample_time_coarse = 0x1070;
inline constexpr std::uint16_t quaternion = 0x2010;
inline constexpr std::uint16_t rotation_matrix = 0x2020;
inline constexpr std::uint16_t euler_angles = 0x2030;
inline constexpr std::uint16_t baro_pressure = 0x3010;
inline constexpr std::uint16_t delta_v = 0x4010;
inline constexpr std::uint16_t acceleration = 0x4020;
inline constexpr std::uint16_t free_acceleration = 0x4030;
inline constexpr std::uint16_t altitude_ellipsoid = 0x5020;
inline constexpr std::uint16_t position_ecef = 0x5030;
inline constexpr std::uint16_t lat_lon = 0x5040;
inline constexpr std::uint16_t gnss_pvt_data = 0x7010;
inline constexpr std::uint16_t gnss_sat_info = 0x7020;
inline constexpr std::uint16_t rate_of_turn = 0x8020;
inline constexpr std::uint16_t delta_q = 0x8030;
inline constexpr std::uint16_t magnetic_field = 0xC020;
inline constexpr std::uint16_t velocity_xyz = 0xD010;
inline constexpr std::uint16_t status_byte = 0xE010;
inline constexpr std::uint16_t status_word = 0xE020;

inline constexpr std::uint16_t kTypeMask = 0xFFF0;
inline constexpr std::uint16_t kPrecisionMask = 0x0003;
inline constexpr std::uint16_t kFrameMask = 0x000C;
}  // namespace xdi

// Wire precision of floating-point items (XDI bits 0-1).
enum class Precision : std::uint8_t { float32 = 0, fp1220 = 1, fp1632 = 2, float64 = 3 };
// Coordinate frame of frame-dependent items (XDI bits 2-3: 0x0, 0x4, 0x8; 0xC is reserved).
enum class CoordinateFrame : std::uint8_t { enu = 0, ned = 1, nwu = 2 };

// Bytes per value on the wire: 4, 4, 6, 8.
std::size_t precision_size(Precision p) noexcept;
const char* precision_name(Precision p) noexcept;         // "float32", "fp1220", "fp1632", "float64"
const char* frame_name(CoordinateFrame f) noexcept;       // "ENU", "NED", "NWU"
// Name of the item type of an XDI ("Acceleration", …), or nullptr if not in the table.
const char* xdi_name(std::uint16_t xdi) noexcept;

// N floating-point values as decoded (exactly representable: float32, 2^-20 and 2^-32
// steps all fit a double), with the precision and frame they came in.
template <std::size_t N>
struct Floats {
  std::array<double, N> v{};
  Precision precision = Precision::float32;
  CoordinateFrame frame = CoordinateFrame::enu;
  friend bool operator==(const Floats&, const Floats&) = default;
};

struct UtcTime {
  std::uint32_t ns = 0;
  std::uint16_t year = 0;
  std::uint8_t month = 0, day = 0, hour = 0, minute = 0, second = 0;
  std::uint8_t flags = 0;  // validity bits as sent
  friend bool operator==(const UtcTime&, const UtcTime&) = default;
};

// GnssPvtData (94 bytes), u-blox NAV-PVT layout, fields in the device's integer units.
struct GnssPvt {
  std::uint32_t itow_ms = 0;
  std::uint16_t year = 0;
  std::uint8_t month = 0, day = 0, hour = 0, min = 0, sec = 0;
  std::uint8_t valid = 0;
  std::uint32_t t_acc_ns = 0;
  std::int32_t nano_ns = 0;
  std::uint8_t fix_type = 0, flags = 0, num_sv = 0, reserved1 = 0;
  std::int32_t lon_1e7deg = 0, lat_1e7deg = 0;
  std::int32_t height_mm = 0, hmsl_mm = 0;
  std::uint32_t h_acc_mm = 0, v_acc_mm = 0;
  std::int32_t vel_n_mmps = 0, vel_e_mmps = 0, vel_d_mmps = 0, g_speed_mmps = 0;
  std::int32_t head_mot_1e5deg = 0;
  std::uint32_t s_acc_mmps = 0, head_acc_1e5deg = 0;
  std::int32_t head_veh_1e5deg = 0;
  std::uint16_t gdop = 0, pdop = 0, tdop = 0, vdop = 0, hdop = 0, ndop = 0, edop = 0;  // 0.01 units
  friend bool operator==(const GnssPvt&, const GnssPvt&) = default;
};

struct GnssSatellite {
  std::uint8_t gnss_id = 0, sv_id = 0, cno_dbhz = 0, flags = 0;
  friend bool operator==(const GnssSatellite&, const GnssSatellite&) = default;
};
struct GnssSatInfo {
  std::uint32_t itow_ms = 0;
  std::uint8_t num_svs = 0, res1 = 0, res2 = 0, res3 = 0;
  std::vector<GnssSatellite> satellites;  // 4 bytes each on the wire
  friend bool operator==(const GnssSatInfo&, const GnssSatInfo&) = default;
};

// An item this decoder does not interpret, kept byte for byte.
struct RawItem {
  std::uint16_t xdi = 0;
  std::vector<std::uint8_t> data;
  friend bool operator==(const RawItem&, const RawItem&) = default;
};

// StatusWord flags: an axis of the accelerometer (bits 8-10) or the gyroscope (bits
// 11-13, x, y, z) reached its range during the sample.
inline constexpr std::uint32_t kStatusAccClipped = 0x7U << 8;
inline constexpr std::uint32_t kStatusGyrClipped = 0x7U << 11;

struct Packet {
  std::optional<Floats<1>> temperature_c;
  std::optional<UtcTime> utc_time;
  std::optional<std::uint16_t> packet_counter;       // wraps at 65536
  std::optional<std::uint32_t> sample_time_fine;     // 10 kHz ticks, wraps
  std::optional<std::uint32_t> sample_time_coarse_s;
  std::optional<Floats<4>> quaternion;               // w, x, y, z
  std::optional<Floats<9>> rotation_matrix;          // row-major a..i as sent
  std::optional<Floats<3>> euler_deg;                // roll, pitch, yaw
  std::optional<std::uint32_t> baro_pressure_pa;
  std::optional<Floats<3>> delta_v_mps;
  std::optional<Floats<3>> acc_mps2;                 // specific force incl. gravity
  std::optional<Floats<3>> free_acc_mps2;
  std::optional<Floats<1>> altitude_ellipsoid_m;
  std::optional<Floats<3>> position_ecef_m;
  std::optional<Floats<2>> lat_lon_deg;
  std::optional<GnssPvt> gnss_pvt;
  std::optional<GnssSatInfo> gnss_sat_info;
  std::optional<Floats<3>> gyr_radps;                // RateOfTurn
  std::optional<Floats<4>> delta_q;
  std::optional<Floats<3>> mag;                      // normalised units (1 ≈ local field at calibration)
  std::optional<Floats<3>> vel_mps;                  // VelocityXYZ
  std::optional<std::uint8_t> status_byte;
  std::optional<std::uint32_t> status_word;  // StatusWord bits 8-10 / 11-13: the accelerometer / gyroscope clipped on x, y, z.
  std::vector<RawItem> unknown;  // unknown XDIs and repeats of a known one, in order

  // Full XDIs (format bits included) in the order they appeared, so that encoding a
  // decoded packet reproduces its bytes. Empty for a packet built by hand.
  std::vector<std::uint16_t> item_order;

  void clear();  // empties every field, keeps vector capacity
  friend bool operator==(const Packet&, const Packet&) = default;
};

// Decodes an MTData2 payload into `out` (cleared first; reusing one Packet avoids
// allocation in a stream). Fails on a truncated item or a known item of impossible size.
Result<void> decode_mtdata2(std::span<const std::uint8_t> payload, Packet& out);
Result<Packet> decode_mtdata2(std::span<const std::uint8_t> payload);

// Encodes a packet as an MTData2 payload (appended to `out`). Items follow
// `item_order`; fields not listed there follow in XDI order with their own precision
// and frame. Fails when a value does not fit its fixed-point precision.
Result<void> encode_mtdata2(const Packet& p, std::vector<std::uint8_t>& out);
Result<std::vector<std::uint8_t>> encode_mtdata2(const Packet& p);

}  // namespace stepcal::xbus

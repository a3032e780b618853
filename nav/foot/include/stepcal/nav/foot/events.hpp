#pragma once
// What the foot INS hands out: events in time order (FootIns::take_events) and a
// running summary. Frames: n = ENU with its origin at the foot IMU's position when the
// alignment ended; b = the IMU's sensor frame. Times in ns on the samples' clock.

#include <cstdint>
#include <limits>
#include <string_view>
#include <variant>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stepcal::nav::foot {

// Quality flags of a stride or a sample (bit set).
enum StrideFlag : std::uint32_t {
  kAccClipped = 1U << 0,  // an accelerometer value was clipped
  kGyrClipped = 1U << 1,  // a gyro value was clipped
  kGap = 1U << 2,         // samples were lost (a bridged gap)
  kBreak = 1U << 3,       // a break: the motion across it is unknown; the stride is invalid
};

// The alignment has ended: navigation starts here, at the origin.
struct AlignedEvent {
  std::int64_t t_ns = 0;
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;  // ZYX, ENU
  bool yaw_from_mag = false;
  Eigen::Vector3d gyr_bias_radps = Eigen::Vector3d::Zero();  // mean rate while still
  double specific_force_mps2 = 0.0;  // |mean f| while still (an accelerometer check)
  double gravity_mps2 = 0.0;         // |g| in use
};

// A stance (zero-velocity interval) began. Stances separated by less motion than
// StrideOptions::min_swing_s are one stance.
struct StanceStartEvent {
  int index = 0;  // 0 = the stance the alignment ends in
  std::int64_t t_ns = 0;
};

// A stance ended (reported once the foot has moved for min_swing_s, or at finish()).
struct StanceEndEvent {
  int index = 0;
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();  // the stance's position (see Stride)
};

// One gait cycle of the foot: from one stance to the next (the paper's "step").
struct Stride {
  int index = 0;              // 0, 1, ...
  std::int64_t start_ns = 0;  // start of the stance it leaves from
  std::int64_t end_ns = 0;    // start of the stance it arrives in
  std::int64_t swing_start_ns = 0;  // end of the departure stance (≈ toe off)
  // Stance positions: the filter's position settle_s after the stance began (or at its
  // end, if earlier).
  Eigen::Vector3d start_p_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_p_n = Eigen::Vector3d::Zero();
  double length_m = 0.0;         // s_f: horizontal distance start → end
  double height_change_m = 0.0;  // end − start, vertical (stairs)
  double heading_deg = 0.0;      // ENU direction of the displacement, CCW from east
  std::uint32_t flags = 0;       // StrideFlag bits
  bool valid = true;             // false across a break (the length is not measured)
  // Across a break: the mean length of the last valid strides (up to 3), which the walk's
  // distance counts instead of the unmeasured one (a lost packet burst must not shorten
  // a walk by a whole stride). NaN before any valid stride, and on valid strides.
  double bridged_length_m = std::numeric_limits<double>::quiet_NaN();
};

// The state after one sample (only with OutputOptions::per_sample_state or smoother).
struct FootState {
  std::int64_t t_ns = 0;
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_n = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  Eigen::Vector3d acc_bias_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyr_bias_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_sigma_m = Eigen::Vector3d::Zero();  // 1σ of the position
  bool stance = false;
  bool smoothed = false;
  std::uint32_t flags = 0;  // StrideFlag bits of this sample
};

// Something about the input worth knowing.
struct DataEvent {
  enum class Kind { gap, brk } kind = Kind::gap;
  std::int64_t t_ns = 0;  // the sample after the gap
  double dt_s = 0.0;      // the interval
};

using FootEvent = std::variant<AlignedEvent, StanceStartEvent, StanceEndEvent, Stride, FootState, DataEvent>;

// Counts and totals so far (FootIns::summary).
struct FootInsSummary {
  std::uint64_t samples_in = 0;         // pushed
  std::uint64_t samples_navigated = 0;  // integrated after the alignment
  std::uint64_t samples_before_alignment = 0;
  std::uint64_t stance_samples = 0;     // decided stance (zero-velocity updates)
  std::uint64_t duplicate_times = 0;    // interval 0 (same time as the previous sample)
  std::uint64_t gaps = 0;               // bridged gaps
  std::uint64_t breaks = 0;
  std::uint64_t acc_clipped = 0;
  std::uint64_t gyr_clipped = 0;
  double nominal_rate_hz = 0.0;
  int detector_window = 0;              // W [samples]
  bool aligned = false;
  std::int64_t aligned_ns = 0;
  std::int64_t last_ns = 0;
  int stances = 0;
  int strides = 0;
  int invalid_strides = 0;
  int standing_pivots = 0;  // standing interrupted by the foot turning on the floor (20 ms updates)
  int still_breaks = 0;  // breaks between stance samples, shorter than a swing: bridged as gaps
  int relevels = 0;           // tilts reset from gravity at the first stance after lost samples
  int magnetic_headings = 0;  // yaw updates from the field across lost samples
  double distance_m = 0.0;  // sum of the valid strides' lengths and the bridged estimates
  double bridged_m = 0.0;   // ...of which estimated across breaks (Stride::bridged_length_m)
  Eigen::Vector3d start_p_n = Eigen::Vector3d::Zero();  // origin
  Eigen::Vector3d end_p_n = Eigen::Vector3d::Zero();    // position after the last sample
};

}  // namespace stepcal::nav::foot

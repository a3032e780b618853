#pragma once
// What the pocket INS hands out: events in time order (PocketIns::take_events) and a
// running summary. Frames: n = ENU with its origin where the walk began and its yaw as
// set by HeadingOptions; b = the IMU's sensor frame. Times in ns on the samples' clock.
// Pitch is the thigh's rotation about its medio-lateral axis, flexion (leg forward)
// positive, zero when standing upright (or, before a standing period has been seen, at
// the mean walking posture).

#include <cstdint>
#include <limits>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "stepcal/nav/pocket/step_model.hpp"

namespace stepcal::nav::pocket {

enum class Activity {
  unknown,      // moving, but no gait cycle (or no mounting yet)
  standing,     // still, thigh near vertical
  sitting,      // still, thigh near horizontal
  still_other,  // still in another posture (lying, kneeling, sensor off the body)
  walking,      // level gait cycles
  stairs_up,
  stairs_down,
};
std::string_view activity_name(Activity a) noexcept;  // "walking", "stairs_up", ...

// Quality bits of a gait cycle.
enum CycleFlag : std::uint32_t {
  kReplayed = 1U << 0,          // found in the look-back after the mounting was estimated
  kRelativePitch = 1U << 1,     // no standing reference yet: pitch relative to walking posture
  kAfterShift = 1U << 2,        // first cycles after a sensor shift was detected
  kSensorMoved = 1U << 3,       // the sensor moved in the pocket during this cycle (SensorMoved): its Δθ is suspect
};

// One gait cycle of the instrumented leg (one stride = two steps): the thigh's minimum
// (leg back, push-off) followed by its maximum (leg forward, late swing).
struct GaitCycle {
  int index = 0;                // 0, 1, ... over the walk
  int bout = 0;                 // walking bouts are separated by stops and breaks
  bool first_of_bout = false;
  bool last_of_bout = false;    // a stop, a break or the end of the data followed it (the stride into standing); not a mounting shift
  std::int64_t t_min_ns = 0;    // the minimum (interpolated between samples)
  std::int64_t t_max_ns = 0;    // the maximum
  std::int64_t t_ns = 0;        // when the maximum was confirmed (the event's time)
  double pitch_min_deg = 0.0;
  double pitch_max_deg = 0.0;
  double amplitude_deg = 0.0;   // Δθ = max − min
  double period_s = 0.0;        // from the previous cycle's maximum (0: first of bout)
  Activity activity = Activity::walking;
  double heading_deg = 0.0;     // mean forward direction since the previous cycle, ENU
  double turn_deg = 0.0;        // heading change from the previous cycle (0: first)
  StepModel model;              // the model in force
  double stride_m = 0.0;        // horizontal advance (model on level ground, treads on stairs)
  double height_change_m = 0.0; // ± steps_per_cycle · riser on stairs, else 0
  // What the thigh rose from this cycle's minimum (toe off) to the next cycle's [m], from
  // its accelerometer (VerticalMotion); NaN when not measured (after a break, or the span
  // left the history). It decides the activity at a flight's ends (docs/pocket-ins.md).
  double rise_m = std::numeric_limits<double>::quiet_NaN();
  // The part of rise_m made during this leg's swing (minimum to maximum: toe off to late
  // swing), when the other leg carries the body; NaN like rise_m.
  double swing_rise_m = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();  // position after this cycle
  std::uint32_t flags = 0;      // CycleFlag bits
  // This cycle's own swing axis in b (the principal axis of the rate since the previous
  // cycle, signed like the mounting's): what reveals a sensor that moves in the pocket.
  // Zero when not measured (replayed cycles).
  Eigen::Vector3d swing_axis_b = Eigen::Vector3d::Zero();
};

// A period of stillness, reported when it ends (or at finish()).
struct StillPeriod {
  std::int64_t start_ns = 0;
  std::int64_t end_ns = 0;
  Activity posture = Activity::still_other;  // standing, sitting, still_other (unknown before a mounting)
  double pitch_deg = 0.0;                    // thigh pitch while still (NaN before a mounting)
  Eigen::Vector3d gyr_mean_radps = Eigen::Vector3d::Zero();
  bool bias_updated = false;                 // the gyro bias was re-estimated from it
  Eigen::Vector3d gyr_bias_radps = Eigen::Vector3d::Zero();  // the bias afterwards
};

// The sensor-to-thigh mounting was found (initial) or has changed (shifted).
struct MountingEvent {
  enum class Reason { initial, shifted } reason = Reason::initial;
  std::int64_t t_ns = 0;
  Eigen::Vector3d swing_axis_b = Eigen::Vector3d::Zero();  // unit; + rotation = leg forward
  Eigen::Vector3d thigh_axis_b = Eigen::Vector3d::Zero();  // unit; knee → hip
  double axis_ratio = 0.0;   // λ1/λ2 of the horizontal rate
  double skewness = 0.0;     // of the rate about the swing axis (> 0: forward swing is the fast one)
  bool sign_ambiguous = false;
  double change_deg = 0.0;   // shifted: angle between old and new axes
};

// A gait cycle the sensor moved during, as corrected afterwards (SensorMoved).
struct CycleCorrection {
  int index = 0;                      // GaitCycle::index
  double amplitude_deg = 0.0;         // Δθ to use: its neighbours' mean if the move's pitch was in it, else its own
  double original_amplitude_deg = 0.0;
  double stride_m = 0.0;              // the horizontal advance with that Δθ (the cycle's own model)
  double original_stride_m = 0.0;
};

// The sensor moved in the pocket. kind slip: the swing axis turned by a few degrees
// between gait cycles (slip_detector.hpp), found confirm_cycles steady cycles later; the
// mounting is re-adopted (so the heading follows the thigh again), the cycles it ran
// through are flagged kSensorMoved and corrected, the position with them. kind shift: it
// turned by more than MountingOptions::shift_deg and a new mounting was estimated
// (MountingEvent::shifted). Either way the sensor sits differently on the thigh now: the
// step-length offset b that went with the old placement must be learned again (the
// calibrator does it from the foot INS in offset and hybrid mode).
struct SensorMoved {
  enum class Kind { slip, shift } kind = Kind::slip;
  std::int64_t t_ns = 0;            // when it moved (estimated; within the cycle it ran through)
  std::int64_t detected_ns = 0;     // when it was confirmed (the event's place in time)
  // How far the swing axis turned in b: the part of the move the INS can see (a rotation
  // about the swing axis itself is not), so at least this much.
  double angle_deg = 0.0;
  Eigen::Vector3d swing_axis_before_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d swing_axis_after_b = Eigen::Vector3d::Zero();
  int first_cycle_after = 0;        // the first gait cycle on the new mounting
  std::vector<CycleCorrection> corrected;
};
std::string_view sensor_moved_kind_name(SensorMoved::Kind k) noexcept;  // "slip", "shift"

struct ActivityEvent {
  std::int64_t t_ns = 0;
  Activity from = Activity::unknown;
  Activity to = Activity::unknown;
};

// An interval too long to bridge: the gait cycle in progress was dropped.
struct BreakEvent {
  std::int64_t t_ns = 0;  // the sample after the break
  double dt_s = 0.0;
};

// The state after a sample (PocketInsOptions::state_every).
struct PocketState {
  std::int64_t t_ns = 0;
  Eigen::Quaterniond q_nb = Eigen::Quaterniond::Identity();
  double pitch_deg = 0.0;    // NaN before a mounting
  double heading_deg = 0.0;  // NaN before a mounting
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();
  Activity activity = Activity::unknown;
};

using PocketEvent =
    std::variant<GaitCycle, StillPeriod, MountingEvent, ActivityEvent, BreakEvent, PocketState, SensorMoved>;

struct PocketInsSummary {
  std::uint64_t samples_in = 0;
  std::uint64_t breaks = 0;
  std::uint64_t duplicate_times = 0;
  int still_periods = 0;
  int bias_updates = 0;
  int bias_rejected = 0;        // still periods whose mean rate failed the gate
  int mounting_estimates = 0;   // 1 + shifts
  int shifts = 0;
  int sensor_moves = 0;         // SensorMoved events (slips and shifts)
  int cycles = 0;
  int cycles_rejected = 0;      // swing too short/long, amplitude out of range
  int stair_cycles_up = 0;
  int stair_cycles_down = 0;
  int stairs_by_rise = 0;       // cycles at a flight's ends whose activity the thigh's rise decided
  int stairs_unconfirmed = 0;   // stair look-alikes with no stair cycle beside them: taken as level
  int mag_accepted_s = 0;       // seconds of accepted magnetometer data (mag aid)
  double distance_m = 0.0;      // sum of stride_m
  double height_m = 0.0;        // sum of height changes
  double nominal_rate_hz = 0.0;
  bool mounted = false;
  std::int64_t first_ns = 0;
  std::int64_t last_ns = 0;
  Eigen::Vector3d p_n = Eigen::Vector3d::Zero();
};

}  // namespace stepcal::nav::pocket

#pragma once
// One paired stride as a calibration point (x = Δθ [deg], y = s_f [m]) and the rule that
// keeps strides the model is not meant for out of every fit:
//   - the foot INS could not measure it (a break in its data);
//   - the pocket sensor moved in the pocket during the gait cycle (pocket::kSensorMoved:
//     its Δθ holds some of the move);
//   - not level walking: the pocket INS saw a stair cycle, or the foot rose or fell by
//     more than max_height_change_m (stairs, steep ramps);
//   - the first cycle of a bout (gait initiation from standing: a different swing) and
//     the last (the stride into standing closes the feet: a step, from a smaller swing;
//     its low Δθ gives it the leverage to flatten the line, on the paper seeds' typical
//     user 4 from 0.0358 to 0.0299 m/deg);
//   - a turn of more than max_turn_deg since the previous cycle (inner steps shorten);
//   - Δθ or s_f outside a plausible range (a stumble, a detector error).
// What passes is then subject to the residual outlier rule (outlier_gate.hpp).

#include <cstdint>
#include <string_view>

#include "stepcal/nav/calibration/stride_pairing.hpp"

namespace stepcal::nav::calibration {

enum class Exclusion { none, foot_invalid, sensor_moved, not_level, bout_start, bout_end, turn, implausible, outlier };
std::string_view exclusion_name(Exclusion e) noexcept;  // "none", "not_level", ...

struct ExclusionOptions {
  double max_height_change_m = 0.10;  // default 0.10 m (one riser is 0.15–0.2 m)
  double max_turn_deg = 20.0;         // default 20°
  bool exclude_bout_start = true;     // default true
  bool exclude_bout_end = true;       // default true
  double min_amplitude_deg = 15.0;    // defaults 15°, 90° (walking: 25–60°)
  double max_amplitude_deg = 90.0;
  double min_length_m = 0.3;          // defaults 0.3 m, 3 m (walking strides: 0.8–2 m)
  double max_length_m = 3.0;
};

struct CalibrationSample {
  std::int64_t t_ns = 0;        // when the pair was complete (max of cycle and stride times)
  double amplitude_deg = 0.0;   // Δθ^k
  double length_m = 0.0;        // s_f^k
  int stride_index = 0;
  int cycle_index = 0;
  Exclusion excluded = Exclusion::none;
};

struct ExclusionCounts {
  int foot_invalid = 0, sensor_moved = 0, not_level = 0, bout_start = 0, bout_end = 0, turn = 0, implausible = 0, outlier = 0;
  void count(Exclusion e);
  [[nodiscard]] int total() const {
    return foot_invalid + sensor_moved + not_level + bout_start + bout_end + turn + implausible + outlier;
  }
};

// The sample of a pair with its class exclusion (none, or why not).
[[nodiscard]] CalibrationSample make_sample(const StridePair& pair, const ExclusionOptions& options);

}  // namespace stepcal::nav::calibration

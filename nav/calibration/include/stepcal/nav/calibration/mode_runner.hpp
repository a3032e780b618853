#pragma once
// Runs one calibration mode over a recorded walk (the pocket INS's cycles and the foot
// INS's strides) and re-runs the pocket INS's dead reckoning with the models that mode
// would have used: the model in force when each cycle was confirmed for universal,
// manual, offset and hybrid (a cycle uses what the strides before it taught; the cycles
// before offset's and hybrid's first estimate take that estimate, not the prior);
// for full, the final parameters for the whole walk (a stored calibration, or this
// walk's own fit when it is trustworthy — otherwise the universal model). A bout's
// lead-off stride is a fraction of the next one's (pocket/start_stride.hpp), measured by
// the foot INS where the mode uses it.
// This is how the paper's Table 3 compares the modes on the same data.

#include <optional>
#include <string>
#include <vector>

#include "stepcal/nav/calibration/stair_geometry.hpp"
#include "stepcal/nav/calibration/calibrator.hpp"
#include "stepcal/nav/calibration/foot_stride.hpp"
#include "stepcal/nav/nav_error.hpp"
#include "stepcal/nav/pocket/dead_reckoning.hpp"

namespace stepcal::nav::calibration {

struct RecordedWalk {
  std::vector<pocket::GaitCycle> cycles;  // with the pocket INS's corrections applied (SensorMoved)
  std::vector<FootStride> strides;
  pocket::StairsOptions stairs;
  std::vector<pocket::SensorMoved> moves;  // in time order
  // Modes that use the foot INS climb stairs by the riser and tread its stair strides
  // measured (stair_geometry.hpp); false when `stairs` is the building's, given by the user.
  bool stairs_from_foot = true;
};

struct ModeRun {
  Mode mode = Mode::universal;
  CalibrationResult result;
  // In time order (pocket clock). If the clocks were aligned, from the last
  // ClocksRealigned on: the events it replaced are left out.
  std::vector<CalibrationEvent> events;
  std::optional<ManualCalibration> manual;
  pocket::Track track;
  // Every paired stride (Δθ, foot stride length) with its exclusion, as the calibrator
  // saw it: the points of the paper's Fig. 5/6 scatter.
  std::vector<CalibrationSample> samples;
  // The model in force before the first stride (the start of the offset convergence).
  pocket::StepModel initial_model;
  // The stairs the track climbs when they came from the foot INS (else the walk's).
  std::optional<StairGeometry> stairs_from_foot;
  // How the track sized the bouts' lead-off strides (pocket/start_stride.hpp): the
  // median factor the foot INS measured on this walk's lead-offs when it paired any
  // (lead_offs_measured of them), else the default.
  pocket::StartStrideOptions start;
  int lead_offs_measured = 0;
};

// options.mode selects the mode; for manual, known_distance_m is needed (the walk's
// horizontal length) unless options.stored_offset_m already holds the manual offset.
[[nodiscard]] NavResult<ModeRun> run_mode(const RecordedWalk& walk, CalibratorOptions options,
                                          std::optional<double> known_distance_m = std::nullopt);

}  // namespace stepcal::nav::calibration

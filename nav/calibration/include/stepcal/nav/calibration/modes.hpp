#pragma once
// The calibration modes of ../shared/design.md (the paper's Table 3), and the manual
// calibration.
//   universal  a = 0.05 m/deg, b = the universal offset (default −0.6 m)
//   manual     a = universal (or the stored slope); b = (D − a·ΣΔθ)/N over a walk of
//              known distance D in N strides
//   offset     a = 0.05; b recursive from the foot INS (Eq. 2), all walk long
//   full       least squares over the strides of a walk with speed changes (Eq. 4–5):
//              the user's a_o, b_o (or a stored a_o, b_o from such a walk)
//   hybrid     a = the stored a_o; b by Eq. 2 from the start of the walk until it has
//              converged, then frozen (or kept running); re-calibrated on drift

#include <optional>
#include <string_view>
#include <vector>

#include "stepcal/nav/pocket/events.hpp"
#include "stepcal/nav/pocket/options.hpp"
#include "stepcal/nav/pocket/start_stride.hpp"

namespace stepcal::nav::calibration {

enum class Mode { universal, manual, offset, full, hybrid };
std::string_view mode_name(Mode m) noexcept;
std::optional<Mode> mode_from_name(std::string_view name) noexcept;
inline constexpr Mode kAllModes[] = {Mode::universal, Mode::manual, Mode::offset, Mode::full, Mode::hybrid};

struct ManualCalibration {
  double offset_m = 0.0;
  int strides = 0;               // N: level cycles used
  double stride_weight = 0.0;    // N with each lead-off counted as start.steps of a stride
  double amplitude_sum_deg = 0.0;  // ΣΔθ over them (a lead-off: its share of the next cycle's)
  double level_distance_m = 0.0;   // D minus the treads walked on stairs
};

// b = (D − a·ΣΔθ)/N over the level cycles of a walk of known horizontal distance D
// (stair cycles advance by their treads, which are taken off D first). A bout's lead-off
// stride is start.steps of the next one's (pocket/start_stride.hpp), so it counts as that
// share of the next cycle: the track then walks D exactly. nullopt if the walk has no
// level cycle.
[[nodiscard]] std::optional<ManualCalibration> manual_offset(double known_distance_m, double slope_m_per_deg,
                                                             const std::vector<pocket::GaitCycle>& cycles,
                                                             const pocket::StairsOptions& stairs,
                                                             const pocket::StartStrideOptions& start = {});

}  // namespace stepcal::nav::calibration

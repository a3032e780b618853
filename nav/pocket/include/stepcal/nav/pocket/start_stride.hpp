#pragma once
// The first stride of a bout when this leg leads off from standing. The feet start side
// by side, so the leading foot covers one step, not a stride (a stride is two steps),
// while its thigh swings from the upright posture nearly as far forward as in steady
// walking: s = a·Δθ + b, made for strides whose foot comes from behind the body, gives
// it about twice its length. Such a cycle is recognised by its minimum: a leg that
// leads off has no push-off behind it, so the thigh never extended past upright. A leg
// that trails (the other one leads) extends first and swings a whole stride; it is left
// to the model.
//
// Its length is `steps` of the next cycle's stride (the steady stride that follows it):
// by default one step of two (0.5); with the foot sensor worn, the factor the foot INS
// measured on this walk's own lead-off strides (calibration/mode_runner). People differ
// here: the real NeuRA S02 walk's lead-off stride is 0.51 of the next (a full step),
// gait initiation studies report first steps shorter than steady ones.

#include <cstddef>
#include <vector>

#include "stepcal/nav/pocket/events.hpp"

namespace stepcal::nav::pocket {

struct StartStrideOptions {
  bool enabled = true;              // default true
  double max_extension_deg = 5.0;   // the minimum may lie this far behind upright, default 5°
  double steps = 0.5;               // of the next cycle's stride, default 0.5 (one step of two)
};

// The cycle is a bout's first, this leg led off from standing (its minimum within
// max_extension_deg of upright, on a standing reference) and it is level walking.
[[nodiscard]] bool is_lead_off(const GaitCycle& c, const StartStrideOptions& o);

// The cycle whose stride a lead-off cycle at `i` is measured against: the next one, when
// it is in the same bout, level and not itself a lead-off. `cycles.size()` when none.
[[nodiscard]] std::size_t lead_off_reference(const std::vector<GaitCycle>& cycles, std::size_t i,
                                             const StartStrideOptions& o);

}  // namespace stepcal::nav::pocket

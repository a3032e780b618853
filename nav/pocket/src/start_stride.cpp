#include "stepcal/nav/pocket/start_stride.hpp"

namespace stepcal::nav::pocket {

bool is_lead_off(const GaitCycle& c, const StartStrideOptions& o) {
  return o.enabled && c.first_of_bout && c.activity == Activity::walking && (c.flags & kRelativePitch) == 0 &&
         c.pitch_min_deg >= -o.max_extension_deg;
}

std::size_t lead_off_reference(const std::vector<GaitCycle>& cycles, std::size_t i, const StartStrideOptions& o) {
  const std::size_t j = i + 1;
  if (j >= cycles.size()) return cycles.size();
  const GaitCycle& next = cycles[j];
  if (next.bout != cycles[i].bout || next.activity != Activity::walking || is_lead_off(next, o)) return cycles.size();
  return j;
}

}  // namespace stepcal::nav::pocket

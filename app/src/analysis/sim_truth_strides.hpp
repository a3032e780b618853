#pragma once
// A simulated walk's true strides against what the two INS detected, both on walk time
// (sim_walk_time.hpp): the pocket INS's gait cycles paired with the true strides at the
// thigh's flexion peak, the foot INS's strides at the stance they arrive in
// (nav/eval/stride_match.hpp). One rule for the realistic tests and the paper's bench, so
// the figures they report mean the same thing.
#include "analysis/pocket_run.hpp"
#include "analysis/sim_recording.hpp"
#include "stepcal/nav/eval/stride_match.hpp"

namespace stepcal::app {

struct SimStrideMatches {
  nav::eval::StrideMatch pocket;  // gait cycles against the true strides (thigh peaks)
  nav::eval::StrideMatch foot;    // foot INS strides against the true strides (arriving stances)
};

[[nodiscard]] SimStrideMatches match_true_strides(const SimRecording& rec, const PocketRun& run);

}  // namespace stepcal::app

#pragma once
// The prose sections of docs/results.md: why our table differs from the paper's, the
// foot INS on the real recordings, and the regression guard.
#include <string>
#include <vector>

#include "paper_experiment.hpp"
#include "real_foot_data.hpp"

namespace stepcal::bench {

void append_differences(std::string& md, const PaperRun& run);
void append_real_data(std::string& md, const std::vector<FootDatasetResult>& foot);
void append_regression_guard(std::string& md);

}  // namespace stepcal::bench

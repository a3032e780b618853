#pragma once
// `stepcal process --all`: every stored walk (of one user, with --user) processed by a
// pool of worker threads, each with its own database connection (a connection is for
// one thread at a time). Each walk's analysis depends only on its own data and its
// user's profile, so the results do not depend on --jobs; lines are printed in walk-id
// order whatever finishes first.
#include <cstddef>
#include <functional>
#include <vector>

#include "commands/process.hpp"
#include "stepcal/nav/calibration/modes.hpp"
#include "stepcal/storage/database.hpp"

namespace stepcal::app {

// Progress for a progress bar: walks done of all, and a call before each line printed to
// stdout (so a bar on the same terminal can step aside). Either may be empty.
struct BatchProgress {
  std::function<void(std::size_t done, std::size_t total)> walks;
  std::function<void()> before_output;
};

int run_process_all(storage::Database& db, const ProcessOptions& options, const std::vector<nav::calibration::Mode>& modes,
                    const BatchProgress& progress);

}  // namespace stepcal::app

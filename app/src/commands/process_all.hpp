#pragma once
// `stepcal process --all`: every stored walk (of one user, with --user) processed by a
// pool of worker threads, each with its own database connection (a connection is for
// one thread at a time). Each walk's analysis depends only on its own data and its
// user's profile, so the results do not depend on --jobs; lines are printed in walk-id
// order whatever finishes first.
#include <vector>

#include "commands/process.hpp"
#include "stepcal/nav/calibration/modes.hpp"
#include "stepcal/storage/database.hpp"

namespace stepcal::app {

int run_process_all(storage::Database& db, const ProcessOptions& options, const std::vector<nav::calibration::Mode>& modes,
                    const ProcessProgress& progress);

}  // namespace stepcal::app

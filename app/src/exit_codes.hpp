#pragma once
// Documented exit codes of the stepcal program (also listed in README.md).
namespace stepcal::app {
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // the command ran but could not do its job
inline constexpr int kExitUsage = 2;       // bad command line
inline constexpr int kExitBadInput = 3;    // an input file or the database is missing, unreadable or damaged
inline constexpr int kExitInterrupted = 130;  // stopped by Ctrl-C (SIGINT) after a clean stop (128 + 2)
inline constexpr int kExitTerminated = 143;   // stopped by SIGTERM after a clean stop (128 + 15)
}  // namespace stepcal::app

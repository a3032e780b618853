#pragma once
// The analysis's progress callback (samples read of how many) drawn as a ProgressBar, for
// the commands that read stored walks; nothing when the bar is off (stderr no terminal).
#include <cstdint>
#include <functional>

#include "ui/terminal.hpp"

namespace stepcal::app {

inline std::function<void(std::uint64_t done, std::uint64_t total)> samples_progress(ui::ProgressBar& bar) {
  if (!bar.enabled()) return {};
  return [&bar](std::uint64_t done, std::uint64_t total) {
    bar.set_total(total);
    bar.set(done);
  };
}

}  // namespace stepcal::app

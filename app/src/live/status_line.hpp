#pragma once
// One line of live status on stderr, redrawn in place — only when stderr is a terminal
// (a log file or a pipe gets no control characters), at most every `min_interval`.
// No colour is used, so NO_COLOR needs nothing; the line is cleared before any other
// message so that messages and the status never mix on one line.
#include <chrono>
#include <string>

namespace stepcal::app {

class LiveStatusLine {
 public:
  explicit LiveStatusLine(std::chrono::milliseconds min_interval = std::chrono::milliseconds(250));
  [[nodiscard]] bool enabled() const noexcept { return enabled_; }
  // Redraws the line (if enabled and the interval has passed, or `force`).
  void show(const std::string& text, bool force = false);
  // Removes the line (before printing a message, and at the end).
  void clear();
  // Prints a message line on stderr without breaking the status line.
  void message(const std::string& line);

 private:
  bool enabled_ = false;
  bool shown_ = false;
  std::chrono::milliseconds min_interval_;
  std::chrono::steady_clock::time_point last_{};
  std::string text_;
};

}  // namespace stepcal::app

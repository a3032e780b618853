#include "live/status_line.hpp"

#include <unistd.h>

#include <cstdio>

namespace stepcal::app {

LiveStatusLine::LiveStatusLine(std::chrono::milliseconds min_interval)
    : enabled_(::isatty(STDERR_FILENO) == 1), min_interval_(min_interval) {}

void LiveStatusLine::show(const std::string& text, bool force) {
  text_ = text;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && shown_ && now - last_ < min_interval_) return;
  last_ = now;
  // \r + erase line: the new text replaces the old one whatever their lengths.
  std::fprintf(stderr, "\r\x1b[2K%s", text.c_str());
  std::fflush(stderr);
  shown_ = true;
}

void LiveStatusLine::clear() {
  if (!enabled_ || !shown_) return;
  std::fputs("\r\x1b[2K", stderr);
  std::fflush(stderr);
  shown_ = false;
}

void LiveStatusLine::message(const std::string& line) {
  const bool was_shown = shown_;
  clear();
  std::fprintf(stderr, "%s\n", line.c_str());
  if (was_shown) show(text_, true);
}

}  // namespace stepcal::app

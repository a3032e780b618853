#include "ui/terminal.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include <fmt/core.h>

namespace stepcal::app::ui {

bool is_terminal(std::FILE* stream) noexcept {
  return stream != nullptr && ::isatty(::fileno(stream)) == 1;
}

bool color_allowed(std::FILE* stream) noexcept {
  if (!is_terminal(stream)) return false;
  const char* no_color = std::getenv("NO_COLOR");
  if (no_color != nullptr && no_color[0] != '\0') return false;
  const char* term = std::getenv("TERM");
  return term == nullptr || std::strcmp(term, "dumb") != 0;
}

std::string styled(std::string_view text, Style style, bool color) {
  if (!color) return std::string(text);
  const char* code = "";
  switch (style) {
    case Style::bold: code = "1"; break;
    case Style::dim: code = "2"; break;
    case Style::red: code = "31"; break;
    case Style::green: code = "32"; break;
    case Style::yellow: code = "33"; break;
  }
  return fmt::format("\033[{}m{}\033[0m", code, text);
}

TerminalOptions TerminalOptions::for_stderr() {
  TerminalOptions o;
  o.stream = stderr;
  o.enabled = is_terminal(stderr);
  // Cut at the terminal's width (one column spare: writing the last column wraps on some terminals).
  winsize ws{};
  if (o.enabled && ::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) o.width = ws.ws_col - 1U;
  return o;
}

StatusLine::StatusLine(TerminalOptions options) : o_(options) {}

StatusLine::~StatusLine() { clear(); }

void StatusLine::draw(std::string_view text) {
  // Cut to the width so that the line never wraps (a wrapped line cannot be erased by "\r").
  const std::string_view shown = text.substr(0, std::min(text.size(), o_.width));
  std::fputs("\r\033[K", o_.stream);
  std::fwrite(shown.data(), 1, shown.size(), o_.stream);
  std::fflush(o_.stream);
  shown_ = true;
  last_draw_ = std::chrono::steady_clock::now();
}

void StatusLine::update(std::string_view text, bool force) {
  if (!o_.enabled) return;
  last_.assign(text);
  const auto now = std::chrono::steady_clock::now();
  if (!force && shown_ && now - last_draw_ < o_.min_interval) return;
  draw(last_);
}

void StatusLine::message(std::string_view line) {
  if (!o_.enabled) {
    fmt::print(o_.stream, "{}\n", line);
    return;
  }
  std::fputs("\r\033[K", o_.stream);
  fmt::print(o_.stream, "{}\n", line);
  if (shown_) {
    draw(last_);
  } else {
    std::fflush(o_.stream);
  }
}

void StatusLine::clear() {
  if (!o_.enabled || !shown_) return;
  std::fputs("\r\033[K", o_.stream);
  std::fflush(o_.stream);
  shown_ = false;
}

ProgressBar::ProgressBar(std::string label, std::uint64_t total, TerminalOptions options)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()), line_(options) {}

void ProgressBar::set(std::uint64_t done) {
  done_ = done;
  if (!line_.enabled()) return;
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  line_.update(render(label_, done_, total_, elapsed_s), total_ != 0 && done_ >= total_);
}

std::string ProgressBar::render(std::string_view label, std::uint64_t done, std::uint64_t total, double elapsed_s,
                                std::size_t bar_width) {
  if (total == 0) return fmt::format("{} {}  {:.1f} s", label, done, elapsed_s);
  const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total));
  const auto filled = static_cast<std::size_t>(fraction * static_cast<double>(bar_width) + 1e-9);
  std::string bar(filled, '#');
  bar.append(bar_width - filled, '.');
  return fmt::format("{} [{}] {:3.0f} %  {}/{}  {:.1f} s", label, bar, 100.0 * fraction, done, total, elapsed_s);
}

}  // namespace stepcal::app::ui

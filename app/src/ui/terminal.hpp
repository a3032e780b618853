#pragma once
// What the commands show on a terminal and nowhere else: a status line rewritten in
// place (live recording), a progress bar (import, processing), and colour. All of it
// goes to stderr (stdout stays data) and only when that stream is a terminal; colour
// also needs NO_COLOR unset (https://no-color.org) and TERM other than "dumb".
// Redraws are rate-limited, so callers may update on every sample.

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace stepcal::app::ui {

// Whether `stream` is a terminal.
[[nodiscard]] bool is_terminal(std::FILE* stream) noexcept;
// Whether colour may be used on `stream`: a terminal, NO_COLOR unset or empty, TERM not "dumb".
[[nodiscard]] bool color_allowed(std::FILE* stream) noexcept;

// ANSI styles; each returns `text` unchanged when colour is off.
enum class Style { bold, dim, red, green, yellow };
[[nodiscard]] std::string styled(std::string_view text, Style style, bool color);

// Where a status line or a bar is drawn, and whether it is drawn at all.
struct TerminalOptions {
  std::FILE* stream = stderr;
  // Draw at all: default is_terminal(stream). Tests force it on with a file.
  bool enabled = false;
  // Shortest time between two redraws. Default 250 ms (4 per second).
  std::chrono::milliseconds min_interval{250};
  // Line width the text is cut to (a line that wraps cannot be rewritten). Default 100;
  // for_stderr() takes the terminal's width.
  std::size_t width = 100;
  static TerminalOptions for_stderr();
};

// One line at the bottom of the terminal, rewritten in place ("\r" + erase to end of line).
class StatusLine {
 public:
  explicit StatusLine(TerminalOptions options = TerminalOptions::for_stderr());
  ~StatusLine();  // clears the line
  StatusLine(const StatusLine&) = delete;
  StatusLine& operator=(const StatusLine&) = delete;

  [[nodiscard]] bool enabled() const noexcept { return o_.enabled; }
  // Shows `text` if the last redraw is at least min_interval old (or force).
  void update(std::string_view text, bool force = false);
  // Prints a whole line above the status line (which is redrawn after it).
  void message(std::string_view line);
  // Removes the status line.
  void clear();

 private:
  void draw(std::string_view text);
  TerminalOptions o_;
  std::string last_;
  bool shown_ = false;
  std::chrono::steady_clock::time_point last_draw_{};
};

// "label [#########.........]  45 %  12.3 s" on a StatusLine. Total 0 = unknown (shows the count).
class ProgressBar {
 public:
  ProgressBar(std::string label, std::uint64_t total, TerminalOptions options = TerminalOptions::for_stderr());
  [[nodiscard]] bool enabled() const noexcept { return line_.enabled(); }
  void set(std::uint64_t done);
  void advance(std::uint64_t n = 1) { set(done_ + n); }
  void set_total(std::uint64_t total) { total_ = total; }
  // Lines printed while the bar is shown go above it.
  void message(std::string_view line) { line_.message(line); }
  // Removes the bar (the command prints its own summary).
  void finish() { line_.clear(); }
  [[nodiscard]] std::uint64_t done() const noexcept { return done_; }

  // The text drawn for `done` of `total` after `elapsed_s` (a pure function, for tests).
  [[nodiscard]] static std::string render(std::string_view label, std::uint64_t done, std::uint64_t total,
                                          double elapsed_s, std::size_t bar_width = 24);

 private:
  std::string label_;
  std::uint64_t total_ = 0;
  std::uint64_t done_ = 0;
  std::chrono::steady_clock::time_point start_;
  StatusLine line_;
};

}  // namespace stepcal::app::ui

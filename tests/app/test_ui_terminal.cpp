// The terminal helpers: what a progress bar draws, that a status line rewrites one line
// and is rate-limited, that nothing is drawn when disabled, and the NO_COLOR rule.
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "ui/terminal.hpp"

using namespace stepcal::app::ui;

namespace {

std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string s;
  char buf[512];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) s.append(buf, n);
  return s;
}

}  // namespace

TEST_CASE("progress bar text: fraction, count and elapsed time") {
  CHECK(ProgressBar::render("import", 0, 10, 0.0, 10) == "import [..........]   0 %  0/10  0.0 s");
  CHECK(ProgressBar::render("import", 5, 10, 1.31, 10) == "import [#####.....]  50 %  5/10  1.3 s");
  CHECK(ProgressBar::render("import", 10, 10, 2.0, 10) == "import [##########] 100 %  10/10  2.0 s");
  // More than the total never overflows the bar.
  CHECK(ProgressBar::render("x", 12, 10, 0.0, 4) == "x [####] 100 %  12/10  0.0 s");
  // Unknown total: the count only.
  CHECK(ProgressBar::render("walks", 3, 0, 0.5, 10) == "walks 3  0.5 s");
}

TEST_CASE("status line: rewritten in place, cut to the width, rate-limited, cleared at the end") {
  std::FILE* f = std::tmpfile();
  REQUIRE(f != nullptr);
  {
    TerminalOptions o;
    o.stream = f;
    o.enabled = true;
    o.min_interval = std::chrono::hours(1);
    o.width = 8;
    StatusLine line(o);
    line.update("first status");
    line.update("second");  // within min_interval: not drawn
    line.message("a message");  // printed above, then the latest status redrawn
    line.update("third", true);
  }
  const std::string s = contents(f);
  std::fclose(f);
  CHECK(s == "\r\033[Kfirst st\r\033[Ka message\n\r\033[Ksecond\r\033[Kthird\r\033[K");
}

TEST_CASE("disabled: nothing drawn, messages still printed") {
  std::FILE* f = std::tmpfile();
  REQUIRE(f != nullptr);
  {
    TerminalOptions o;
    o.stream = f;
    o.enabled = false;
    ProgressBar bar("work", 100, o);
    bar.set(50);
    bar.message("note");
    bar.finish();
    CHECK(bar.done() == 50);
  }
  CHECK(contents(f) == "note\n");
  std::fclose(f);
}

TEST_CASE("colour: never on a file, whatever NO_COLOR says; styles only with colour") {
  std::FILE* f = std::tmpfile();
  REQUIRE(f != nullptr);
  ::unsetenv("NO_COLOR");
  CHECK_FALSE(color_allowed(f));
  CHECK_FALSE(is_terminal(f));
  std::fclose(f);
  CHECK(styled("ok", Style::green, false) == "ok");
  CHECK(styled("ok", Style::green, true) == "\033[32mok\033[0m");
}

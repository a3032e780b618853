#pragma once
// Runs this program (or another) as a child process, the way a user would run it from a
// shell: for `stepcal demo`, whose steps are ordinary stepcal commands. The child's
// stderr is the terminal's (status lines and messages show as they would); stdout is
// either the terminal's too or captured through a pipe.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <tl/expected.hpp>

namespace stepcal::app {

// The path of the running executable (/proc/self/exe), for running its own commands.
[[nodiscard]] tl::expected<std::string, std::string> self_executable();

struct ChildOptions {
  std::vector<std::pair<std::string, std::string>> env;  // set in the child, on top of ours
  bool capture_stdout = false;
};

class ChildProcess {
 public:
  static tl::expected<ChildProcess, std::string> spawn(const std::string& exe, const std::vector<std::string>& args,
                                                       const ChildOptions& options = {});
  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&&) = delete;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // A child still running is interrupted (SIGINT) and reaped.
  ~ChildProcess();

  // The next line of the captured stdout (without '\n'); empty optional on EOF or when
  // `timeout` passed.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout);
  // All remaining captured stdout (until the child closes it).
  std::string read_all();
  // Waits for the child; its exit code, or 128 + signal when a signal ended it.
  int wait();
  void interrupt() noexcept;  // SIGINT
  [[nodiscard]] pid_t pid() const noexcept { return pid_; }

 private:
  ChildProcess(pid_t pid, int out_fd) : pid_(pid), out_fd_(out_fd) {}
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string buffered_;
  std::optional<int> status_;
};

}  // namespace stepcal::app

#pragma once
// A stepcal command as a child process whose stdout and stderr go to files, for tests
// that signal it (SIGINT, SIGTERM, SIGKILL) while it runs. Only async-signal-safe calls
// between fork and exec: everything the child needs is prepared before the fork.
#include <doctest/doctest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "run_command.hpp"
#include "test_paths.hpp"

namespace stepcal::test {

class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> args)
      : out_path(make_temp_file(".stdout")), err_path(make_temp_file(".stderr")) {
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>("stepcal"));
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const char* out = out_path.c_str();
    const char* err = err_path.c_str();
    pid_ = ::fork();
    REQUIRE(pid_ >= 0);
    if (pid_ == 0) {
      const int o = ::open(out, O_WRONLY | O_TRUNC);
      const int e = ::open(err, O_WRONLY | O_TRUNC);
      if (o < 0 || e < 0) ::_exit(126);
      ::dup2(o, STDOUT_FILENO);
      ::dup2(e, STDERR_FILENO);
      ::execv(STEPCAL_EXE, argv.data());
      ::_exit(127);
    }
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  void signal(int signo) const { ::kill(pid_, signo); }
  // The exit code, or 128 + the signal that ended it; -1 if it is still running after `timeout`.
  int wait(std::chrono::milliseconds timeout = std::chrono::seconds(60)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        if (WIFEXITED(status)) return WEXITSTATUS(status);
        if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
        return -1;
      }
      if (std::chrono::steady_clock::now() >= deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  [[nodiscard]] std::string out() const { return read_text(out_path); }
  [[nodiscard]] std::string err() const { return read_text(err_path); }

  std::string out_path, err_path;

 private:
  pid_t pid_ = -1;
};

}  // namespace stepcal::test

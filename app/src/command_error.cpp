#include "command_error.hpp"

#include <cstdio>

#include <fmt/core.h>

namespace stepcal::app {

int fail(std::string_view command, int exit_code, const std::string& message) {
  fmt::print(stderr, "stepcal {}: {}\n", command, message);
  return exit_code;
}

}  // namespace stepcal::app

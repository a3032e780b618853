#pragma once
// The one-line error of every command: "stepcal <command>: <message>" on stderr.
#include <string>
#include <string_view>

namespace stepcal::app {

// Prints "stepcal <command>: <message>" and returns `exit_code` (for `return fail(...)`).
int fail(std::string_view command, int exit_code, const std::string& message);

}  // namespace stepcal::app

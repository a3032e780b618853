// Every command explains itself: `stepcal --help` lists the commands, and each one's
// --help exits 0 and ends with worked examples.
#include <doctest/doctest.h>

#include <algorithm>
#include <cctype>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"

using stepcal::test::run_command;

namespace {

// The command names under the "Subcommands:" heading of CLI11's help.
std::vector<std::string> commands_in_help(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  bool in_list = false;
  for (std::string line; std::getline(in, line);) {
    std::string lower = line;
    for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower.rfind("subcommands:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (!in_list) continue;
    if (line.size() < 3 || line[0] != ' ') {
      if (!line.empty()) in_list = false;
      continue;
    }
    std::istringstream words(line);
    std::string name;
    words >> name;
    if (!name.empty()) names.push_back(name);
  }
  return names;
}

}  // namespace

TEST_CASE("every command has --help with examples") {
  const auto top = run_command(std::string(STEPCAL_EXE) + " --help");
  REQUIRE(top.exit_code == 0);
  const auto names = commands_in_help(top.out);
  MESSAGE("commands: " << names.size());
  // The commands every later one builds on must be listed.
  for (const char* must : {"decode", "sim", "devices", "stream", "users", "walks", "import", "foot", "pocket", "demo"}) {
    CHECK_MESSAGE(std::find(names.begin(), names.end(), must) != names.end(), must << " is not in stepcal --help");
  }
  for (const auto& name : names) {
    const auto r = run_command(std::string(STEPCAL_EXE) + " " + name + " --help");
    CHECK_MESSAGE(r.exit_code == 0, name);
    CHECK_MESSAGE(r.out.find("Examples:") != std::string::npos, "stepcal " << name << " --help has no examples");
    CHECK_MESSAGE(r.out.find("stepcal " + name) != std::string::npos, "stepcal " << name << ": examples do not use it");
  }
}

TEST_CASE("an unknown command or option is a usage error (exit 2) with one line on stderr") {
  const auto r = run_command(std::string(STEPCAL_EXE) + " frobnicate");
  CHECK(r.exit_code == 2);
  CHECK_FALSE(r.err.empty());
  const auto o = run_command(std::string(STEPCAL_EXE) + " decode --no-such-option x.mtb");
  CHECK(o.exit_code == 2);
}

#include "commands/decode.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>

#include <fmt/core.h>

#include "exit_codes.hpp"
#include "format/message_json.hpp"
#include "format/message_text.hpp"
#include "stepcal/xbus/messages.hpp"
#include "stepcal/xbus/parser.hpp"

namespace stepcal::app {

CLI::App* add_decode_command(CLI::App& parent, DecodeOptions& o) {
  auto* cmd = parent.add_subcommand(
      "decode", "Print every Xbus message in raw captures (.mtb files or any byte log); '-' reads stdin");
  cmd->add_option("FILE", o.files, "Raw Xbus capture(s)")->required();
  cmd->add_flag("--json", o.json, "One JSON object per line (fields in SI units) instead of a table");
  cmd->footer(
      "Examples:\n"
      "  stepcal decode walk.mtb                  # one line per message, summary on stderr\n"
      "  stepcal decode --json walk.mtb | head -1 # the same as JSON lines, SI units\n"
      "  cat capture.bin | stepcal decode -       # from a pipe");
  return cmd;
}

namespace {

struct FileOrStdinCloser {
  void operator()(std::FILE* f) const noexcept {
    if (f != nullptr && f != stdin) std::fclose(f);
  }
};
using FilePtr = std::unique_ptr<std::FILE, FileOrStdinCloser>;

struct FileSummary {
  std::map<std::uint8_t, std::uint64_t> per_mid;
  std::uint64_t decode_errors = 0;
};

void print_summary(const std::string& name, const xbus::ParserStats& s, const FileSummary& f) {
  std::string mids;
  for (const auto& [mid, n] : f.per_mid) mids += fmt::format("{}{} {}", mids.empty() ? "" : ", ", xbus::mid_label(mid), n);
  fmt::print(stderr, "{}: {} bytes, {} messages ({}), {} checksum errors, {} skipped bytes, {} undecodable\n", name,
             s.bytes_in, s.messages, mids.empty() ? "none" : mids, s.checksum_errors, s.skipped_bytes,
             f.decode_errors);
}

}  // namespace

int run_decode(const DecodeOptions& o) {
  // Open everything first, so a typo in the third name fails before any output.
  std::vector<FilePtr> inputs;
  for (const auto& name : o.files) {
    std::FILE* f = name == "-" ? stdin : std::fopen(name.c_str(), "rb");
    if (f == nullptr) {
      fmt::print(stderr, "stepcal decode: cannot open '{}': {}; check the path and permissions\n", name,
                 std::strerror(errno));
      return kExitBadInput;
    }
    inputs.emplace_back(f);
  }

  std::vector<std::uint8_t> chunk(1 << 20);
  std::string out;
  xbus::Packet scratch;
  if (!o.json) fmt::print("{}\n", message_table_header());
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const std::string& name = o.files[i];
    if (!o.json && inputs.size() > 1) fmt::print("== {}\n", name);
    xbus::Parser parser;
    FileSummary summary;
    std::uint64_t index = 0;
    auto emit = [&](const xbus::MessageView& m) {
      ++summary.per_mid[m.mid];
      const DecodedMessage d = decode_message(m, scratch);
      if (d.error) ++summary.decode_errors;
      if (o.json) {
        auto j = message_to_json(d);
        if (inputs.size() > 1) j["file"] = name;
        out += j.dump();
      } else {
        out += message_to_text(index, d);
      }
      out += '\n';
      ++index;
    };
    for (;;) {
      const std::size_t n = std::fread(chunk.data(), 1, chunk.size(), inputs[i].get());
      if (n > 0) parser.feed(std::span(chunk).first(n), emit);
      std::fwrite(out.data(), 1, out.size(), stdout);
      out.clear();
      if (n < chunk.size()) {
        if (std::ferror(inputs[i].get()) != 0) {
          fmt::print(stderr, "stepcal decode: read error on '{}': {}; the messages above were read before it\n",
                     name, std::strerror(errno));
          return kExitBadInput;
        }
        break;
      }
    }
    parser.finish(emit);
    std::fwrite(out.data(), 1, out.size(), stdout);
    out.clear();
    std::fflush(stdout);
    print_summary(name, parser.stats(), summary);
  }
  return kExitOk;
}

}  // namespace stepcal::app

#pragma once
// Writes a whole file or nothing: the text goes to a temporary file in the same folder,
// is flushed to disk, then renamed over the target. A failure (disk full, killed
// half-way) leaves the target as it was and no temporary behind.
#include <string>
#include <string_view>

#include <tl/expected.hpp>

namespace stepcal::app {

// Error: one line naming the file and the reason.
tl::expected<void, std::string> write_file_atomically(const std::string& path, std::string_view content);

}  // namespace stepcal::app

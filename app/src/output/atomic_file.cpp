#include "output/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <fmt/core.h>

namespace stepcal::app {

tl::expected<void, std::string> write_file_atomically(const std::string& path, std::string_view content) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string tmp = (dir / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) return tl::unexpected(fmt::format("cannot write '{}': {}", path, std::strerror(errno)));
  auto give_up = [&](int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    return tl::unexpected(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
  };
  for (std::size_t done = 0; done < content.size();) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return give_up(errno);
    }
    done += static_cast<std::size_t>(n);
  }
  // mkstemp makes the file 0600; a trajectory is not secret, so give it the usual mode.
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0) return give_up(errno);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return tl::unexpected(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return tl::unexpected(fmt::format("cannot write '{}': {}", path, std::strerror(err)));
  }
  return {};
}

}  // namespace stepcal::app

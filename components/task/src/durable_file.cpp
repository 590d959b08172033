#include "mosaic/task/durable_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace mosaic {
namespace fs = std::filesystem;

std::string hex_float(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

int write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return n < 0 ? errno : ENOSPC;
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return 0;
}

std::string write_file_atomically_or_why(const std::string& path, const std::string& text) {
  const fs::path final_path(path);
  const fs::path dir = final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
  const fs::path tmp = dir / ("." + final_path.filename().string() + ".tmp." + std::to_string(::getpid()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return tmp.string() + ": cannot write: " + std::strerror(errno);
  // Every failure after the open: the temporary file goes, `path` is untouched.
  const auto give_up = [&](const std::string& what, int err, bool open) {
    if (open) ::close(fd);
    ::unlink(tmp.c_str());
    return what + ": " + std::strerror(err);
  };
  if (const int err = write_all(fd, text)) return give_up(tmp.string() + ": write failed", err, true);
  if (::fsync(fd) != 0) return give_up(tmp.string() + ": fsync failed", errno, true);
  if (::close(fd) != 0) return give_up(tmp.string() + ": close failed", errno, false);
  if (::rename(tmp.c_str(), final_path.c_str()) != 0) return give_up(path + ": rename failed", errno, false);
  // The rename itself is durable only once the folder is synced.
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return dir.string() + ": cannot open the folder to sync it: " + std::strerror(errno);
  const int rc = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (rc) return dir.string() + ": fsync of the folder failed: " + std::strerror(err);
  return "";
}

}  // namespace mosaic

#include "arap/atomic_write.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "arap/error.h"

namespace arap {

namespace fs = std::filesystem;

void write_atomically(const fs::path& path, const std::string& bytes) {
  const fs::path tmp = path.string() + fmt::format(".tmp-{}", ::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(fmt::format("{}: cannot write: {}", path.string(), std::strerror(errno)));
  // Every byte, then fsync before the rename: a full disk or an I/O error fails here, and after a crash
  // of the machine the target holds the old file or the new one, never a part.
  const auto fail = [&](const char* what) {
    const int error = errno;
    ::close(fd);
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error(fmt::format("{}: {}: {}", path.string(), what, std::strerror(error)));
  };
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("write failed");
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) fail("write failed");
  if (::close(fd) != 0) {
    const int error = errno;
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error(fmt::format("{}: write failed: {}", path.string(), std::strerror(error)));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error(fmt::format("{}: cannot replace the file: {}", path.string(), ec.message()));
  }
}

void require_writable(const fs::path& path) {
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::exists(folder, ec))
    throw Error(fmt::format("{}: cannot write: the folder '{}' does not exist", path.string(), folder.string()));
  if (!fs::is_directory(folder, ec))
    throw Error(fmt::format("{}: cannot write: '{}' is not a folder", path.string(), folder.string()));
  if (::access(folder.c_str(), W_OK) != 0)
    throw Error(fmt::format("{}: cannot write: {}", path.string(), std::strerror(errno)));
  if (fs::is_directory(path, ec)) throw Error(fmt::format("{}: cannot write: is a folder", path.string()));
}

}  // namespace arap

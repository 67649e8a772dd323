#include "io/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "core/sha256.hpp"

namespace caldera::io {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
  throw RunError(path + ": cannot " + what + ": " + std::strerror(err));
}

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) fail(path, "open it to flush it to disk", errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) fail(path, "flush it to disk", err);
}

/// For the tests that kill a process while it writes: CALDERA_TEST_COMMIT_DELAY_MS holds every
/// written file under its temporary name that long before it is committed. Unset, it costs one
/// getenv per process.
void test_commit_delay() {
  static const long delay_ms = [] {
    const char* v = std::getenv("CALDERA_TEST_COMMIT_DELAY_MS");
    return v != nullptr ? std::strtol(v, nullptr, 10) : 0L;
  }();
  if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
}

}  // namespace

std::string temporary_name(const std::string& path) { return path + ".tmp"; }

void commit_file(const std::string& tmp, const std::string& path) {
  try {
    fsync_path(tmp, false);
    test_commit_delay();
    if (std::rename(tmp.c_str(), path.c_str()) != 0) fail(path, "rename " + tmp + " to it", errno);
    std::string dir = std::filesystem::path(path).parent_path().string();
    fsync_path(dir.empty() ? "." : dir, true);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void write_bytes_durably(const std::string& path, const void* bytes, std::size_t size) {
  const std::string tmp = temporary_name(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(tmp, "create it", errno);
  const char* p = static_cast<const char*>(bytes);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      ::unlink(tmp.c_str());
      fail(tmp, "write it", err);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(tmp, "write it", err);
  }
  commit_file(tmp, path);
}

void write_file_durably(const std::string& path, const std::string& text) {
  write_bytes_durably(path, text.data(), text.size());
}

std::string bytes_sha256(const void* bytes, std::size_t size) {
  Sha256 h;
  h.update(bytes, size);
  return h.hex();
}

std::string file_sha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "read it", errno);
  Sha256 h;
  char buffer[1 << 16];
  while (in) {
    in.read(buffer, sizeof buffer);
    h.update(buffer, static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) fail(path, "read it", errno);
  return h.hex();
}

void create_directories_durably(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  // The missing levels, outermost first.
  std::vector<fs::path> missing;
  std::error_code ec;
  for (fs::path p = fs::path(dir); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    missing.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) throw RunError(dir + ": cannot create the " + what + ": " + ec.message());
  try {
    for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
      const std::string parent = it->parent_path().string();
      fsync_path(parent.empty() ? "." : parent, true);
    }
  } catch (const RunError& e) {
    throw RunError(dir + ": cannot create the " + what + ": " + e.what());
  }
}

bool gone_beside(const std::string& path, const std::string& beside) {
  namespace fs = std::filesystem;
  if (path == beside || fs::path(path).parent_path() != fs::path(beside).parent_path()) return false;
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  return !exists && !ec;
}

}  // namespace caldera::io

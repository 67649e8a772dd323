// The catalogue's path, checked before SQLite opens it: a folder, a missing folder, a file that
// is not an SQLite database, one this process cannot write where a command writes.
#include "catalog/paths.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "catalog/catalog.hpp"
#include "core/error.hpp"

namespace caldera::catalog {

void check_catalogue_path(const std::string& path) {
  namespace fs = std::filesystem;
  if (path.empty()) throw InputError("--catalog: expected the catalogue's file, got an empty path");
  std::error_code ec;
  const fs::path file(path);
  if (fs::is_directory(file, ec)) {
    throw InputError(path + ": is a folder; --catalog expects the catalogue's file (such as " +
                     (file / "caldera.db").string() + ")");
  }
  const fs::path folder = file.has_parent_path() ? file.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec)) {
    throw InputError(path + ": the folder " + folder.string() + " does not exist; create it first");
  }
  // A FIFO would block the open for ever, and a device or socket is no database either.
  if (fs::exists(file, ec) && !fs::is_regular_file(file, ec)) {
    throw InputError(path + ": is not a regular file (a FIFO, a device or a socket); --catalog expects the " +
                     "catalogue's file");
  }
  if (fs::exists(file, ec) && fs::file_size(file, ec) > 0) {
    // Every SQLite database begins with this 16-byte header (sqlite.org, "Database File Format").
    char header[16] = {};
    std::ifstream in(file, std::ios::binary);
    if (!in.is_open()) {
      throw InputError(path + ": cannot read the catalogue (" + std::strerror(errno) + ")");
    }
    in.read(header, sizeof header);
    if (!in || std::string(header, sizeof header) != std::string("SQLite format 3\0", 16)) {
      throw InputError(path + ": not a catalogue (not an SQLite database)");
    }
  }
}

std::string unwritable(const std::string& path) {
  const std::filesystem::path file(path);
  const std::filesystem::path folder =
      file.has_parent_path() ? file.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (std::filesystem::exists(file, ec) && ::access(path.c_str(), W_OK) != 0) return std::strerror(errno);
  if (::access(folder.c_str(), W_OK) != 0) return folder.string() + ": " + std::strerror(errno);
  return {};
}

const std::string& checked_path(const std::string& path, Access access) {
  check_catalogue_path(path);
  if (access == Access::read_write) {
    if (const std::string why = unwritable(path); !why.empty()) {
      throw InputError(path + ": cannot write the catalogue here (" + why +
                       "), and this command writes to it; give --catalog a file in a folder you can write");
    }
  }
  return path;
}

void check_catalogue_exists(const std::string& path) {
  check_catalogue_path(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    throw InputError(path + ": no catalogue here (run a study first, or give --catalog PATH)");
  }
  if (std::filesystem::file_size(path, ec) == 0 && !ec) {
    throw InputError(path + ": an empty file, not a catalogue yet (run a study with --catalog " + path +
                     " first)");
  }
}

std::string recorded_path(const std::string& catalog, const std::string& path) {
  const std::filesystem::path p = path;
  if (p.empty() || !p.is_relative()) return path;
  std::error_code ec;
  const std::filesystem::path beside =
      (std::filesystem::absolute(catalog, ec).parent_path() / p).lexically_normal();
  return !ec && std::filesystem::exists(beside, ec) ? beside.string() : path;
}

}  // namespace caldera::catalog

#pragma once
// Durable file replacement: a file is written under a temporary name in its final directory,
// flushed to disk, renamed over the final name and the directory entry flushed, so that a
// crash at any moment leaves either the old file or the new one, never a mixture.

#include <cstddef>
#include <string>

namespace caldera::io {

/// The temporary name `path` is written under before it is committed: "<path>.tmp".
std::string temporary_name(const std::string& path);

/// fsyncs `tmp`, renames it to `path` and fsyncs the directory. Throws RunError naming the
/// file and the system's reason (disk full, read-only, ...); `tmp` is removed on failure.
void commit_file(const std::string& tmp, const std::string& path);

/// Writes `bytes` to `path` durably (temporary name, fsync, rename, fsync the directory).
void write_bytes_durably(const std::string& path, const void* bytes, std::size_t size);

/// Writes `text` to `path` durably (temporary name, fsync, rename, fsync the directory).
void write_file_durably(const std::string& path, const std::string& text);

/// Creates the folder `dir` and any missing parents, flushing each new entry into its parent
/// so that the folder survives a power loss as the files committed into it do. Throws RunError
/// "<dir>: cannot create the <what>: <reason>".
void create_directories_durably(const std::string& dir, const std::string& what);

/// Whether `path`, named in the same folder as `beside` (an existing file, written by this
/// process), is gone from it: a record of a file there that no longer exists. Paths in another
/// folder are never judged, since a relative one may have been written from another directory.
bool gone_beside(const std::string& path, const std::string& beside);

/// SHA-256 of bytes in memory as 64 hex digits.
std::string bytes_sha256(const void* bytes, std::size_t size);

/// SHA-256 of a file's bytes as 64 hex digits; throws RunError when it cannot be read.
std::string file_sha256(const std::string& path);

}  // namespace caldera::io

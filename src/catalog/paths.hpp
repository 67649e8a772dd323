#pragma once
// The checks of a catalogue's path that Catalog's constructors make (paths.cpp); the public one,
// check_catalogue_path, is in catalog.hpp.

#include <string>

#include "catalog/sqlite.hpp"

namespace caldera::catalog {

/// Why this process cannot write the catalogue at `path`: its file, or the folder that its -wal
/// and -shm files (or the file itself) go into; empty when it can.
std::string unwritable(const std::string& path);

/// `path`, once it has passed check_catalogue_path and, for read_write, the check that this
/// process may write the file and the folder of its -wal and -shm files.
const std::string& checked_path(const std::string& path, Access access);

/// check_catalogue_path, and that the file exists and is not empty: a catalogue to read (opening
/// an empty one would write a schema into it).
void check_catalogue_exists(const std::string& path);

/// A path a run's row records (its results file), as found from here: a relative one is taken
/// beside the catalogue at `catalog` where a file is there, else from the working folder.
std::string recorded_path(const std::string& catalog, const std::string& path);

}  // namespace caldera::catalog

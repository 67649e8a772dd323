#pragma once
// A run's own record of itself, in its run directory: what a Slurm array task writes instead of
// the catalogue (SQLite must not be written over a network filesystem), and what `caldera
// sync` ingests. The record is `state.json`, replaced atomically (temporary file, fsync,
// rename), so a reader sees the old record or the new one, never a mixture; every write raises
// its sequence number. A done record names its results file's SHA-256, and is only believed
// when the file on disk has it.

#include <optional>
#include <string>

#include "catalog/catalog.hpp"

namespace caldera {

/// The record and the results file's digest (done records).
struct RunState {
  catalog::RunRecord record;
  std::string study, study_file;
  std::string results_sha256;
  std::string digest;  ///< SHA-256 of the record's file as read (read_run_state)
};

/// `<run_dir>/state.json`.
std::string run_state_path(const std::string& run_dir);

/// Raises the sequence number and replaces the run directory's record durably.
void write_run_state(const std::string& run_dir, RunState& state);

/// The run directory's record; none when there is none. Throws RunError naming the file when it
/// cannot be read or is not a record of the expected format.
std::optional<RunState> read_run_state(const std::string& run_dir);

/// Why a done record is not to be believed ("" when it is): its results file is missing, is
/// not marked done, or does not have the digest the record names.
std::string done_record_problem(const RunState& state);

}  // namespace caldera

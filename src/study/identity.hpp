#pragma once
// A run's identity: the hash of its canonical physics parameters. Two runs with the same
// physics have the same id whatever the order or spelling of their study files; parameters
// declared as not physics (names, output cadence, threads) are left out.

#include <string>

#include "core/params.hpp"

namespace caldera {

/// One line "key = value\n" per physics parameter that has a value (explicit or declared
/// default), sorted by key, each value as format_value writes it: a Real given as 30 or 30.0 is
/// "30.0", an Integer 30 is "30". A parameter whose default is derived from others (phir, K0,
/// the ramp, ...) appears only when given explicitly, so writing out a derived default changes
/// the id: a needless re-run, never a wrong cache hit.
std::string canonical_physics(const ParamSet& params);

/// The first 16 hex digits of SHA-256 over "caldera-run-v1\n" + canonical_physics(params).
std::string run_id(const ParamSet& params);

}  // namespace caldera

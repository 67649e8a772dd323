#pragma once
// A text file the user names (a study, a table spec) read whole, with a bound: a wrong path
// (/dev/zero, a results file) is refused rather than read without end, and every failure says
// the file, what it was meant to be and why.

#include <cstddef>
#include <string>

namespace caldera {

/// The bytes of `path`, which is to be `what` ("the study file", "the table spec"); InputError
/// when it is a folder, cannot be opened or read (with the system's reason), or is longer than
/// `max_bytes` (`expected`, such as "a study file (TOML)", names it in that message).
std::string read_text_file(const std::string& path, const std::string& what, const std::string& expected,
                           std::size_t max_bytes);

}  // namespace caldera

namespace caldera {

/// Whether `text` is well-formed UTF-8 (no overlong forms, surrogates or code points past
/// U+10FFFF). Text that goes into the catalogue and into JSON must be.
bool is_utf8(const std::string& text);

}  // namespace caldera

#pragma once
// Whole-file reads of small inputs (configs, CSVs, checkpoints) with the errors a user
// can act on, in one place.
#include <filesystem>
#include <string>

namespace skyrelay {

/// Every byte of the file `path`. `what` names what the file should be, for the messages
/// ("a scenario file"). Throws InputError "<path>: file not found", "<path>: is a
/// directory, expected <what>", or "<path>: cannot read <what> (<reason>)".
std::string read_input_file(const std::filesystem::path& path, const std::string& what);

/// read_input_file for a text input (a CSV or TOML file): also throws InputError "<path>:
/// holds NUL bytes, so it is not a text file: expected <what>" (a GeoTIFF given for a CSV,
/// say), rather than echoing binary lines in a parse error.
std::string read_text_input_file(const std::filesystem::path& path, const std::string& what);

}  // namespace skyrelay

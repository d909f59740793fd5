#pragma once
// Land-cover code -> LandClass tables (for example assets/clc_to_class.csv), so the
// grouping of a land-cover product's codes into propagation classes is data, not code.
#include <filesystem>
#include <map>
#include <optional>
#include <string_view>

#include "terrain/terrain_stack.h"

namespace skyrelay {

/// A mapping from integer land-cover codes to classes, read from a CSV file.
struct LandClassTable {
  std::map<int, LandClass> classes;  ///< code -> class
  std::filesystem::path source;      ///< the CSV it came from

  /// The class of `code`, or nullopt if the table does not list it.
  [[nodiscard]] std::optional<LandClass> lookup(int code) const {
    const auto it = classes.find(code);
    return it == classes.end() ? std::nullopt : std::optional<LandClass>(it->second);
  }
};

/// Parses a class name as written by land_class_name() ("water", "open",
/// "sparse_vegetation", "dense_vegetation", "built_up"). Throws InputError otherwise.
LandClass parse_land_class(std::string_view name);

/// Reads a CSV with a header line whose first two columns are `code,class` (further
/// columns, e.g. a label, are ignored; '#' starts a comment line). Throws InputError
/// naming the file and line for a missing file, a bad code, an unknown class or a
/// duplicated code.
LandClassTable load_land_class_table(const std::filesystem::path& csv);

}  // namespace skyrelay

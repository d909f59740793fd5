#pragma once
// Land-cover (clutter) loss at the ground terminal, by land-cover class (docs/propagation.md).
// The documented source of the values is assets/landcover_loss.csv; the in-class
// defaults below hold the same values (a test keeps the two equal), so code that never
// loads the file gets the documented table, and a user table overrides it.
#include <array>
#include <filesystem>
#include <string_view>

#include "core/land_class.h"

namespace skyrelay {

/// Loss in dB applied at the ground terminal, per land-cover class.
struct LandcoverLossTable {
  /// Loss per class code, dB: water 0, open 0, sparse vegetation 5, dense vegetation 12,
  /// built-up 10 (assets/landcover_loss.csv).
  std::array<double, kLandClassCount> loss_db{0.0, 0.0, 5.0, 12.0, 10.0};

  /// Loss of a class code, dB. InputError for a code outside 0..4.
  [[nodiscard]] double loss_for(int class_code) const;

  friend bool operator==(const LandcoverLossTable&, const LandcoverLossTable&) = default;
};

/// Parses the CSV text of a land-cover loss table. Format: '#' comment lines and blank
/// lines are ignored; the first other line is the header "class_code,class_name,loss_db";
/// then exactly one row per class, code and name matching kLandClassNames, loss a
/// finite number in [0, 100] dB (a warning above 40 dB). `source` names the file in
/// error messages. InputError (naming source and line) on any deviation.
LandcoverLossTable parse_landcover_loss_csv(std::string_view text, std::string_view source);

/// Reads and parses a land-cover loss CSV file; InputError if it cannot be read or is bad.
LandcoverLossTable load_landcover_loss_table(const std::filesystem::path& path);

}  // namespace skyrelay

#pragma once
// The land-cover classes shared by the terrain stack (band 2 codes) and the propagation
// model (land-cover loss per class). One list: codes, count and names live here only.
#include <array>
#include <cstdint>
#include <string_view>

namespace skyrelay {

/// Land-cover classes used by the propagation model (codes stored in band 2 of a stack).
enum class LandClass : std::uint8_t {
  kWater = 0,
  kOpen = 1,
  kSparseVegetation = 2,
  kDenseVegetation = 3,
  kBuiltUp = 4,
};
/// Number of classes; codes are 0..kLandClassCount-1.
inline constexpr int kLandClassCount = 5;

/// Lower-case name of each class code, as written in stack metadata, the class tables and
/// the land-cover loss CSV's class_name column.
inline constexpr std::array<std::string_view, kLandClassCount> kLandClassNames = {
    "water", "open", "sparse_vegetation", "dense_vegetation", "built_up"};

static_assert(static_cast<int>(LandClass::kBuiltUp) + 1 == kLandClassCount,
              "class codes run 0..kLandClassCount-1");
static_assert(
    [] {
      for (const std::string_view name : kLandClassNames)
        if (name.empty()) return false;
      return true;
    }(),
    "every class has a name");

/// Lower-case name of a class ("water", "open", "sparse_vegetation", ...); "unknown" for a
/// code outside the enum.
constexpr const char* land_class_name(LandClass c) {
  const auto i = static_cast<std::size_t>(c);
  return i < kLandClassNames.size() ? kLandClassNames[i].data() : "unknown";
}

}  // namespace skyrelay

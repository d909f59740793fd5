#pragma once
// Strict decimal numbers from user text (CSV cells, command-line lists).

#include <optional>
#include <string_view>

namespace skyrelay {

/// `text`, less spaces and tabs around it, as a decimal number: an optional sign, digits
/// with an optional '.', an optional exponent ("-1.5e3"), or "inf"/"nan" (left to the
/// caller's finiteness check). Nullopt for anything else, where std::stod would take a
/// prefix or a C99 form: hexadecimal ("0x1p3"), trailing characters ("12abc", "1,"),
/// nothing at all, or a value beyond double's range.
[[nodiscard]] std::optional<double> parse_decimal(std::string_view text);

}  // namespace skyrelay

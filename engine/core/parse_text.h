#pragma once
// Reading user text (CSV files, command-line lists): a byte order mark, separated fields,
// and strict decimal numbers.

#include <optional>
#include <string_view>
#include <vector>

namespace skyrelay {

/// `text` less a leading UTF-8 byte order mark, as spreadsheets write one.
[[nodiscard]] std::string_view without_utf8_bom(std::string_view text);

/// The fields of `text` between each `separator`, as they are (no trimming): "a,,b" holds
/// an empty second field and "1,2," an empty third; "" is one empty field.
[[nodiscard]] std::vector<std::string_view> split_fields(std::string_view text, char separator);

/// `text`, less spaces and tabs around it, as a decimal number: an optional sign, digits
/// with an optional '.', an optional exponent ("-1.5e3"), or "inf"/"nan" (left to the
/// caller's finiteness check). Nullopt for anything else, where std::stod would take a
/// prefix or a C99 form: hexadecimal ("0x1p3"), trailing characters ("12abc", "1,"),
/// nothing at all, or a value beyond double's range.
[[nodiscard]] std::optional<double> parse_decimal(std::string_view text);

}  // namespace skyrelay

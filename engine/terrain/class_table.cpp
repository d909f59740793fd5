#include "terrain/class_table.h"

#include <charconv>
#include <fstream>
#include <string>

#include "core/error.h"
#include "core/parse_text.h"
#include "core/read_file.h"

namespace skyrelay {

LandClass parse_land_class(std::string_view name) {
  for (int c = 0; c < kLandClassCount; ++c)
    if (name == land_class_name(static_cast<LandClass>(c))) return static_cast<LandClass>(c);
  throw InputError("unknown land-cover class '" + std::string(name) +
                   "' (expected water, open, sparse_vegetation, dense_vegetation or built_up)");
}

namespace {
std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '"'))
    s.remove_suffix(1);
  return s;
}
}  // namespace

LandClassTable load_land_class_table(const std::filesystem::path& csv) {
  const std::string text = read_text_input_file(csv, "a land-cover class table (CSV)");
  std::istringstream in{std::string(without_utf8_bom(text))};
  LandClassTable table;
  table.source = csv;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view l = trim(line);
    if (l.empty() || l.front() == '#') continue;
    const auto c1 = l.find(',');
    const std::string_view f0 = trim(l.substr(0, c1));
    std::string_view f1;
    if (c1 != std::string_view::npos) {
      const auto rest = l.substr(c1 + 1);
      f1 = trim(rest.substr(0, rest.find(',')));
    }
    if (!header_seen) {
      header_seen = true;
      if (f0 != "code" || f1 != "class")
        throw InputError(csv.string() + ":" + std::to_string(line_no) + ": expected header 'code,class,...'");
      continue;
    }
    int code = 0;
    const auto [ptr, ec] = std::from_chars(f0.data(), f0.data() + f0.size(), code);
    if (ec != std::errc() || ptr != f0.data() + f0.size())
      throw InputError(csv.string() + ":" + std::to_string(line_no) + ": bad code '" + std::string(f0) + "'");
    LandClass cls;
    try {
      cls = parse_land_class(f1);
    } catch (const InputError& e) {
      throw InputError(csv.string() + ":" + std::to_string(line_no) + ": " + e.what());
    }
    if (!table.classes.emplace(code, cls).second)
      throw InputError(csv.string() + ":" + std::to_string(line_no) + ": code " + std::to_string(code) +
                       " is listed twice");
  }
  if (table.classes.empty()) throw InputError(csv.string() + ": land-cover class table lists no codes");
  return table;
}

}  // namespace skyrelay

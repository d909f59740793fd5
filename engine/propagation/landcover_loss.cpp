#include "propagation/landcover_loss.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/parse_text.h"
#include "core/read_file.h"
#include "propagation/validation.h"

namespace skyrelay {
namespace {

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

std::vector<std::string> split_csv(std::string_view line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                          : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

[[noreturn]] void fail(std::string_view source, int line_no, const std::string& what) {
  std::ostringstream os;
  os << source << ":" << line_no << ": " << what;
  throw InputError(os.str());
}

bool parse_double(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size();
}

}  // namespace

double LandcoverLossTable::loss_for(int class_code) const {
  if (class_code < 0 || class_code >= kLandClassCount) {
    std::ostringstream os;
    os << "land-cover class code " << class_code << ": expected 0.." << kLandClassCount - 1;
    throw InputError(os.str());
  }
  return loss_db[static_cast<std::size_t>(class_code)];
}

LandcoverLossTable parse_landcover_loss_csv(std::string_view text, std::string_view source) {
  text = without_utf8_bom(text);
  LandcoverLossTable table;
  std::array<bool, kLandClassCount> seen{};
  bool header = false;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const auto nl = text.find('\n', pos);
    const std::string_view raw =
        text.substr(pos, nl == std::string_view::npos ? std::string_view::npos : nl - pos);
    pos = nl == std::string_view::npos ? text.size() + 1 : nl + 1;
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const auto cols = split_csv(line);
    if (!header) {
      if (cols != std::vector<std::string>{"class_code", "class_name", "loss_db"})
        fail(source, line_no, "expected the header 'class_code,class_name,loss_db', got '" + line + "'");
      header = true;
      continue;
    }
    if (cols.size() != 3) fail(source, line_no, "expected 3 columns, got '" + line + "'");
    double code_d = 0, loss = 0;
    if (!parse_double(cols[0], code_d) || code_d != std::floor(code_d) || code_d < 0 ||
        code_d >= kLandClassCount)
      fail(source, line_no, "class_code '" + cols[0] + "': expected an integer 0.." +
                                std::to_string(kLandClassCount - 1));
    const int code = static_cast<int>(code_d);
    if (cols[1] != kLandClassNames[static_cast<std::size_t>(code)])
      fail(source, line_no, "class_name '" + cols[1] + "' does not match code " + cols[0] +
                                " (expected '" +
                                std::string(kLandClassNames[static_cast<std::size_t>(code)]) + "')");
    if (seen[static_cast<std::size_t>(code)])
      fail(source, line_no, "class " + cols[1] + " is listed twice");
    if (!parse_double(cols[2], loss) || !std::isfinite(loss) || loss < 0.0 || loss > 100.0)
      fail(source, line_no, "loss_db '" + cols[2] + "': expected a number in [0, 100] dB");
    if (loss > 40.0)
      warn_near_limit(PropagationWarning::kLargeLandcoverLoss,
                      std::string(source) + ": land-cover loss above 40 dB for " + cols[1]);
    seen[static_cast<std::size_t>(code)] = true;
    table.loss_db[static_cast<std::size_t>(code)] = loss;
  }
  if (!header) fail(source, line_no, "no header line 'class_code,class_name,loss_db'");
  for (int c = 0; c < kLandClassCount; ++c)
    if (!seen[static_cast<std::size_t>(c)])
      fail(source, line_no, "class " + std::string(kLandClassNames[static_cast<std::size_t>(c)]) +
                                " (code " + std::to_string(c) + ") is missing");
  return table;
}

LandcoverLossTable load_landcover_loss_table(const std::filesystem::path& path) {
  return parse_landcover_loss_csv(read_text_input_file(path, "a land-cover loss table (CSV)"), path.string());
}

}  // namespace skyrelay

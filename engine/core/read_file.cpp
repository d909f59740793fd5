#include "core/read_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

#include "core/error.h"

namespace skyrelay {

std::string read_input_file(const std::filesystem::path& path, const std::string& what) {
  const std::string name = path.string();
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (st.type() == std::filesystem::file_type::not_found) throw InputError(name + ": file not found");
  if (st.type() == std::filesystem::file_type::directory) throw InputError(name + ": is a directory, expected " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(name + ": cannot read " + what + " (" + std::strerror(errno) + ")");
  std::string bytes;
  try {
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const std::exception& e) {
    throw InputError(name + ": cannot read " + what + " (" + e.what() + ")");
  }
  if (in.bad()) throw InputError(name + ": cannot read " + what + " (read error)");
  return bytes;
}

std::string read_text_input_file(const std::filesystem::path& path, const std::string& what) {
  std::string text = read_input_file(path, what);
  if (text.find('\0') != std::string::npos)
    throw InputError(path.string() + ": holds NUL bytes, so it is not a text file: expected " + what);
  return text;
}

}  // namespace skyrelay

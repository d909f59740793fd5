#pragma once
// SHA-256 digests (OpenSSL EVP) for provenance metadata and cache keys.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace skyrelay {

/// Lower-case hex SHA-256 of a file's bytes. Throws InputError if it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);
/// Lower-case hex SHA-256 of a byte buffer.
std::string sha256_hex(const void* data, std::size_t bytes);
inline std::string sha256_hex(std::string_view text) { return sha256_hex(text.data(), text.size()); }

/// How many leading characters of two hex keys an error shows so that they differ there:
/// 12, or 4 more at a time up to their length while the shown parts are equal.
inline std::size_t distinguishing_prefix(std::string_view a, std::string_view b) {
  std::size_t shown = 12;
  while (shown < a.size() && a.substr(0, shown) == b.substr(0, shown)) shown += 4;
  return shown;
}

/// Incremental SHA-256, for hashing several buffers into one key.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  Sha256& update(const void* data, std::size_t bytes);
  Sha256& update(std::string_view text) { return update(text.data(), text.size()); }
  /// Finishes the digest and returns it as lower-case hex. Call once.
  std::string hex();

 private:
  void* ctx_;
};

}  // namespace skyrelay

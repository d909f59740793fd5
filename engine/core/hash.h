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

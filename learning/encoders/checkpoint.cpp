#include "encoders/checkpoint.h"

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/read_file.h"
#include "core/hash.h"

namespace skyrelay::encoders {
namespace fs = std::filesystem;
namespace {

/// A shape as "(d0, d1, ...)", for messages.
std::string text(const std::vector<std::int64_t>& v) {
  std::string t = "(";
  for (std::size_t i = 0; i < v.size(); ++i) t += (i ? ", " : "") + std::to_string(v[i]);
  return t + ")";
}

}  // namespace

const std::string& Checkpoint::meta(const std::string& key) const {
  const auto it = meta_.find(key);
  if (it == meta_.end()) throw InputError(origin_ + ": checkpoint lacks the entry '" + key + "'");
  return it->second;
}

void Checkpoint::put_floats(const std::string& name, std::vector<std::int64_t> shape, const float* data) {
  std::size_t n = 1;
  for (const auto d : shape) n *= static_cast<std::size_t>(d);
  Section s{"f32", std::move(shape), std::string(n * sizeof(float), '\0')};
  if (n) std::memcpy(s.data.data(), data, n * sizeof(float));  // little-endian hosts only (x86-64, aarch64)
  sections_[name] = std::move(s);
}

const Checkpoint::Section& Checkpoint::section(const std::string& name) const {
  const auto it = sections_.find(name);
  if (it == sections_.end()) throw InputError(origin_ + ": checkpoint lacks the section '" + name + "'");
  return it->second;
}

const std::vector<std::int64_t>& Checkpoint::shape(const std::string& name) const { return section(name).shape; }

std::vector<float> Checkpoint::floats(const std::string& name, const std::vector<std::int64_t>& shape) const {
  const Section& s = section(name);
  if (s.dtype != "f32" || s.shape != shape)
    throw InputError(origin_ + ": section '" + name + "' has shape " + text(s.shape) + ", expected " + text(shape));
  std::vector<float> v(s.data.size() / sizeof(float));
  if (!v.empty()) std::memcpy(v.data(), s.data.data(), s.data.size());
  return v;
}

void Checkpoint::write(const fs::path& path) const {
  nlohmann::ordered_json h;
  h["kind"] = kind_;
  h["format_version"] = version_;
  h["meta"] = meta_;
  std::string payload;
  nlohmann::ordered_json table = nlohmann::ordered_json::array();
  for (const auto& [name, s] : sections_) {
    table.push_back({{"name", name}, {"dtype", s.dtype}, {"shape", s.shape}, {"offset", payload.size()},
                     {"bytes", s.data.size()}});
    payload += s.data;
  }
  h["sections"] = table;
  h["payload_bytes"] = payload.size();
  h["payload_sha256"] = sha256_hex(payload.data(), payload.size());
  const std::string header = h.dump();
  std::string out(kCheckpointMagic, sizeof kCheckpointMagic);
  const std::uint64_t header_bytes = header.size();
  out.append(reinterpret_cast<const char*>(&header_bytes), sizeof header_bytes);
  out += header;
  out += payload;
  write_file_atomic(path, out.data(), out.size());
}

Checkpoint Checkpoint::read(const fs::path& path, const std::string& kind, std::int64_t format_version) {
  const std::string name = path.string();
  const std::string all = read_input_file(path, "a checkpoint");
  if (all.size() < sizeof kCheckpointMagic || std::memcmp(all.data(), kCheckpointMagic, sizeof kCheckpointMagic) != 0)
    throw InputError(name + ": not a skyrelay checkpoint (bad magic)");
  const std::size_t at = sizeof kCheckpointMagic;
  std::uint64_t header_bytes = 0;
  if (all.size() < at + sizeof header_bytes)
    throw InputError(name + ": checkpoint is truncated (" + std::to_string(all.size()) + " bytes)");
  std::memcpy(&header_bytes, all.data() + at, sizeof header_bytes);
  const std::size_t body = at + sizeof header_bytes;
  if (header_bytes > all.size() - body)
    throw InputError(name + ": checkpoint is truncated (" + std::to_string(all.size()) + " bytes, header alone needs " +
                     std::to_string(body + header_bytes) + ")");
  const auto h = nlohmann::json::parse(all.begin() + static_cast<std::ptrdiff_t>(body),
                                       all.begin() + static_cast<std::ptrdiff_t>(body + header_bytes), nullptr, false);
  if (h.is_discarded() || !h.is_object()) throw InputError(name + ": checkpoint header is not valid JSON");
  Checkpoint c;
  c.origin_ = name;
  try {
    c.kind_ = h.at("kind").get<std::string>();
    c.version_ = h.at("format_version").get<std::int64_t>();
    const std::size_t payload_bytes = h.at("payload_bytes").get<std::size_t>();
    const std::size_t start = body + header_bytes;
    if (all.size() - start != payload_bytes)
      throw InputError(name + ": checkpoint is truncated or padded (" + std::to_string(all.size()) +
                       " bytes, header says " + std::to_string(start + payload_bytes) + ")");
    if (c.kind_ != kind) throw InputError(name + ": a " + c.kind_ + " checkpoint, expected a " + kind + " checkpoint");
    if (c.version_ != format_version)
      throw InputError(name + ": " + kind + " checkpoint format version " + std::to_string(c.version_) +
                       ", this skyrelay reads " + std::to_string(format_version));
    if (sha256_hex(all.data() + start, payload_bytes) != h.at("payload_sha256").get<std::string>())
      throw InputError(name + ": checkpoint is corrupt (payload checksum mismatch)");
    for (const auto& [k, v] : h.at("meta").items()) c.meta_[k] = v.get<std::string>();
    for (const auto& s : h.at("sections")) {
      const std::size_t off = s.at("offset").get<std::size_t>(), n = s.at("bytes").get<std::size_t>();
      if (off > payload_bytes || n > payload_bytes - off) throw InputError(name + ": checkpoint section out of range");
      Section sec{s.at("dtype").get<std::string>(), s.at("shape").get<std::vector<std::int64_t>>(), {}};
      const std::string section_name = s.at("name").get<std::string>();
      // The checksum covers the payload only: the header's sizes must agree with themselves.
      std::size_t values = 1;
      for (const std::int64_t d : sec.shape) {
        if (d < 0 || (d > 0 && values > (payload_bytes / sizeof(float)) / static_cast<std::size_t>(d)))
          throw InputError(name + ": checkpoint section '" + section_name + "' has an impossible shape " + text(sec.shape));
        values *= static_cast<std::size_t>(d);
      }
      if (sec.dtype != "f32" || values * sizeof(float) != n)
        throw InputError(name + ": checkpoint section '" + section_name + "' holds " + std::to_string(n) + " bytes of " +
                         sec.dtype + ", its shape " + text(sec.shape) + " needs " +
                         std::to_string(values * sizeof(float)) + " bytes of f32");
      sec.data = all.substr(start + off, n);
      c.sections_[section_name] = std::move(sec);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(name + ": checkpoint header is malformed (" + e.what() + ")");
  }
  return c;
}

}  // namespace skyrelay::encoders

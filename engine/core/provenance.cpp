#include "core/provenance.h"

#include <nlohmann/json.hpp>

#include "core/hash.h"
#include "core/source_hash.h"
#include "core/version.h"

namespace skyrelay {

const std::string& software_id() {
  static const std::string id = std::string("skyrelay ") + kVersion + " source " + std::string(kSourceHash).substr(0, 16);
  return id;
}

Provenance::Provenance(std::string format) : format_(std::move(format)), software_(software_id()) {}

Provenance::Provenance(std::string format, std::string software)
    : format_(std::move(format)), software_(std::move(software)) {}

Provenance& Provenance::add_hash(std::string role, std::string sha256_hex) {
  inputs_.emplace_back(std::move(role), std::move(sha256_hex));
  return *this;
}

Provenance& Provenance::add_text(std::string role, const std::string& canonical_text) {
  return add_hash(std::move(role), sha256_hex(canonical_text));
}

std::string Provenance::text() const {
  std::string t = "format " + format_ + "\nsoftware " + software_ + "\n";
  for (const auto& [role, hash] : inputs_) t.append(role).append(" ").append(hash).append("\n");
  return t;
}

std::string Provenance::key() const { return sha256_hex(text()); }

std::string Provenance::json() const {
  nlohmann::ordered_json j;
  j["format"] = format_;
  j["software"] = software_;
  j["inputs"] = nlohmann::ordered_json::object();
  for (const auto& [role, hash] : inputs_) j["inputs"][role] = hash;
  j["key"] = key();
  return j.dump();
}

}  // namespace skyrelay

#pragma once
// The provenance stamp of an artefact (a cache, a dataset, a checkpoint): what made it.
// Its format and version, the skyrelay build that wrote it, and the content hashes of
// its inputs, in a fixed order. The stamp's key (SHA-256 of its canonical text) is what a
// reader compares: a mismatch is a clear error, never silent reuse.
#include <string>
#include <utility>
#include <vector>

namespace skyrelay {

/// "skyrelay <kVersion> source <16 hex digits>": the version and the start of the hash of
/// the sources that decide what caches, rasters and datasets hold (core, terrain, raycast,
/// propagation, coverage, relay, learning/dataset; taken at build time). Every stamp and
/// cache key records it, so an artefact of a build of other sources is refused.
const std::string& software_id();

class Provenance {
 public:
  /// `format` names the artefact's layout and its version, e.g. "skyrelay-csfub-cache 2".
  /// The software is the running build's software_id().
  explicit Provenance(std::string format);
  /// The same with the software given: for a stamp that describes an existing artefact by
  /// what its writer recorded, so that it does not change with the build that reads it.
  Provenance(std::string format, std::string software);

  /// Adds an input by the SHA-256 of its content (lower-case hex), under `role`.
  Provenance& add_hash(std::string role, std::string sha256_hex);
  /// Adds an input given as canonical text (a resolved config, a cache-key text): its
  /// SHA-256 is what the stamp records.
  Provenance& add_text(std::string role, const std::string& canonical_text);

  [[nodiscard]] const std::string& format() const { return format_; }
  /// The software recorded (by default the running build's software_id()).
  [[nodiscard]] const std::string& software() const { return software_; }
  [[nodiscard]] const std::vector<std::pair<std::string, std::string>>& inputs() const { return inputs_; }

  /// Canonical text: "format <f>\nsoftware <software_id()>\n<role> <sha256>\n..." in the
  /// order the inputs were added.
  [[nodiscard]] std::string text() const;
  /// Lower-case hex SHA-256 of text(): the key that readers compare.
  [[nodiscard]] std::string key() const;
  /// The same stamp as a JSON object {"format", "software", "inputs": {role: sha256}, "key"}.
  [[nodiscard]] std::string json() const;

 private:
  std::string format_;
  std::string software_;
  std::vector<std::pair<std::string, std::string>> inputs_;
};

}  // namespace skyrelay

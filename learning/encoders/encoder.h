#pragma once
// Representations of the dataset's observations for offline RL (DESIGN.md section 7,
// docs/learning.md): raw (per-feature standardisation), PCA (Eigen), AE and VAE (libtorch
// MLPs). One Encoder interface: fit on observations, then frozen; encode rows to latents;
// save to and load from a checkpoint that records what made it.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/progress.h"
#include "encoders/checkpoint.h"
#include "encoders/offline_data.h"

namespace skyrelay::encoders {

/// Widest hidden layer of any network (encoders and the Q-network): a 5136-input layer of
/// this width holds 0.34 GB of float32 weights, before its gradients and Adam's moments.
inline constexpr int kMaxHiddenUnits = 16384;

/// Format version of encoder checkpoints.
inline constexpr std::int64_t kEncoderFormatVersion = 1;

enum class EncoderKind { kRaw, kPca, kAe, kVae };
/// "raw", "pca", "ae", "vae".
const char* encoder_kind_name(EncoderKind k);
/// Parses a representation name; InputError "--repr foo: expected raw, pca, ae or vae" otherwise.
EncoderKind parse_encoder_kind(const std::string& name);

/// How a representation is built and fitted. Fields not used by a kind are ignored by it.
struct EncoderConfig {
  /// Representation: raw (per-feature standardisation), pca, ae or vae.
  std::string repr = "vae";
  /// Latent dimension d_z of pca, ae and vae (the paper uses 32, 64, 128); raw keeps the
  /// observation's dimension.
  int latent_dim = 64;
  /// Training epochs over the fitting rows (ae, vae).
  int epochs = 10;
  /// Minibatch size of ae and vae training.
  int batch_size = 256;
  /// Adam learning rate of ae and vae training.
  double learning_rate = 1e-3;
  /// Hidden layer widths of the ae / vae encoder MLP, input side first, comma-separated;
  /// the decoder mirrors them.
  std::string hidden_units = "512,256";
  /// Weight beta_KL of the KL term of the vae loss: per-row squared error summed over the
  /// observation, plus beta_KL times the KL divergence summed over the latent, both
  /// averaged over the batch.
  double beta_kl = 1.0;
  /// Rows the encoder is fitted on: a seeded sample without replacement (0 = every row).
  /// PCA uses at most pca_sample_rows of them.
  int fit_rows = 0;
  /// PCA: largest sample the SVD is computed on (a seeded subset of the fitting rows).
  int pca_sample_rows = 20000;
  /// PCA: extra random directions of the randomised SVD (Halko et al. 2011).
  int pca_oversampling = 10;
  /// PCA: power iterations of the randomised SVD.
  int pca_power_iterations = 4;
  /// PCA: divide each score by its component's standard deviation (unit-variance latents).
  bool pca_whiten = true;
};

/// The field list of EncoderConfig (core/config.h), without a table of its own.
template <class C, class V>
void encoder_fields(C& c, V& v) {
  v.field("repr", c.repr, config::kKeyed);
  v.field("latent_dim", c.latent_dim, config::kKeyed);
  v.field("epochs", c.epochs, config::kKeyed);
  v.field("batch_size", c.batch_size, config::kKeyed);
  v.field("learning_rate", c.learning_rate, config::kKeyed);
  v.field("hidden_units", c.hidden_units, config::kKeyed);
  v.field("beta_kl", c.beta_kl, config::kKeyed);
  v.field("fit_rows", c.fit_rows, config::kKeyed);
  v.field("pca_sample_rows", c.pca_sample_rows, config::kKeyed);
  v.field("pca_oversampling", c.pca_oversampling, config::kKeyed);
  v.field("pca_power_iterations", c.pca_power_iterations, config::kKeyed);
  v.field("pca_whiten", c.pca_whiten, config::kKeyed);
}
/// The config as a standalone TOML document (stored in checkpoints).
struct EncoderConfigDoc {
  EncoderConfig config;
  int seed = 1;
};
template <class C, class V>
void for_each_field(C& d, V& v) {
  v.field("seed", d.seed, config::kKeyed);
  encoder_fields(d.config, v);
  v.end();
}

/// Throws InputError unless the config is usable: a known repr, latent_dim > 0, epochs,
/// batch size, hidden widths > 0, finite learning rate > 0, beta_kl >= 0, PCA settings.
void validate_encoder_config(const EncoderConfig& c);
/// The hidden widths of `hidden_units` ("512,256"); InputError when malformed.
std::vector<int> parse_hidden_units(const std::string& text);

/// What fitting measured, per epoch (ae, vae) or once (raw, pca).
struct FitReport {
  double initial_reconstruction = 0;          ///< mean squared error per element before training (ae, vae, pca: of the mean)
  /// The same after training, from the latent mean, on the rows initial_reconstruction used
  /// (ae, vae: a seeded sample of up to 2048 fitting rows; pca: every sampled row; raw: 0).
  double final_reconstruction = 0;
  std::vector<double> reconstruction;         ///< mean squared error per element, per epoch (pca: one value)
  std::vector<double> kl;                     ///< vae: mean KL per row, per epoch
  std::vector<double> loss;                   ///< the training loss per epoch (ae, vae)
  double seconds = 0;                         ///< wall time of the fit
};

/// What an encoder was fitted on, recorded in its checkpoint.
struct EncoderOrigin {
  std::string layout_json;         ///< the dataset's observation layout
  std::string dataset_stamp_key;   ///< dataset_stamp(info).key()
  std::string dataset_stamp_json;  ///< dataset_stamp(info).json()
};

class Encoder {
 public:
  virtual ~Encoder() = default;
  [[nodiscard]] virtual EncoderKind kind() const = 0;
  [[nodiscard]] std::size_t input_dim() const { return input_dim_; }
  /// Dimension of encode's output rows.
  [[nodiscard]] virtual std::size_t latent_dim() const = 0;
  [[nodiscard]] bool fitted() const { return fitted_; }
  [[nodiscard]] const EncoderConfig& config() const { return config_; }
  [[nodiscard]] int seed() const { return seed_; }
  [[nodiscard]] const EncoderOrigin& origin() const { return origin_; }
  void set_origin(EncoderOrigin o) { origin_ = std::move(o); }

  /// Fits on the rows of `obs` chosen by config().fit_rows (seeded by seed()); the
  /// encoder is frozen afterwards. RunError when already fitted; InputError when `obs`
  /// has another width than input_dim().
  FitReport fit(const HalfMatrix& obs, Progress* progress = nullptr);
  /// Encodes `rows` observations (row-major, input_dim() floats each) into `out`
  /// (latent_dim() floats each). Deterministic; thread-compatible (const).
  virtual void encode(const float* in, std::size_t rows, float* out) const = 0;
  /// Mean squared reconstruction error per element of `rows` observations (raw: 0).
  [[nodiscard]] virtual double reconstruction_mse(const float* in, std::size_t rows) const = 0;

  /// Writes the checkpoint: weights, config, input layout, format version, origin.
  void save(const std::filesystem::path& path) const;

 protected:
  Encoder(const EncoderConfig& c, std::size_t input_dim, int seed) : config_(c), input_dim_(input_dim), seed_(seed) {}
  virtual FitReport fit_rows(const HalfMatrix& obs, const std::vector<std::size_t>& rows, Progress* progress) = 0;
  virtual void write_state(Checkpoint& c) const = 0;
  virtual void read_state(const Checkpoint& c) = 0;
  friend std::unique_ptr<Encoder> load_encoder(const std::filesystem::path& path);

 private:
  EncoderConfig config_;
  std::size_t input_dim_ = 0;
  int seed_ = 1;
  bool fitted_ = false;
  EncoderOrigin origin_;
};

/// A new, unfitted encoder of c.repr for observations of `input_dim` values.
std::unique_ptr<Encoder> make_encoder(const EncoderConfig& c, std::size_t input_dim, int seed);
/// Loads a fitted encoder (InputError for a missing, truncated, foreign file or another format version).
std::unique_ptr<Encoder> load_encoder(const std::filesystem::path& path);
/// Throws InputError unless `e` was fitted on observations of this dataset's layout:
/// "<ckpt>: encoder expects observations of dimension 5136, <data> has 1296".
void check_encoder_layout(const Encoder& e, const std::string& checkpoint_name, const dataset::DatasetInfo& info);

/// Encodes every row of `obs` into a (rows, latent_dim) float32 matrix, in chunks.
std::vector<float> encode_all(const Encoder& e, const HalfMatrix& obs, Progress* progress = nullptr);

}  // namespace skyrelay::encoders

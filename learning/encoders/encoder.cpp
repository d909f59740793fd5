// The encoder interface, its checkpoints, and the two linear representations: raw
// (per-feature standardisation) and PCA (Eigen, randomised or thin SVD).
#include "encoders/encoder.h"

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "encoders/neural.h"
#include "encoders/random.h"

namespace skyrelay::encoders {
namespace fs = std::filesystem;

const char* encoder_kind_name(EncoderKind k) {
  switch (k) {
    case EncoderKind::kRaw: return "raw";
    case EncoderKind::kPca: return "pca";
    case EncoderKind::kAe: return "ae";
    case EncoderKind::kVae: return "vae";
  }
  return "?";
}

EncoderKind parse_encoder_kind(const std::string& name) {
  for (EncoderKind k : {EncoderKind::kRaw, EncoderKind::kPca, EncoderKind::kAe, EncoderKind::kVae})
    if (name == encoder_kind_name(k)) return k;
  throw InputError("--repr " + name + ": expected raw, pca, ae or vae");
}

std::vector<int> parse_hidden_units(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, ',');) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size() || v <= 0 || v > kMaxHiddenUnits)
      throw InputError("hidden_units '" + text + "': expected widths 1.." + std::to_string(kMaxHiddenUnits) +
                       " separated by commas");
    out.push_back(v);
  }
  if (out.empty()) throw InputError("hidden_units '" + text + "': expected at least one width");
  return out;
}

void validate_encoder_config(const EncoderConfig& c) {
  parse_encoder_kind(c.repr);
  if (c.latent_dim <= 0)
    throw InputError("--latent " + std::to_string(c.latent_dim) + ": expected a positive latent dimension");
  if (c.epochs <= 0) throw InputError("--encoder-epochs " + std::to_string(c.epochs) + ": expected a positive number of epochs");
  if (c.batch_size <= 0) throw InputError("encoder batch_size " + std::to_string(c.batch_size) + ": expected > 0");
  if (!std::isfinite(c.learning_rate) || c.learning_rate <= 0)
    throw InputError("encoder learning_rate: expected a finite number > 0");
  if (!std::isfinite(c.beta_kl) || c.beta_kl < 0) throw InputError("beta_kl: expected a finite number >= 0");
  if (c.fit_rows < 0) throw InputError("fit_rows: expected >= 0 (0: every row)");
  if (c.pca_sample_rows <= 0 || c.pca_oversampling < 0 || c.pca_power_iterations < 0)
    throw InputError("pca_sample_rows > 0, pca_oversampling >= 0 and pca_power_iterations >= 0 expected");
  parse_hidden_units(c.hidden_units);
}

FitReport Encoder::fit(const HalfMatrix& obs, Progress* progress) {
  if (fitted_) throw RunError("encoder is already fitted (frozen)");
  if (obs.cols != input_dim_)
    throw InputError("observations have " + std::to_string(obs.cols) + " values per row, the encoder expects " +
                     std::to_string(input_dim_));
  if (obs.rows == 0) throw InputError("no observations to fit the encoder on");
  const auto t0 = std::chrono::steady_clock::now();
  const auto rows = sample_indices(obs.rows, static_cast<std::size_t>(config_.fit_rows),
                                   static_cast<std::uint64_t>(seed_) * 0x2545f4914f6cdd1dULL + 17);
  FitReport r = fit_rows(obs, rows, progress);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fitted_ = true;
  return r;
}

void Encoder::save(const fs::path& path) const {
  if (!fitted_) throw RunError("cannot save an encoder that is not fitted");
  Checkpoint c("encoder", kEncoderFormatVersion);
  c.set_meta("repr", encoder_kind_name(kind()));
  c.set_meta("config_toml", config::to_toml(EncoderConfigDoc{config_, seed_}, "skyrelay encoder config"));
  c.set_meta("input_dim", std::to_string(input_dim_));
  c.set_meta("latent_dim", std::to_string(latent_dim()));
  c.set_meta("layout_json", origin_.layout_json);
  c.set_meta("dataset_stamp_key", origin_.dataset_stamp_key);
  c.set_meta("dataset_stamp_json", origin_.dataset_stamp_json);
  write_state(c);
  c.write(path);
}

std::unique_ptr<Encoder> load_encoder(const fs::path& path) {
  const Checkpoint c = Checkpoint::read(path, "encoder", kEncoderFormatVersion);
  EncoderConfigDoc doc;
  config::parse_toml(doc, c.meta("config_toml"), path.string() + " (config_toml)");
  std::size_t dim = 0;
  try {
    dim = std::stoull(c.meta("input_dim"));
  } catch (const std::exception&) {
    throw InputError(path.string() + ": checkpoint entry input_dim is not a number");
  }
  validate_encoder_config(doc.config);
  auto e = make_encoder(doc.config, dim, doc.seed);
  e->read_state(c);
  e->fitted_ = true;
  e->origin_ = EncoderOrigin{c.meta("layout_json"), c.meta("dataset_stamp_key"), c.meta("dataset_stamp_json")};
  return e;
}

void check_encoder_layout(const Encoder& e, const std::string& checkpoint_name, const dataset::DatasetInfo& info) {
  if (info.observation_dim != e.input_dim())
    throw InputError(checkpoint_name + ": encoder expects observations of dimension " + std::to_string(e.input_dim()) +
                     ", " + info.path.string() + " has " + std::to_string(info.observation_dim));
  if (info.layout_json != e.origin().layout_json)
    throw InputError(checkpoint_name + ": encoder was fitted on another observation layout than " + info.path.string() +
                     "'s (same dimension, other channels or scaling)");
}

std::vector<float> encode_all(const Encoder& e, const HalfMatrix& obs, Progress* progress) {
  const std::size_t chunk = 2048, d = e.latent_dim();
  std::vector<float> out(obs.rows * d), buf(chunk * obs.cols);
  progress_begin(progress, "encoding the dataset", obs.rows);
  for (std::size_t first = 0; first < obs.rows; first += chunk) {
    const std::size_t n = std::min(chunk, obs.rows - first);
    obs.rows_to_float(first, n, buf.data());
    e.encode(buf.data(), n, out.data() + first * d);
    progress_advance(progress, n);
  }
  progress_end(progress);
  return out;
}

namespace {

using MatrixXd = Eigen::MatrixXd;
using RowMatrixF = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Raw observations, standardised per feature: z = (x - mean) / std over the fitting
/// rows; a feature with std < 1e-6 (a constant cell) keeps scale 1, and no other has a
/// scale below kMinRawScale.
class RawEncoder final : public Encoder {
 public:
  /// Least scale of a feature that varies over the fitting rows. The dataset stores every
  /// feature pre-scaled to about unit size (docs/dataset.md), so a spread below a hundredth of
  /// that, a feature that is nearly constant over the rows (a rarely visited cell), is taken
  /// as 0.01: a row outside them lands at most 100 per unit away, not beyond float16's range.
  static constexpr double kMinRawScale = 0.01;

  RawEncoder(const EncoderConfig& c, std::size_t dim, int seed) : Encoder(c, dim, seed), mean_(dim, 0.f), scale_(dim, 1.f) {}
  EncoderKind kind() const override { return EncoderKind::kRaw; }
  std::size_t latent_dim() const override { return input_dim(); }
  void encode(const float* in, std::size_t rows, float* out) const override {
    const std::size_t d = input_dim();
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t j = 0; j < d; ++j) out[r * d + j] = (in[r * d + j] - mean_[j]) * inv_[j];
  }
  double reconstruction_mse(const float*, std::size_t) const override { return 0.0; }

 protected:
  FitReport fit_rows(const HalfMatrix& obs, const std::vector<std::size_t>& rows, Progress* progress) override {
    const std::size_t d = input_dim();
    std::vector<double> sum(d, 0.0), sq(d, 0.0);
    std::vector<float> row(d);
    progress_begin(progress, "raw: feature statistics", rows.size());
    for (const std::size_t r : rows) {
      obs.rows_to_float(r, 1, row.data());
      for (std::size_t j = 0; j < d; ++j) {
        sum[j] += row[j];
        sq[j] += static_cast<double>(row[j]) * row[j];
      }
      progress_advance(progress, 1);
    }
    progress_end(progress);
    const double n = static_cast<double>(rows.size());
    for (std::size_t j = 0; j < d; ++j) {
      const double m = sum[j] / n, var = std::max(0.0, sq[j] / n - m * m), s = std::sqrt(var);
      mean_[j] = static_cast<float>(m);
      scale_[j] = s < 1e-6 ? 1.f : static_cast<float>(std::max(s, kMinRawScale));
    }
    set_inverse();
    FitReport rep;
    rep.reconstruction.push_back(0.0);
    return rep;
  }
  void write_state(Checkpoint& c) const override {
    const auto d = static_cast<std::int64_t>(input_dim());
    c.put_floats("mean", {d}, mean_.data());
    c.put_floats("scale", {d}, scale_.data());
  }
  void read_state(const Checkpoint& c) override {
    const auto d = static_cast<std::int64_t>(input_dim());
    mean_ = c.floats("mean", {d});
    scale_ = c.floats("scale", {d});
    set_inverse();
  }

 private:
  void set_inverse() {
    inv_.resize(scale_.size());
    for (std::size_t j = 0; j < scale_.size(); ++j) inv_[j] = 1.f / scale_[j];
  }
  std::vector<float> mean_, scale_, inv_;
};

/// Orthonormal basis of the columns of `a` (Householder QR, thin).
MatrixXd orthonormal_columns(const MatrixXd& a) {
  Eigen::HouseholderQR<MatrixXd> qr(a);
  return qr.householderQ() * MatrixXd::Identity(a.rows(), a.cols());
}

/// Principal components of a seeded sample of the fitting rows: z = (x - mean) V_k, and
/// with whitening divided by each component's standard deviation s_j / sqrt(M - 1).
/// V_k comes from a thin SVD (Eigen BDCSVD) of the centred sample when min(M, D) <=
/// max(4 (k + p), 512), else from a randomised SVD (Halko, Martinsson and Tropp 2011,
/// Alg. 4.4): k + p Gaussian directions, q power iterations with re-orthonormalisation.
/// Signs: each component's largest-magnitude entry is positive.
class PcaEncoder final : public Encoder {
 public:
  PcaEncoder(const EncoderConfig& c, std::size_t dim, int seed) : Encoder(c, dim, seed) {}
  EncoderKind kind() const override { return EncoderKind::kPca; }
  std::size_t latent_dim() const override { return static_cast<std::size_t>(config().latent_dim); }
  void encode(const float* in, std::size_t rows, float* out) const override {
    const auto d = static_cast<Eigen::Index>(input_dim()), k = static_cast<Eigen::Index>(latent_dim());
    Eigen::Map<const RowMatrixF> x(in, static_cast<Eigen::Index>(rows), d);
    Eigen::Map<RowMatrixF> z(out, static_cast<Eigen::Index>(rows), k);
    z.noalias() = (x.rowwise() - mean_.transpose()) * components_;
    for (Eigen::Index j = 0; j < k; ++j) z.col(j) *= inv_scale_(j);
  }
  double reconstruction_mse(const float* in, std::size_t rows) const override {
    const auto d = static_cast<Eigen::Index>(input_dim());
    Eigen::Map<const RowMatrixF> x(in, static_cast<Eigen::Index>(rows), d);
    const RowMatrixF centred = x.rowwise() - mean_.transpose();
    const RowMatrixF back = (centred * components_) * components_.transpose();
    return static_cast<double>((centred - back).squaredNorm()) / static_cast<double>(x.size());
  }
  /// Singular values of the centred sample, per component.
  [[nodiscard]] const Eigen::VectorXf& singular_values() const { return singular_; }

 protected:
  FitReport fit_rows(const HalfMatrix& obs, const std::vector<std::size_t>& rows, Progress* progress) override {
    const auto d = static_cast<Eigen::Index>(input_dim()), k = static_cast<Eigen::Index>(latent_dim());
    const std::vector<std::size_t> pick =
        sample_indices(rows.size(), static_cast<std::size_t>(config().pca_sample_rows), static_cast<std::uint64_t>(seed()) + 101);
    const auto m = static_cast<Eigen::Index>(pick.size());
    if (k > std::min(m, d))
      throw InputError("--latent " + std::to_string(k) + ": PCA needs at most min(rows, dimension) = " +
                       std::to_string(std::min(m, d)) + " components");
    progress_begin(progress, "pca: sample and SVD", 3);
    MatrixXd x(m, d);
    {
      std::vector<float> row(static_cast<std::size_t>(d));
      for (Eigen::Index i = 0; i < m; ++i) {
        obs.rows_to_float(rows[pick[static_cast<std::size_t>(i)]], 1, row.data());
        for (Eigen::Index j = 0; j < d; ++j) x(i, j) = row[static_cast<std::size_t>(j)];
      }
    }
    const Eigen::VectorXd mean = x.colwise().mean().transpose();
    x.rowwise() -= mean.transpose();
    progress_advance(progress, 1);
    MatrixXd v;           // d x k
    Eigen::VectorXd s;    // k
    const Eigen::Index l = std::min<Eigen::Index>(k + config().pca_oversampling, std::min(m, d));
    if (std::min(m, d) <= std::max<Eigen::Index>(4 * l, 512)) {
      Eigen::BDCSVD<MatrixXd> svd(x, Eigen::ComputeThinV);
      v = svd.matrixV().leftCols(k);
      s = svd.singularValues().head(k);
    } else {
      Rng rng(static_cast<std::uint64_t>(seed()) * 7919 + 3);
      MatrixXd omega(d, l);
      for (Eigen::Index j = 0; j < l; ++j)
        for (Eigen::Index i = 0; i < d; ++i) omega(i, j) = rng.normal();
      MatrixXd q = orthonormal_columns(x * omega);
      for (int it = 0; it < config().pca_power_iterations; ++it) {
        const MatrixXd w = orthonormal_columns(x.transpose() * q);
        q = orthonormal_columns(x * w);
      }
      const MatrixXd b = q.transpose() * x;  // l x d
      Eigen::BDCSVD<MatrixXd> svd(b, Eigen::ComputeThinV);
      v = svd.matrixV().leftCols(k);
      s = svd.singularValues().head(k);
    }
    progress_advance(progress, 1);
    for (Eigen::Index j = 0; j < k; ++j) {
      Eigen::Index at = 0;
      v.col(j).cwiseAbs().maxCoeff(&at);
      if (v(at, j) < 0) v.col(j) = -v.col(j);
    }
    mean_ = mean.cast<float>();
    components_ = v.cast<float>();
    singular_ = s.cast<float>();
    set_scale(m);
    FitReport rep;
    const double total = x.squaredNorm();
    rep.initial_reconstruction = total / static_cast<double>(x.size());
    rep.reconstruction.push_back(std::max(0.0, total - s.squaredNorm()) / static_cast<double>(x.size()));
    rep.final_reconstruction = rep.reconstruction.back();
    progress_advance(progress, 1);
    progress_end(progress);
    return rep;
  }
  void write_state(Checkpoint& c) const override {
    const auto d = static_cast<std::int64_t>(input_dim()), k = static_cast<std::int64_t>(latent_dim());
    c.put_floats("mean", {d}, mean_.data());
    const RowMatrixF comp = components_.transpose();  // k x d, row j = component j
    c.put_floats("components", {k, d}, comp.data());
    c.put_floats("singular_values", {k}, singular_.data());
    c.set_meta("pca_sample_rows_used", std::to_string(sample_rows_));
  }
  void read_state(const Checkpoint& c) override {
    const auto d = static_cast<std::int64_t>(input_dim()), k = static_cast<std::int64_t>(latent_dim());
    const auto mean = c.floats("mean", {d}), comp = c.floats("components", {k, d}), s = c.floats("singular_values", {k});
    mean_ = Eigen::Map<const Eigen::VectorXf>(mean.data(), d);
    components_ = Eigen::Map<const RowMatrixF>(comp.data(), k, d).transpose();
    singular_ = Eigen::Map<const Eigen::VectorXf>(s.data(), k);
    set_scale(static_cast<Eigen::Index>(std::stoll(c.meta("pca_sample_rows_used"))));
  }

 private:
  void set_scale(Eigen::Index m) {
    sample_rows_ = m;
    const auto k = static_cast<Eigen::Index>(latent_dim());
    inv_scale_ = Eigen::VectorXf::Ones(k);
    if (!config().pca_whiten) return;
    const double top = singular_.size() ? singular_(0) / std::sqrt(std::max<double>(1.0, static_cast<double>(m - 1))) : 0;
    for (Eigen::Index j = 0; j < k; ++j) {
      const double sd = singular_(j) / std::sqrt(std::max<double>(1.0, static_cast<double>(m - 1)));
      inv_scale_(j) = sd > 1e-6 * top && sd > 0 ? static_cast<float>(1.0 / sd) : 1.f;
    }
  }
  Eigen::VectorXf mean_, singular_, inv_scale_;
  Eigen::MatrixXf components_;  // d x k
  Eigen::Index sample_rows_ = 0;
};

}  // namespace

std::unique_ptr<Encoder> make_encoder(const EncoderConfig& c, std::size_t input_dim, int seed) {
  validate_encoder_config(c);
  if (input_dim == 0) throw InputError("encoder input dimension must be > 0");
  switch (parse_encoder_kind(c.repr)) {
    case EncoderKind::kRaw: return std::make_unique<RawEncoder>(c, input_dim, seed);
    case EncoderKind::kPca: return std::make_unique<PcaEncoder>(c, input_dim, seed);
    case EncoderKind::kAe: return detail::make_neural_encoder(EncoderKind::kAe, c, input_dim, seed);
    case EncoderKind::kVae: return detail::make_neural_encoder(EncoderKind::kVae, c, input_dim, seed);
  }
  throw InputError("unknown representation");
}

}  // namespace skyrelay::encoders

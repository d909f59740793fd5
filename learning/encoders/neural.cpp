// The libtorch representations: an autoencoder (AE) and a variational autoencoder (VAE,
// Kingma and Welling 2014), MLPs over the flattened observation. Trained with Adam on
// minibatches of the fitting rows, converted from float16 per batch.
#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "encoders/neural.h"
#include "encoders/random.h"

namespace skyrelay::encoders::detail {
namespace {

/// Encoder MLP in -> h_1 -> ... -> h_n (ReLU), a mean head (and for the VAE a log-variance
/// head) h_n -> d_z; decoder d_z -> h_n -> ... -> h_1 (ReLU) -> in (linear output).
struct AutoencoderNetImpl : torch::nn::Module {
  AutoencoderNetImpl(std::int64_t in, const std::vector<int>& hidden, std::int64_t latent, bool variational) {
    std::int64_t w = in;
    for (const int h : hidden) {
      encoder->push_back(torch::nn::Linear(w, h));
      encoder->push_back(torch::nn::ReLU());
      w = h;
    }
    mean_head = torch::nn::Linear(w, latent);
    if (variational) logvar_head = register_module("logvar_head", torch::nn::Linear(w, latent));
    std::int64_t v = latent;
    for (auto it = hidden.rbegin(); it != hidden.rend(); ++it) {
      decoder->push_back(torch::nn::Linear(v, *it));
      decoder->push_back(torch::nn::ReLU());
      v = *it;
    }
    decoder->push_back(torch::nn::Linear(v, in));
    register_module("encoder", encoder);
    register_module("mean_head", mean_head);
    register_module("decoder", decoder);
  }
  torch::nn::Sequential encoder, decoder;
  torch::nn::Linear mean_head{nullptr}, logvar_head{nullptr};
};
TORCH_MODULE(AutoencoderNet);

/// Log-variances are clamped to [-20, 10] before exp, so a wild early step cannot overflow.
constexpr double kLogVarMin = -20.0, kLogVarMax = 10.0;

class NeuralEncoder final : public Encoder {
 public:
  NeuralEncoder(EncoderKind kind, const EncoderConfig& c, std::size_t dim, int seed)
      : Encoder(c, dim, seed), kind_(kind), hidden_(parse_hidden_units(c.hidden_units)) {
    torch::manual_seed(static_cast<std::uint64_t>(seed));
    net_ = AutoencoderNet(static_cast<std::int64_t>(dim), hidden_, c.latent_dim, kind == EncoderKind::kVae);
    net_->eval();
    latent_mean_.assign(static_cast<std::size_t>(c.latent_dim), 0.f);
    latent_scale_.assign(static_cast<std::size_t>(c.latent_dim), 1.f);
  }
  EncoderKind kind() const override { return kind_; }
  std::size_t latent_dim() const override { return static_cast<std::size_t>(config().latent_dim); }

  void encode(const float* in, std::size_t rows, float* out) const override {
    torch::NoGradGuard no_grad;
    const auto x = torch::from_blob(const_cast<float*>(in), {static_cast<std::int64_t>(rows), static_cast<std::int64_t>(input_dim())});
    const torch::Tensor z = net_->mean_head(net_->encoder->forward(x)).contiguous();
    const float* zp = z.data_ptr<float>();
    const std::size_t k = latent_dim();
    for (std::size_t r = 0; r < rows; ++r)
      for (std::size_t j = 0; j < k; ++j) out[r * k + j] = (zp[r * k + j] - latent_mean_[j]) / latent_scale_[j];
  }

  double reconstruction_mse(const float* in, std::size_t rows) const override {
    torch::NoGradGuard no_grad;
    const auto x = torch::from_blob(const_cast<float*>(in), {static_cast<std::int64_t>(rows), static_cast<std::int64_t>(input_dim())});
    const torch::Tensor xh = net_->decoder->forward(net_->mean_head(net_->encoder->forward(x)));
    return (xh - x).pow(2).mean().item<double>();
  }

 protected:
  FitReport fit_rows(const HalfMatrix& obs, const std::vector<std::size_t>& rows, Progress* progress) override {
    const EncoderConfig& c = config();
    const bool vae = kind_ == EncoderKind::kVae;
    const auto d = static_cast<std::int64_t>(input_dim());
    const std::size_t n = rows.size(), bs = std::min<std::size_t>(static_cast<std::size_t>(c.batch_size), n);
    const std::size_t batches = (n + bs - 1) / bs;
    torch::manual_seed(static_cast<std::uint64_t>(seed()) + 1);  // the VAE's reparameterisation noise
    torch::optim::Adam opt(net_->parameters(), torch::optim::AdamOptions(c.learning_rate));
    std::vector<float> buf(bs * input_dim());
    FitReport rep;
    // Reconstruction before and after training, from the latent mean, on one seeded sample
    // of up to 2048 fitting rows (the first rows would be the first few episodes only).
    std::vector<float> probe;
    std::size_t probe_rows = 0;
    {
      std::vector<std::size_t> pick = rows;
      Rng pick_rng(static_cast<std::uint64_t>(seed()) * 0x9e3779b97f4a7c15ULL + 11);
      probe_rows = std::min<std::size_t>(n, 2048);
      for (std::size_t i = 0; i < probe_rows; ++i) std::swap(pick[i], pick[i + pick_rng.below(n - i)]);
      probe.resize(probe_rows * input_dim());
      obs.gather(pick.data(), probe_rows, probe.data());
      rep.initial_reconstruction = reconstruction_mse(probe.data(), probe_rows);
    }
    std::vector<std::size_t> order = rows;
    Rng rng(static_cast<std::uint64_t>(seed()) * 0x9e3779b97f4a7c15ULL + 5);
    net_->train();
    progress_begin(progress, vae ? "vae: training" : "ae: training", static_cast<std::size_t>(c.epochs) * batches);
    for (int epoch = 0; epoch < c.epochs; ++epoch) {
      for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
      double sum_loss = 0, sum_recon = 0, sum_kl = 0;
      for (std::size_t b = 0; b < batches; ++b) {
        const std::size_t first = b * bs, m = std::min(bs, n - first);
        obs.gather(order.data() + first, m, buf.data());
        const torch::Tensor x = torch::from_blob(buf.data(), {static_cast<std::int64_t>(m), d});
        const torch::Tensor h = net_->encoder->forward(x);
        const torch::Tensor mu = net_->mean_head(h);
        torch::Tensor z = mu, kl;
        if (vae) {
          const torch::Tensor logvar = net_->logvar_head(h).clamp(kLogVarMin, kLogVarMax);
          z = mu + torch::exp(0.5 * logvar) * torch::randn_like(mu);
          // KL(N(mu, sigma^2) || N(0, I)) summed over the latent, averaged over the batch.
          kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum(1).mean();
        }
        // Squared error summed over the observation, averaged over the batch.
        const torch::Tensor recon = (net_->decoder->forward(z) - x).pow(2).sum(1).mean();
        const torch::Tensor loss = vae ? recon + c.beta_kl * kl : recon;
        opt.zero_grad();
        loss.backward();
        opt.step();
        sum_loss += loss.item<double>();
        sum_recon += recon.item<double>() / static_cast<double>(d);
        if (vae) sum_kl += kl.item<double>();
        progress_advance(progress, 1);
      }
      const double nb = static_cast<double>(batches);
      rep.loss.push_back(sum_loss / nb);
      rep.reconstruction.push_back(sum_recon / nb);
      if (vae) rep.kl.push_back(sum_kl / nb);
    }
    progress_end(progress);
    net_->eval();
    rep.final_reconstruction = reconstruction_mse(probe.data(), probe_rows);
    if (!vae) standardise_latents(obs, rows);
    return rep;
  }

  void write_state(Checkpoint& c) const override {
    for (const auto& p : net_->named_parameters()) {
      const torch::Tensor t = p.value().detach().contiguous();
      c.put_floats("net/" + p.key(), t.sizes().vec(), t.data_ptr<float>());
    }
    const auto k = static_cast<std::int64_t>(latent_dim());
    c.put_floats("latent_mean", {k}, latent_mean_.data());
    c.put_floats("latent_scale", {k}, latent_scale_.data());
  }
  void read_state(const Checkpoint& c) override {
    torch::NoGradGuard no_grad;
    for (auto& p : net_->named_parameters()) {
      const auto v = c.floats("net/" + p.key(), p.value().sizes().vec());
      p.value().copy_(torch::from_blob(const_cast<float*>(v.data()), p.value().sizes()));
    }
    const auto k = static_cast<std::int64_t>(latent_dim());
    latent_mean_ = c.floats("latent_mean", {k});
    latent_scale_ = c.floats("latent_scale", {k});
  }

 private:
  /// AE latents have no prior: each coordinate is standardised over the fitting rows, so
  /// CQL sees unit-scale inputs as it does for the other representations.
  void standardise_latents(const HalfMatrix& obs, const std::vector<std::size_t>& rows) {
    const std::size_t k = latent_dim(), chunk = 2048;
    std::vector<double> sum(k, 0.0), sq(k, 0.0);
    std::vector<float> buf(chunk * input_dim()), z(chunk * k);
    for (std::size_t first = 0; first < rows.size(); first += chunk) {
      const std::size_t m = std::min(chunk, rows.size() - first);
      obs.gather(rows.data() + first, m, buf.data());
      encode(buf.data(), m, z.data());  // still identity-scaled
      for (std::size_t r = 0; r < m; ++r)
        for (std::size_t j = 0; j < k; ++j) {
          sum[j] += z[r * k + j];
          sq[j] += static_cast<double>(z[r * k + j]) * z[r * k + j];
        }
    }
    const double n = static_cast<double>(rows.size());
    for (std::size_t j = 0; j < k; ++j) {
      const double m = sum[j] / n, s = std::sqrt(std::max(0.0, sq[j] / n - m * m));
      latent_mean_[j] = static_cast<float>(m);
      latent_scale_[j] = s < 1e-6 ? 1.f : static_cast<float>(s);
    }
  }

  EncoderKind kind_;
  std::vector<int> hidden_;
  mutable AutoencoderNet net_{nullptr};  // forward is not const in libtorch; encode never changes it
  std::vector<float> latent_mean_, latent_scale_;
};

}  // namespace

std::unique_ptr<Encoder> make_neural_encoder(EncoderKind kind, const EncoderConfig& c, std::size_t input_dim, int seed) {
  return std::make_unique<NeuralEncoder>(kind, c, input_dim, seed);
}

}  // namespace skyrelay::encoders::detail

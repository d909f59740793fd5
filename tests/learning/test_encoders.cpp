// The representations (learning/encoders): raw standardisation, PCA on exactly low-rank
// data (thin and randomised SVD), AE and VAE on a small real dataset, checkpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/provenance.h"
#include "encoders/checkpoint.h"
#include "encoders/encoder.h"
#include "encoders/random.h"
#include "learning_fixtures.h"

namespace skyrelay::encoders {
namespace {
namespace fs = std::filesystem;

/// rows x cols matrix of rank `rank` plus a per-column offset, as float16 (values kept
/// small so the float16 rounding is exact enough: the test reads back the rounded values).
HalfMatrix low_rank(std::size_t rows, std::size_t cols, std::size_t rank, std::uint64_t seed, std::vector<float>* dense) {
  Rng rng(seed);
  std::vector<double> a(rows * rank), b(rank * cols), off(cols);
  for (auto& v : a) v = rng.normal();
  for (auto& v : b) v = rng.normal() * 0.5;
  for (auto& v : off) v = rng.uniform();
  HalfMatrix m{rows, cols, std::vector<std::uint16_t>(rows * cols)};
  std::vector<float> x(rows * cols);
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t j = 0; j < cols; ++j) {
      double v = off[j];
      for (std::size_t k = 0; k < rank; ++k) v += a[i * rank + k] * b[k * cols + j];
      x[i * cols + j] = static_cast<float>(v);
    }
  floats_to_halves(x.data(), x.size(), m.bits.data());
  if (dense) {
    dense->resize(x.size());
    halves_to_floats(m.bits.data(), x.size(), dense->data());
  }
  return m;
}

TEST(Raw, StandardisesEveryFeature) {
  std::vector<float> x;
  const HalfMatrix m = low_rank(300, 20, 3, 1, &x);
  EncoderConfig c;
  c.repr = "raw";
  auto e = make_encoder(c, 20, 1);
  e->fit(m);
  ASSERT_EQ(e->latent_dim(), 20u);
  std::vector<float> z(x.size());
  e->encode(x.data(), 300, z.data());
  for (std::size_t j = 0; j < 20; ++j) {
    double s = 0, sq = 0;
    for (std::size_t i = 0; i < 300; ++i) {
      s += z[i * 20 + j];
      sq += z[i * 20 + j] * z[i * 20 + j];
    }
    EXPECT_NEAR(s / 300, 0.0, 1e-4);
    EXPECT_NEAR(sq / 300, 1.0, 1e-3);
  }
}

TEST(Raw, NearlyConstantFeaturesKeepRowsOutsideTheFitInRange) {
  // Column 0 is constant (scale 1); column 1 is 0 but on one row of 400 (std 0.0031, taken
  // as 0.01), so a row at 1 there lands about 100 away, not at 320.
  constexpr std::size_t rows = 400;
  std::vector<float> x(rows * 2, 0.0f);
  for (std::size_t i = 0; i < rows; ++i) x[2 * i] = 0.5f;
  x[1] = 0.0625f;
  HalfMatrix m{rows, 2, std::vector<std::uint16_t>(rows * 2)};
  floats_to_halves(x.data(), x.size(), m.bits.data());
  EncoderConfig c;
  c.repr = "raw";
  auto e = make_encoder(c, 2, 1);
  e->fit(m);
  const float outside[2] = {1.5f, 1.0f};
  float z[2];
  e->encode(outside, 1, z);
  EXPECT_FLOAT_EQ(z[0], 1.0f);
  EXPECT_NEAR(z[1], (1.0 - 0.0625 / rows) / 0.01, 1e-3);
}

/// PCA of rank `k` on exactly rank-r data: reconstruction error ~0 at k = r, > 0 below.
void check_low_rank(std::size_t rows, std::size_t cols, std::size_t rank) {
  std::vector<float> x;
  const HalfMatrix m = low_rank(rows, cols, rank, 2, &x);
  // float16 rounding of the entries adds a full-rank error of about 1e-3 relative; it is
  // what bounds "exactly" here.
  EncoderConfig c;
  c.repr = "pca";
  c.latent_dim = static_cast<int>(rank);
  auto e = make_encoder(c, cols, 1);
  const FitReport r = e->fit(m);
  const double at_rank = e->reconstruction_mse(x.data(), rows);
  c.latent_dim = static_cast<int>(rank) - 2;
  auto below = make_encoder(c, cols, 1);
  below->fit(m);
  const double under = below->reconstruction_mse(x.data(), rows);
  std::printf("pca %zux%zu rank %zu: mse at rank %.3g, at rank-2 %.3g, variance %.3g\n", rows, cols, rank, at_rank, under,
              r.initial_reconstruction);
  EXPECT_LT(at_rank, 1e-6 * r.initial_reconstruction);
  EXPECT_GT(under, 1e-2 * r.initial_reconstruction);
  // Whitened scores have unit variance.
  std::vector<float> z(rows * rank);
  e->encode(x.data(), rows, z.data());
  double sq = 0;
  for (std::size_t i = 0; i < rows; ++i) sq += z[i * rank] * z[i * rank];
  EXPECT_NEAR(sq / static_cast<double>(rows - 1), 1.0, 1e-3);
}

TEST(Pca, RecoversExactlyLowRankDataWithTheThinSvd) { check_low_rank(200, 60, 5); }
TEST(Pca, RecoversExactlyLowRankDataWithTheRandomisedSvd) { check_low_rank(1500, 700, 8); }

TEST(Pca, TooManyComponentsIsAnInputError) {
  const HalfMatrix m = low_rank(10, 6, 2, 3, nullptr);
  EncoderConfig c;
  c.repr = "pca";
  c.latent_dim = 8;
  auto e = make_encoder(c, 6, 1);
  EXPECT_THROW(e->fit(m), InputError);
}

TEST(EncoderConfig, BadValuesAreInputErrors) {
  EncoderConfig c;
  c.repr = "foo";
  EXPECT_THROW(validate_encoder_config(c), InputError);
  c.repr = "pca";
  c.latent_dim = 0;
  EXPECT_THROW(validate_encoder_config(c), InputError);
  c.latent_dim = 64;
  c.hidden_units = "512,x";
  EXPECT_THROW(validate_encoder_config(c), InputError);
}

class RealData : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { data_ = new OfflineData(read_offline_data(test::small_dataset())); }
  static void TearDownTestSuite() { delete data_; }
  static OfflineData* data_;
};
OfflineData* RealData::data_ = nullptr;

struct NeuralResult {
  FitReport fit;
  double before = 0, after = 0;
  std::vector<float> z;
};

NeuralResult fit_neural(const OfflineData& d, const std::string& repr, int epochs) {
  EncoderConfig c;
  c.repr = repr;
  c.latent_dim = 32;
  c.epochs = epochs;
  c.batch_size = 64;
  c.hidden_units = "256,128";  // smaller than the default 512,256: keeps the suite fast
  auto e = make_encoder(c, d.observations.cols, 5);
  NeuralResult r;
  const std::size_t n = d.observations.rows;
  std::vector<float> x(n * d.observations.cols);
  d.observations.rows_to_float(0, n, x.data());
  r.before = e->reconstruction_mse(x.data(), n);
  r.fit = e->fit(d.observations);
  r.after = e->reconstruction_mse(x.data(), n);
  r.z.resize(n * 32);
  e->encode(x.data(), n, r.z.data());
  return r;
}

TEST_F(RealData, DatasetHasTheDefaultObservation) {
  EXPECT_EQ(data_->observations.rows, 1200u);
  EXPECT_EQ(data_->observations.cols, 5136u);
}

TEST_F(RealData, AutoencoderLowersTheReconstructionError) {
  const NeuralResult r = fit_neural(*data_, "ae", 5);
  std::printf("ae: reconstruction MSE %.4g -> %.4g (per epoch: first %.4g, last %.4g)\n", r.before, r.after,
              r.fit.reconstruction.front(), r.fit.reconstruction.back());
  EXPECT_LT(r.after, 0.5 * r.before);
  EXPECT_LT(r.fit.reconstruction.back(), r.fit.reconstruction.front());
  // The fit's own before/after figures are the mean-latent error on one sample of rows (here
  // all 1200), so the after figure is the trained encoder's on them.
  EXPECT_NEAR(r.fit.initial_reconstruction, r.before, 1e-4 * r.before);
  EXPECT_NEAR(r.fit.final_reconstruction, r.after, 1e-4 * r.after);
}

TEST_F(RealData, VaeLowersTheReconstructionErrorWithFiniteKlAndRoughlyStandardLatents) {
  const NeuralResult r = fit_neural(*data_, "vae", 5);
  const std::size_t n = data_->observations.rows;
  double worst_mean = 0, min_sd = 1e30, max_sd = 0;
  for (std::size_t j = 0; j < 32; ++j) {
    double s = 0, sq = 0;
    for (std::size_t i = 0; i < n; ++i) {
      s += r.z[i * 32 + j];
      sq += r.z[i * 32 + j] * r.z[i * 32 + j];
    }
    const double m = s / n, sd = std::sqrt(std::max(0.0, sq / n - m * m));
    worst_mean = std::max(worst_mean, std::abs(m));
    min_sd = std::min(min_sd, sd);
    max_sd = std::max(max_sd, sd);
  }
  std::printf("vae: reconstruction MSE %.4g -> %.4g, KL per row %.4g -> %.4g, latent means |m| <= %.3g, sd %.3g..%.3g\n",
              r.before, r.after, r.fit.kl.front(), r.fit.kl.back(), worst_mean, min_sd, max_sd);
  EXPECT_LT(r.after, 0.5 * r.before);
  for (const double k : r.fit.kl) EXPECT_TRUE(std::isfinite(k));
  EXPECT_LT(worst_mean, 1.0);
  EXPECT_LT(max_sd, 2.0);
}

TEST_F(RealData, NeuralFitsAreDeterministic) {
  const NeuralResult a = fit_neural(*data_, "vae", 1), b = fit_neural(*data_, "vae", 1);
  EXPECT_EQ(a.fit.loss, b.fit.loss);
  EXPECT_EQ(a.z, b.z);
}

// The payload's checksum does not cover the header: a section whose byte count disagrees
// with its shape (the JSON still valid, the checksum still right) is refused on reading,
// before any caller copies shape-many values out of it.
TEST(Checkpoint, RefusesASectionWhoseBytesDisagreeWithItsShape) {
  test::TempDir dir;
  Checkpoint c("test", 1);
  const std::vector<float> v(27, 0.5f);
  c.put_floats("out.bias", {27}, v.data());
  const fs::path p = dir / "c.ckpt";
  c.write(p);
  EXPECT_EQ(Checkpoint::read(p, "test", 1).floats("out.bias", {27}), v);
  std::string bytes;
  {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream all;
    all << in.rdbuf();
    bytes = all.str();
  }
  for (const auto& [from, to] : {std::pair{std::string("\"bytes\":108"), std::string("\"bytes\":  0")},
                                 std::pair{std::string("\"shape\":[27]"), std::string("\"shape\":[28]")},
                                 std::pair{std::string("\"shape\":[27]"), std::string("\"shape\":[-1]")}}) {
    std::string edited = bytes;
    const auto at = edited.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    edited.replace(at, from.size(), to);
    const fs::path q = dir / "edited.ckpt";
    std::ofstream(q, std::ios::binary) << edited;
    try {
      (void)Checkpoint::read(q, "test", 1);
      ADD_FAILURE() << "no error for " << to;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("section 'out.bias'"), std::string::npos) << e.what();
    }
  }
}

// The dataset's stamp (what resumes and the encoded-dataset cache compare) records the
// writer's version from the file, not the reading build's software id, which changes with
// every rebuild of the engine's sources.
TEST_F(RealData, DatasetStampDoesNotDependOnTheReadingBuild) {
  const Provenance p = dataset_stamp(data_->info);
  EXPECT_EQ(p.software(), "skyrelay " + data_->info.skyrelay_version);
  EXPECT_NE(p.software(), software_id());
  EXPECT_EQ(p.key(), dataset_stamp(data_->info).key());
}

TEST_F(RealData, CheckpointRoundTripsAndRejectsBadFiles) {
  test::TempDir dir;
  for (const char* repr : {"raw", "pca", "ae"}) {
    EncoderConfig c;
    c.repr = repr;
    c.latent_dim = 16;
    c.epochs = 1;
    auto e = make_encoder(c, data_->observations.cols, 2);
    e->fit(data_->observations);
    e->set_origin({data_->info.layout_json, "k", "{}"});
    const fs::path p = dir / (std::string(repr) + ".ckpt");
    e->save(p);
    auto back = load_encoder(p);
    ASSERT_EQ(back->latent_dim(), e->latent_dim());
    std::vector<float> x(4 * data_->observations.cols), z1(4 * e->latent_dim()), z2(z1.size());
    data_->observations.rows_to_float(10, 4, x.data());
    e->encode(x.data(), 4, z1.data());
    back->encode(x.data(), 4, z2.data());
    EXPECT_EQ(z1, z2) << repr;
    EXPECT_NO_THROW(check_encoder_layout(*back, p.string(), data_->info));
    // Truncated.
    const auto size = fs::file_size(p);
    fs::copy_file(p, dir / "t.ckpt", fs::copy_options::overwrite_existing);
    fs::resize_file(dir / "t.ckpt", size - 7);
    EXPECT_THROW(load_encoder(dir / "t.ckpt"), InputError);
  }
  dataset::DatasetInfo other = data_->info;
  other.observation_dim = 1296;
  auto e = load_encoder(dir / "raw.ckpt");
  try {
    check_encoder_layout(*e, "raw.ckpt", other);
    ADD_FAILURE() << "no error for another observation dimension";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("expects observations of dimension 5136"), std::string::npos) << err.what();
  }
  EXPECT_THROW(load_encoder(dir / "missing.ckpt"), InputError);
}

}  // namespace
}  // namespace skyrelay::encoders

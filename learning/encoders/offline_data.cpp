#include "encoders/offline_data.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "dataset/float16.h"
#include "dataset/hdf5_file.h"

namespace skyrelay::encoders {
namespace h5 = dataset::h5;

namespace {

__attribute__((target("f16c,avx"))) void halves_to_floats_f16c(const std::uint16_t* in, std::size_t n, float* out) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i))));
  for (; i < n; ++i) out[i] = dataset::float_from_half(in[i]);
}

bool has_f16c() {
  static const bool yes = __builtin_cpu_supports("f16c") && __builtin_cpu_supports("avx");
  return yes;
}

}  // namespace

void halves_to_floats(const std::uint16_t* in, std::size_t n, float* out) {
  if (has_f16c()) return halves_to_floats_f16c(in, n, out);
  for (std::size_t i = 0; i < n; ++i) out[i] = dataset::float_from_half(in[i]);
}

void floats_to_halves(const float* in, std::size_t n, std::uint16_t* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = dataset::half_from_float(in[i]);
}

void HalfMatrix::rows_to_float(std::size_t first, std::size_t n, float* out) const {
  halves_to_floats(bits.data() + first * cols, n * cols, out);
}

void HalfMatrix::gather(const std::size_t* index, std::size_t count, float* out) const {
  for (std::size_t k = 0; k < count; ++k) halves_to_floats(bits.data() + index[k] * cols, cols, out + k * cols);
}

OfflineData read_offline_data(const std::filesystem::path& path, Progress* progress) {
  OfflineData d;
  d.info = dataset::read_dataset_info(path);
  const std::size_t n = static_cast<std::size_t>(d.info.transitions), dim = d.info.observation_dim;
  h5::File f = h5::File::open(path, false);
  h5::Id f16 = h5::float16_type(), boolean = h5::bool_type();
  auto column = [&](const char* name, hid_t type, std::vector<hsize_t> inner) {
    return h5::Column::open(f, h5::ColumnSpec{name, type, std::move(inner), 1, 0});
  };
  d.actions.resize(n);
  d.rewards.resize(n);
  d.terminals.resize(n);
  d.timeouts.resize(n);
  d.episode.resize(n);
  column("actions", H5T_STD_U8LE, {}).read_rows(0, n, H5T_NATIVE_UINT8, d.actions.data());
  column("rewards", H5T_IEEE_F32LE, {}).read_rows(0, n, H5T_NATIVE_FLOAT, d.rewards.data());
  column("terminals", boolean.get(), {}).read_rows(0, n, boolean.get(), d.terminals.data());
  column("timeouts", boolean.get(), {}).read_rows(0, n, boolean.get(), d.timeouts.data());
  column("infos/episode", H5T_STD_I32LE, {}).read_rows(0, n, H5T_NATIVE_INT32, d.episode.data());
  for (std::size_t i = 0; i < n; ++i) {
    if (d.actions[i] >= 27) throw InputError(path.string() + ": actions[" + std::to_string(i) + "] = " +
                                             std::to_string(d.actions[i]) + ", expected 0..26");
    if (!std::isfinite(d.rewards[i]))
      throw InputError(path.string() + ": rewards[" + std::to_string(i) + "] = " + config::number_text(d.rewards[i]) +
                       ", expected a finite number");
    if (d.rewards[i] < 0.0f || d.rewards[i] > 1.0f)  // as the dataset writer checks
      throw InputError(path.string() + ": rewards[" + std::to_string(i) + "] = " + config::number_text(d.rewards[i]) +
                       ", expected 0..1 (the users served over the bound N*)");
  }
  d.observations.rows = n;
  d.observations.cols = dim;
  d.observations.bits.resize(n * dim);
  const h5::Column obs = column("observations", f16.get(), {dim});
  const std::size_t chunk = std::max<std::size_t>(1, (64u << 20) / (2 * dim));  // about 64 MB per read
  progress_begin(progress, "reading observations", n);
  for (std::size_t first = 0; first < n; first += chunk) {
    const std::size_t k = std::min(chunk, n - first);
    const std::uint16_t* bits = d.observations.bits.data() + first * dim;
    obs.read_rows(first, k, f16.get(), d.observations.bits.data() + first * dim);
    // float16 NaN and inf have every exponent bit set; NaN would reach the loss as NaN.
    bool any = false;
    for (std::size_t j = 0; j < k * dim; ++j) any |= (bits[j] & 0x7C00u) == 0x7C00u;
    if (any)
      for (std::size_t j = 0; j < k * dim; ++j)
        if ((bits[j] & 0x7C00u) == 0x7C00u)
          throw InputError(path.string() + ": observations row " + std::to_string(first + j / dim) + ", feature " +
                           std::to_string(j % dim) + " is " + ((bits[j] & 0x03FFu) ? "NaN" : "infinite") +
                           ", expected a finite number");
    progress_advance(progress, k);
  }
  progress_end(progress);
  return d;
}

Provenance dataset_stamp(const dataset::DatasetInfo& info) {
  // The dataset as its writer recorded it (its own stamp, with the writer's build, is in
  // provenance_json): the key must not change with the build that reads it, or every
  // rebuild would refuse to resume a run.
  Provenance p(std::string(dataset::kDatasetFormatName) + " " + std::to_string(info.format_version),
               "skyrelay " + info.skyrelay_version);
  p.add_text("config", info.config_toml);
  p.add_text("observation_layout", info.layout_json);
  p.add_text("provenance", info.provenance_json);
  p.add_text("transitions", std::to_string(info.transitions));
  return p;
}

}  // namespace skyrelay::encoders

#include "dataset/hdf5_file.h"

#include <mutex>
#include <numeric>

#include "core/error.h"

namespace skyrelay::dataset::h5 {
namespace {

std::string where(const std::filesystem::path& file, const std::string& what) {
  std::string msg = file.string() + ": " + what;
  const std::string e = last_error();
  if (!e.empty()) msg += " (" + e + ")";
  return msg;
}

[[noreturn]] void write_failed(const std::filesystem::path& file, const std::string& what) {
  throw RunError(where(file, what));
}

herr_t collect(unsigned n, const H5E_error2_t* err, void* out) {
  // The stack is walked from the innermost error outwards: keep the first.
  auto* s = static_cast<std::string*>(out);
  if (n == 0 && err && err->desc) *s = err->desc;
  return 0;
}

}  // namespace

Id& Id::operator=(Id&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    closer_ = o.closer_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

bool Id::reset() {
  bool ok = true;
  if (id_ >= 0 && closer_) ok = closer_(id_) >= 0;
  id_ = H5I_INVALID_HID;
  return ok;
}

void silence_errors() {
  static std::once_flag once;
  std::call_once(once, [] {
    // No library clean-up at exit: HDF5 1.10 crashes there (H5F__close_cb) when a file's
    // close failed on a write error. Every file is closed, and synced, explicitly.
    H5dont_atexit();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  });
}

std::string last_error() {
  std::string s;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &s);
  // The sec2 driver reports "... errno = 27, error message = 'File too large', ...".
  const std::string key = "error message = '";
  if (const auto p = s.find(key); p != std::string::npos) {
    const auto q = s.find('\'', p + key.size());
    if (q != std::string::npos) return s.substr(p + key.size(), q - p - key.size());
  }
  return s;
}

Id float16_type() {
  // The layout h5py uses for numpy float16: sign bit 15, exponent bits 10-14 (bias 15),
  // mantissa bits 0-9, implied leading one.
  Id t(H5Tcopy(H5T_IEEE_F32LE), H5Tclose);
  H5Tset_fields(t.get(), 15, 10, 5, 0, 10);
  H5Tset_size(t.get(), 2);
  H5Tset_ebias(t.get(), 15);
  return t;
}

Id bool_type() {
  Id t(H5Tenum_create(H5T_NATIVE_INT8), H5Tclose);
  const std::int8_t f = 0, v = 1;
  H5Tenum_insert(t.get(), "FALSE", &f);
  H5Tenum_insert(t.get(), "TRUE", &v);
  return t;
}

Id utf8_string_type() {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

File File::create(const std::filesystem::path& path) {
  silence_errors();
  File f;
  f.path_ = path;
  Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_link_creation_order(fcpl.get(), H5P_CRT_ORDER_TRACKED);
  f.id_ = Id(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose);
  if (!f.id_.valid()) write_failed(path, "cannot create HDF5 file");
  return f;
}

File File::open(const std::filesystem::path& path, bool write) {
  silence_errors();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string() + ": is a folder, expected a dataset file");
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path.string() + ": file not found");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(path.string() + ": not a skyrelay dataset (not an HDF5 file)");
  File f;
  f.path_ = path;
  f.id_ = Id(H5Fopen(path.c_str(), write ? H5F_ACC_RDWR : H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.id_.valid()) throw InputError(where(path, "truncated or corrupt HDF5 file"));
  return f;
}

void File::flush() {
  if (H5Fflush(id_.get(), H5F_SCOPE_GLOBAL) < 0) write_failed(path_, "write failed");
}

void File::close() {
  if (id_.valid() && !id_.reset()) write_failed(path_, "write failed");
}

void File::set_string_attr(const std::string& name, const std::string& value) {
  const Id type = utf8_string_type();
  if (H5Aexists(id_.get(), name.c_str()) > 0) H5Adelete(id_.get(), name.c_str());
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(id_.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = value.c_str();
  if (!a.valid() || H5Awrite(a.get(), type.get(), &p) < 0) write_failed(path_, "cannot write attribute " + name);
}

void File::set_int_attr(const std::string& name, std::int64_t value) {
  Id a;
  if (H5Aexists(id_.get(), name.c_str()) > 0) {
    a = Id(H5Aopen(id_.get(), name.c_str(), H5P_DEFAULT), H5Aclose);
  } else {
    Id space(H5Screate(H5S_SCALAR), H5Sclose);
    a = Id(H5Acreate2(id_.get(), name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  }
  if (!a.valid() || H5Awrite(a.get(), H5T_NATIVE_INT64, &value) < 0) write_failed(path_, "cannot write attribute " + name);
}

bool File::has_attr(const std::string& name) const { return H5Aexists(id_.get(), name.c_str()) > 0; }

bool File::has_link(const std::string& name) const {
  // Checks each component, as H5Lexists requires.
  std::size_t pos = 0;
  while (true) {
    pos = name.find('/', pos + 1);
    const std::string part = name.substr(0, pos);
    if (H5Lexists(id_.get(), part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

std::string File::string_attr(const std::string& name) const {
  Id a(H5Aopen(id_.get(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) throw InputError(path_.string() + ": attribute '" + name + "' missing");
  Id ftype(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(ftype.get()) != H5T_STRING || H5Tis_variable_str(ftype.get()) <= 0)
    throw InputError(path_.string() + ": attribute '" + name + "' is not a string");
  const Id type = utf8_string_type();
  char* p = nullptr;
  if (H5Aread(a.get(), type.get(), &p) < 0 || !p) throw InputError(where(path_, "cannot read attribute " + name));
  std::string s(p);
  H5free_memory(p);
  return s;
}

std::int64_t File::int_attr(const std::string& name) const {
  Id a(H5Aopen(id_.get(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!a.valid()) throw InputError(path_.string() + ": attribute '" + name + "' missing");
  Id ftype(H5Aget_type(a.get()), H5Tclose);
  std::int64_t v = 0;
  if (H5Tget_class(ftype.get()) != H5T_INTEGER || H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0)
    throw InputError(path_.string() + ": attribute '" + name + "' is not an integer");
  return v;
}

Column Column::create(File& file, const ColumnSpec& spec) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{spec.chunk_rows};
  for (hsize_t d : spec.inner) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data());
  H5Pset_obj_track_times(dcpl.get(), false);  // no timestamps: same inputs, same bytes
  if (spec.deflate_level > 0) {
    H5Pset_shuffle(dcpl.get());
    H5Pset_deflate(dcpl.get(), static_cast<unsigned>(spec.deflate_level));
  }
  Id lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  Id d(H5Dcreate2(file.get(), spec.name.c_str(), spec.mem_type, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
       H5Dclose);
  if (!d.valid()) write_failed(file.path(), "cannot create dataset " + spec.name);
  return Column(std::move(d), spec, file.path());
}

Column Column::open(File& file, const ColumnSpec& spec) {
  if (!file.has_link(spec.name)) throw InputError(file.path().string() + ": dataset '" + spec.name + "' missing");
  Id d(H5Dopen2(file.get(), spec.name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.valid()) throw InputError(where(file.path(), "cannot open dataset " + spec.name));
  Id space(H5Dget_space(d.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  Id ftype(H5Dget_type(d.get()), H5Tclose);
  const bool same_type = H5Tget_class(ftype.get()) == H5Tget_class(spec.mem_type) &&
                         H5Tget_size(ftype.get()) == H5Tget_size(spec.mem_type);
  if (rank != static_cast<int>(spec.inner.size()) + 1 || !std::equal(spec.inner.begin(), spec.inner.end(), dims.begin() + 1) ||
      !same_type)
    throw InputError(file.path().string() + ": dataset '" + spec.name + "' has another shape or type than expected");
  return Column(std::move(d), spec, file.path());
}

hsize_t Column::rows() const {
  Id space(H5Dget_space(id_.get()), H5Sclose);
  std::vector<hsize_t> dims(spec_.inner.size() + 1);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return dims[0];
}

std::size_t Column::row_elements() const {
  return std::accumulate(spec_.inner.begin(), spec_.inner.end(), std::size_t{1}, std::multiplies<>());
}

void Column::resize(hsize_t rows) {
  std::vector<hsize_t> dims{rows};
  dims.insert(dims.end(), spec_.inner.begin(), spec_.inner.end());
  if (H5Dset_extent(id_.get(), dims.data()) < 0) write_failed(file_, "cannot resize dataset " + spec_.name);
}

std::pair<Id, Id> Column::row_spaces(hsize_t first, hsize_t n) const {
  std::vector<hsize_t> start{first}, count{n};
  for (hsize_t d : spec_.inner) {
    start.push_back(0);
    count.push_back(d);
  }
  Id fspace(H5Dget_space(id_.get()), H5Sclose);
  H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Id mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose);
  return {std::move(fspace), std::move(mspace)};
}

void Column::write_rows(hsize_t first, hsize_t n, const void* data) {
  if (n == 0) return;
  const auto [fspace, mspace] = row_spaces(first, n);
  if (H5Dwrite(id_.get(), spec_.mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data) < 0)
    write_failed(file_, "write failed");
}

void Column::read_rows(hsize_t first, hsize_t n, hid_t mem_type, void* data) const {
  if (n == 0) return;
  const auto [fspace, mspace] = row_spaces(first, n);
  if (H5Dread(id_.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data) < 0)
    throw InputError(where(file_, "truncated or corrupt dataset " + spec_.name));
}

void Column::set_string_attr(const std::string& name, const std::string& value) {
  const Id type = utf8_string_type();
  if (H5Aexists(id_.get(), name.c_str()) > 0) H5Adelete(id_.get(), name.c_str());
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(H5Acreate2(id_.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = value.c_str();
  if (!a.valid() || H5Awrite(a.get(), type.get(), &p) < 0) write_failed(file_, "cannot write attribute " + name);
}

}  // namespace skyrelay::dataset::h5

#include "engine/results_h5.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "core/check.hpp"
#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/version.hpp"
#include "learners/checksum.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

constexpr char kTrialFormat[] = "xcsf-arm trial";
constexpr char kResultsFormat[] = "xcsf-arm results";
constexpr char kQuantileRows[] = "min,q1,median,q3,max";
constexpr double kQuantileProbabilities[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
constexpr unsigned kDeflateLevel = 4;
constexpr hsize_t kCompressFrom = 1024;    // elements; smaller datasets stay contiguous
constexpr hsize_t kChunkElements = 65536;  // 512 KiB of doubles per chunk at most
constexpr hsize_t kMaxElements = hsize_t{1} << 31;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Whom a failure blames: the file given by the user (InputError) or this program's write
// (std::runtime_error). Both messages name the file and the object.
struct Context {
  std::string file;
  bool input = false;

  // `object` is a path in the file, or empty for the file as a whole.
  [[noreturn]] void fail(const std::string& object, const std::string& what) const {
    const std::string rule = object.empty() ? what : object + ": " + what;
    if (input) throw InputError(file, rule);
    throw std::runtime_error(file + ": " + rule);
  }
};

// An owned HDF5 identifier, closed by its closer.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      close();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { close(); }

  hid_t get() const { return id_; }
  // Closes now; false when HDF5 reports a failure (e.g. flushing a file).
  bool close() {
    if (id_ < 0) return true;
    const herr_t status = closer_(std::exchange(id_, H5I_INVALID_HID));
    return status >= 0;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

Handle checked(hid_t id, Handle::Closer closer, const Context& ctx, const std::string& object,
               const std::string& what) {
  if (id < 0) ctx.fail(object, what);
  return Handle(id, closer);
}

// A dataset or group with its path in the file, for messages.
struct Object {
  hid_t id;
  std::string path;
  const Context* ctx;
};

// The HDF5 file and memory types of each element type stored here.
template <typename T>
struct Type;
template <>
struct Type<double> {
  static hid_t file() { return H5T_IEEE_F64LE; }
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
};
template <>
struct Type<std::int64_t> {
  static hid_t file() { return H5T_STD_I64LE; }
  static hid_t memory() { return H5T_NATIVE_INT64; }
};
template <>
struct Type<std::int32_t> {
  static hid_t file() { return H5T_STD_I32LE; }
  static hid_t memory() { return H5T_NATIVE_INT32; }
};
template <>
struct Type<std::uint8_t> {
  static hid_t file() { return H5T_STD_U8LE; }
  static hid_t memory() { return H5T_NATIVE_UINT8; }
};
template <>
struct Type<std::uint64_t> {
  static hid_t file() { return H5T_STD_U64LE; }
  static hid_t memory() { return H5T_NATIVE_UINT64; }
};

// Datasets and groups are created without modification times, so that two writes of
// the same records differ only in /timing.
Handle creation_plist(hid_t plist_class, const Object& where) {
  Handle plist = checked(H5Pcreate(plist_class), H5Pclose, *where.ctx, where.path,
                         "cannot create a property list");
  if (H5Pset_obj_track_times(plist.get(), false) < 0) {
    where.ctx->fail(where.path, "cannot disable time tracking");
  }
  return plist;
}

class Group {
 public:
  Group(Handle handle, std::string path, const Context& ctx)
      : handle_(std::move(handle)), path_(std::move(path)), ctx_(&ctx) {}

  static Group root(hid_t file, const Context& ctx) {
    return Group(
        checked(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose, ctx, "/", "cannot open the root group"),
        "/", ctx);
  }

  hid_t id() const { return handle_.get(); }
  const std::string& path() const { return path_; }
  const Context& context() const { return *ctx_; }
  Object object() const { return {id(), path_, ctx_}; }
  std::string child(const std::string& name) const {
    return path_ == "/" ? "/" + name : path_ + "/" + name;
  }
  [[noreturn]] void fail(const std::string& name, const std::string& what) const {
    ctx_->fail(child(name), what);
  }

  bool has(const std::string& name) const {
    const htri_t exists = H5Lexists(id(), name.c_str(), H5P_DEFAULT);
    if (exists < 0) fail(name, "cannot be looked up (corrupt file?)");
    return exists > 0;
  }

  Group create(const std::string& name) const {
    const Handle gcpl = creation_plist(H5P_GROUP_CREATE, object());
    return Group(checked(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                         H5Gclose, *ctx_, child(name), "cannot create the group"),
                 child(name), *ctx_);
  }

  Group open(const std::string& name) const {
    if (!has(name)) fail(name, "missing group");
    return Group(checked(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), H5Gclose, *ctx_, child(name),
                         "not a group, or cannot be opened (corrupt file?)"),
                 child(name), *ctx_);
  }

  // The names of the group's members, in name order.
  std::vector<std::string> members() const {
    H5G_info_t info;
    if (H5Gget_info(id(), &info) < 0) ctx_->fail(path_, "cannot list the group");
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t size =
          H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      std::string name(static_cast<std::size_t>(std::max<ssize_t>(size, 0)) + 1, '\0');
      if (size < 0 || H5Lget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(),
                                         name.size(), H5P_DEFAULT) != size) {
        ctx_->fail(path_, "cannot list the group");
      }
      name.resize(static_cast<std::size_t>(size));
      names.push_back(std::move(name));
    }
    return names;
  }

 private:
  Handle handle_;
  std::string path_;
  const Context* ctx_;
};

std::string attribute_name(const Object& o, const std::string& name) {
  return o.path + " attribute " + name;
}

// ---- Writing ----------------------------------------------------------------------------------

void write_attribute(const Object& o, const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  const std::string what = attribute_name(o, name);
  const Handle space =
      checked(H5Screate(H5S_SCALAR), H5Sclose, *o.ctx, what, "cannot create a dataspace");
  const Handle attribute =
      checked(H5Acreate2(o.id, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose, *o.ctx, what, "cannot create the attribute");
  if (H5Awrite(attribute.get(), memory_type, value) < 0) o.ctx->fail(what, "cannot be written");
}

template <typename T>
void write_attribute(const Object& o, const std::string& name, T value) {
  write_attribute(o, name, Type<T>::file(), Type<T>::memory(), &value);
}

// A variable-length UTF-8 string, which h5py decodes to str.
Handle utf8_string_type(const Context& ctx, const std::string& what) {
  Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, ctx, what, "cannot create the string type");
  if (H5Tset_size(type.get(), H5T_VARIABLE) < 0 || H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0) {
    ctx.fail(what, "cannot create the string type");
  }
  return type;
}

void write_attribute(const Object& o, const std::string& name, const std::string& value) {
  const Handle type = utf8_string_type(*o.ctx, attribute_name(o, name));
  const char* text = value.c_str();
  write_attribute(o, name, type.get(), type.get(), &text);
}

hsize_t element_count(const std::vector<hsize_t>& dims) {
  hsize_t count = 1;
  for (const hsize_t d : dims) count *= d;
  return count;
}

// Chunked and deflated (with the shuffle filter) from kCompressFrom elements on; chunks are whole
// rows of the first dimension, at most kChunkElements elements.
void set_layout(hid_t dcpl, const std::vector<hsize_t>& dims, const Context& ctx,
                const std::string& what) {
  const hsize_t count = element_count(dims);
  if (dims.empty() || count < kCompressFrom) return;
  std::vector<hsize_t> chunk = dims;
  const hsize_t row = count / dims[0];
  chunk[0] = std::clamp<hsize_t>(kChunkElements / row, 1, dims[0]);
  if (H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) < 0 ||
      H5Pset_shuffle(dcpl) < 0 || H5Pset_deflate(dcpl, kDeflateLevel) < 0) {
    ctx.fail(what, "cannot set chunking and compression");
  }
}

// A dataset of shape `dims` (row-major `data`; a scalar for empty `dims`). Returns it open, for
// attributes.
template <typename T>
Handle write_array(const Group& g, const std::string& name, const T* data,
                   const std::vector<hsize_t>& dims) {
  const std::string what = g.child(name);
  const Context& ctx = g.context();
  const Handle space =
      checked(dims.empty() ? H5Screate(H5S_SCALAR)
                           : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
              H5Sclose, ctx, what, "cannot create a dataspace");
  const Handle dcpl = creation_plist(H5P_DATASET_CREATE, {g.id(), what, &ctx});
  set_layout(dcpl.get(), dims, ctx, what);
  Handle dataset = checked(H5Dcreate2(g.id(), name.c_str(), Type<T>::file(), space.get(),
                                      H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
                           H5Dclose, ctx, what, "cannot create the dataset");
  if (element_count(dims) > 0 &&
      H5Dwrite(dataset.get(), Type<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    ctx.fail(what, "cannot be written");
  }
  return dataset;
}

template <typename T>
void write_vector(const Group& g, const std::string& name, const std::vector<T>& v) {
  write_array(g, name, v.data(), {v.size()});
}

// A row-major matrix as rows x cols, or as rows x trailing[0] x trailing[1] when `trailing` is
// given (its product must be the number of columns).
void write_rows(const Group& g, const std::string& name, const Rows& m,
                const std::vector<hsize_t>& trailing = {}) {
  std::vector<hsize_t> dims{static_cast<hsize_t>(m.rows())};
  if (trailing.empty()) {
    dims.push_back(static_cast<hsize_t>(m.cols()));
  } else {
    XCSFARM_CHECK(element_count(trailing) == static_cast<hsize_t>(m.cols()),
                  g.child(name) + ": columns do not match the stated shape");
    dims.insert(dims.end(), trailing.begin(), trailing.end());
  }
  write_array(g, name, m.data(), dims);
}

template <typename T, typename Item, typename F>
std::vector<T> column(const std::vector<Item>& items, F field) {
  std::vector<T> out;
  out.reserve(items.size());
  for (const Item& item : items) out.push_back(static_cast<T>(field(item)));
  return out;
}

// h5diff skips empty datasets ("not comparable"), so every group states its sizes also as
// attributes, which it compares: two runs differing only in an empty dataset's length still differ.
void write_tests(const Group& g, const std::vector<TestPoint>& tests) {
  write_attribute(g.object(), "points", static_cast<std::int64_t>(tests.size()));
  write_vector(g, "iteration", column<std::int64_t>(tests, [](auto& t) { return t.iteration; }));
  write_vector(g, "tasks", column<std::int32_t>(tests, [](auto& t) { return t.result.tasks; }));
  write_vector(g, "reached", column<std::int32_t>(tests, [](auto& t) { return t.result.reached; }));
  write_vector(g, "reach", column<double>(tests, [](auto& t) { return t.result.reach_share; }));
  write_vector(g, "path_efficiency",
               column<double>(tests, [](auto& t) { return t.result.path_efficiency; }));
  write_vector(g, "path_efficiency_all",
               column<double>(tests, [](auto& t) { return t.result.path_efficiency_all; }));
  write_vector(g, "mean_steps", column<double>(tests, [](auto& t) { return t.result.mean_steps; }));
}

void write_curve(const Group& g, const std::vector<CurvePoint>& curve) {
  write_attribute(g.object(), "points", static_cast<std::int64_t>(curve.size()));
  write_vector(g, "iteration", column<std::int64_t>(curve, [](auto& c) { return c.iteration; }));
  write_vector(g, "macro", column<std::int32_t>(curve, [](auto& c) { return c.macro; }));
  write_vector(g, "micro", column<std::int64_t>(curve, [](auto& c) { return c.micro; }));
  write_vector(g, "mean_error", column<double>(curve, [](auto& c) { return c.mean_error; }));
  write_vector(g, "learning_share",
               column<double>(curve, [](auto& c) { return c.learning_share; }));
}

void write_population(const Group& g, const learners::PopulationExport& p, const Rows& extents) {
  const auto n = static_cast<hsize_t>(p.condition_dim);
  const auto m = static_cast<hsize_t>(p.output_dim);
  const auto q = static_cast<hsize_t>(p.prediction_dim);
  write_attribute(g.object(), "condition_dim", std::int32_t{p.condition_dim});
  write_attribute(g.object(), "prediction_dim", std::int32_t{p.prediction_dim});
  write_attribute(g.object(), "output_dim", std::int32_t{p.output_dim});
  write_attribute(g.object(), "offset", std::int32_t{p.offset ? 1 : 0});
  write_attribute(g.object(), "fields", static_cast<std::int64_t>(p.centres.rows()));
  write_rows(g, "centres", p.centres);
  write_rows(g, "stretches", p.stretches);
  write_rows(g, "angles", p.angles);
  write_rows(g, "shapes", p.shapes, {n, n});
  write_rows(g, "jacobians", p.jacobians, {m, q});
  write_rows(g, "offsets", p.offsets);
  write_vector(g, "numerosity", p.numerosity);
  write_vector(g, "experience", p.experience);
  write_vector(g, "fitness", p.fitness);
  write_vector(g, "error", p.error);
  write_vector(g, "set_size", p.set_size);
  write_rows(g, "extents", extents);
}

bool has_movement(const MovementTrace& m) {
  return m.q.rows() > 0 || !m.distance.empty();
}

void write_movement(const Group& g, const MovementTrace& m) {
  write_attribute(g.object(), "switch_at", std::int32_t{m.switch_at});
  write_attribute(g.object(), "reached_at", std::int32_t{m.reached_at});
  write_rows(g, "q", m.q);
  write_rows(g, "cartesian", m.cartesian);
  write_rows(g, "egocentric", m.egocentric);
  write_vector(g, "distance", m.distance);
}

std::string trial_name(int trial) {
  char name[32];
  std::snprintf(name, sizeof name, "trial-%03d", trial);
  return name;
}

// ---- Reading ----------------------------------------------------------------------------------

template <typename T>
struct Array {
  std::vector<hsize_t> dims;
  std::vector<T> data;
};

// The dataset `name` of rank `rank`, which must hold exactly the element type T.
template <typename T>
Array<T> read_array(const Group& g, const std::string& name, int rank) {
  const std::string what = g.child(name);
  const Context& ctx = g.context();
  if (!g.has(name)) ctx.fail(what, "missing dataset");
  const Handle dataset = checked(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), H5Dclose, ctx, what,
                                 "not a dataset, or cannot be opened (corrupt file?)");
  const Handle type =
      checked(H5Dget_type(dataset.get()), H5Tclose, ctx, what, "cannot read the type");
  if (H5Tequal(type.get(), Type<T>::file()) <= 0) ctx.fail(what, "unexpected element type");
  const Handle space =
      checked(H5Dget_space(dataset.get()), H5Sclose, ctx, what, "cannot read the shape");
  if (H5Sget_simple_extent_ndims(space.get()) != rank) {
    ctx.fail(what, "expected " + std::to_string(rank) + " dimensions");
  }
  Array<T> a;
  a.dims.resize(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), a.dims.data(), nullptr) < 0) {
    ctx.fail(what, "cannot read the shape");
  }
  const hsize_t count = element_count(a.dims);
  if (count > kMaxElements) ctx.fail(what, "implausibly large (corrupt file?)");
  a.data.resize(static_cast<std::size_t>(count));
  if (count > 0 &&
      H5Dread(dataset.get(), Type<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data()) < 0) {
    ctx.fail(what, "cannot be read (truncated or corrupt file?)");
  }
  return a;
}

template <typename T>
std::vector<T> read_vector(const Group& g, const std::string& name) {
  return read_array<T>(g, name, 1).data;
}

// A dataset of rank 2 (or 3) as a row-major matrix rows x (product of the other dimensions).
Rows read_rows(const Group& g, const std::string& name, int rank = 2) {
  const Array<double> a = read_array<double>(g, name, rank);
  const hsize_t cols = element_count({a.dims.begin() + 1, a.dims.end()});
  Rows m(static_cast<Eigen::Index>(a.dims[0]), static_cast<Eigen::Index>(cols));
  std::copy(a.data.begin(), a.data.end(), m.data());
  return m;
}

Handle open_attribute(const Object& o, const std::string& name, H5T_class_t type_class) {
  const std::string what = attribute_name(o, name);
  const htri_t exists = H5Aexists(o.id, name.c_str());
  if (exists < 0) o.ctx->fail(what, "cannot be looked up (corrupt file?)");
  if (exists == 0) o.ctx->fail(what, "missing");
  Handle attribute = checked(H5Aopen(o.id, name.c_str(), H5P_DEFAULT), H5Aclose, *o.ctx, what,
                             "cannot be opened (corrupt file?)");
  const Handle type =
      checked(H5Aget_type(attribute.get()), H5Tclose, *o.ctx, what, "cannot read the type");
  const Handle space =
      checked(H5Aget_space(attribute.get()), H5Sclose, *o.ctx, what, "cannot read the shape");
  if (H5Tget_class(type.get()) != type_class ||
      H5Sget_simple_extent_type(space.get()) != H5S_SCALAR) {
    o.ctx->fail(what, type_class == H5T_STRING ? "not a scalar string" : "not a scalar integer");
  }
  return attribute;
}

template <typename T>
T read_attribute(const Object& o, const std::string& name) {
  const Handle attribute = open_attribute(o, name, H5T_INTEGER);
  T value{};
  if (H5Aread(attribute.get(), Type<T>::memory(), &value) < 0) {
    o.ctx->fail(attribute_name(o, name), "cannot be read");
  }
  return value;
}

// A string attribute, variable-length (as written here) or fixed-length.
std::string read_string_attribute(const Object& o, const std::string& name) {
  const std::string what = attribute_name(o, name);
  const Handle attribute = open_attribute(o, name, H5T_STRING);
  const Handle stored =
      checked(H5Aget_type(attribute.get()), H5Tclose, *o.ctx, what, "cannot read the type");
  const htri_t variable = H5Tis_variable_str(stored.get());
  if (variable < 0) o.ctx->fail(what, "cannot read the type");
  if (variable > 0) {
    const Handle type = utf8_string_type(*o.ctx, what);
    char* text = nullptr;
    if (H5Aread(attribute.get(), type.get(), &text) < 0 || text == nullptr) {
      o.ctx->fail(what, "cannot be read");
    }
    std::string value(text);
    H5free_memory(text);
    return value;
  }
  const std::size_t size = H5Tget_size(stored.get());
  std::string value(size, '\0');
  if (size > 0 && H5Aread(attribute.get(), stored.get(), value.data()) < 0) {
    o.ctx->fail(what, "cannot be read");
  }
  value.resize(std::strlen(value.c_str()));
  return value;
}

// File access: HDF5's file locks where the file system has them (ignored where it does not, e.g.
// some NFS mounts). For writing, the 1.8 format, which stores attributes larger than 64 KiB (long
// configurations), and the SEMI close degree, which refuses to close a file with objects still
// open, so that a leaked handle shows as an error.
Handle file_access(const Context& ctx, bool writing) {
  Handle fapl =
      checked(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, ctx, "", "cannot create a property list");
  // No HDF5 file locking (flock): the engine's own fcntl locks give every file one writer, files
  // are written under a temporary name and renamed into place, and readers open only finished
  // files; HDF5's flock fails on NFS without a lock manager and on Lustre without -o flock
  // (docs/SLURM.md).
  if (H5Pset_file_locking(fapl.get(), false, true) < 0 ||
      (writing && (H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST) < 0 ||
                   H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_SEMI) < 0))) {
    ctx.fail("", "cannot set the file access properties");
  }
  return fapl;
}

// ---- The seal: a whole-file checksum in the HDF5 user block ------------------------------------
//
// Every file written here starts with a 512-byte user block (which HDF5, h5py and h5diff skip)
// holding "xcsf-arm fnv1a64 <16 hex digits>\n": FNV-1a over every byte after the block. Readers
// check it before HDF5 sees the file: HDF5 checksums its newer metadata but neither raw data nor
// the global heap of variable-length strings, and a flipped byte in the latter crashes
// libhdf5 (H5HG_read) instead of failing.

constexpr hsize_t kUserBlock = 512;
constexpr char kSealPrefix[] = "xcsf-arm fnv1a64 ";

std::string seal_text(std::string_view body) {
  char text[64];
  std::snprintf(text, sizeof text, "%s%016llx\n", kSealPrefix,
                static_cast<unsigned long long>(learners::fnv1a64(body)));
  return text;
}

// Writes the seal into the user block of the closed file `path`.
void seal(const std::string& path, const Context& ctx) {
  std::string bytes = read_file(path);
  if (bytes.size() < kUserBlock) ctx.fail("", "written shorter than its user block");
  const std::string text = seal_text(std::string_view(bytes).substr(kUserBlock));
  std::FILE* f = std::fopen(path.c_str(), "r+b");
  const bool written = f != nullptr && std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (f == nullptr || std::fclose(f) != 0 || !written) {
    ctx.fail("", "cannot write the checksum (disk full?)");
  }
}

// Checks the seal of `ctx.file` (an input: failures are InputErrors naming it).
void check_seal(const Context& ctx) {
  std::string bytes;
  try {
    bytes = read_file(ctx.file);
  } catch (const std::exception& e) {
    throw InputError(ctx.file, e.what());
  }
  const std::size_t prefix = sizeof kSealPrefix - 1;
  if (bytes.size() < kUserBlock || bytes.compare(0, prefix, kSealPrefix) != 0) {
    throw InputError(ctx.file,
                     bytes.size() >= 8 && bytes.compare(0, 8, "\x89HDF\r\n\x1a\n") == 0
                         ? "an HDF5 file without the xcsf-arm checksum (written by another "
                           "program or an engine before 2026-12-16)"
                         : "not an HDF5 file written by xcsf-arm (truncated or corrupt?)");
  }
  const std::string expected = seal_text(std::string_view(bytes).substr(kUserBlock));
  if (bytes.compare(0, expected.size(), expected) != 0) {
    throw InputError(ctx.file, "checksum mismatch (corrupt or truncated file)");
  }
}

// Checks that a file is an xcsf-arm file of `format` and of this schema version; returns it open.
Handle open_for_reading(const Context& ctx, const std::string& format) {
  std::error_code ec;
  if (!fs::is_regular_file(ctx.file, ec)) throw InputError(ctx.file, "no such file");
  check_seal(ctx);
  if (H5Fis_hdf5(ctx.file.c_str()) <= 0) {
    throw InputError(ctx.file, "not an HDF5 file (truncated or corrupt?)");
  }
  const Handle fapl = file_access(ctx, false);
  Handle file = checked(H5Fopen(ctx.file.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, ctx, "",
                        "cannot be opened (truncated or corrupt file?)");
  const Group root = Group::root(file.get(), ctx);
  if (H5Aexists(root.id(), "format") <= 0 ||
      read_string_attribute(root.object(), "format") != format) {
    throw InputError(ctx.file, "not an " + format + " file (root attribute format)");
  }
  const auto version = read_attribute<std::int64_t>(root.object(), "schema_version");
  if (version != kResultsSchemaVersion) {
    throw InputError(ctx.file, "schema version " + std::to_string(version) +
                                   ", this engine reads version " +
                                   std::to_string(kResultsSchemaVersion));
  }
  return file;
}

void require_length(const Group& g, const std::string& name, std::size_t got, std::size_t want) {
  if (got != want) {
    g.fail(name, "has " + std::to_string(got) + " entries, expected " + std::to_string(want));
  }
}

void require_points(const Group& g, std::size_t points) {
  const auto stated = read_attribute<std::int64_t>(g.object(), "points");
  if (stated != static_cast<std::int64_t>(points)) {
    g.context().fail(attribute_name(g.object(), "points"),
                     std::to_string(stated) + " while /iteration has " + std::to_string(points));
  }
}

std::vector<TestPoint> read_tests(const Group& g) {
  const auto iteration = read_vector<std::int64_t>(g, "iteration");
  const auto tasks = read_vector<std::int32_t>(g, "tasks");
  const auto reached = read_vector<std::int32_t>(g, "reached");
  const auto reach = read_vector<double>(g, "reach");
  const auto efficiency = read_vector<double>(g, "path_efficiency");
  const auto efficiency_all = read_vector<double>(g, "path_efficiency_all");
  const auto steps = read_vector<double>(g, "mean_steps");
  const std::size_t t = iteration.size();
  require_points(g, t);
  require_length(g, "tasks", tasks.size(), t);
  require_length(g, "reached", reached.size(), t);
  require_length(g, "reach", reach.size(), t);
  require_length(g, "path_efficiency", efficiency.size(), t);
  require_length(g, "path_efficiency_all", efficiency_all.size(), t);
  require_length(g, "mean_steps", steps.size(), t);
  std::vector<TestPoint> tests(t);
  for (std::size_t i = 0; i < t; ++i) {
    tests[i].iteration = iteration[i];
    tests[i].result = {tasks[i], reached[i], reach[i], efficiency[i], efficiency_all[i], steps[i]};
  }
  return tests;
}

std::vector<CurvePoint> read_curve(const Group& g) {
  const auto iteration = read_vector<std::int64_t>(g, "iteration");
  const auto macro = read_vector<std::int32_t>(g, "macro");
  const auto micro = read_vector<std::int64_t>(g, "micro");
  const auto error = read_vector<double>(g, "mean_error");
  const auto share = read_vector<double>(g, "learning_share");
  const std::size_t p = iteration.size();
  require_points(g, p);
  require_length(g, "macro", macro.size(), p);
  require_length(g, "micro", micro.size(), p);
  require_length(g, "mean_error", error.size(), p);
  require_length(g, "learning_share", share.size(), p);
  std::vector<CurvePoint> curve(p);
  for (std::size_t i = 0; i < p; ++i)
    curve[i] = {iteration[i], macro[i], micro[i], error[i], share[i]};
  return curve;
}

void require_shape(const Group& g, const std::string& name, const Rows& m, Eigen::Index rows,
                   Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) {
    g.fail(name, "has shape " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
                     " (flattened), expected " + std::to_string(rows) + " x " +
                     std::to_string(cols));
  }
}

void read_population(const Group& g, learners::PopulationExport& p, Rows& extents) {
  p.condition_dim = read_attribute<std::int32_t>(g.object(), "condition_dim");
  p.prediction_dim = read_attribute<std::int32_t>(g.object(), "prediction_dim");
  p.output_dim = read_attribute<std::int32_t>(g.object(), "output_dim");
  p.offset = read_attribute<std::int32_t>(g.object(), "offset") != 0;
  p.centres = read_rows(g, "centres");
  p.stretches = read_rows(g, "stretches");
  p.angles = read_rows(g, "angles");
  p.shapes = read_rows(g, "shapes", 3);
  p.jacobians = read_rows(g, "jacobians", 3);
  p.offsets = read_rows(g, "offsets");
  p.numerosity = read_vector<std::int64_t>(g, "numerosity");
  p.experience = read_vector<std::int64_t>(g, "experience");
  p.fitness = read_vector<double>(g, "fitness");
  p.error = read_vector<double>(g, "error");
  p.set_size = read_vector<double>(g, "set_size");
  extents = read_rows(g, "extents");
  const Eigen::Index k = p.centres.rows(), n = p.condition_dim;
  if (read_attribute<std::int64_t>(g.object(), "fields") != k) {
    g.context().fail(attribute_name(g.object(), "fields"), "differs from the rows of centres");
  }
  require_shape(g, "shapes", p.shapes, k, n * n);
  require_shape(g, "jacobians", p.jacobians, k, Eigen::Index{p.output_dim} * p.prediction_dim);
  require_shape(g, "stretches", p.stretches, k, p.stretches.cols());
  require_shape(g, "angles", p.angles, k, p.angles.cols());
  require_shape(g, "offsets", p.offsets, k, p.offsets.cols());
  require_shape(g, "extents", extents, k, extents.cols());
  const std::pair<const char*, std::size_t> lengths[] = {{"numerosity", p.numerosity.size()},
                                                         {"experience", p.experience.size()},
                                                         {"fitness", p.fitness.size()},
                                                         {"error", p.error.size()},
                                                         {"set_size", p.set_size.size()}};
  for (const auto& [name, size] : lengths) {
    require_length(g, name, size, static_cast<std::size_t>(k));
  }
}

MovementTrace read_movement(const Group& g) {
  MovementTrace m;
  m.switch_at = read_attribute<std::int32_t>(g.object(), "switch_at");
  m.reached_at = read_attribute<std::int32_t>(g.object(), "reached_at");
  m.q = read_rows(g, "q");
  m.cartesian = read_rows(g, "cartesian");
  m.egocentric = read_rows(g, "egocentric");
  m.distance = read_vector<double>(g, "distance");
  const Eigen::Index steps = m.q.rows();
  require_shape(g, "cartesian", m.cartesian, steps, 3);
  require_shape(g, "egocentric", m.egocentric, steps, 3);
  require_length(g, "distance", m.distance.size(), static_cast<std::size_t>(steps));
  return m;
}

// A trial file with its identity.
struct TrialFile {
  std::string study;
  int trial = 0;
  std::uint64_t seed = 0;
  TrialRecords records;
};

TrialFile read_trial(const std::string& path, const Experiment& experiment) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{path, true};
  const Handle file = open_for_reading(ctx, kTrialFormat);
  const Group root = Group::root(file.get(), ctx);
  const std::string name = read_string_attribute(root.object(), "experiment");
  if (name != experiment.name) {
    throw InputError(path,
                     "a trial of experiment '" + name + "', expected '" + experiment.name + "'");
  }
  const std::string hash = read_string_attribute(root.object(), "config_hash");
  if (hash != experiment.hash) {
    throw InputError(path, "written under configuration hash " + hash + ", but experiment '" +
                               experiment.name + "' now has hash " + experiment.hash +
                               " (the configuration changed)");
  }
  TrialFile f;
  f.study = read_string_attribute(root.object(), "study");
  f.trial = read_attribute<std::int32_t>(root.object(), "trial");
  f.seed = read_attribute<std::uint64_t>(root.object(), "seed");
  f.records.tests = read_tests(root.open("tests"));
  f.records.curve = read_curve(root.open("curve"));
  read_population(root.open("population"), f.records.population, f.records.extents);
  if (root.has("movement")) f.records.movement = read_movement(root.open("movement"));
  const Group timing = root.open("timing");
  f.records.seconds = read_array<double>(timing, "seconds", 0).data.at(0);
  return f;
}

// ---- Durable files ----------------------------------------------------------------------------

// Writes the HDF5 file at `path` through `fill`: under path + ".tmp", closed, fsync'ed, renamed,
// the directory fsync'ed. The temporary file is removed when anything fails.
void write_durably(const std::string& path, const std::function<void(Group&)>& fill) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (const fs::path dir = fs::path(path).parent_path(); !dir.empty()) fs::create_directories(dir);
  const std::string tmp = path + ".tmp";
  const Context ctx{path, false};
  try {
    const Handle fapl = file_access(ctx, true);
    const Handle fcpl =
        checked(H5Pcreate(H5P_FILE_CREATE), H5Pclose, ctx, "", "cannot create a property list");
    if (H5Pset_userblock(fcpl.get(), kUserBlock) < 0) ctx.fail("", "cannot set the user block");
    Handle file = checked(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), H5Fclose,
                          ctx, "", "cannot create the file");
    {
      Group root = Group::root(file.get(), ctx);
      fill(root);
    }
    if (!file.close()) ctx.fail("", "cannot be closed (disk full?)");
    seal(tmp, ctx);
    commit_file(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

// ---- Merging ----------------------------------------------------------------------------------

// The test and curve iterations the configuration implies (for an experiment without any trial
// file): tests every test.interval, curve points every record_interval.
std::vector<std::int64_t> multiples(std::int64_t step, std::int64_t last) {
  std::vector<std::int64_t> out;
  for (std::int64_t i = step; step > 0 && i <= last; i += step) out.push_back(i);
  return out;
}

// The quantiles (rows of kQuantileProbabilities) over the present rows of `values` (trials x
// points) at each point; NaN where no trial is present or a present value is NaN (as numpy).
Rows quantiles_over_trials(const Rows& values, const std::vector<std::uint8_t>& present) {
  Rows out(5, values.cols());
  std::vector<double> column;
  for (Eigen::Index j = 0; j < values.cols(); ++j) {
    column.clear();
    for (Eigen::Index i = 0; i < values.rows(); ++i) {
      if (present[static_cast<std::size_t>(i)] != 0) column.push_back(values(i, j));
    }
    const bool undefined = column.empty() || std::any_of(column.begin(), column.end(),
                                                         [](double v) { return std::isnan(v); });
    std::sort(column.begin(), column.end());
    for (int r = 0; r < 5; ++r) {
      out(r, j) = undefined ? kNaN : type7_quantile(column, kQuantileProbabilities[r]);
    }
  }
  return out;
}

// One experiment's trial files, read.
struct ExperimentTrials {
  std::vector<std::optional<TrialRecords>> trials;
  std::vector<std::uint8_t> present;
  std::vector<std::uint64_t> seeds;
  std::vector<std::int64_t> test_iterations, curve_iterations;
};

// A trial file found at trial t's place must be trial t of this study, with its seed.
void check_identity(const TrialFile& f, const std::string& path, const std::string& study, int t,
                    std::uint64_t seed) {
  if (f.study != study) {
    throw InputError(path, "a trial of study '" + f.study + "', expected '" + study + "'");
  }
  if (f.trial != t || f.seed != seed) {
    throw InputError(path, "holds trial " + std::to_string(f.trial) + " with seed " +
                               std::to_string(f.seed) + ", expected trial " + std::to_string(t) +
                               " with seed " + std::to_string(seed));
  }
}

ExperimentTrials read_experiment(const std::string& study_dir, const Manifest& manifest,
                                 const Experiment& e, MergeReport& report) {
  ExperimentTrials x;
  std::string reference;  // the first present trial file
  for (int t = 0; t < manifest.trials; ++t) {
    x.seeds.push_back(trial_seed(manifest, e, t));
    const std::string path = trial_result_path(study_dir, e.name, t);
    std::error_code ec;
    if (!fs::exists(path, ec)) {
      x.trials.emplace_back();
      x.present.push_back(0);
      report.missing.emplace_back(e.name, t);
      continue;
    }
    TrialFile f = read_trial(path, e);
    check_identity(f, path, manifest.study, t, x.seeds.back());
    const auto tests = column<std::int64_t>(f.records.tests, [](auto& p) { return p.iteration; });
    const auto curve = column<std::int64_t>(f.records.curve, [](auto& p) { return p.iteration; });
    if (reference.empty()) {
      reference = path;
      x.test_iterations = tests;
      x.curve_iterations = curve;
    } else if (tests != x.test_iterations || curve != x.curve_iterations) {
      throw InputError(path, std::string(tests != x.test_iterations ? "/tests" : "/curve") +
                                 "/iteration: other iterations than in " + reference);
    }
    x.trials.emplace_back(std::move(f.records));
    x.present.push_back(1);
    ++report.present;
  }
  if (reference.empty()) {
    x.test_iterations = multiples(e.config.test.interval, e.config.iterations);
    x.curve_iterations = multiples(e.config.record_interval, e.config.iterations);
  }
  return x;
}

// trials x points of one field of every present trial; NaN rows for missing trials.
template <typename Item, typename F>
Rows per_trial(const ExperimentTrials& x, std::size_t points,
               std::vector<Item> TrialRecords::*series, F field) {
  Rows out = Rows::Constant(static_cast<Eigen::Index>(x.trials.size()),
                            static_cast<Eigen::Index>(points), kNaN);
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    if (!x.trials[i]) continue;
    const std::vector<Item>& items = (*x.trials[i]).*series;
    for (std::size_t j = 0; j < points; ++j) {
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          static_cast<double>(field(items[j]));
    }
  }
  return out;
}

void write_test_series(const Group& g, const std::string& name, const Rows& values,
                       const std::vector<std::uint8_t>& present) {
  write_rows(g, name, values);
  const Rows q = quantiles_over_trials(values, present);
  const Handle dataset =
      write_array(g, name + "_quantiles", q.data(), {5, static_cast<hsize_t>(q.cols())});
  write_attribute({dataset.get(), g.child(name + "_quantiles"), &g.context()}, "rows",
                  std::string(kQuantileRows));
}

void write_experiment(const Group& g, const Experiment& e, const ExperimentTrials& x) {
  write_attribute(g.object(), "config", e.resolved.dump());
  write_attribute(g.object(), "config_hash", e.hash);
  write_vector(g, "trial_seeds", x.seeds);
  write_vector(g, "present", x.present);
  const std::size_t t = x.test_iterations.size(), p = x.curve_iterations.size();
  write_attribute(g.object(), "test_points", static_cast<std::int64_t>(t));
  write_attribute(g.object(), "curve_points", static_cast<std::int64_t>(p));
  write_vector(g, "test_iterations", x.test_iterations);
  const auto tests = &TrialRecords::tests;
  write_test_series(
      g, "reach", per_trial(x, t, tests, [](auto& v) { return v.result.reach_share; }), x.present);
  write_test_series(g, "path_efficiency",
                    per_trial(x, t, tests, [](auto& v) { return v.result.path_efficiency; }),
                    x.present);
  write_test_series(g, "path_efficiency_all",
                    per_trial(x, t, tests, [](auto& v) { return v.result.path_efficiency_all; }),
                    x.present);
  write_test_series(g, "mean_steps",
                    per_trial(x, t, tests, [](auto& v) { return v.result.mean_steps; }), x.present);
  write_vector(g, "curve_iterations", x.curve_iterations);
  const auto curve = &TrialRecords::curve;
  write_rows(g, "macro", per_trial(x, p, curve, [](auto& c) { return c.macro; }));
  write_rows(g, "micro", per_trial(x, p, curve, [](auto& c) { return c.micro; }));
  write_rows(g, "mean_error", per_trial(x, p, curve, [](auto& c) { return c.mean_error; }));
  write_rows(g, "learning_share", per_trial(x, p, curve, [](auto& c) { return c.learning_share; }));
  const Group populations = g.create("populations");
  bool movement = false;
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    if (!x.trials[i]) continue;
    write_population(populations.create(trial_name(static_cast<int>(i))), x.trials[i]->population,
                     x.trials[i]->extents);
    movement = movement || has_movement(x.trials[i]->movement);
  }
  if (!movement) return;
  const Group traces = g.create("movement");
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    if (!x.trials[i] || !has_movement(x.trials[i]->movement)) continue;
    write_movement(traces.create(trial_name(static_cast<int>(i))), x.trials[i]->movement);
  }
}

// ---- CSV --------------------------------------------------------------------------------------

class CsvFile {
 public:
  explicit CsvFile(std::string path)
      : path_(std::move(path)), file_(std::fopen(path_.c_str(), "w")) {
    if (file_ == nullptr) {
      throw std::runtime_error(path_ + ": cannot be written: " + std::strerror(errno));
    }
  }
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  ~CsvFile() {
    if (file_ != nullptr) std::fclose(file_);
  }
  std::FILE* get() const { return file_; }
  void close() {
    const bool failed = std::ferror(file_) != 0;
    const int status = std::fclose(std::exchange(file_, nullptr));
    if (failed || status != 0) throw std::runtime_error(path_ + ": cannot be written");
  }

 private:
  std::string path_;
  std::FILE* file_;
};

void export_quantiles(const Group& g, const std::string& name, const std::string& path) {
  const auto iterations = read_vector<std::int64_t>(g, "test_iterations");
  const Rows q = read_rows(g, name + "_quantiles");
  require_shape(g, name + "_quantiles", q, 5, static_cast<Eigen::Index>(iterations.size()));
  CsvFile csv(path);
  std::fprintf(csv.get(), "iteration,min,q1,median,q3,max\n");
  for (std::size_t j = 0; j < iterations.size(); ++j) {
    const auto c = static_cast<Eigen::Index>(j);
    std::fprintf(csv.get(), "%lld,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                 static_cast<long long>(iterations[j]), q(0, c), q(1, c), q(2, c), q(3, c),
                 q(4, c));
  }
  csv.close();
}

void export_curve(const Group& g, const std::string& path) {
  const auto iterations = read_vector<std::int64_t>(g, "curve_iterations");
  const auto present = read_vector<std::uint8_t>(g, "present");
  const auto rows = static_cast<Eigen::Index>(present.size());
  const auto cols = static_cast<Eigen::Index>(iterations.size());
  std::vector<Rows> series;
  for (const char* name : {"macro", "micro", "mean_error", "learning_share"}) {
    series.push_back(read_rows(g, name));
    require_shape(g, name, series.back(), rows, cols);
  }
  CsvFile csv(path);
  std::fprintf(csv.get(), "trial,iteration,macro,micro,mean_error,learning_share\n");
  for (Eigen::Index i = 0; i < rows; ++i) {
    if (present[static_cast<std::size_t>(i)] == 0) continue;
    for (Eigen::Index j = 0; j < cols; ++j) {
      std::fprintf(csv.get(), "%lld,%lld,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(i),
                   static_cast<long long>(iterations[static_cast<std::size_t>(j)]), series[0](i, j),
                   series[1](i, j), series[2](i, j), series[3](i, j));
    }
  }
  csv.close();
}

}  // namespace

std::string trial_result_path(const std::string& study_dir, const std::string& experiment,
                              int trial) {
  XCSFARM_CHECK(trial >= 0, "negative trial index");
  return (fs::path(study_dir) / "trials" / experiment / (trial_name(trial) + ".h5")).string();
}

double type7_quantile(const std::vector<double>& sorted, double p) {
  XCSFARM_CHECK(!sorted.empty(), "quantile of no values");
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const double below = std::floor(h);
  const auto i = static_cast<std::size_t>(below);
  if (i + 1 >= sorted.size()) return sorted.back();
  // numpy's _lerp: from the nearer end, so that t = 1 gives b exactly.
  const double a = sorted[i], b = sorted[i + 1], t = h - below, d = b - a;
  return t >= 0.5 ? b - d * (1.0 - t) : a + d * t;
}

void write_trial_file(const std::string& path, const Manifest& manifest,
                      const Experiment& experiment, int trial, const TrialRecords& records) {
  write_durably(path, [&](Group& root) {
    const Object o = root.object();
    write_attribute(o, "format", std::string(kTrialFormat));
    write_attribute(o, "schema_version", std::int32_t{kResultsSchemaVersion});
    write_attribute(o, "study", manifest.study);
    write_attribute(o, "experiment", experiment.name);
    write_attribute(o, "trial", std::int32_t{trial});
    write_attribute(o, "seed", trial_seed(manifest, experiment, trial));
    write_attribute(o, "config", experiment.resolved.dump());
    write_attribute(o, "config_hash", experiment.hash);
    write_attribute(o, "engine_version", version_string());
    write_tests(root.create("tests"), records.tests);
    write_curve(root.create("curve"), records.curve);
    write_population(root.create("population"), records.population, records.extents);
    if (has_movement(records.movement)) write_movement(root.create("movement"), records.movement);
    write_array(root.create("timing"), "seconds", &records.seconds, {});
  });
}

TrialRecords read_trial_file(const std::string& path, const Experiment& experiment) {
  return read_trial(path, experiment).records;
}

MergeReport write_results(const std::string& study_dir, const Manifest& manifest,
                          const std::string& out_path) {
  MergeReport report;
  report.expected = manifest.trials * static_cast<int>(manifest.experiments.size());
  write_durably(out_path, [&](Group& root) {
    const Group experiments = root.create("experiments");
    const Group timing = root.create("timing");
    nlohmann::json names = nlohmann::json::array();
    for (const Experiment& e : manifest.experiments) {
      const ExperimentTrials x = read_experiment(study_dir, manifest, e, report);
      write_experiment(experiments.create(e.name), e, x);
      std::vector<double> seconds(x.trials.size(), kNaN);
      for (std::size_t i = 0; i < x.trials.size(); ++i) {
        if (x.trials[i]) seconds[i] = x.trials[i]->seconds;
      }
      write_vector(timing.create(e.name), "seconds", seconds);
      names.push_back(e.name);
    }
    const Object o = root.object();
    write_attribute(o, "format", std::string(kResultsFormat));
    write_attribute(o, "schema_version", std::int32_t{kResultsSchemaVersion});
    write_attribute(o, "study", manifest.study);
    write_attribute(o, "seed", manifest.seed);
    write_attribute(o, "trials", std::int32_t{manifest.trials});
    write_attribute(o, "experiments", names.dump());
    write_attribute(o, "manifest", manifest.source.dump());
    write_attribute(o, "engine_version", version_string());
    write_attribute(o, "complete", std::int32_t{report.missing.empty() ? 1 : 0});
  });
  return report;
}

bool results_complete(const std::string& results_path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{results_path, true};
  const Handle file = open_for_reading(ctx, kResultsFormat);
  const Group root = Group::root(file.get(), ctx);
  return read_attribute<std::int32_t>(root.object(), "complete") != 0;
}

void export_csv(const std::string& results_path, const std::string& out_dir) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{results_path, true};
  const Handle file = open_for_reading(ctx, kResultsFormat);
  const Group experiments = Group::root(file.get(), ctx).open("experiments");
  fs::create_directories(out_dir);
  for (const std::string& name : experiments.members()) {
    const Group g = experiments.open(name);
    const fs::path base = fs::path(out_dir) / name;
    export_quantiles(g, "reach", base.string() + "_reach.csv");
    export_quantiles(g, "path_efficiency", base.string() + "_path_efficiency.csv");
    export_curve(g, base.string() + "_curve.csv");
  }
}

}  // namespace xcsfarm::engine

#include "engine/hdf5.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string_view>

#include "core/checksum.hpp"
#include "core/errors.hpp"
#include "engine/files.hpp"

namespace xcsfarm::engine::h5 {
namespace {

namespace fs = std::filesystem;

constexpr unsigned kDeflateLevel = 4;
constexpr hsize_t kCompressFrom = 1024;    // elements; smaller datasets stay contiguous
constexpr hsize_t kChunkElements = 65536;  // 512 KiB of doubles per chunk at most
constexpr hsize_t kMaxElements = hsize_t{1} << 31;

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

// A variable-length UTF-8 string, which h5py decodes to str.
Handle utf8_string_type(const Context& ctx, const std::string& what) {
  Handle type = checked(H5Tcopy(H5T_C_S1), H5Tclose, ctx, what, "cannot create the string type");
  if (H5Tset_size(type.get(), H5T_VARIABLE) < 0 || H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0) {
    ctx.fail(what, "cannot create the string type");
  }
  return type;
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
                static_cast<unsigned long long>(fnv1a64(body)));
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
                           "program or by an engine that did not seal its files)"
                         : "not an HDF5 file written by xcsf-arm (truncated or corrupt?)");
  }
  const std::string expected = seal_text(std::string_view(bytes).substr(kUserBlock));
  if (bytes.compare(0, expected.size(), expected) != 0) {
    throw InputError(ctx.file, "checksum mismatch (corrupt or truncated file)");
  }
}

}  // namespace

void Context::fail(const std::string& object, const std::string& what) const {
  const std::string rule = object.empty() ? what : object + ": " + what;
  if (input) throw InputError(file, rule);
  throw std::runtime_error(file + ": " + rule);
}

Handle checked(hid_t id, Handle::Closer closer, const Context& ctx, const std::string& object,
               const std::string& what) {
  if (id < 0) ctx.fail(object, what);
  return Handle(id, closer);
}

Group Group::root(hid_t file, const Context& ctx) {
  return Group(
      checked(H5Gopen2(file, "/", H5P_DEFAULT), H5Gclose, ctx, "/", "cannot open the root group"),
      "/", ctx);
}

bool Group::has(const std::string& name) const {
  const htri_t exists = H5Lexists(id(), name.c_str(), H5P_DEFAULT);
  if (exists < 0) fail(name, "cannot be looked up (corrupt file?)");
  return exists > 0;
}

Group Group::create(const std::string& name) const {
  const Handle gcpl = creation_plist(H5P_GROUP_CREATE, object());
  return Group(checked(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                       H5Gclose, *ctx_, child(name), "cannot create the group"),
               child(name), *ctx_);
}

Group Group::open(const std::string& name) const {
  if (!has(name)) fail(name, "missing group");
  return Group(checked(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), H5Gclose, *ctx_, child(name),
                       "not a group, or cannot be opened (corrupt file?)"),
               child(name), *ctx_);
}

std::vector<std::string> Group::members() const {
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

std::vector<std::string> Group::attributes() const {
  H5O_info_t info;
  if (H5Oget_info2(id(), &info, H5O_INFO_NUM_ATTRS) < 0) {
    ctx_->fail(path_, "cannot list the attributes");
  }
  std::vector<std::string> names;
  for (hsize_t i = 0; i < info.num_attrs; ++i) {
    const ssize_t size =
        H5Aget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    std::string name(static_cast<std::size_t>(std::max<ssize_t>(size, 0)) + 1, '\0');
    if (size < 0 || H5Aget_name_by_idx(id(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(),
                                       name.size(), H5P_DEFAULT) != size) {
      ctx_->fail(path_, "cannot list the attributes");
    }
    name.resize(static_cast<std::size_t>(size));
    names.push_back(std::move(name));
  }
  return names;
}

std::string attribute_name(const Object& o, const std::string& name) {
  return o.path + " attribute " + name;
}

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

Handle write_dataset(const Group& g, const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* data, const std::vector<hsize_t>& dims) {
  const std::string what = g.child(name);
  const Context& ctx = g.context();
  const Handle space =
      checked(dims.empty() ? H5Screate(H5S_SCALAR)
                           : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
              H5Sclose, ctx, what, "cannot create a dataspace");
  const Handle dcpl = creation_plist(H5P_DATASET_CREATE, {g.id(), what, &ctx});
  set_layout(dcpl.get(), dims, ctx, what);
  Handle dataset = checked(H5Dcreate2(g.id(), name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                      dcpl.get(), H5P_DEFAULT),
                           H5Dclose, ctx, what, "cannot create the dataset");
  if (element_count(dims) > 0 &&
      H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    ctx.fail(what, "cannot be written");
  }
  return dataset;
}

void write_rows(const Group& g, const std::string& name, const Rows& m) {
  write_array(g, name, m.data(), {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())});
}

void read_dataset(const Group& g, const std::string& name, int rank, hid_t file_type,
                  hid_t memory_type, std::vector<hsize_t>& dims,
                  const std::function<void*(std::size_t)>& resize) {
  const std::string what = g.child(name);
  const Context& ctx = g.context();
  if (!g.has(name)) ctx.fail(what, "missing dataset");
  const Handle dataset = checked(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), H5Dclose, ctx, what,
                                 "not a dataset, or cannot be opened (corrupt file?)");
  const Handle type =
      checked(H5Dget_type(dataset.get()), H5Tclose, ctx, what, "cannot read the type");
  if (H5Tequal(type.get(), file_type) <= 0) ctx.fail(what, "unexpected element type");
  const Handle space =
      checked(H5Dget_space(dataset.get()), H5Sclose, ctx, what, "cannot read the shape");
  const int found = H5Sget_simple_extent_ndims(space.get());
  if (found < 0 || (rank >= 0 && found != rank)) {
    ctx.fail(what, "expected " + std::to_string(rank) + " dimensions");
  }
  dims.resize(static_cast<std::size_t>(found));
  if (found > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) {
    ctx.fail(what, "cannot read the shape");
  }
  const hsize_t count = element_count(dims);
  if (count > kMaxElements) ctx.fail(what, "implausibly large (corrupt file?)");
  void* out = resize(static_cast<std::size_t>(count));
  if (count > 0 && H5Dread(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
    ctx.fail(what, "cannot be read (truncated or corrupt file?)");
  }
}

Rows read_rows(const Group& g, const std::string& name) {
  const Array<double> a = read_array<double>(g, name, 2);
  Rows m(static_cast<Eigen::Index>(a.dims[0]), static_cast<Eigen::Index>(a.dims[1]));
  std::copy(a.data.begin(), a.data.end(), m.data());
  return m;
}

H5T_class_t dataset_class(const Group& g, const std::string& name) {
  const std::string what = g.child(name);
  const Context& ctx = g.context();
  const Handle dataset = checked(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), H5Dclose, ctx, what,
                                 "not a dataset, or cannot be opened (corrupt file?)");
  const Handle type =
      checked(H5Dget_type(dataset.get()), H5Tclose, ctx, what, "cannot read the type");
  return H5Tget_class(type.get());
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

Handle open_for_reading(const Context& ctx, const std::string& format, int schema_version) {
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
  if (version != schema_version) {
    throw InputError(ctx.file, "schema version " + std::to_string(version) +
                                   ", this engine reads version " + std::to_string(schema_version));
  }
  return file;
}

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

}  // namespace xcsfarm::engine::h5

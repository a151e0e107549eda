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
#include "engine/write_faults.hpp"

namespace xcsfarm::engine::h5 {
namespace {

namespace fs = std::filesystem;

constexpr unsigned kDeflateLevel = 4;
constexpr hsize_t kCompressFrom = 1024;    // elements; smaller datasets stay contiguous
constexpr hsize_t kChunkElements = 65536;  // 512 KiB of doubles per chunk at most
constexpr hsize_t kMaxElements = hsize_t{1} << 31;
constexpr std::size_t kCoreIncrement = std::size_t{1} << 20;  // the in-memory file grows by 1 MiB

thread_local long close_failures = 0;

// The write calls below count for the failure seam (engine/write_faults.hpp): a create that
// suffers an error returns an invalid identifier, a write returns an error or, lost, success
// without writing, a close closes and reports an error.
template <typename Create>
hid_t counted_create(Create create) {
  return write_faults::next() == write_faults::Fault::kError ? H5I_INVALID_HID : create();
}

template <typename Write>
herr_t counted_write(Write write) {
  switch (write_faults::next()) {
    case write_faults::Fault::kError:
      return -1;
    case write_faults::Fault::kLost:
      return 0;
    case write_faults::Fault::kNone:
      break;
  }
  return write();
}

bool counted_close(Handle& handle) {
  const bool injected = write_faults::next() == write_faults::Fault::kError;
  return handle.close() && !injected;
}

std::uint64_t digest(const void* data, std::size_t bytes) {
  return fnv1a64(std::string_view(static_cast<const char*>(data), bytes));
}

}  // namespace

// What write_durably() wrote, to verify the file against: every dataset (by path) and attribute
// (by its object's path and name) with its shape and a digest of its values as passed to HDF5.
struct WriteLog {
  struct Entry {
    std::string object;
    std::string attribute;  // empty for a dataset
    hid_t memory_type;      // a predefined type, or -1 for a string attribute
    std::vector<hsize_t> dims;
    std::uint64_t digest = 0;
    std::string text;  // a string attribute's value
  };
  std::vector<Entry> entries;
};

namespace {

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
  // Files are written in memory, without a backing store, and their image written out here.
  if (writing && H5Pset_fapl_core(fapl.get(), kCoreIncrement, false) < 0) {
    ctx.fail("", "cannot set the in-memory file driver");
  }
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
  return Group(checked(counted_create([&] {
                         return H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, gcpl.get(),
                                           H5P_DEFAULT);
                       }),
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

namespace {

void write_attribute_checked(const Object& o, const std::string& name, hid_t file_type,
                             hid_t memory_type, const void* value) {
  const std::string what = attribute_name(o, name);
  const Handle space =
      checked(H5Screate(H5S_SCALAR), H5Sclose, *o.ctx, what, "cannot create a dataspace");
  Handle attribute = checked(counted_create([&] {
                               return H5Acreate2(o.id, name.c_str(), file_type, space.get(),
                                                 H5P_DEFAULT, H5P_DEFAULT);
                             }),
                             H5Aclose, *o.ctx, what, "cannot create the attribute");
  if (counted_write([&] { return H5Awrite(attribute.get(), memory_type, value); }) < 0) {
    o.ctx->fail(what, "cannot be written");
  }
  if (!counted_close(attribute)) o.ctx->fail(what, "cannot be closed (disk full?)");
}

}  // namespace

void write_attribute(const Object& o, const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* value) {
  write_attribute_checked(o, name, file_type, memory_type, value);
  if (o.ctx->log != nullptr) {
    o.ctx->log->entries.push_back(
        {o.path, name, memory_type, {}, digest(value, H5Tget_size(memory_type)), {}});
  }
}

void write_attribute(const Object& o, const std::string& name, const std::string& value) {
  const Handle type = utf8_string_type(*o.ctx, attribute_name(o, name));
  const char* text = value.c_str();
  write_attribute_checked(o, name, type.get(), type.get(), &text);
  if (o.ctx->log != nullptr) o.ctx->log->entries.push_back({o.path, name, -1, {}, 0, value});
}

hsize_t element_count(const std::vector<hsize_t>& dims) {
  hsize_t count = 1;
  for (const hsize_t d : dims) count *= d;
  return count;
}

void write_dataset(const Group& g, const std::string& name, hid_t file_type, hid_t memory_type,
                   const void* data, const std::vector<hsize_t>& dims) {
  const std::string what = g.child(name);
  const Context& ctx = g.context();
  const Handle space =
      checked(dims.empty() ? H5Screate(H5S_SCALAR)
                           : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
              H5Sclose, ctx, what, "cannot create a dataspace");
  const Handle dcpl = creation_plist(H5P_DATASET_CREATE, {g.id(), what, &ctx});
  set_layout(dcpl.get(), dims, ctx, what);
  Handle dataset = checked(counted_create([&] {
                             return H5Dcreate2(g.id(), name.c_str(), file_type, space.get(),
                                               H5P_DEFAULT, dcpl.get(), H5P_DEFAULT);
                           }),
                           H5Dclose, ctx, what, "cannot create the dataset");
  const hsize_t count = element_count(dims);
  if (count > 0 && counted_write([&] {
                     return H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                     data);
                   }) < 0) {
    ctx.fail(what, "cannot be written");
  }
  // Closing a chunked dataset writes its last chunks: a failure here loses data.
  if (!counted_close(dataset)) ctx.fail(what, "cannot be closed (disk full?)");
  if (ctx.log != nullptr) {
    const std::size_t bytes = static_cast<std::size_t>(count) * H5Tget_size(memory_type);
    ctx.log->entries.push_back({what, {}, memory_type, dims, digest(data, bytes), {}});
  }
}

Handle open_dataset(const Group& g, const std::string& name) {
  return checked(H5Dopen2(g.id(), name.c_str(), H5P_DEFAULT), H5Dclose, g.context(), g.child(name),
                 "not a dataset, or cannot be opened (corrupt file?)");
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
  const Handle dataset = open_dataset(g, name);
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
  std::string found;
  return open_for_reading(ctx, std::vector<std::string>{format}, schema_version, &found);
}

Handle open_for_reading(const Context& ctx, const std::vector<std::string>& formats,
                        int schema_version, std::string* format) {
  std::error_code ec;
  if (!fs::is_regular_file(ctx.file, ec)) {
    if (fs::is_directory(ctx.file, ec)) throw InputError(ctx.file, "is a directory, not a file");
    if (fs::exists(ctx.file, ec)) throw InputError(ctx.file, "is not a regular file");
    throw InputError(ctx.file, "no such file");
  }
  check_seal(ctx);
  if (H5Fis_hdf5(ctx.file.c_str()) <= 0) {
    throw InputError(ctx.file, "not an HDF5 file (truncated or corrupt?)");
  }
  const Handle fapl = file_access(ctx, false);
  Handle file = checked(H5Fopen(ctx.file.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, ctx, "",
                        "cannot be opened (truncated or corrupt file?)");
  const Group root = Group::root(file.get(), ctx);
  *format = H5Aexists(root.id(), "format") > 0 ? read_string_attribute(root.object(), "format")
                                               : std::string();
  if (std::find(formats.begin(), formats.end(), *format) == formats.end()) {
    std::string names;
    for (const std::string& f : formats) names += (names.empty() ? "" : " or ") + f;
    throw InputError(ctx.file, "not an " + names + " file (root attribute format)");
  }
  const auto version = read_attribute<std::int64_t>(root.object(), "schema_version");
  if (version != schema_version) {
    throw InputError(ctx.file, "schema version " + std::to_string(version) +
                                   ", this engine reads version " + std::to_string(schema_version));
  }
  return file;
}

namespace {

// Reads `e` back from the open file and fails unless it holds what was written.
void verify_entry(hid_t file, const WriteLog::Entry& e, const Context& ctx) {
  const std::string what = e.attribute.empty() ? e.object : e.object + " attribute " + e.attribute;
  const auto differs = [&] {
    ctx.fail(what, "reads back differently from what was written (disk full or failing?)");
  };
  std::vector<unsigned char> bytes;
  if (!e.attribute.empty()) {
    const Handle attribute = checked(
        H5Aopen_by_name(file, e.object.c_str(), e.attribute.c_str(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose, ctx, what, "missing when read back (disk full or failing?)");
    if (e.memory_type < 0) {
      const Handle type = utf8_string_type(ctx, what);
      char* text = nullptr;
      if (H5Aread(attribute.get(), type.get(), &text) < 0 || text == nullptr) differs();
      const bool same = e.text == text;
      H5free_memory(text);
      if (!same) differs();
      return;
    }
    bytes.resize(H5Tget_size(e.memory_type));
    if (H5Aread(attribute.get(), e.memory_type, bytes.data()) < 0) differs();
  } else {
    const Handle dataset = checked(H5Dopen2(file, e.object.c_str(), H5P_DEFAULT), H5Dclose, ctx,
                                   what, "missing when read back (disk full or failing?)");
    const Handle space =
        checked(H5Dget_space(dataset.get()), H5Sclose, ctx, what, "cannot read the shape");
    std::vector<hsize_t> dims(e.dims.size());
    if (H5Sget_simple_extent_ndims(space.get()) != static_cast<int>(e.dims.size()) ||
        (!dims.empty() && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) ||
        dims != e.dims) {
      differs();
    }
    bytes.resize(static_cast<std::size_t>(element_count(dims)) * H5Tget_size(e.memory_type));
    if (!bytes.empty() &&
        H5Dread(dataset.get(), e.memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0) {
      differs();
    }
  }
  if (digest(bytes.data(), bytes.size()) != e.digest) differs();
}

// Opens the written (temporary) file `path` as a reader would and verifies every logged object.
void verify_file(const std::string& path, const WriteLog& log, const Context& ctx) {
  // Its bytes were compared with the sealed image already; this reads them as HDF5 objects.
  const Handle fapl = file_access(ctx, false);
  const Handle file = checked(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, ctx, "",
                              "cannot be opened when read back (disk full or failing?)");
  for (const WriteLog::Entry& e : log.entries) verify_entry(file.get(), e, ctx);
}

// HDF5 1.10's file image carries a stale checksum in superblocks of version 2 and 3 (the image is
// taken before the close writes the final superblock, and the copy's end-of-file address is
// patched without its checksum). Recomputes it as the HDF5 file format specifies: lookup3 over the
// superblock before the checksum field (signature, version, sizes, flags and four addresses).
void repair_superblock_checksum(std::string& image, std::size_t at, const Context& ctx) {
  constexpr std::size_t kFixed = 12;  // signature (8), version, offset size, length size, flags
  if (image.size() < at + kFixed || image.compare(at, 8, "\x89HDF\r\n\x1a\n") != 0) {
    ctx.fail("", "the file's image does not start with its superblock");
  }
  const auto version = static_cast<std::uint8_t>(image[at + 8]);
  if (version < 2) return;  // versions 0 and 1 have no checksum
  const std::size_t covered = kFixed + 4 * static_cast<std::uint8_t>(image[at + 9]);
  if (image.size() < at + covered + 4)
    ctx.fail("", "the file's image is shorter than its superblock");
  const std::uint32_t sum = lookup3(std::string_view(image).substr(at, covered));
  for (int k = 0; k < 4; ++k) image[at + covered + k] = static_cast<char>((sum >> (8 * k)) & 0xff);
}

}  // namespace

void Handle::note_close_failure() {
  ++close_failures;
}

void write_durably(const std::string& path, const std::function<void(Group&)>& fill) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  WriteLog log;
  const Context ctx{path, false, &log};
  const long failures_before = close_failures;
  std::string bytes(kUserBlock, '\0');
  {
    const Handle fapl = file_access(ctx, true);
    const Handle fcpl =
        checked(H5Pcreate(H5P_FILE_CREATE), H5Pclose, ctx, "", "cannot create a property list");
    if (H5Pset_userblock(fcpl.get(), kUserBlock) < 0) ctx.fail("", "cannot set the user block");
    // The root group too is created without times, so that a file's bytes do not depend on the
    // second it was written in.
    if (H5Pset_obj_track_times(fcpl.get(), false) < 0) {
      ctx.fail("", "cannot disable time tracking");
    }
    Handle file = checked(counted_create([&] {
                            return H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
                          }),
                          H5Fclose, ctx, "", "cannot create the file");
    {
      Group root = Group::root(file.get(), ctx);
      fill(root);
    }
    if (counted_write([&] { return H5Fflush(file.get(), H5F_SCOPE_LOCAL); }) < 0) {
      ctx.fail("", "cannot be flushed");
    }
    // The image is the file after its user block.
    const ssize_t size = H5Fget_file_image(file.get(), nullptr, 0);
    if (size <= 0) ctx.fail("", "cannot take the file's image");
    bytes.resize(kUserBlock + static_cast<std::size_t>(size));
    if (counted_write([&] {
          return H5Fget_file_image(file.get(), bytes.data() + kUserBlock,
                                   static_cast<std::size_t>(size)) == size
                     ? 0
                     : -1;
        }) < 0) {
      ctx.fail("", "cannot take the file's image");
    }
    if (!counted_close(file)) ctx.fail("", "cannot be closed");
  }
  if (close_failures != failures_before) ctx.fail("", "an object of it could not be closed");
  repair_superblock_checksum(bytes, kUserBlock, ctx);
  const std::string text = seal_text(std::string_view(bytes).substr(kUserBlock));
  bytes.replace(0, text.size(), text);
  write_file_atomically(path, bytes, [&](const std::string& temp) { verify_file(temp, log, ctx); });
}

}  // namespace xcsfarm::engine::h5

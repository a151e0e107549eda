#pragma once
// A thin layer over HDF5's C API for the engine's results files (engine/trial_file.hpp,
// engine/results.hpp): owned identifiers, groups, scalar attributes, numeric datasets, and durable
// files sealed with a whole-file checksum. Every failure names the file and the object: a file
// given by the user that cannot be read throws InputError, a write that fails std::runtime_error.
// HDF5's own error stack is never printed.
//
// Durability: write_durably() builds the file in memory (HDF5's core driver, so that HDF5 itself
// never meets a full disk), seals its image, writes it with checked system calls under
// `<path>.tmp`, reads it back, verifies every dataset and attribute it wrote against what it meant
// to write (shapes and values, through HDF5), and only then renames it over `<path>` and syncs the
// directory: a file at its final path is always complete and verified. The seal is
// "xcsf-arm fnv1a64 <16 hex digits>\n" in a 512-byte user block (which HDF5, h5py and h5diff
// skip): FNV-1a over every byte after the block, checked before HDF5 sees a file, since HDF5
// checksums neither raw data nor the global heap of variable-length strings, and a flipped byte in
// the latter crashes libhdf5 instead of failing.
//
// Debian's HDF5 is not built thread-safe: callers serialise every call (the scheduler holds one
// mutex for all HDF5 work).

#include <hdf5.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "engine/records.hpp"

namespace xcsfarm::engine::h5 {

// Whom a failure blames: the file given by the user (InputError) or this program's write
// (std::runtime_error). Both messages name the file and the object.
struct WriteLog;

struct Context {
  std::string file;
  bool input = false;
  WriteLog* log = nullptr;  // while writing: what was written, for the read-back

  // `object` is a path in the file, or empty for the file as a whole.
  [[noreturn]] void fail(const std::string& object, const std::string& what) const;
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
  ~Handle() {
    if (!close()) note_close_failure();
  }

  hid_t get() const { return id_; }
  // Counts a close that failed in a destructor, where it cannot throw; write_durably() refuses a
  // file during whose writing one did.
  static void note_close_failure();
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

// `id` owned, or a failure `what` at `object` when HDF5 returned an error.
Handle checked(hid_t id, Handle::Closer closer, const Context& ctx, const std::string& object,
               const std::string& what);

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

class Group {
 public:
  Group(Handle handle, std::string path, const Context& ctx)
      : handle_(std::move(handle)), path_(std::move(path)), ctx_(&ctx) {}

  static Group root(hid_t file, const Context& ctx);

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

  bool has(const std::string& name) const;
  Group create(const std::string& name) const;
  Group open(const std::string& name) const;
  // The names of the group's members, in name order.
  std::vector<std::string> members() const;
  // The names of the object's attributes, in name order.
  std::vector<std::string> attributes() const;

 private:
  Handle handle_;
  std::string path_;
  const Context* ctx_;
};

std::string attribute_name(const Object& o, const std::string& name);

// ---- Writing ----------------------------------------------------------------------------------

void write_attribute(const Object& o, const std::string& name, hid_t file_type, hid_t memory_type,
                     const void* value);
template <typename T>
void write_attribute(const Object& o, const std::string& name, T value) {
  write_attribute(o, name, Type<T>::file(), Type<T>::memory(), &value);
}
// A variable-length UTF-8 string, which h5py decodes to str.
void write_attribute(const Object& o, const std::string& name, const std::string& value);

hsize_t element_count(const std::vector<hsize_t>& dims);

// A dataset of shape `dims` (row-major `data`; a scalar for empty `dims`), chunked and deflated
// from 1024 elements on.
void write_dataset(const Group& g, const std::string& name, hid_t file_type, hid_t memory_type,
                   const void* data, const std::vector<hsize_t>& dims);
template <typename T>
void write_array(const Group& g, const std::string& name, const T* data,
                 const std::vector<hsize_t>& dims) {
  write_dataset(g, name, Type<T>::file(), Type<T>::memory(), data, dims);
}
template <typename T>
void write_vector(const Group& g, const std::string& name, const std::vector<T>& v) {
  write_array(g, name, v.data(), {v.size()});
}
// The dataset `name`, open (e.g. to give it attributes).
Handle open_dataset(const Group& g, const std::string& name);
// A row-major matrix as rows x cols.
void write_rows(const Group& g, const std::string& name, const Rows& m);

// ---- Reading ----------------------------------------------------------------------------------

template <typename T>
struct Array {
  std::vector<hsize_t> dims;
  std::vector<T> data;
};

// The dataset `name` of rank `rank` (any rank for -1), which must hold exactly the element type of
// `memory_type`'s file type `file_type`; its dims into `dims` and its elements through `resize`,
// which receives the element count and returns where to read them.
void read_dataset(const Group& g, const std::string& name, int rank, hid_t file_type,
                  hid_t memory_type, std::vector<hsize_t>& dims,
                  const std::function<void*(std::size_t)>& resize);
template <typename T>
Array<T> read_array(const Group& g, const std::string& name, int rank) {
  Array<T> a;
  read_dataset(g, name, rank, Type<T>::file(), Type<T>::memory(), a.dims, [&](std::size_t n) {
    a.data.resize(n);
    return static_cast<void*>(a.data.data());
  });
  return a;
}
template <typename T>
std::vector<T> read_vector(const Group& g, const std::string& name) {
  return read_array<T>(g, name, 1).data;
}
// A dataset of rank 2 as a row-major matrix.
Rows read_rows(const Group& g, const std::string& name);
// The element type of dataset `name`: its HDF5 class (H5T_INTEGER, H5T_FLOAT, ...).
H5T_class_t dataset_class(const Group& g, const std::string& name);

// A scalar integer attribute.
Handle open_attribute(const Object& o, const std::string& name, H5T_class_t type_class);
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
std::string read_string_attribute(const Object& o, const std::string& name);

// ---- Files ------------------------------------------------------------------------------------

// Writes the HDF5 file at `path` through `fill` (see the file comment). Throws std::runtime_error
// naming the file and the object when any call fails or the read-back differs, leaving no
// temporary file and `path` as it was.
void write_durably(const std::string& path, const std::function<void(Group&)>& fill);

// Opens the file `ctx.file` for reading after checking its seal, that it is an xcsf-arm file of
// `format` (its root attribute `format`) and of schema version `version`.
Handle open_for_reading(const Context& ctx, const std::string& format, int version);
// The same for a file of any of `formats`; `*format` is set to the one it is.
Handle open_for_reading(const Context& ctx, const std::vector<std::string>& formats, int version,
                        std::string* format);

}  // namespace xcsfarm::engine::h5

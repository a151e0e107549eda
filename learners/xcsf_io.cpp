// Binary save and restore of an Xcsf learner. Layout (little-endian, as the host writes it):
//
//   8 bytes  magic "XCSFLRN\0"
//   u32      format version (kFormatVersion)
//   i32 x 4  n, p, m, prediction input
//   options  u64 length, then the options as JSON text (to_json(XcsfOptions): doubles are written
//            in the shortest form that reads back exactly; a key that a later engine adds is
//            absent here and reads as its default, or as the value the writing engine used where
//            the default has changed: with_stored_defaults)
//   counters i64 iteration, learning iterations, the six XcsfEventCounts
//            (covering ... match_set_sum), condensation iteration, micro; u8 condensing
//   fields   i64 K; f64 geometry (K x geo), genome, weights, gains; per field 3 f64 + 3 i64
//   u64      FNV-1a 64 of every byte before it
//
// Format 5, written by the engine before the options were data, is read too: its options are
// binary fields in a fixed order (kFormat5Options) and a statistics window follows the counters.

#include <cstring>
#include <istream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <type_traits>

#include "core/checksum.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners {
namespace {

constexpr char kMagic[8] = {'X', 'C', 'S', 'F', 'L', 'R', 'N', '\0'};
constexpr std::uint32_t kFormatVersion = 6;
constexpr std::uint32_t kFormat5 = 5;

// Format 5's options: every field as it wrote them, in its order; 'i' i32, 'd' f64, 'b' u8.
struct LegacyOption {
  const char* key;
  char type;
};
constexpr LegacyOption kFormat5Options[] = {{"max_population", 'i'},
                                            {"eps0", 'd'},
                                            {"alpha", 'd'},
                                            {"nu", 'd'},
                                            {"beta", 'd'},
                                            {"delta", 'd'},
                                            {"chi", 'd'},
                                            {"mu", 'd'},
                                            {"tau", 'd'},
                                            {"theta_ga", 'd'},
                                            {"theta_del", 'd'},
                                            {"theta_sub", 'd'},
                                            {"condensation_start", 'd'},
                                            {"rls_init", 'd'},
                                            {"rls_lambda", 'd'},
                                            {"learn_only_from_failures", 'b'},
                                            {"offset", 'b'},
                                            {"cover_stretch_min", 'd'},
                                            {"cover_stretch_max", 'd'},
                                            {"stats_window", 'i'},
                                            {"condensation_closest", 'i'},
                                            {"a_priori_error", 'b'},
                                            {"offspring_gain_reset", 'b'},
                                            {"condensation_gain_boost", 'b'},
                                            {"control_fallback_always", 'b'}};

// The event counts in checkpoint order.
constexpr std::int64_t XcsfEventCounts::*kEventCounts[] = {
    &XcsfEventCounts::covering_events,    &XcsfEventCounts::ga_events,
    &XcsfEventCounts::offspring_subsumed, &XcsfEventCounts::offspring_merged,
    &XcsfEventCounts::offspring_inserted, &XcsfEventCounts::match_set_sum};

class Writer {
 public:
  template <typename T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void put_doubles(const std::vector<double>& v) {
    bytes_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  }
  void raw(const char* p, std::size_t size) { bytes_.append(p, size); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::size_t end, std::string source)
      : bytes_(bytes), end_(end), source_(std::move(source)) {}
  template <typename T>
  T get() {
    T v;
    need(sizeof(T));
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void get_doubles(std::vector<double>& v, std::size_t count) {
    need(count * sizeof(double));
    v.resize(count);
    std::memcpy(v.data(), bytes_.data() + pos_, count * sizeof(double));
    pos_ += count * sizeof(double);
  }
  std::string get_text(std::uint64_t size) {
    need(size);
    std::string out(bytes_.data() + pos_, size);
    pos_ += size;
    return out;
  }
  void skip(std::size_t size) {
    need(size);
    pos_ += size;
  }
  void need(std::size_t size) const {
    if (size > end_ - pos_) fail("is truncated");
  }
  [[noreturn]] void fail(const std::string& rule) const { throw InputError(source_, rule); }
  bool at_end() const { return pos_ == end_; }

 private:
  const std::string& bytes_;
  std::size_t end_;
  std::size_t pos_ = 0;
  std::string source_;
};

}  // namespace

class Xcsf::Io {
 public:
  static void write_options(Writer& w, const XcsfOptions& o) {
    const std::string text = to_json(o).dump();
    w.put<std::uint64_t>(text.size());
    w.raw(text.data(), text.size());
  }

  static XcsfOptions read_options(Reader& r) {
    const auto size = r.get<std::uint64_t>();
    const std::string text = r.get_text(size);
    try {
      return xcsf_options_from_json(with_stored_defaults(nlohmann::json::parse(text)), "/options");
    } catch (const std::exception& e) {
      r.fail(std::string("has unreadable options: ") + e.what());
    }
  }

  // Format 5's options and its statistics window (skipped: nothing reads it any more).
  static XcsfOptions read_format5_options(Reader& r, std::int64_t* window) {
    nlohmann::json j = nlohmann::json::object();
    for (const LegacyOption& option : kFormat5Options) {
      switch (option.type) {
        case 'i':
          j[option.key] = r.get<std::int32_t>();
          break;
        case 'd':
          j[option.key] = r.get<double>();
          break;
        default:
          j[option.key] = r.get<std::uint8_t>() != 0;
      }
    }
    *window = j["stats_window"].get<std::int64_t>();
    if (*window < 1) r.fail("has an invalid statistics window");
    try {
      return xcsf_options_from_json(with_stored_defaults(j), "/options");
    } catch (const InputError& e) {
      r.fail(std::string("has invalid options: ") + e.what());
    }
  }

  static std::string save(const Xcsf& x) {
    Writer w;
    w.raw(kMagic, sizeof(kMagic));
    w.put(kFormatVersion);
    w.put<std::int32_t>(x.n_);
    w.put<std::int32_t>(x.p_);
    w.put<std::int32_t>(x.m_);
    w.put<std::int32_t>(static_cast<std::int32_t>(x.dims_.prediction_input));
    write_options(w, x.options_);
    w.put(x.iteration_);
    w.put(x.learning_iterations_);
    for (const auto count : kEventCounts) w.put(x.events_.*count);
    w.put(x.condensation_iteration_);
    w.put(x.micro_);
    w.put<std::uint8_t>(x.condensing_ ? 1 : 0);
    w.put<std::int64_t>(x.macro_size());
    w.put_doubles(x.geometry_);
    w.put_doubles(x.genome_);
    w.put_doubles(x.weights_);
    w.put_doubles(x.gains_);
    for (const FieldStats& s : x.stats_) {
      w.put(s.fitness);
      w.put(s.error);
      w.put(s.set_size);
      w.put(s.numerosity);
      w.put(s.experience);
      w.put(s.time_stamp);
    }
    w.put(::xcsfarm::fnv1a64(w.bytes()));
    return std::move(w.bytes());
  }

  static Xcsf restore(const std::string& bytes, const std::string& source) {
    constexpr std::size_t kChecksum = sizeof(std::uint64_t);
    if (bytes.size() < sizeof(kMagic) + sizeof(std::uint32_t) + kChecksum ||
        std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
      throw InputError(source, "is not a saved XCSF learner (bad magic or too short)");
    }
    const std::size_t body = bytes.size() - kChecksum;
    std::uint64_t stored;
    std::memcpy(&stored, bytes.data() + body, kChecksum);
    Reader r(bytes, body, source);
    r.get<std::uint64_t>();  // magic
    const auto version = r.get<std::uint32_t>();
    if (version != kFormatVersion && version != kFormat5) {
      r.fail("has format version " + std::to_string(version) + ", this build reads versions " +
             std::to_string(kFormat5) + " and " + std::to_string(kFormatVersion) +
             " (an image from a newer engine: run it with that engine)");
    }
    if (::xcsfarm::fnv1a64(std::string_view(bytes.data(), body)) != stored) {
      r.fail("checksum mismatch (the file is corrupt)");
    }
    XcsfDims dims;
    dims.condition_dim = r.get<std::int32_t>();
    dims.prediction_dim = r.get<std::int32_t>();
    dims.output_dim = r.get<std::int32_t>();
    const auto input = r.get<std::int32_t>();
    if (input < 0 || input > 1) r.fail("has an unknown prediction input kind");
    dims.prediction_input = static_cast<PredictionInput>(input);
    std::int64_t window = 0;
    const XcsfOptions options =
        version == kFormat5 ? read_format5_options(r, &window) : read_options(r);
    Xcsf x(dims, options);
    x.iteration_ = r.get<std::int64_t>();
    x.learning_iterations_ = r.get<std::int64_t>();
    for (const auto count : kEventCounts) {
      x.events_.*count = r.get<std::int64_t>();
      if (x.events_.*count < 0) r.fail("has a negative event count");
    }
    x.condensation_iteration_ = r.get<std::int64_t>();
    x.micro_ = r.get<std::int64_t>();
    x.condensing_ = r.get<std::uint8_t>() != 0;
    if (version == kFormat5) {
      const auto next = r.get<std::int64_t>(), count = r.get<std::int64_t>();
      if (next < 0 || next >= window || count < 0 || count > window) {
        r.fail("has inconsistent counters");
      }
      r.skip(static_cast<std::size_t>(window) * (sizeof(double) + 1));
    }
    const auto k = r.get<std::int64_t>();
    if (k < 0 || k > x.capacity_) r.fail("has an invalid population size");
    const auto fields = static_cast<std::size_t>(k);
    r.get_doubles(x.geometry_, fields * x.geo_stride_);
    r.get_doubles(x.genome_, fields * x.gen_stride_);
    r.get_doubles(x.weights_, fields * x.w_stride_);
    r.get_doubles(x.gains_, fields * x.v_stride_);
    x.stats_.resize(fields);
    std::int64_t micro = 0;
    for (FieldStats& s : x.stats_) {
      s.fitness = r.get<double>();
      s.error = r.get<double>();
      s.set_size = r.get<double>();
      s.numerosity = r.get<std::int64_t>();
      s.experience = r.get<std::int64_t>();
      s.time_stamp = r.get<std::int64_t>();
      if (s.numerosity < 1) r.fail("has a field with numerosity below 1");
      micro += s.numerosity;
    }
    if (!r.at_end()) r.fail("has trailing bytes");
    for (int i = 0; i < x.macro_size(); ++i) x.sync_box(i, nullptr);
    if (micro != x.micro_) r.fail("has inconsistent counters");
    return x;
  }
};

void Xcsf::save(std::ostream& out) const {
  const std::string bytes = Io::save(*this);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string Xcsf::save_to_string() const {
  return Io::save(*this);
}

Xcsf Xcsf::restore(std::istream& in, const std::string& source) {
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return Io::restore(bytes, source);
}

Xcsf Xcsf::restore_from_string(const std::string& bytes, const std::string& source) {
  return Io::restore(bytes, source);
}

}  // namespace xcsfarm::learners

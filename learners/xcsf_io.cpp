// Binary save and restore of an Xcsf learner. Layout (little-endian, as the host writes it):
//
//   8 bytes  magic "XCSFLRN\0"
//   u32      format version (kFormatVersion)
//   i32 x 4  n, p, m, prediction input
//   options  every XcsfOptions field in declaration order (f64, i32 and u8 for the bool)
//   counters i64 iteration, learning iterations, the six XcsfEventCounts
//            (covering ... match_set_sum), condensation iteration, micro; u8 condensing
//   window   i64 next, count; f64 x stats_window errors; u8 x stats_window learned flags
//   fields   i64 K; f64 geometry (K x geo), genome, weights, gains; per field 3 f64 + 3 i64
//   u64      FNV-1a 64 of every byte before it

#include <cstring>
#include <istream>
#include <iterator>
#include <ostream>
#include <sstream>
#include <type_traits>

#include "learners/checksum.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners {
namespace {

constexpr char kMagic[8] = {'X', 'C', 'S', 'F', 'L', 'R', 'N', '\0'};
constexpr std::uint32_t kFormatVersion = 5;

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
    w.put<std::int32_t>(o.max_population);
    for (const double v :
         {o.eps0, o.alpha, o.nu, o.beta, o.delta, o.chi, o.mu, o.tau, o.theta_ga, o.theta_del,
          o.theta_sub, o.condensation_start, o.rls_init, o.rls_lambda}) {
      w.put(v);
    }
    w.put<std::uint8_t>(o.learn_only_from_failures ? 1 : 0);
    w.put<std::uint8_t>(o.offset ? 1 : 0);
    w.put(o.cover_stretch_min);
    w.put(o.cover_stretch_max);
    w.put<std::int32_t>(o.stats_window);
    w.put<std::int32_t>(o.condensation_closest);
    w.put<std::uint8_t>(o.a_priori_error ? 1 : 0);
    w.put<std::uint8_t>(o.offspring_gain_reset ? 1 : 0);
    w.put<std::uint8_t>(o.condensation_gain_boost ? 1 : 0);
    w.put<std::uint8_t>(o.control_fallback_always ? 1 : 0);
  }

  static XcsfOptions read_options(Reader& r) {
    XcsfOptions o;
    o.max_population = r.get<std::int32_t>();
    for (double* v :
         {&o.eps0, &o.alpha, &o.nu, &o.beta, &o.delta, &o.chi, &o.mu, &o.tau, &o.theta_ga,
          &o.theta_del, &o.theta_sub, &o.condensation_start, &o.rls_init, &o.rls_lambda}) {
      *v = r.get<double>();
    }
    o.learn_only_from_failures = r.get<std::uint8_t>() != 0;
    o.offset = r.get<std::uint8_t>() != 0;
    o.cover_stretch_min = r.get<double>();
    o.cover_stretch_max = r.get<double>();
    o.stats_window = r.get<std::int32_t>();
    o.condensation_closest = r.get<std::int32_t>();
    o.a_priori_error = r.get<std::uint8_t>() != 0;
    o.offspring_gain_reset = r.get<std::uint8_t>() != 0;
    o.condensation_gain_boost = r.get<std::uint8_t>() != 0;
    o.control_fallback_always = r.get<std::uint8_t>() != 0;
    return o;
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
    w.put(x.window_next_);
    w.put(x.window_count_);
    w.put_doubles(x.window_error_);
    w.raw(reinterpret_cast<const char*>(x.window_learned_.data()), x.window_learned_.size());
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
    w.put(fnv1a64(w.bytes()));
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
    if (version != kFormatVersion) {
      r.fail("has format version " + std::to_string(version) + ", this build reads " +
             std::to_string(kFormatVersion));
    }
    if (fnv1a64(std::string_view(bytes.data(), body)) != stored) {
      r.fail("checksum mismatch (the file is corrupt)");
    }
    XcsfDims dims;
    dims.condition_dim = r.get<std::int32_t>();
    dims.prediction_dim = r.get<std::int32_t>();
    dims.output_dim = r.get<std::int32_t>();
    const auto input = r.get<std::int32_t>();
    if (input < 0 || input > 1) r.fail("has an unknown prediction input kind");
    dims.prediction_input = static_cast<PredictionInput>(input);
    const XcsfOptions options = read_options(r);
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
    x.window_next_ = r.get<std::int64_t>();
    x.window_count_ = r.get<std::int64_t>();
    const auto window = static_cast<std::size_t>(options.stats_window);
    r.get_doubles(x.window_error_, window);
    for (std::size_t k = 0; k < window; ++k) x.window_learned_[k] = r.get<std::uint8_t>();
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
    x.rebuild_boxes();
    if (micro != x.micro_ || x.window_next_ < 0 || x.window_next_ >= options.stats_window ||
        x.window_count_ < 0 || x.window_count_ > options.stats_window) {
      r.fail("has inconsistent counters");
    }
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

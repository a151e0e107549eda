#pragma once
// Options as data: every configuration struct describes its fields once, and the JSON reader and
// writer, the validator, the JSON Schema and the options reference are derived from that one
// description (core/fields_json.hpp, core/fields_schema.hpp).
//
// A struct takes part by specialising Described<T> next to its definition:
//
//   template <>
//   struct Described<BabblingOptions> {
//     static constexpr const char* kName = "babbling";   // its $defs name in the schema
//     static constexpr const char* kDoc = "Goal babbling during learning (paper section 4).";
//     template <typename Self, typename Visit>           // Self: the struct, const or not
//     static void fields(Self& o, Visit&& visit) {
//       visit(o.reach_distance, Field("reach_distance", FieldGroup::kProtocol,
//                                     "a new goal once this close to the old one")
//                                   .unit("arm lengths").in_left_open(0, 1));
//       visit(o.max_steps, Field("max_steps", FieldGroup::kProtocol, "...").at_least(1));
//     }
//   };
//
// The member's C++ type says what its JSON is: bool, an integer type (its range is checked
// exactly), double, std::string, an enum with EnumNames<E>, Eigen::Vector3d (three numbers),
// std::vector<double>, std::optional<double> or <Eigen::Vector3d> (absent means unset), another
// described struct (an object) or a std::vector of one (an array of objects). A field whose JSON
// needs more than its type says (an arm given by name, file or object) passes a codec as a third
// argument (see core/fields_json.hpp). The struct's default member initialisers are the defaults,
// or Described<T>::defaults() where the struct has one.
//
// Rules that span fields are data too, so that the validator applies them and the reference lists
// them: `static constexpr CrossRule<T> kCrossRules[] = {...};` in Described<T> (and, for a rule
// whose pointer depends on the value, `static void check(...)`, see HasCheck). So are keys that
// were removed: `static constexpr RetiredKey kRetired[] = {...};` (accepted and ignored).

#include <array>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

namespace xcsfarm {

// What a field is for, as the options reference groups them:
//   paper         stated by the paper (its symbols and values are the defaults);
//   protocol      what the paper leaves open and the engine fixes (test tasks, goal babbling);
//   engine        how the engine runs and records, without effect on what is learnt;
//   experimental  research switches measured against the paper's reading; their defaults are
//                 the reading the project keeps (docs/REPRODUCTION.md, research/).
enum class FieldGroup { kPaper, kProtocol, kEngine, kExperimental };

constexpr const char* group_name(FieldGroup group) {
  switch (group) {
    case FieldGroup::kPaper:
      return "paper";
    case FieldGroup::kProtocol:
      return "protocol";
    case FieldGroup::kEngine:
      return "engine";
    case FieldGroup::kExperimental:
      return "experimental";
  }
  return "?";
}

// An interval of allowed numbers, open or closed at each end (infinite ends: unbounded).
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  constexpr bool has_min() const { return min > -std::numeric_limits<double>::infinity(); }
  constexpr bool has_max() const { return max < std::numeric_limits<double>::infinity(); }
  constexpr bool contains(double v) const {
    const bool above = min_open ? v > min : v >= min;
    const bool below = max_open ? v < max : v <= max;
    return above && below;
  }
  // The rule a value outside the range breaks: "must be at least 1", "must be in (0, 1]", ...;
  // empty for an unbounded range.
  std::string rule() const;
  // The range as a reader of the reference sees it: ">= 1", "(0, 1]", ...; empty when unbounded.
  std::string text() const;
};

// One field's description: its JSON key, group, one-line doc, unit and allowed range, built as
// Field("eps0", FieldGroup::kPaper, "target error").unit("cm per step").greater_than(0).
class Field {
 public:
  constexpr Field(const char* key, FieldGroup group, const char* doc)
      : key_(key), group_(group), doc_(doc) {}

  constexpr Field unit(const char* unit) const {
    return with([&](Field& f) { f.unit_ = unit; });
  }
  constexpr Field at_least(double lo) const { return bounded(lo, false, kInf, false); }
  constexpr Field greater_than(double lo) const { return bounded(lo, true, kInf, false); }
  constexpr Field at_most(double hi) const { return bounded(-kInf, false, hi, false); }
  constexpr Field in_closed(double lo, double hi) const { return bounded(lo, false, hi, false); }
  constexpr Field in_left_open(double lo, double hi) const { return bounded(lo, true, hi, false); }
  constexpr Field in_right_open(double lo, double hi) const { return bounded(lo, false, hi, true); }
  // The key must be present (joint names and limits in an arm file).
  constexpr Field required() const {
    return with([](Field& f) { f.required_ = true; });
  }
  // A string field that may be empty.
  constexpr Field allow_empty() const {
    return with([](Field& f) { f.allow_empty_ = true; });
  }
  // An array field holds lo to hi elements (stated in the schema; the struct's validator checks).
  constexpr Field count(int lo, int hi) const {
    return with([&](Field& f) {
      f.count_min_ = lo;
      f.count_max_ = hi;
    });
  }
  // A longer explanation for the reference, beyond the one-line doc.
  constexpr Field note(const char* note) const {
    return with([&](Field& f) { f.note_ = note; });
  }

  constexpr const char* key() const { return key_; }
  constexpr FieldGroup group() const { return group_; }
  constexpr const char* doc() const { return doc_; }
  constexpr const char* unit() const { return unit_; }
  constexpr const char* note() const { return note_; }
  constexpr const Range& range() const { return range_; }
  constexpr bool is_required() const { return required_; }
  constexpr bool empty_allowed() const { return allow_empty_; }
  constexpr int count_min() const { return count_min_; }
  constexpr int count_max() const { return count_max_; }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  template <typename F>
  constexpr Field with(F change) const {
    Field copy = *this;
    change(copy);
    return copy;
  }
  constexpr Field bounded(double lo, bool lo_open, double hi, bool hi_open) const {
    return with([&](Field& f) { f.range_ = Range{lo, hi, lo_open, hi_open}; });
  }

  const char* key_;
  FieldGroup group_;
  const char* doc_;
  const char* unit_ = "";
  const char* note_ = "";
  Range range_{};
  bool required_ = false;
  bool allow_empty_ = false;
  int count_min_ = 0;
  int count_max_ = 0;  // 0: no upper bound
};

// The JSON names of an enum's values, in the order the reference lists them. Specialise with
//   static constexpr std::array<std::pair<std::string_view, E>, K> kNames = {{...}};
template <typename E>
struct EnumNames;

template <typename E>
concept NamedEnum = std::is_enum_v<E> && requires {
  EnumNames<E>::kNames;
};

template <NamedEnum E>
std::string enum_name(E value) {
  for (const auto& [name, v] : EnumNames<E>::kNames) {
    if (v == value) return std::string(name);
  }
  return "?";
}

// "a, b, c": the valid names, for messages and the reference.
template <NamedEnum E>
std::string enum_name_list() {
  std::string out;
  for (const auto& [name, v] : EnumNames<E>::kNames)
    out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

// The value named `name`, or nothing.
template <NamedEnum E>
std::optional<E> enum_from_name(std::string_view name) {
  for (const auto& [n, v] : EnumNames<E>::kNames) {
    if (n == name) return v;
  }
  return std::nullopt;
}

// A rule over several fields of T: `holds` says whether it is met; when not, the problem is
// reported at `key` (a JSON pointer relative to T's object, without the leading slash) with
// `rule`, followed by `detail`'s text (e.g. " (10000)") when there is one. A rule that several
// fields can break alike may name the one to report with `key_of` (`key` is then what the
// reference lists).
template <typename T>
struct CrossRule {
  const char* key;
  const char* rule;
  bool (*holds)(const T&);
  std::string (*detail)(const T&) = nullptr;
  const char* (*key_of)(const T&) = nullptr;
};

struct ReadContext;   // core/fields_json.hpp
class SchemaBuilder;  // core/fields_schema.hpp

// A key that an earlier engine wrote and this one no longer has: accepted and ignored, so that
// stored configurations and manifests written for it keep working; `why` says what replaced it.
struct RetiredKey {
  const char* key;
  const char* why;
};

// Specialised for every described struct (see the file comment).
template <typename T>
struct Described;

template <typename T>
concept DescribedStruct = requires {
  { Described<T>::kName } -> std::convertible_to<const char*>;
  { Described<T>::kDoc } -> std::convertible_to<const char*>;
};

template <typename T>
concept HasCrossRules = DescribedStruct<T> && requires {
  Described<T>::kCrossRules;
};

// A rule that a cross rule cannot state, because its pointer depends on the value (an element of
// an array): `static void check(const T&, const std::string& pointer, std::vector<InputProblem>&)`
// in Described<T>, run after the cross rules.
template <typename T>
concept HasCheck = DescribedStruct<T> && requires {
  &Described<T>::check;
};

template <typename T>
concept HasRetiredKeys = DescribedStruct<T> && requires {
  Described<T>::kRetired;
};

template <typename T>
concept HasDefaults = DescribedStruct<T> && requires {
  Described<T>::defaults();
};

// The struct's defaults: Described<T>::defaults() where it has one, else T{}.
template <DescribedStruct T>
T default_instance() {
  if constexpr (HasDefaults<T>) {
    return Described<T>::defaults();
  } else {
    return T{};
  }
}

// Calls visit(member, field) (or visit(member, field, codec)) for every field of `object`, in the
// order of its description. `object` may be const.
template <typename Self, typename Visit>
requires DescribedStruct<std::remove_const_t<Self>>
void for_each_field(Self& object, Visit&& visit) {
  Described<std::remove_const_t<Self>>::fields(object, visit);
}

// ---- Range ------------------------------------------------------------------------------------

// A number as a message shows it: integral values without a fractional part ("1", not "1.0"),
// others in the shortest form that reads back exactly.
inline std::string format_number(double v) {
  if (std::isfinite(v) && std::floor(v) == v && std::abs(v) < 1e15) {
    return std::to_string(static_cast<long long>(v));
  }
  return nlohmann::json(v).dump();
}

inline std::string Range::rule() const {
  if (has_min() && has_max()) {
    return "must be in " + text();
  }
  if (has_min())
    return (min_open ? "must be greater than " : "must be at least ") + format_number(min);
  if (has_max()) return (max_open ? "must be less than " : "must be at most ") + format_number(max);
  return "";
}

inline std::string Range::text() const {
  if (has_min() && has_max()) {
    return std::string(min_open ? "(" : "[") + format_number(min) + ", " + format_number(max) +
           (max_open ? ")" : "]");
  }
  if (has_min()) return (min_open ? "> " : ">= ") + format_number(min);
  if (has_max()) return (max_open ? "< " : "<= ") + format_number(max);
  return "";
}

}  // namespace xcsfarm

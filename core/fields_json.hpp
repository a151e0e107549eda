#pragma once
// JSON for described structs (core/fields.hpp): reading with every problem named by its JSON
// pointer, writing the fully resolved form, and validating a struct built in code, all derived
// from Described<T>::fields().
//
//   XcsfOptions o = read_described<XcsfOptions>(json, "/xcsf");  // throws InputError
//   nlohmann::json j = write_described(o);                        // every field, defaults too
//   std::vector<InputProblem> p = validate_described(o, "/xcsf"); // ranges and cross rules
//
// A field whose JSON is more than its C++ type passes a codec to its visit: a type with
//   static void read(const nlohmann::json& j, const std::string& pointer, const ReadContext& ctx,
//                    T& out, std::vector<InputProblem>& problems);
//   static nlohmann::json write(const T& value);
// (and, for the schema and the reference, what core/fields_schema.hpp asks of it).

#include <Eigen/Core>
#include <cmath>
#include <concepts>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/errors.hpp"
#include "core/fields.hpp"
#include "core/json_reader.hpp"

namespace xcsfarm {

// What reading may need beyond the JSON: the directory that relative file paths resolve against.
struct ReadContext {
  std::string base_dir = ".";
};

namespace fields_detail {

template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {
  using Element = T;
};

template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};

// The codec a visit passed (the pack of one), as a type.
template <typename... C>
struct CodecOf;
template <typename C>
struct CodecOf<C> {
  using type = std::remove_cvref_t<C>;
};

template <typename T>
concept Integer = std::integral<T> && !std::same_as<T, bool>;

template <typename T>
concept DescribedVector = IsVector<T>::value && DescribedStruct<typename IsVector<T>::Element>;

template <typename T>
concept FixedVector3 = std::same_as<T, Eigen::Vector3d>;

inline NumberRule rule_of(const Field& f) {
  const Range range = f.range();
  if (!range.has_min() && !range.has_max()) return any_number();
  return [range](double v) { return range.contains(v) ? std::string() : range.rule(); };
}

template <NamedEnum E>
std::vector<std::pair<std::string, E>> choices() {
  std::vector<std::pair<std::string, E>> out;
  for (const auto& [name, value] : EnumNames<E>::kNames) out.emplace_back(std::string(name), value);
  return out;
}

template <DescribedStruct T>
void read_fields(JsonReader& r, T& out, const ReadContext& ctx,
                 std::vector<InputProblem>& problems);

template <DescribedStruct T>
void cross_check(const T& value, const std::string& pointer, std::vector<InputProblem>& problems);

// Reads the value of one field from the object `r` reads, by the member's type.
template <typename M>
void read_member(JsonReader& r, M& member, const Field& f, const ReadContext& ctx,
                 std::vector<InputProblem>& problems) {
  const std::string key = f.key();
  if (f.is_required() && !r.has(key)) {
    r.field(key);
    r.problem(key, "is required");
    return;
  }
  if constexpr (std::same_as<M, bool>) {
    r.boolean(key, member);
  } else if constexpr (Integer<M>) {
    r.integer(key, member, rule_of(f));
  } else if constexpr (std::floating_point<M>) {
    r.number(key, member, rule_of(f));
  } else if constexpr (std::same_as<M, std::string>) {
    r.string(key, member, f.empty_allowed());
  } else if constexpr (NamedEnum<M>) {
    r.choice(key, member, choices<M>());
  } else if constexpr (FixedVector3<M>) {
    r.numbers(key, member, 3, rule_of(f));
  } else if constexpr (std::same_as<M, std::vector<double>>) {
    const nlohmann::json* j = r.field(key);
    if (j == nullptr) return;
    if (!j->is_array()) {
      r.problem(key, std::string("must be an array of numbers") +
                         (*f.unit() != '\0' ? std::string(" (") + f.unit() + ")" : "") + ", not " +
                         json_type_name(*j));
      return;
    }
    std::vector<double> values(j->size());
    if (r.numbers(key, values, static_cast<int>(j->size()), rule_of(f))) {
      member = std::move(values);
    }
  } else if constexpr (IsOptional<M>::value) {
    typename M::value_type value{};
    if constexpr (FixedVector3<typename M::value_type>) {
      if (r.numbers(key, value, 3, rule_of(f))) member = value;
    } else {
      if (r.number(key, value, rule_of(f))) member = value;
    }
  } else if constexpr (DescribedStruct<M>) {
    const nlohmann::json* j = r.field(key);
    if (j == nullptr) return;
    JsonReader sub(*j, r.pointer_to(key), problems);
    if (!sub.ok()) return;
    read_fields(sub, member, ctx, problems);
    sub.finish();
    cross_check(member, sub.pointer(), problems);
  } else if constexpr (DescribedVector<M>) {
    using E = typename IsVector<M>::Element;
    const nlohmann::json* j = r.field(key);
    if (j == nullptr) return;
    if (!j->is_array()) {
      r.problem(key, std::string("must be an array of ") + Described<E>::kName + " objects, not " +
                         json_type_name(*j));
      return;
    }
    M values;
    for (std::size_t i = 0; i < j->size(); ++i) {
      E element = default_instance<E>();
      JsonReader sub((*j)[i], r.pointer_to(key) + "/" + std::to_string(i), problems);
      if (sub.ok()) {
        read_fields(sub, element, ctx, problems);
        sub.finish();
      }
      values.push_back(std::move(element));
    }
    member = std::move(values);
  } else {
    static_assert(sizeof(M) == 0, "no JSON reading for this member type: pass a codec");
  }
}

class ReadVisitor {
 public:
  ReadVisitor(JsonReader& r, const ReadContext& ctx, std::vector<InputProblem>& problems)
      : r_(r), ctx_(ctx), problems_(problems) {}

  template <typename M>
  void operator()(M& member, const Field& f) const {
    read_member(r_, member, f, ctx_, problems_);
  }
  template <typename M, typename Codec>
  void operator()(M& member, const Field& f, const Codec&) const {
    const nlohmann::json* j = r_.field(f.key());
    if (j == nullptr) {
      if (f.is_required()) r_.problem(f.key(), "is required");
      return;
    }
    Codec::read(*j, r_.pointer_to(f.key()), ctx_, member, problems_);
  }

 private:
  JsonReader& r_;
  const ReadContext& ctx_;
  std::vector<InputProblem>& problems_;
};

template <DescribedStruct T>
void read_fields(JsonReader& r, T& out, const ReadContext& ctx,
                 std::vector<InputProblem>& problems) {
  for_each_field(out, ReadVisitor(r, ctx, problems));
  if constexpr (HasRetiredKeys<T>) {
    for (const RetiredKey& retired : Described<T>::kRetired) r.field(retired.key);
  }
}

template <DescribedStruct T>
void cross_check(const T& value, const std::string& pointer, std::vector<InputProblem>& problems) {
  if constexpr (HasCrossRules<T>) {
    for (const CrossRule<T>& rule : Described<T>::kCrossRules) {
      if (rule.holds(value)) continue;
      std::string text = rule.rule;
      if (rule.detail != nullptr) text += rule.detail(value);
      const char* key = rule.key_of != nullptr ? rule.key_of(value) : rule.key;
      problems.push_back({pointer + "/" + key, std::move(text)});
    }
  }
  // Rules whose pointer depends on the value (an element of an array), in code.
  if constexpr (HasCheck<T>) Described<T>::check(value, pointer, problems);
}

template <typename M>
nlohmann::json write_member(const M& member) {
  if constexpr (NamedEnum<M>) {
    return enum_name(member);
  } else if constexpr (FixedVector3<M>) {
    return nlohmann::json::array({member.x(), member.y(), member.z()});
  } else if constexpr (DescribedStruct<M>) {
    nlohmann::json out = nlohmann::json::object();
    for_each_field(member, [&out](const auto& m, const Field& f, auto&&... codec) {
      if constexpr (sizeof...(codec) == 1) {
        out[f.key()] = CodecOf<decltype(codec)...>::type::write(m);
      } else if constexpr (IsOptional<std::remove_cvref_t<decltype(m)>>::value) {
        if (m) out[f.key()] = write_member(*m);
      } else {
        out[f.key()] = write_member(m);
      }
    });
    return out;
  } else if constexpr (DescribedVector<M>) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& element : member) out.push_back(write_member(element));
    return out;
  } else {
    return member;
  }
}

// The problem of the numbers `values` of a vector field (three numbers, or a list): each must be
// finite and in the field's range. One problem at the field's pointer, naming the element.
template <typename Values>
void validate_elements(const Values& values, const Field& f, const std::string& at,
                       std::vector<InputProblem>& problems) {
  using Index = decltype(values.size());
  for (Index i = 0; i < values.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v)) {
      problems.push_back({at, "must be finite"});
      return;
    }
    if (!f.range().contains(v)) {
      problems.push_back({at, "must have every element in " + f.range().text() + " (element " +
                                  std::to_string(i) + " is " + format_number(v) + ")"});
      return;
    }
  }
}

// The problems of a value built in code: numbers finite and in range (each element of a vector),
// enums named, strings not empty (unless allowed), nested structs, then the cross rules.
template <DescribedStruct T>
void validate_fields(const T& value, const std::string& pointer,
                     std::vector<InputProblem>& problems) {
  const std::size_t before = problems.size();
  for_each_field(value, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    const std::string at = pointer + "/" + f.key();
    if constexpr (sizeof...(codec) == 1) {
      // A codec's value is checked where it is read (and by its own type's validator).
    } else if constexpr (Integer<M> || std::floating_point<M>) {
      const double v = static_cast<double>(m);
      if (std::floating_point<M> && !std::isfinite(v)) {
        problems.push_back({at, "must be a finite number"});
      } else if (!f.range().contains(v)) {
        problems.push_back({at, f.range().rule()});
      }
    } else if constexpr (FixedVector3<M> || std::same_as<M, std::vector<double>>) {
      validate_elements(m, f, at, problems);
    } else if constexpr (IsOptional<M>::value) {
      if constexpr (FixedVector3<typename M::value_type>) {
        if (m) validate_elements(*m, f, at, problems);
      } else if (m && !std::isfinite(*m)) {
        problems.push_back({at, "must be a finite number"});
      } else if (m && !f.range().contains(*m)) {
        problems.push_back({at, f.range().rule()});
      }
    } else if constexpr (std::same_as<M, std::string>) {
      if (m.empty() && !f.empty_allowed()) problems.push_back({at, "must not be empty"});
    } else if constexpr (NamedEnum<M>) {
      if (enum_name(m) == "?") problems.push_back({at, "is not a valid value"});
    } else if constexpr (DescribedStruct<M>) {
      validate_fields(m, at, problems);
    } else if constexpr (DescribedVector<M>) {
      for (std::size_t i = 0; i < m.size(); ++i) {
        validate_fields(m[i], at + "/" + std::to_string(i), problems);
      }
    }
  });
  if (problems.size() == before) cross_check(value, pointer, problems);
}

}  // namespace fields_detail

// Reads `j` (the object at `pointer` in its document) over `defaults`: every problem (types,
// ranges, unknown keys, required keys, then the cross rules, applied to what was read with the
// defaults in place of what could not be) by its JSON pointer.
template <DescribedStruct T>
T read_described(const nlohmann::json& j, const std::string& pointer = "",
                 T defaults = default_instance<T>(), const ReadContext& ctx = {}) {
  std::vector<InputProblem> problems;
  JsonReader r(j, pointer, problems);
  if (r.ok()) {
    fields_detail::read_fields(r, defaults, ctx, problems);
    r.finish();
    fields_detail::cross_check(defaults, pointer, problems);
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return defaults;
}

// The fully resolved JSON of `value`: every field, defaults included.
template <DescribedStruct T>
nlohmann::json write_described(const T& value) {
  return fields_detail::write_member(value);
}

// Every problem of `value` built in code, each named below `pointer`.
template <DescribedStruct T>
std::vector<InputProblem> validate_described(const T& value, const std::string& pointer = "") {
  std::vector<InputProblem> problems;
  fields_detail::validate_fields(value, pointer, problems);
  return problems;
}

}  // namespace xcsfarm

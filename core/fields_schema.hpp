#pragma once
// The JSON Schema (draft 2020-12) and the options reference of described structs
// (core/fields.hpp), derived from the same Described<T>::fields() as the reader and the writer, so
// that neither can drift from the engine.
//
//   SchemaBuilder b;
//   nlohmann::json ref = b.object_ref<TrialConfig>();   // defines $defs/trialConfig and friends
//   nlohmann::json defs = b.defs();
//
// Every described struct S gets two definitions: S::kName, the object (every key optional unless
// required, unknown keys rejected, defaults stated), and S::kName + "Patch", an RFC 7386 merge
// patch of it (every key optional, null removes it). A codec (core/fields_json.hpp) adds
//   static nlohmann::json schema(SchemaBuilder&);        // its value
//   static nlohmann::json patch_schema(SchemaBuilder&);  // a merge patch of it
//   static nlohmann::json default_json();                // its default as the reference shows it
//   static std::string type_text();                      // its type as the reference shows it

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/fields.hpp"
#include "core/fields_json.hpp"

namespace xcsfarm {

class SchemaBuilder {
 public:
  // {"$ref": "#/$defs/<T's name>"}, defining the object and its patch on first use.
  template <DescribedStruct T>
  nlohmann::json object_ref();
  // {"$ref": "#/$defs/<T's name>Patch"}.
  template <DescribedStruct T>
  nlohmann::json patch_ref() {
    object_ref<T>();
    return ref(std::string(Described<T>::kName) + "Patch");
  }

  static nlohmann::json ref(const std::string& name) { return {{"$ref", "#/$defs/" + name}}; }
  bool defined(const std::string& name) const { return defs_.contains(name); }
  void define(const std::string& name, nlohmann::json schema) { defs_[name] = std::move(schema); }
  const nlohmann::json& defs() const { return defs_; }

 private:
  nlohmann::json defs_ = nlohmann::json::object();
};

namespace fields_detail {

// Whether a field of type M holds several numbers, each in the field's range.
template <typename M>
constexpr bool holds_numbers() {
  if constexpr (IsOptional<M>::value) {
    return holds_numbers<typename M::value_type>();
  } else {
    return FixedVector3<M> || std::same_as<M, std::vector<double>>;
  }
}

// The field's documentation as a schema description: the doc, the unit, the allowed range (of
// each element, for a field of several numbers), the group when it is experimental, and the note.
inline std::string describe_field(const Field& f, const std::string& extra = "",
                                  bool elements = false) {
  std::string text = f.doc();
  if (!text.empty() && text.back() != '.') text += ".";
  if (*f.unit() != '\0') text += std::string(" Unit: ") + f.unit() + ".";
  if (const std::string range = f.range().text(); !range.empty()) {
    text += (elements ? " Each element in " : " In ") + range + ".";
  }
  if (!extra.empty()) text += " " + extra;
  if (*f.note() != '\0') text += std::string(" ") + f.note();
  if (f.group() == FieldGroup::kExperimental) {
    text = "[experimental: a research switch; the default is the project's reading] " + text;
  }
  return text;
}

// The bounds of a number field: the range's, within what the C++ type holds.
template <typename M>
void add_bounds(nlohmann::json& s, const Field& f) {
  const Range& r = f.range();
  if constexpr (Integer<M>) {
    using L = std::numeric_limits<M>;
    nlohmann::json lo = L::lowest(), hi = L::max();
    if (r.has_min() && r.min > static_cast<double>(L::lowest())) {
      lo = static_cast<std::int64_t>(r.min) + (r.min_open ? 1 : 0);
    }
    if (r.has_max() && r.max < static_cast<double>(L::max())) {
      hi = static_cast<std::int64_t>(r.max) - (r.max_open ? 1 : 0);
    }
    s["minimum"] = lo;
    s["maximum"] = hi;
  } else {
    if (r.has_min()) s[r.min_open ? "exclusiveMinimum" : "minimum"] = r.min;
    if (r.has_max()) s[r.max_open ? "exclusiveMaximum" : "maximum"] = r.max;
  }
}

// The schema of a member's value (without its description and default).
template <typename M>
nlohmann::json value_schema(SchemaBuilder& b, const Field& f) {
  if constexpr (std::same_as<M, bool>) {
    return {{"type", "boolean"}};
  } else if constexpr (Integer<M>) {
    nlohmann::json s = {{"type", "integer"}};
    add_bounds<M>(s, f);
    return s;
  } else if constexpr (std::floating_point<M>) {
    nlohmann::json s = {{"type", "number"}};
    add_bounds<M>(s, f);
    return s;
  } else if constexpr (IsOptional<M>::value) {
    return value_schema<typename M::value_type>(b, f);
  } else if constexpr (std::same_as<M, std::string>) {
    nlohmann::json s = {{"type", "string"}};
    if (!f.empty_allowed()) s["minLength"] = 1;
    return s;
  } else if constexpr (NamedEnum<M>) {
    nlohmann::json names = nlohmann::json::array();
    for (const auto& [name, value] : EnumNames<M>::kNames) names.push_back(std::string(name));
    return {{"type", "string"}, {"enum", names}};
  } else if constexpr (FixedVector3<M> || std::same_as<M, std::vector<double>>) {
    nlohmann::json item = {{"type", "number"}};
    add_bounds<double>(item, f);
    nlohmann::json s = {{"type", "array"}, {"items", item}};
    if constexpr (FixedVector3<M>) {
      s["minItems"] = 3;
      s["maxItems"] = 3;
    }
    return s;
  } else if constexpr (DescribedStruct<M>) {
    return b.object_ref<M>();
  } else if constexpr (DescribedVector<M>) {
    nlohmann::json s = {{"type", "array"},
                        {"items", b.object_ref<typename IsVector<M>::Element>()}};
    if (f.count_min() > 0) s["minItems"] = f.count_min();
    if (f.count_max() > 0) s["maxItems"] = f.count_max();
    return s;
  } else {
    static_assert(sizeof(M) == 0, "no schema for this member type: pass a codec");
  }
}

template <DescribedStruct T>
nlohmann::json object_schema(SchemaBuilder& b) {
  const T defaults = default_instance<T>();
  nlohmann::json properties = nlohmann::json::object();
  nlohmann::json required = nlohmann::json::array();
  for_each_field(defaults, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    nlohmann::json s;
    if constexpr (sizeof...(codec) == 1) {
      using Codec = typename CodecOf<decltype(codec)...>::type;
      s = Codec::schema(b);
      s["default"] = Codec::default_json();
    } else {
      s = value_schema<M>(b, f);
      if constexpr (!DescribedStruct<M> && !IsOptional<M>::value) {
        if (!f.is_required()) s["default"] = write_member(m);
      }
    }
    s["description"] = describe_field(f, "", holds_numbers<M>());
    if (f.is_required()) required.push_back(f.key());
    properties[f.key()] = std::move(s);
  });
  if constexpr (HasRetiredKeys<T>) {
    for (const RetiredKey& retired : Described<T>::kRetired) {
      properties[retired.key] = {
          {"deprecated", true},
          {"description", std::string("Retired, accepted and ignored: ") + retired.why}};
    }
  }
  std::string doc = Described<T>::kDoc;
  if constexpr (HasCrossRules<T>) {
    doc += " Checked by the engine only:";
    for (const CrossRule<T>& rule : Described<T>::kCrossRules) {
      doc += std::string(" /") + rule.key + " " + rule.rule + ";";
    }
    doc.back() = '.';
  }
  doc += " Unknown keys are rejected.";
  nlohmann::json s = {{"type", "object"},
                      {"description", doc},
                      {"additionalProperties", false},
                      {"properties", properties}};
  if (!required.empty()) s["required"] = required;
  return s;
}

template <DescribedStruct T>
nlohmann::json patch_schema(SchemaBuilder& b) {
  const T defaults = default_instance<T>();
  const nlohmann::json null = SchemaBuilder::ref("null");
  nlohmann::json properties = nlohmann::json::object();
  for_each_field(defaults, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    nlohmann::json value;
    if constexpr (sizeof...(codec) == 1) {
      value = CodecOf<decltype(codec)...>::type::patch_schema(b);
    } else if constexpr (DescribedStruct<M>) {
      value = b.patch_ref<M>();
    } else {
      value = SchemaBuilder::ref(std::string(Described<T>::kName) + "/properties/" + f.key());
    }
    properties[f.key()] = {{"anyOf", {null, value}}};
  });
  return {{"type", "object"},
          {"description", std::string("A merge patch (RFC 7386) of ") + Described<T>::kName +
                              ": every key optional, null removes it (its default applies)."},
          {"additionalProperties", false},
          {"properties", properties}};
}

}  // namespace fields_detail

template <DescribedStruct T>
nlohmann::json SchemaBuilder::object_ref() {
  const std::string name = Described<T>::kName;
  if (!defined(name)) {
    define(name, nlohmann::json::object());  // placeholder: recursion stops here
    define("null", {{"type", "null"},
                    {"description",
                     "In a merge patch (RFC 7386), null removes the key: the base's value or the "
                     "default applies."}});
    define(name, fields_detail::object_schema<T>(*this));
    define(name + "Patch", fields_detail::patch_schema<T>(*this));
  }
  return ref(name);
}

// ---- The options reference ----------------------------------------------------------------

// One row of the options reference: a field by its JSON pointer.
struct ReferenceRow {
  std::string pointer;        // e.g. "/xcsf/eps0"
  std::string type;           // "number", "integer", "boolean", "string: a | b", "object", ...
  std::string default_value;  // its JSON, empty when required or unset by default
  std::string allowed;        // the range, or empty
  std::string unit;
  FieldGroup group = FieldGroup::kEngine;
  std::string doc;
  std::string note;
  bool object = false;  // a nested object (its fields follow)
};

namespace fields_detail {

template <typename M>
std::string type_text() {
  if constexpr (std::same_as<M, bool>) {
    return "boolean";
  } else if constexpr (Integer<M>) {
    return "integer";
  } else if constexpr (std::floating_point<M>) {
    return "number";
  } else if constexpr (IsOptional<M>::value) {
    return type_text<typename M::value_type>() + " (optional)";
  } else if constexpr (std::same_as<M, std::string>) {
    return "string";
  } else if constexpr (NamedEnum<M>) {
    std::string names;
    for (const auto& [name, value] : EnumNames<M>::kNames) {
      names += (names.empty() ? "" : " | ") + std::string(name);
    }
    return names;
  } else if constexpr (FixedVector3<M>) {
    return "3 numbers";
  } else if constexpr (std::same_as<M, std::vector<double>>) {
    return "numbers";
  } else if constexpr (DescribedStruct<M>) {
    return "object";
  } else if constexpr (DescribedVector<M>) {
    return "array of objects";
  }
}

template <DescribedStruct T>
void reference_rows(const T& defaults, const std::string& prefix, std::vector<ReferenceRow>& rows) {
  for_each_field(defaults, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    ReferenceRow row;
    row.pointer = prefix + "/" + f.key();
    row.allowed = f.range().text();
    if (holds_numbers<M>() && !row.allowed.empty()) row.allowed = "each in " + row.allowed;
    row.unit = f.unit();
    row.group = f.group();
    row.doc = f.doc();
    row.note = f.note();
    if constexpr (sizeof...(codec) == 1) {
      using Codec = typename CodecOf<decltype(codec)...>::type;
      row.type = Codec::type_text();
      row.default_value = Codec::default_json().dump();
      rows.push_back(std::move(row));
    } else if constexpr (DescribedStruct<M>) {
      row.type = "object";
      row.object = true;
      rows.push_back(std::move(row));
      reference_rows(m, prefix + "/" + f.key(), rows);
    } else if constexpr (DescribedVector<M>) {
      row.type =
          std::string("array of ") + Described<typename IsVector<M>::Element>::kName + " objects";
      row.object = true;
      rows.push_back(std::move(row));
      reference_rows(default_instance<typename IsVector<M>::Element>(),
                     prefix + "/" + f.key() + "/N", rows);
    } else {
      row.type = type_text<M>();
      if constexpr (!IsOptional<M>::value) {
        if (!f.is_required()) row.default_value = write_member(m).dump();
      }
      if (f.is_required()) row.default_value = "(required)";
      rows.push_back(std::move(row));
    }
  });
}

}  // namespace fields_detail

// Every field of T (and of the structs nested in it), in description order, with `defaults`'s
// values as the defaults.
template <DescribedStruct T>
std::vector<ReferenceRow> reference_rows(const T& defaults = default_instance<T>(),
                                         const std::string& prefix = "") {
  std::vector<ReferenceRow> rows;
  fields_detail::reference_rows(defaults, prefix, rows);
  return rows;
}

// The retired keys of T and of every struct nested in it: (pointer, why) pairs.
template <DescribedStruct T>
void retired_key_texts(const std::string& prefix,
                       std::vector<std::pair<std::string, std::string>>& out) {
  if constexpr (HasRetiredKeys<T>) {
    for (const RetiredKey& retired : Described<T>::kRetired) {
      out.emplace_back(prefix + "/" + retired.key, retired.why);
    }
  }
  const T defaults = default_instance<T>();
  for_each_field(defaults, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    if constexpr (sizeof...(codec) == 0 && DescribedStruct<M>) {
      retired_key_texts<M>(prefix + "/" + f.key(), out);
    }
  });
}

// The cross rules of T and of every struct nested in it: (pointer, rule) pairs.
template <DescribedStruct T>
void cross_rule_texts(const std::string& prefix,
                      std::vector<std::pair<std::string, std::string>>& out) {
  if constexpr (HasCrossRules<T>) {
    for (const CrossRule<T>& rule : Described<T>::kCrossRules) {
      out.emplace_back(prefix + "/" + rule.key, rule.rule);
    }
  }
  const T defaults = default_instance<T>();
  for_each_field(defaults, [&](const auto& m, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(m)>;
    if constexpr (sizeof...(codec) == 0 && DescribedStruct<M>) {
      cross_rule_texts<M>(prefix + "/" + f.key(), out);
    }
  });
}

}  // namespace xcsfarm

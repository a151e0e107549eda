#pragma once
// Reads a JSON object field by field into an options struct, collecting every problem instead of
// stopping at the first: wrong types, non-finite or out-of-range numbers, bad
// enum names and unknown keys (typos), each named by its JSON pointer. Fields that are absent keep
// the struct's default. Typical use:
//
//   JsonReader r(json, "/learner", problems);
//   r.number("beta", options.beta, in_closed(0, 1));
//   r.integer("max_population", options.max_population, at_least(1));
//   r.finish();  // reports keys that were never read
//
// After all readers are done, throw InputError(problems) if the list is not empty.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/errors.hpp"
#include "core/fields.hpp"
#include "core/input_file.hpp"

namespace xcsfarm {

// A rule on a number: returns an empty string when the value is fine, else the rule it breaks.
using NumberRule = std::function<std::string(double)>;

inline NumberRule any_number() {
  return [](double) { return std::string(); };
}
inline NumberRule greater_than(double lo) {
  return [lo](double v) { return v > lo ? "" : "must be greater than " + format_number(lo); };
}
inline NumberRule at_least(double lo) {
  return [lo](double v) { return v >= lo ? "" : "must be at least " + format_number(lo); };
}
inline NumberRule in_closed(double lo, double hi) {
  return [lo, hi](double v) {
    return (v >= lo && v <= hi)
               ? ""
               : "must be in [" + format_number(lo) + ", " + format_number(hi) + "]";
  };
}
inline NumberRule in_half_open(double lo, double hi) {  // (lo, hi]
  return [lo, hi](double v) {
    return (v > lo && v <= hi)
               ? ""
               : "must be in (" + format_number(lo) + ", " + format_number(hi) + "]";
  };
}

// Escapes one reference token of a JSON pointer (RFC 6901).
inline std::string pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

inline std::string json_type_name(const nlohmann::json& j) {
  if (j.is_number_integer()) return "an integer";
  if (j.is_number()) return "a number";
  if (j.is_boolean()) return "a boolean";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  return "null";
}

// The value of a JSON number as `Int`, when it is an integer that `Int` represents exactly: a JSON
// integer (nlohmann keeps non-negative ones as unsigned, negative ones as signed, both exactly) in
// Int's range, or an integral double of magnitude below 2^digits (a double at -2^63 is refused too,
// since a text beyond the int64 range rounds to it). Otherwise nullopt: no comparison goes through
// a double, so 2^63 is no int64 and 2^64 no uint64.
template <typename Int>
std::optional<Int> exact_integer(const nlohmann::json& j) {
  using Limits = std::numeric_limits<Int>;
  if (j.is_number_unsigned()) {
    const std::uint64_t u = j.get<std::uint64_t>();
    if (std::cmp_greater(u, Limits::max())) return std::nullopt;
    return static_cast<Int>(u);
  }
  if (j.is_number_integer()) {
    const std::int64_t s = j.get<std::int64_t>();
    if (std::cmp_less(s, Limits::lowest()) || std::cmp_greater(s, Limits::max())) {
      return std::nullopt;
    }
    return static_cast<Int>(s);
  }
  if (!j.is_number_float()) return std::nullopt;
  const double v = j.get<double>();
  if (!std::isfinite(v) || std::floor(v) != v) return std::nullopt;
  if (v < static_cast<double>(Limits::lowest()) || std::abs(v) >= std::ldexp(1.0, Limits::digits)) {
    return std::nullopt;
  }
  return static_cast<Int>(v);
}

class JsonReader {
 public:
  // `pointer` is where `object` sits in the whole document ("" for the root).
  JsonReader(const nlohmann::json& object, std::string pointer, std::vector<InputProblem>& problems)
      : object_(object), pointer_(std::move(pointer)), problems_(problems) {
    ok_ = object_.is_object();
    if (!ok_) add(pointer_, "must be an object, not " + json_type_name(object_));
  }

  bool ok() const { return ok_; }
  const std::string& pointer() const { return pointer_; }
  std::string pointer_to(const std::string& key) const {
    return pointer_ + "/" + pointer_token(key);
  }
  bool has(const std::string& key) const { return ok_ && object_.contains(key); }

  // Marks `key` as known and returns its value, or nullptr when absent.
  const nlohmann::json* field(const std::string& key) {
    known_.insert(key);
    if (!has(key)) return nullptr;
    return &object_.at(key);
  }

  // A finite number satisfying `rule`. Returns true when the key was present and valid.
  bool number(const std::string& key, double& out, const NumberRule& rule = any_number()) {
    const nlohmann::json* j = field(key);
    if (j == nullptr) return false;
    if (!j->is_number()) return type_problem(key, "a number", *j);
    const double v = j->get<double>();
    if (!std::isfinite(v)) return problem(key, "must be a finite number");
    if (const std::string broken = rule(v); !broken.empty()) {
      return problem(key, broken + " (got " + format_number(v) + ")");
    }
    out = v;
    return true;
  }

  // An integer (a JSON number with no fractional part) that `Int` holds exactly, satisfying
  // `rule`. The range of `Int` is checked exactly (exact_integer); `rule` sees the value as a
  // double, which is exact for the bounds the rules use (below 2^53).
  template <typename Int>
  bool integer(const std::string& key, Int& out, const NumberRule& rule = any_number()) {
    const nlohmann::json* j = field(key);
    if (j == nullptr) return false;
    if (!j->is_number()) return type_problem(key, "an integer", *j);
    const double v = j->get<double>();
    if (!std::isfinite(v) || std::floor(v) != v) {
      return problem(key, "must be an integer (got " + j->dump() + ")");
    }
    const std::optional<Int> exact = exact_integer<Int>(*j);
    if (!exact) {
      return problem(key, "is out of the representable range: must be in [" +
                              std::to_string(std::numeric_limits<Int>::lowest()) + ", " +
                              std::to_string(std::numeric_limits<Int>::max()) + "] (got " +
                              j->dump() + ")");
    }
    if (const std::string broken = rule(static_cast<double>(*exact)); !broken.empty()) {
      return problem(key, broken + " (got " + j->dump() + ")");
    }
    out = *exact;
    return true;
  }

  bool boolean(const std::string& key, bool& out) {
    const nlohmann::json* j = field(key);
    if (j == nullptr) return false;
    if (!j->is_boolean()) return type_problem(key, "a boolean", *j);
    out = j->get<bool>();
    return true;
  }

  bool string(const std::string& key, std::string& out, bool allow_empty = false) {
    const nlohmann::json* j = field(key);
    if (j == nullptr) return false;
    if (!j->is_string()) return type_problem(key, "a string", *j);
    std::string v = j->get<std::string>();
    if (!allow_empty && v.empty()) return problem(key, "must not be empty");
    out = std::move(v);
    return true;
  }

  // A string naming one of `choices`; the message lists the valid names.
  template <typename Enum>
  bool choice(const std::string& key, Enum& out,
              const std::vector<std::pair<std::string, Enum>>& choices) {
    const nlohmann::json* j = field(key);
    if (j == nullptr) return false;
    if (!j->is_string()) return type_problem(key, "a string", *j);
    const std::string v = j->get<std::string>();
    for (const auto& [name, value] : choices) {
      if (name == v) {
        out = value;
        return true;
      }
    }
    std::string names;
    for (const auto& c : choices) names += (names.empty() ? "" : ", ") + c.first;
    return problem(key, "must be one of " + names + " (got \"" + v + "\")");
  }

  // A fixed-length array of finite numbers, each satisfying `rule` (a problem names the element:
  // "/tool/1").
  template <typename Vector>
  bool numbers(const std::string& key, Vector& out, int length,
               const NumberRule& rule = any_number()) {
    const nlohmann::json* j = field(key);
    if (j == nullptr) return false;
    if (!j->is_array())
      return type_problem(key, "an array of " + std::to_string(length) + " numbers", *j);
    if (static_cast<int>(j->size()) != length) {
      return problem(key, "must have " + std::to_string(length) + " elements (got " +
                              std::to_string(j->size()) + ")");
    }
    bool good = true;
    for (int i = 0; i < length; ++i) {
      const nlohmann::json& e = (*j)[static_cast<std::size_t>(i)];
      if (!e.is_number() || !std::isfinite(e.get<double>())) {
        add(pointer_to(key) + "/" + std::to_string(i), "must be a finite number");
        good = false;
      } else if (const std::string broken = rule(e.get<double>()); !broken.empty()) {
        add(pointer_to(key) + "/" + std::to_string(i),
            broken + " (got " + format_number(e.get<double>()) + ")");
        good = false;
      }
    }
    if (!good) return false;
    for (int i = 0; i < length; ++i) out[i] = (*j)[static_cast<std::size_t>(i)].get<double>();
    return true;
  }

  // Reports `rule` against `key`; returns false for use in return statements.
  bool problem(const std::string& key, const std::string& rule) {
    add(pointer_to(key), rule);
    return false;
  }

  // Reports every key of the object that no call above asked for, listing the valid keys.
  void finish() {
    if (!ok_) return;
    for (const auto& [key, value] : object_.items()) {
      if (known_.count(key) != 0) continue;
      std::string valid;
      for (const auto& k : known_) valid += (valid.empty() ? "" : ", ") + k;
      add(pointer_to(key), "unknown key (valid keys: " + valid + ")");
    }
  }

 private:
  bool type_problem(const std::string& key, const std::string& expected, const nlohmann::json& j) {
    return problem(key, "must be " + expected + ", not " + json_type_name(j));
  }
  void add(std::string where, std::string rule) {
    problems_.push_back({where.empty() ? "/" : std::move(where), std::move(rule)});
  }

  const nlohmann::json& object_;
  std::string pointer_;
  std::vector<InputProblem>& problems_;
  std::set<std::string> known_;
  bool ok_ = false;
};

// Parses JSON text; a syntax error becomes an InputError naming `source` with line and column.
// The deepest nesting of objects and arrays a configuration may have. Configurations need about
// 6 levels; nlohmann::json copies and compares values recursively, so a document nested 100,000
// deep would overflow the stack on its first copy, and is refused before it is parsed.
inline constexpr int kMaxJsonDepth = 64;

// Where `text` first nests deeper than kMaxJsonDepth, as "line L, column C", or "" when it
// does not (brackets inside strings do not count).
inline std::string json_too_deep_at(const std::string& text) {
  int depth = 0, line = 1, column = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    ++column;
    if (c == '\n') {
      ++line;
      column = 0;
    }
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"')
      in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) {
        return "line " + std::to_string(line) + ", column " + std::to_string(column);
      }
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return "";
}

// "line L, column C" of the byte at `offset` in `text` (both counted from 1, columns in bytes).
inline std::string text_position(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  const std::size_t line_start = offset == 0 ? std::string::npos : text.rfind('\n', offset - 1);
  const auto line =
      std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n') + 1;
  const std::size_t column = offset - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// A SAX handler that accepts every value and remembers where the parser gave up: nlohmann's
// parse errors say where, but a number too large for a double (1e400, out_of_range.406) does not,
// so a second, SAX pass over the text finds its position.
class JsonErrorOffset : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::size_t offset = 0;  // bytes read when the parser stopped
  std::string token;       // the last token read

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::json::exception&) override {
    offset = position;
    token = last_token;
    return false;
  }
};

// A parser callback that collects the JSON pointer of every key an object repeats: nlohmann keeps
// the last value silently, so {"xcsf": {"eps0": 0.01}, "xcsf": {"max_population": 500}} would
// drop the first "xcsf" without a word.
class DuplicateKeys {
 public:
  std::vector<std::string> pointers;

  bool operator()(int, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        frames_.push_back({event == Event::array_start, {}, "0", 0});
        break;
      case Event::key:
        on_key(parsed.get<std::string>());
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        next_element();
        break;
      case Event::value:
        next_element();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool array;
    std::set<std::string> keys;  // of an object, so far
    std::string token;           // the current member's key or element's index
    std::size_t index;
  };

  void on_key(const std::string& key) {
    Frame& f = frames_.back();
    f.token = pointer_token(key);
    if (f.keys.insert(key).second) return;
    std::string pointer;
    for (const Frame& frame : frames_) pointer += "/" + frame.token;
    pointers.push_back(pointer);
  }
  void next_element() {
    if (frames_.empty() || !frames_.back().array) return;
    Frame& f = frames_.back();
    f.token = std::to_string(++f.index);
  }

  std::vector<Frame> frames_;
};

inline nlohmann::json parse_json_text(const std::string& text, const std::string& source) {
  if (text.rfind("\xFF\xFE", 0) == 0 || text.rfind("\xFE\xFF", 0) == 0) {
    throw InputError(source,
                     "invalid JSON: parse error at line 1, column 1: a UTF-16 byte order mark "
                     "(JSON text must be UTF-8)");
  }
  // nlohmann's lexer takes a NUL byte for the end of the input, so {"study": "s"} followed by a
  // NUL and anything at all would parse as the object alone. JSON text holds no NUL byte (inside
  // a string it must be written \u0000).
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos) {
    throw InputError(source, "invalid JSON: parse error at " + text_position(text, nul) +
                                 ": a NUL byte (JSON text holds none; the rest of the file would "
                                 "be ignored)");
  }
  if (const std::string at = json_too_deep_at(text); !at.empty()) {
    throw InputError(source, "invalid JSON: nested deeper than " + std::to_string(kMaxJsonDepth) +
                                 " levels at " + at);
  }
  try {
    DuplicateKeys duplicates;
    nlohmann::json j = nlohmann::json::parse(text, std::ref(duplicates));
    if (duplicates.pointers.empty()) return j;
    std::vector<InputProblem> problems;
    for (const std::string& pointer : duplicates.pointers) {
      problems.push_back({source, "invalid JSON: " + pointer +
                                      ": repeats a key of its object (the later value would "
                                      "silently replace the earlier)"});
    }
    throw InputError(std::move(problems));
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    // nlohmann's message starts with "[json.exception.parse_error.101] parse error at line L,
    // column C: ..."; keep everything after the bracketed id.
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    throw InputError(source, "invalid JSON: " + what);
  } catch (const nlohmann::json::exception& e) {
    // No position in the message (e.g. "number overflow parsing '1e400'"): point at the token.
    std::string what = e.what();
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    JsonErrorOffset where;
    nlohmann::json::sax_parse(text, &where);
    const std::size_t start =
        where.offset >= where.token.size() ? where.offset - where.token.size() : where.offset;
    throw InputError(source,
                     "invalid JSON: parse error at " + text_position(text, start) + ": " + what);
  }
}

// Reads and parses a JSON file; InputError names the path when it cannot be opened, is a
// directory or larger than kMaxJsonFileBytes (`what` says what the file is, e.g. "arm file"), or
// is not JSON (with line and column).
inline nlohmann::json read_json_file(const std::string& path, const std::string& what) {
  return parse_json_text(read_input_file(path, what, kMaxJsonFileBytes), path);
}

}  // namespace xcsfarm

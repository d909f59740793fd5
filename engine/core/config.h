#pragma once
// One config reader for every skyrelay config (scenarios, datasets, training, experiments).
//
// A config type lists its fields once, in a function found by argument-dependent lookup:
//
//   template <class C, class Visitor> void for_each_field(C& config, Visitor& v) {
//     v.field("name", config.name, config::kPlain);
//     v.table("link");                               // every field after this is in [link]
//     v.field("freq_ghz", config.link.freq_ghz, config::kKeyed);
//     v.end();
//   }
//
// (C is the config type or its const.) Parsing (parse_toml: unknown keys, wrong types and
// NaN / inf are InputError naming the file and the key), printing (to_toml: every field,
// defaults included, parses back to the same config) and the key text of caches built
// from it (key_text: the keyed fields only) are visitors over that one list, so a new
// field is added in one place.
#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/geometry.h"

namespace skyrelay::config {

/// An enum a config can hold, written as one of its names: a function
/// `config_names(E)`, found by argument-dependent lookup, returns every name, indexed by
/// the enumerator's value (0, 1, ...).
template <class E>
concept NamedEnum = std::is_enum_v<E> && requires(E e) {
  { config_names(e)[0] } -> std::convertible_to<std::string_view>;
  { config_names(e).size() } -> std::convertible_to<std::size_t>;
};

/// The name of `e` (config_names(e)[e]).
template <NamedEnum E>
std::string enum_name(E e) {
  return std::string(config_names(e)[static_cast<std::size_t>(e)]);
}

/// Parses `name` into `out`; false when it is none of the names.
template <NamedEnum E>
bool enum_from_name(std::string_view name, E& out) {
  const auto names = config_names(E{});
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) {
      out = static_cast<E>(i);
      return true;
    }
  return false;
}

/// "a, b, c": every name of E, for error messages.
template <NamedEnum E>
std::string enum_names_text() {
  std::string out;
  for (const auto& n : config_names(E{})) out.append(out.empty() ? "" : ", ").append(n);
  return out;
}

// ---- reading ---------------------------------------------------------------------------

/// How a field takes part in reading and in the config's key text.
struct FieldUse {
  /// The field changes what a cache or artefact built from the config holds, so it is
  /// part of key_text() (e.g. the CS-FUB cache key, docs/csfub.md "Cache").
  bool cache_key = false;
  /// +inf / -inf are valid values (k_factor = inf is a flat Earth).
  bool allow_inf = false;
};
constexpr FieldUse kPlain{};
constexpr FieldUse kKeyed{.cache_key = true};

/// Reads keys of one TOML table into fields, remembering which keys were consumed, so
/// that any key left over can be reported as unknown.
class TableReader {
 public:
  TableReader(const toml::table& table, std::string prefix, const std::string& origin)
      : table_(table), prefix_(std::move(prefix)), origin_(origin) {}

  [[nodiscard]] std::string where(const std::string& key) const {
    return origin_ + ": key '" + prefix_ + key + "'";
  }

  void read(const std::string& key, double& out, FieldUse use) {
    const toml::node* n = take(key);
    if (!n) return;
    if (auto v = n->value<double>(); v && (n->is_floating_point() || n->is_integer())) {
      if (std::isnan(*v) || (!use.allow_inf && std::isinf(*v)))
        throw InputError(where(key) + ": expected a finite number, got " + to_text(*v));
      out = *v;
      return;
    }
    throw InputError(where(key) + ": expected a number");
  }
  void read(const std::string& key, int& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    if (!n->is_integer()) throw InputError(where(key) + ": expected an integer");
    const auto v = n->as_integer()->get();
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      throw InputError(where(key) + ": integer out of range");
    out = static_cast<int>(v);
  }
  void read(const std::string& key, bool& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    if (!n->is_boolean()) throw InputError(where(key) + ": expected true or false");
    out = n->as_boolean()->get();
  }
  void read(const std::string& key, std::string& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    if (!n->is_string()) throw InputError(where(key) + ": expected a string");
    out = n->as_string()->get();
  }
  template <NamedEnum E>
  void read(const std::string& key, E& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    const std::string expect = ": expected one of " + enum_names_text<E>();
    if (!n->is_string()) throw InputError(where(key) + expect);
    if (!enum_from_name(n->as_string()->get(), out))
      throw InputError(where(key) + expect + ", got '" + n->as_string()->get() + "'");
  }
  void read(const std::string& key, std::vector<double>& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    const toml::array* arr = n->as_array();
    if (!arr) throw InputError(where(key) + ": expected an array of numbers");
    out.clear();
    for (const auto& e : *arr) out.push_back(element_number(e, key));
  }
  void read(const std::string& key, std::optional<Point2>& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    out = to_point(*n, key);
  }
  void read(const std::string& key, std::vector<Point2>& out, FieldUse) {
    const toml::node* n = take(key);
    if (!n) return;
    const toml::array* arr = n->as_array();
    if (!arr) throw InputError(where(key) + ": expected an array of [E, N] pairs");
    out.clear();
    for (const auto& e : *arr) out.push_back(to_point(e, key));
  }
  /// A sub-table; nullptr when absent.
  const toml::table* table(const std::string& key) {
    const toml::node* n = take(key);
    if (!n) return nullptr;
    if (!n->is_table()) throw InputError(where(key) + ": expected a table [" + prefix_ + key + "]");
    return n->as_table();
  }
  /// Throws InputError naming the first key that no field consumed.
  void reject_unknown() const {
    for (const auto& [k, v] : table_) {
      const std::string key(k.str());
      if (!seen_.count(key))
        throw InputError(origin_ + ": unknown key '" + prefix_ + key + "'");
    }
  }

 private:
  const toml::node* take(const std::string& key) {
    seen_.insert(key);
    return table_.get(key);
  }
  double element_number(const toml::node& e, const std::string& key) const {
    if (!(e.is_floating_point() || e.is_integer()))
      throw InputError(where(key) + ": expected numbers");
    const double v = *e.value<double>();
    if (!std::isfinite(v)) throw InputError(where(key) + ": expected finite numbers, got " + to_text(v));
    return v;
  }
  Point2 to_point(const toml::node& n, const std::string& key) const {
    const toml::array* arr = n.as_array();
    if (!arr || arr->size() != 2) throw InputError(where(key) + ": expected [E, N] in metres");
    return {element_number(*arr->get(0), key), element_number(*arr->get(1), key)};
  }
  static std::string to_text(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

  const toml::table& table_;
  std::string prefix_;
  const std::string& origin_;
  std::set<std::string> seen_;
};

// ---- writing ---------------------------------------------------------------------------

inline std::string number_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[64];
  // Whole numbers below 10^15 in plain digits (500000.0, not 5e+05), as people write
  // eastings; the rest in the shortest form that reads back exactly.
  const bool whole = v == std::floor(v) && std::abs(v) < 1e15;
  auto [p, ec] = whole ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed)
                       : std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, p);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}
/// A TOML basic string: quotes, backslashes and control characters escaped.
inline std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04X", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

/// Reads a parsed TOML document into a config (unknown keys rejected per table).
class FieldReader {
 public:
  FieldReader(const toml::table& root, const std::string& origin) : top_(root, "", origin), origin_(origin) {}

  void table(const std::string& name) {
    close_table();
    const toml::table* t = top_.table(name);
    if (t) sub_.emplace(*t, name + ".", origin_);
    in_table_ = true;
  }
  void end() {
    close_table();
    top_.reject_unknown();
  }
  template <class T>
  void field(const std::string& key, T& out, FieldUse use) {
    if (TableReader* r = current()) r->read(key, out, use);
  }

 private:
  /// The reader of the table being visited; nullptr inside a table the file leaves out.
  TableReader* current() {
    if (!in_table_) return &top_;
    return sub_ ? &*sub_ : nullptr;
  }
  void close_table() {
    if (sub_) sub_->reject_unknown();
    sub_.reset();
  }

  TableReader top_;
  const std::string& origin_;
  std::optional<TableReader> sub_;
  bool in_table_ = false;
};

inline std::string value_text(double v) { return number_text(v); }
inline std::string value_text(int v) { return std::to_string(v); }
inline std::string value_text(bool v) { return v ? "true" : "false"; }
template <NamedEnum E>
std::string value_text(E e) {
  return quoted(enum_name(e));
}
inline std::string value_text(const std::string& v) { return quoted(v); }
inline std::string value_text(const Point2& p) {
  std::string out(1, '[');
  return out.append(number_text(p.e_m)).append(", ").append(number_text(p.n_m)).append("]");
}
inline std::string value_text(const std::optional<Point2>& p) { return p ? value_text(*p) : std::string("none"); }
template <class T>
std::string value_text(const std::vector<T>& v) {
  std::string out(1, '[');
  for (std::size_t i = 0; i < v.size(); ++i) out.append(i ? ", " : "").append(value_text(v[i]));
  return out + "]";
}

/// Prints every field as TOML; optional fields that are unset (an empty start list, no
/// UAV start) are left out, which parses back to the same unset value.
class TomlWriter {
 public:
  explicit TomlWriter(std::ostringstream& o) : o_(o) {}
  void table(const std::string& name) { o_ << "\n[" << name << "]\n"; }
  void end() {}
  template <class T>
  void field(const std::string& key, const T& v, FieldUse) {
    o_ << key << " = " << value_text(v) << "\n";
  }
  void field(const std::string& key, const std::optional<Point2>& v, FieldUse use) {
    if (v) field(key, *v, use);
  }
  void field(const std::string& key, const std::vector<Point2>& v, FieldUse use) {
    if (!v.empty()) field<std::vector<Point2>>(key, v, use);
  }

 private:
  std::ostringstream& o_;
};

/// Prints the keyed fields as "table.key = value" lines.
class KeyWriter {
 public:
  explicit KeyWriter(std::ostringstream& o) : o_(o) {}
  void table(const std::string& name) { prefix_ = name + "."; }
  void end() {}
  template <class T>
  void field(const std::string& key, const T& v, FieldUse use) {
    if (use.cache_key) o_ << prefix_ << key << " = " << value_text(v) << "\n";
  }

 private:
  std::ostringstream& o_;
  std::string prefix_;
};

/// Lists every field as ("table.key", value as TOML text), in field-list order.
class FieldLister {
 public:
  std::vector<std::pair<std::string, std::string>> fields;
  void table(const std::string& name) { prefix_ = name + "."; }
  void end() {}
  template <class T>
  void field(const std::string& key, const T& v, FieldUse) {
    fields.emplace_back(prefix_ + key, value_text(v));
  }

 private:
  std::string prefix_;
};

/// Parses TOML text into `config` over its current values (the defaults). `origin` names
/// the text in error messages. Throws InputError for a syntax error, an unknown key, a
/// wrong type or a non-finite number.
template <class C>
void parse_toml(C& config, const std::string& toml_text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(toml_text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << origin << ":" << e.source().begin.line << ":" << e.source().begin.column << ": " << e.description();
    throw InputError(os.str());
  }
  FieldReader reader(root, origin);
  for_each_field(config, reader);
}

/// Every field of `config` as TOML, defaults included, under a `# <heading>` line.
template <class C>
std::string to_toml(const C& config, const std::string& heading) {
  std::ostringstream o;
  o << "# " << heading << "\n";
  TomlWriter writer(o);
  for_each_field(config, writer);
  return o.str();
}

/// The keyed fields of `config` as "table.key = value" lines under a `<version>` line:
/// canonical text for a provenance stamp.
template <class C>
std::string key_text(const C& config, const std::string& version) {
  std::ostringstream o;
  o << version << "\n";
  KeyWriter writer(o);
  for_each_field(config, writer);
  return o.str();
}

/// A field whose value differs between two configs of one type: "table.key" and the
/// value in each, as TOML text.
struct FieldDifference {
  std::string key, a, b;
};

/// The first field, in field-list order, in which `a` and `b` differ; none if none does.
template <class C>
std::optional<FieldDifference> first_difference(const C& a, const C& b) {
  FieldLister la, lb;
  for_each_field(a, la);
  for_each_field(b, lb);
  for (std::size_t i = 0; i < la.fields.size(); ++i)  // one type, so one list of fields
    if (la.fields[i].second != lb.fields[i].second)
      return FieldDifference{la.fields[i].first, la.fields[i].second, lb.fields[i].second};
  return std::nullopt;
}

}  // namespace skyrelay::config

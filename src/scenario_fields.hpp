#pragma once
// One scenario key as data: its name, how it is read (type, range, default),
// how the resolved scenario writes it, and the row that documents it. The
// tables of these in scenario.cpp are the only list of the keys; loading,
// the resolved scenario.yaml and the reference in scenarios/README.md are
// loops over them.

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "plant/yaml_reader.hpp"

namespace nmpc {

struct Scenario;

// A value of an enumeration, its name in a scenario and what it means.
template <class E>
struct Named {
  E value;
  const char* name;
  const char* doc;
};

template <class E>
const char* NameOf(const std::vector<Named<E>>& names, E value) {
  for (const Named<E>& n : names)
    if (n.value == value) return n.name;
  return "unknown";
}

template <class E>
std::vector<std::string> NamesOf(const std::vector<Named<E>>& names) {
  std::vector<std::string> out;
  for (const Named<E>& n : names) out.emplace_back(n.name);
  return out;
}

// A number as the reference prints it: the shortest text that reads back.
// Powers of ten from 1e4 up and below 1e-3 as 1e5, 1e-4.
inline std::string Pretty(double v) {
  if (v == std::numbers::pi) return "π";
  if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
  const double a = std::abs(v);
  if (a != 0.0 && (a >= 1e4 || a < 1e-3)) {
    const int exponent = static_cast<int>(std::lround(std::log10(a)));
    const double mantissa = v / std::pow(10.0, exponent);
    if (std::abs(mantissa) >= 1.0 && std::abs(mantissa) < 10.0 && fmt::format("{}", mantissa).size() <= 3 &&
        std::stod(fmt::format("{}e{}", mantissa, exponent)) == v) {
      return fmt::format("{}e{}", mantissa, exponent);
    }
  }
  return fmt::format("{}", v);
}

inline std::string RangeText(const Range& r) {
  if (std::isinf(r.hi) && std::isinf(r.lo)) return "";
  if (std::isinf(r.hi)) return (r.lo_open ? "> " : "≥ ") + Pretty(r.lo);
  return fmt::format("{}{}, {}{}", r.lo_open ? '(' : '[', Pretty(r.lo), Pretty(r.hi), r.hi_open ? ')' : ']');
}

template <class T>
struct Field {
  const char* key;
  // The reference's columns.
  std::string type, unit, default_text, values;
  // Reads the key from the section (keeping the value in `t` when it is
  // absent, unless it is required); `sc` is the scenario as read so far.
  std::function<void(MapReader& r, T& t, const Scenario& sc)> load;
  // Writes `key: value` (nothing for an absent optional value).
  std::function<void(YAML::Emitter& y, const T& t)> emit;
};

template <class T>
using Fields = std::vector<Field<T>>;

// A field's own check that throws is reported through the reader, so that
// a collecting reader goes on to the next field.
template <class T>
void ReadFields(const Fields<T>& fields, MapReader& r, T& t, const Scenario& sc) {
  for (const Field<T>& f : fields) {
    try {
      f.load(r, t, sc);
    } catch (const InputError& e) {
      if (!r.collecting()) throw;
      r.Report(e, f.key);
    }
  }
}

template <class T>
void EmitFields(const Fields<T>& fields, YAML::Emitter& y, const T& t) {
  for (const Field<T>& f : fields) f.emit(y, t);
}

// The markdown table of `fields` (`prefix` before each key).
template <class T>
std::string FieldTable(const Fields<T>& fields, const std::string& prefix = "") {
  std::string s = "| key | type | unit | default | values |\n| --- | --- | --- | --- | --- |\n";
  for (const Field<T>& f : fields) {
    s += fmt::format("| `{}{}` | {} | {} | {} | {} |\n", prefix, f.key, f.type, f.unit, f.default_text, f.values);
  }
  return s;
}

// `values` column: the range or the choices, then the doc.
inline std::string Values(const std::string& range, const std::string& doc) {
  if (range.empty()) return doc;
  if (doc.empty()) return range;
  return range + "; " + doc;
}

// Where a field's value lives in T: a pointer to a data member, or a
// callable taking `auto&` (T& or const T&) and returning a reference.
template <class At, class T>
decltype(auto) Ref(const At& at, T& t) {
  return std::invoke(at, t);
}

// The range of a number may depend on keys read before (e.g. [0, sample_s]):
// `range_of` gives it then, and `range_text` documents it.
struct NumberSpec {
  Range range;
  std::function<Range(const Scenario&)> range_of = {};
  std::string range_text = {};
  bool required = false;
};

template <class T, class At>
Field<T> NumberField(const char* key, At at, NumberSpec spec, const char* unit, const std::string& doc) {
  Field<T> f;
  f.key = key;
  f.type = "number";
  f.unit = unit;
  static T defaults{};
  f.default_text = spec.required ? "required" : Pretty(Ref(at, defaults));
  f.values = Values(spec.range_text.empty() ? RangeText(spec.range) : spec.range_text, doc);
  f.load = [key, at, spec](MapReader& r, T& t, const Scenario& sc) {
    const Range range = spec.range_of ? spec.range_of(sc) : spec.range;
    if (spec.required) {
      Ref(at, t) = r.Number(key, range);
    } else {
      Ref(at, t) = r.Number(key, Ref(at, t), range);
    }
  };
  f.emit = [key, at](YAML::Emitter& y, const T& t) { y << YAML::Key << key << YAML::Value << Ref(at, t); };
  return f;
}

template <class T, class At>
Field<T> NumberField(const char* key, At at, Range range, const char* unit, const std::string& doc) {
  return NumberField<T>(key, at, NumberSpec{range}, unit, doc);
}

// An expectation: absent unless given.
template <class T>
Field<T> OptionalNumberField(const char* key, std::optional<double> T::*at, Range range, const char* unit,
                             const std::string& doc) {
  Field<T> f;
  f.key = key;
  f.type = "number";
  f.unit = unit;
  f.default_text = "none";
  f.values = Values(RangeText(range), doc);
  f.load = [key, at, range](MapReader& r, T& t, const Scenario&) {
    if (r.Has(key)) t.*at = r.Number(key, range);
  };
  f.emit = [key, at](YAML::Emitter& y, const T& t) {
    if (t.*at) y << YAML::Key << key << YAML::Value << *(t.*at);
  };
  return f;
}

template <class T, class M>
Field<T> IntegerField(const char* key, M T::*at, int lo, int hi, const char* unit, const std::string& doc) {
  Field<T> f;
  f.key = key;
  f.type = "integer";
  f.unit = unit;
  static T defaults{};
  f.default_text = fmt::format("{}", defaults.*at);
  f.values = Values(fmt::format("[{}, {}]", lo, hi), doc);
  f.load = [key, at, lo, hi](MapReader& r, T& t, const Scenario&) {
    t.*at = static_cast<M>(r.Integer(key, static_cast<int>(t.*at), lo, hi));
  };
  f.emit = [key, at](YAML::Emitter& y, const T& t) { y << YAML::Key << key << YAML::Value << t.*at; };
  return f;
}

template <class T>
Field<T> FlagField(const char* key, bool T::*at, const std::string& doc) {
  Field<T> f;
  f.key = key;
  f.type = "bool";
  static T defaults{};
  f.default_text = defaults.*at ? "true" : "false";
  f.values = doc;
  f.load = [key, at](MapReader& r, T& t, const Scenario&) { t.*at = r.Flag(key, t.*at); };
  f.emit = [key, at](YAML::Emitter& y, const T& t) { y << YAML::Key << key << YAML::Value << t.*at; };
  return f;
}

// One of `names`; `required` leaves no default.
template <class T, class E, class At>
Field<T> ChoiceField(const char* key, At at, const std::vector<Named<E>>& names, const std::string& doc,
                     bool required = false) {
  Field<T> f;
  f.key = key;
  f.type = "string";
  static T defaults{};
  f.default_text = required ? "required" : fmt::format("`{}`", NameOf(names, Ref(at, defaults)));
  std::string list;
  for (const Named<E>& n : names) {
    list += fmt::format("{}`{}`", list.empty() ? "" : ", ", n.name);
    if (*n.doc) list += fmt::format(" ({})", n.doc);
  }
  f.values = Values(list, doc);
  f.load = [key, at, &names, required](MapReader& r, T& t, const Scenario&) {
    const std::string fallback = required ? std::string() : std::string(NameOf(names, Ref(at, t)));
    const std::string v = r.Choice(key, fallback, NamesOf(names));
    for (const Named<E>& n : names)
      if (v == n.name) Ref(at, t) = n.value;
  };
  f.emit = [key, at, &names](YAML::Emitter& y, const T& t) {
    y << YAML::Key << key << YAML::Value << NameOf(names, Ref(at, t));
  };
  return f;
}

}  // namespace nmpc

// Parameter descriptors: the one description of every configuration parameter.
//
// A descriptor names a parameter's key ("section.name"), unit, allowed range (with the inclusivity
// of each end) or allowed choices, what it is (doc) and where its default comes from (source). It
// reaches the value through an accessor into its owner struct; the default value is the owner's
// default member initializer read through that accessor (`default_value()`), never a second copy.
// The driver validates, prints (`config show`, the JSON echo) and documents (the README and
// docs/high_fidelity.md parameter tables) from these records; models validate their parameter
// structs with them. Descriptors of plant parameters live beside the model (models/), those of the
// driver's keys in apps/.
#pragma once

#include "aero/core/enum_names.hpp"

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace aero {

/// A table of positive numbers by name, in the order written (e.g. per-state tolerances).
using NamedNumbers = std::vector<std::pair<std::string, double>>;

/// A matrix of numbers, row by row (every row the same length); {} = empty.
using NumberMatrix = std::vector<std::vector<double>>;

/// A parameter's value. An "auto" number is the string "auto".
using ParameterValue = std::variant<double, long, bool, std::string, NamedNumbers, NumberMatrix>;

enum class ParameterKind {
  kNumber,        ///< A finite double inside `bounds`.
  kInteger,       ///< An integer inside `bounds`.
  kBool,          ///< true or false.
  kChoice,        ///< One of `choices`.
  kNumberOrAuto,  ///< A finite double inside `bounds`, or the string "auto".
  kNamedNumbers,  ///< A table name = number, every number finite and inside `bounds`.
  kMatrix,        ///< An array of rows [[a, b], [c, d]], rectangular, every number finite and inside `bounds`.
};

/// An interval of the real line; each end open or closed; infinite ends are always open.
struct Bounds {
  double min{-std::numeric_limits<double>::infinity()};
  bool min_inclusive{false};
  double max{std::numeric_limits<double>::infinity()};
  bool max_inclusive{false};

  [[nodiscard]] bool contains(double x) const;
  /// The requirement as a user reads it: "> 0", ">= 0", "in (0, 1]", "" when unbounded.
  /// `unit` (e.g. "kg") is appended to one-sided bounds, as "> 0 kg".
  [[nodiscard]] std::string requirement(const std::string& unit = "") const;
  /// Interval notation for tables: "(0, ∞)", "[0, 1]", "(−∞, ∞)".
  [[nodiscard]] std::string interval() const;
};

/// x > 0, x ≥ 0, any finite x, [lo, hi], (lo, hi), …
[[nodiscard]] Bounds positive();
[[nodiscard]] Bounds non_negative();
[[nodiscard]] Bounds any_finite();
[[nodiscard]] Bounds interval(double min, bool min_inclusive, double max, bool max_inclusive);

template <class Owner>
struct ParameterDescriptor {
  std::string key;     ///< "section.name", the TOML key.
  ParameterKind kind{ParameterKind::kNumber};
  std::string unit;    ///< SI unit in ASCII ("m/s", "N*m", "kg*m^2"), "-" dimensionless, "" for choices and flags.
  Bounds bounds;       ///< Allowed numbers (kNumber, kInteger, kNumberOrAuto, kNamedNumbers, kMatrix).
  std::vector<std::string> choices;  ///< Allowed strings (kChoice), from the enum's name table.
  std::string doc;     ///< What it is, one line.
  std::string source;  ///< Where the default value comes from.
  std::function<ParameterValue(const Owner&)> get;
  std::function<void(Owner&, const ParameterValue&)> set;  ///< Takes a value check() accepted.

  /// The owner's default member initializer, read through the accessor.
  [[nodiscard]] ParameterValue default_value() const { return get(Owner{}); }
};

/// Why `value` is not allowed for a parameter of this kind, bounds and choices ("must be > 0 kg",
/// "must be a finite number", "unknown value; allowed: a, b"), or nothing if it is allowed. Type
/// mismatches are the reader's business; here a wrong alternative is reported as such.
[[nodiscard]] std::optional<std::string> check_value(ParameterKind kind, const Bounds& bounds, const std::string& unit,
                                                     const std::vector<std::string>& choices,
                                                     const ParameterValue& value);

template <class Owner>
[[nodiscard]] std::optional<std::string> check_value(const ParameterDescriptor<Owner>& d, const ParameterValue& value) {
  return check_value(d.kind, d.bounds, d.unit, d.choices, value);
}

/// "80000.0", "0.7", "\"seed\"", "true", "{ alpha_rad = 1e-10 }": TOML text that reads back as the
/// same value (shortest round-trip formatting; floats keep a decimal point).
[[nodiscard]] std::string toml_text(const ParameterValue& value);

// ---------------------------------------------------------------------------------------------
// Makers. `ref` is a generic accessor `[](auto& owner) -> auto& { return owner.field; }`, so one
// lambda serves reading (const owner) and writing.
// ---------------------------------------------------------------------------------------------

namespace parameter_detail {
/// The record every scalar maker fills: reads and writes the field as a `Value`.
template <class Owner, class Value, class Ref>
[[nodiscard]] ParameterDescriptor<Owner> scalar(std::string key, ParameterKind kind, std::string unit, Bounds bounds,
                                                std::string doc, std::string source, Ref ref) {
  ParameterDescriptor<Owner> d;
  d.key = std::move(key);
  d.kind = kind;
  d.unit = std::move(unit);
  d.bounds = bounds;
  d.doc = std::move(doc);
  d.source = std::move(source);
  d.get = [ref](const Owner& o) { return ParameterValue(static_cast<Value>(ref(o))); };
  d.set = [ref](Owner& o, const ParameterValue& v) { ref(o) = std::get<Value>(v); };
  return d;
}
}  // namespace parameter_detail

template <class Owner, class Ref>
[[nodiscard]] ParameterDescriptor<Owner> number_parameter(std::string key, std::string unit, Bounds bounds,
                                                          std::string doc, std::string source, Ref ref) {
  return parameter_detail::scalar<Owner, double>(std::move(key), ParameterKind::kNumber, std::move(unit), bounds,
                                                 std::move(doc), std::move(source), ref);
}

template <class Owner, class Ref>
[[nodiscard]] ParameterDescriptor<Owner> matrix_parameter(std::string key, std::string unit, std::string doc,
                                                          std::string source, Ref ref) {
  return parameter_detail::scalar<Owner, NumberMatrix>(std::move(key), ParameterKind::kMatrix, std::move(unit),
                                                       any_finite(), std::move(doc), std::move(source), ref);
}

template <class Owner, class Ref>
[[nodiscard]] ParameterDescriptor<Owner> integer_parameter(std::string key, std::string unit, Bounds bounds,
                                                           std::string doc, std::string source, Ref ref) {
  return parameter_detail::scalar<Owner, long>(std::move(key), ParameterKind::kInteger, std::move(unit), bounds,
                                               std::move(doc), std::move(source), ref);
}

template <class Owner, class Ref>
[[nodiscard]] ParameterDescriptor<Owner> flag_parameter(std::string key, std::string doc, std::string source,
                                                        Ref ref) {
  return parameter_detail::scalar<Owner, bool>(std::move(key), ParameterKind::kBool, "", Bounds{}, std::move(doc),
                                               std::move(source), ref);
}

/// An enum parameter: its choices, printing and parsing all come from `table`.
template <class Owner, class Enum, std::size_t N, class Ref>
[[nodiscard]] ParameterDescriptor<Owner> choice_parameter(std::string key, const EnumTable<Enum, N>& table,
                                                          std::string doc, std::string source, Ref ref) {
  ParameterDescriptor<Owner> d;
  d.key = std::move(key);
  d.kind = ParameterKind::kChoice;
  d.choices = names_of(table);
  d.doc = std::move(doc);
  d.source = std::move(source);
  d.get = [ref, &table](const Owner& o) { return ParameterValue(std::string(name_of(table, ref(o)))); };
  d.set = [ref, &table, key = d.key](Owner& o, const ParameterValue& v) {
    ref(o) = parse_enum(key, std::get<std::string>(v), table);
  };
  return d;
}

/// `inner` seen from an enclosing struct: the same record, reached through `member`.
template <class Outer, class Inner>
[[nodiscard]] ParameterDescriptor<Outer> nested_parameter(const ParameterDescriptor<Inner>& inner,
                                                          Inner Outer::*member) {
  ParameterDescriptor<Outer> d;
  d.key = inner.key;
  d.kind = inner.kind;
  d.unit = inner.unit;
  d.bounds = inner.bounds;
  d.choices = inner.choices;
  d.doc = inner.doc;
  d.source = inner.source;
  d.get = [get = inner.get, member](const Outer& o) { return get(o.*member); };
  d.set = [set = inner.set, member](Outer& o, const ParameterValue& v) { set(o.*member, v); };
  return d;
}

/// Checks every parameter of `owner` against its descriptor; throws std::invalid_argument
/// "KEY = VALUE is invalid: must be …" for the first that fails.
template <class Owner>
void validate_parameters(const std::vector<ParameterDescriptor<Owner>>& descriptors, const Owner& owner);

[[noreturn]] void throw_invalid_parameter(const std::string& key, const ParameterValue& value,
                                          const std::string& why);

template <class Owner>
void validate_parameters(const std::vector<ParameterDescriptor<Owner>>& descriptors, const Owner& owner) {
  for (const auto& d : descriptors) {
    const ParameterValue value = d.get(owner);
    if (const auto why = check_value(d, value)) throw_invalid_parameter(d.key, value, *why);
  }
}

}  // namespace aero

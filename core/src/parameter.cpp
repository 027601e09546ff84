#include "aero/core/parameter.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {

namespace {

std::string number_text(double x) { return fmt::format("{}", x); }

std::string unit_suffix(const std::string& unit) { return unit.empty() || unit == "-" ? "" : " " + unit; }

std::optional<std::string> check_number(const Bounds& bounds, const std::string& unit, double x) {
  if (!std::isfinite(x)) return std::string("must be a finite number");
  if (bounds.contains(x)) return std::nullopt;
  return "must be " + bounds.requirement(unit);
}

}  // namespace

bool Bounds::contains(double x) const {
  const bool low_ok = min_inclusive ? x >= min : x > min;
  const bool high_ok = max_inclusive ? x <= max : x < max;
  return low_ok && high_ok;
}

std::string Bounds::requirement(const std::string& unit) const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  if (has_min && has_max) {
    return fmt::format("in {}{}, {}{}{}", min_inclusive ? "[" : "(", number_text(min), number_text(max),
                       max_inclusive ? "]" : ")", unit_suffix(unit));
  }
  if (has_min) return fmt::format("{} {}{}", min_inclusive ? ">=" : ">", number_text(min), unit_suffix(unit));
  if (has_max) return fmt::format("{} {}{}", max_inclusive ? "<=" : "<", number_text(max), unit_suffix(unit));
  return "";
}

std::string Bounds::interval() const {
  const std::string low = std::isfinite(min) ? number_text(min) : "−∞";
  const std::string high = std::isfinite(max) ? number_text(max) : "∞";
  return fmt::format("{}{}, {}{}", std::isfinite(min) && min_inclusive ? "[" : "(", low, high,
                     std::isfinite(max) && max_inclusive ? "]" : ")");
}

Bounds positive() { return {0.0, false}; }
Bounds non_negative() { return {0.0, true}; }
Bounds any_finite() { return {}; }
Bounds interval(double min, bool min_inclusive, double max, bool max_inclusive) {
  return {min, min_inclusive, max, max_inclusive};
}

std::optional<std::string> check_value(ParameterKind kind, const Bounds& bounds, const std::string& unit,
                                       const std::vector<std::string>& choices, const ParameterValue& value) {
  switch (kind) {
    case ParameterKind::kNumber:
      if (const double* x = std::get_if<double>(&value)) return check_number(bounds, unit, *x);
      return std::string("expected a number");
    case ParameterKind::kInteger:
      if (const long* n = std::get_if<long>(&value)) return check_number(bounds, unit, static_cast<double>(*n));
      return std::string("expected an integer");
    case ParameterKind::kBool:
      if (std::holds_alternative<bool>(value)) return std::nullopt;
      return std::string("expected true or false");
    case ParameterKind::kChoice: {
      const std::string* s = std::get_if<std::string>(&value);
      if (s == nullptr) return std::string("expected a string");
      if (std::find(choices.begin(), choices.end(), *s) != choices.end()) return std::nullopt;
      return fmt::format("unknown value; allowed: {}", fmt::join(choices, ", "));
    }
    case ParameterKind::kNumberOrAuto:
      if (const double* x = std::get_if<double>(&value)) return check_number(bounds, unit, *x);
      if (const std::string* s = std::get_if<std::string>(&value); s != nullptr && *s == "auto") return std::nullopt;
      return std::string("expected a number or \"auto\"");
    case ParameterKind::kNamedNumbers: {
      const NamedNumbers* table = std::get_if<NamedNumbers>(&value);
      if (table == nullptr) return std::string("expected a table of name = number");
      for (const auto& [name, x] : *table) {
        if (auto why = check_number(bounds, unit, x)) return fmt::format("{} = {}: {}", name, number_text(x), *why);
      }
      return std::nullopt;
    }
    case ParameterKind::kMatrix: {
      const NumberMatrix* rows = std::get_if<NumberMatrix>(&value);
      if (rows == nullptr) return std::string("expected an array of rows [[a, b], [c, d]]");
      for (std::size_t i = 0; i < rows->size(); ++i) {
        if ((*rows)[i].size() != rows->front().size()) {
          return fmt::format("row {} has {} entries, row 1 has {}: rows must have the same length", i + 1,
                             (*rows)[i].size(), rows->front().size());
        }
        if ((*rows)[i].empty()) return fmt::format("row {} is empty", i + 1);
        for (std::size_t j = 0; j < (*rows)[i].size(); ++j) {
          if (auto why = check_number(bounds, unit, (*rows)[i][j])) {
            return fmt::format("entry ({}, {}) = {}: {}", i + 1, j + 1, number_text((*rows)[i][j]), *why);
          }
        }
      }
      return std::nullopt;
    }
  }
  return std::string("unknown parameter kind");
}

std::string toml_text(const ParameterValue& value) {
  struct Visitor {
    std::string operator()(double x) const {
      std::string s = fmt::format("{}", x);
      // Keep floats floats in TOML (80000 → 80000.0) so the file reads back with the same types.
      if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
      return s;
    }
    std::string operator()(long x) const { return fmt::format("{}", x); }
    std::string operator()(bool x) const { return x ? "true" : "false"; }
    std::string operator()(const std::string& x) const { return fmt::format("\"{}\"", x); }
    std::string operator()(const NamedNumbers& table) const {
      if (table.empty()) return "{}";
      std::string s = "{ ";
      for (std::size_t i = 0; i < table.size(); ++i) {
        s += (i ? ", " : "") + table[i].first + " = " + (*this)(table[i].second);
      }
      return s + " }";
    }
    std::string operator()(const NumberMatrix& rows) const {
      std::string s = "[";
      for (std::size_t i = 0; i < rows.size(); ++i) {
        s += i ? ", [" : "[";
        for (std::size_t j = 0; j < rows[i].size(); ++j) s += (j ? ", " : "") + (*this)(rows[i][j]);
        s += "]";
      }
      return s + "]";
    }
  };
  return std::visit(Visitor{}, value);
}

void throw_invalid_parameter(const std::string& key, const ParameterValue& value, const std::string& why) {
  std::string text = toml_text(value);
  if (const double* x = std::get_if<double>(&value)) text = number_text(*x);  // 0.5, not 0.5 as TOML would
  throw std::invalid_argument(fmt::format("{} = {} is invalid: {}", key, text, why));
}

}  // namespace aero

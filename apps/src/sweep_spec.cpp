#include "aero/app/sweep_spec.hpp"

#include "aero/core/parameter.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace aero::app {
namespace {

/// The largest grid a study accepts: a million points is days of CPU on this plant; beyond that a
/// typo (1:100:1e7) is likelier than intent.
constexpr std::size_t kMaxGridPoints = 1'000'000;

const ParameterDescriptor<Config>* numeric_descriptor(const std::string& key) {
  for (const auto& d : config_descriptors()) {
    if (d.key != key) continue;
    const bool numeric = d.kind == ParameterKind::kNumber || d.kind == ParameterKind::kInteger ||
                         d.kind == ParameterKind::kNumberOrAuto;
    return numeric ? &d : nullptr;
  }
  return nullptr;
}

std::string numeric_keys() {
  std::string keys;
  for (const auto& d : config_descriptors()) {
    if (d.kind == ParameterKind::kNumber || d.kind == ParameterKind::kInteger || d.kind == ParameterKind::kNumberOrAuto) {
      keys += (keys.empty() ? "" : ", ") + d.key;
    }
  }
  return keys;
}

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = text.find(separator, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

double parse_number(const std::string& where, const std::string& text) {
  double x = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  const auto [end, ec] = std::from_chars(first, last, x);
  if (ec != std::errc() || end != last || text.empty()) {
    throw std::invalid_argument(fmt::format("{}: '{}' is not a number", where, text));
  }
  if (!std::isfinite(x)) throw std::invalid_argument(fmt::format("{}: '{}' is not a finite number", where, text));
  return x;
}

long parse_count(const std::string& where, const std::string& text) {
  long n = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), n);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty() || n < 1) {
    throw std::invalid_argument(fmt::format("{}: the count '{}' must be a whole number >= 1", where, text));
  }
  return n;
}

/// start:stop:count[:log]; the ends are exact, interior values k/(n−1) of the way.
std::vector<double> parse_range(const std::string& where, const std::vector<std::string>& parts, bool& log) {
  if (parts.size() == 4 && parts[3] != "log") {
    throw std::invalid_argument(fmt::format("{}: the fourth field of a range must be 'log', not '{}'", where, parts[3]));
  }
  log = parts.size() == 4;
  const double start = parse_number(where, parts[0]);
  const double stop = parse_number(where, parts[1]);
  const long n = parse_count(where, parts[2]);
  if (n > static_cast<long>(kMaxGridPoints)) {
    throw std::invalid_argument(fmt::format("{}: {} values; at most {} are allowed", where, n, kMaxGridPoints));
  }
  if (log && !(start > 0.0 && stop > 0.0)) {
    throw std::invalid_argument(fmt::format("{}: a log range needs start and stop > 0 (got {} and {})", where, start, stop));
  }
  if (n == 1 && start != stop) {
    throw std::invalid_argument(fmt::format("{}: one value cannot span {} to {}; use a count >= 2 or a list", where,
                                            start, stop));
  }
  std::vector<double> values(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) {
    const double f = n == 1 ? 0.0 : static_cast<double>(k) / static_cast<double>(n - 1);
    values[static_cast<std::size_t>(k)] =
        log ? std::pow(10.0, std::log10(start) + f * (std::log10(stop) - std::log10(start))) : start + f * (stop - start);
  }
  values.front() = start;
  values.back() = stop;
  return values;
}

}  // namespace

SweepAxis parse_sweep(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw std::invalid_argument(fmt::format("--sweep '{}': expected KEY=SPEC, e.g. scenario.demand_step_N=1:100:12:log",
                                            text));
  }
  SweepAxis axis;
  axis.key = text.substr(0, eq);
  axis.spec = text.substr(eq + 1);
  const ParameterDescriptor<Config>* d = numeric_descriptor(axis.key);
  if (d == nullptr) {
    throw std::invalid_argument(fmt::format("--sweep {}: '{}' is not a numeric configuration key (numeric keys: {})",
                                            text, axis.key, numeric_keys()));
  }
  axis.unit = d->unit;
  axis.integer = d->kind == ParameterKind::kInteger;
  const std::string where = "--sweep " + text;
  const std::vector<std::string> fields = split(axis.spec, ':');
  if (fields.size() == 1) {
    for (const std::string& item : split(axis.spec, ',')) axis.values.push_back(parse_number(where, item));
  } else if (fields.size() == 3 || fields.size() == 4) {
    axis.values = parse_range(where, fields, axis.log);
  } else {
    throw std::invalid_argument(fmt::format("{}: SPEC must be a list a,b,c, a range start:stop:count or a log range "
                                            "start:stop:count:log",
                                            where));
  }
  if (axis.integer) {
    for (const double v : axis.values) {
      if (v != std::round(v)) {
        throw std::invalid_argument(fmt::format("{}: {} is an integer key, and {} is not a whole number", where,
                                                axis.key, v));
      }
    }
  }
  return axis;
}

std::string sweep_assignment(const SweepAxis& axis, double value) {
  if (axis.integer) return fmt::format("{}={}", axis.key, static_cast<long>(value));
  return fmt::format("{}={}", axis.key, toml_text(ParameterValue(value)));
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  const auto whole = [](const std::string& s, long& n) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), n);
    return ec == std::errc() && end == s.data() + s.size() && !s.empty();
  };
  long k = 0;
  long n = 0;
  if (slash == std::string::npos || !whole(text.substr(0, slash), k) || !whole(text.substr(slash + 1), n) || n < 1 ||
      k < 0 || k >= n || n > 1'000'000) {
    throw std::invalid_argument(fmt::format("--shard {}: expected K/N with 0 <= K < N (K counted from 0, as a Slurm "
                                            "array task id), e.g. --shard 0/4",
                                            text));
  }
  return {static_cast<int>(k), static_cast<int>(n)};
}

std::size_t grid_size(const std::vector<SweepAxis>& axes) {
  std::size_t n = 1;
  for (const SweepAxis& a : axes) {
    n *= a.values.size();
    if (n > kMaxGridPoints) {
      throw std::invalid_argument(fmt::format("--sweep: the grid has more than {} points; split the study", kMaxGridPoints));
    }
  }
  return n;
}

std::vector<std::size_t> grid_index(const std::vector<SweepAxis>& axes, std::size_t point) {
  std::vector<std::size_t> index(axes.size());
  for (std::size_t k = axes.size(); k-- > 0;) {
    index[k] = point % axes[k].values.size();
    point /= axes[k].values.size();
  }
  return index;
}

std::size_t grid_point(const std::vector<SweepAxis>& axes, const std::vector<std::size_t>& index) {
  std::size_t point = 0;
  for (std::size_t k = 0; k < axes.size(); ++k) point = point * axes[k].values.size() + index[k];
  return point;
}

std::vector<double> grid_values(const std::vector<SweepAxis>& axes, std::size_t point) {
  const std::vector<std::size_t> index = grid_index(axes, point);
  std::vector<double> values(axes.size());
  for (std::size_t k = 0; k < axes.size(); ++k) values[k] = axes[k].values[index[k]];
  return values;
}

Config point_config(const Config& base, const std::vector<SweepAxis>& axes, const std::vector<double>& values) {
  // The base configuration as assignments (exact: toml_text round-trips), then the point's values.
  std::vector<std::string> assignments;
  for (const auto& d : config_descriptors()) assignments.push_back(d.key + "=" + toml_text(d.get(base)));
  std::string point;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    assignments.push_back(sweep_assignment(axes[k], values[k]));
    point += (point.empty() ? "" : ", ") + assignments.back();
  }
  try {
    return load_config(std::nullopt, assignments);
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("--sweep point ({}): {}", point, e.what()));
  }
}

double base_value(const Config& base, const SweepAxis& axis) {
  for (const auto& d : config_descriptors()) {
    if (d.key != axis.key) continue;
    const ParameterValue v = d.get(base);
    if (const double* x = std::get_if<double>(&v)) return *x;
    if (const long* n = std::get_if<long>(&v)) return static_cast<double>(*n);
    return std::numeric_limits<double>::quiet_NaN();  // "auto"
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace aero::app

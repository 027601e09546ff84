// The grid of a parameter study: `--sweep KEY=SPEC` axes and `--shard K/N` slices of their grid.
//
// KEY is a numeric configuration key (a number, an integer or a number-or-"auto" key of
// config_descriptors()); SPEC is one of
//   a,b,c                 the listed values, in the order given;
//   start:stop:count      count values evenly spaced from start to stop (both included);
//   start:stop:count:log  count values evenly spaced in log10 from start to stop (start, stop > 0).
// Several axes span the full grid. Point i of the grid has the multi-index (i_0, …, i_{n−1}) with
// the LAST axis varying fastest (row-major): i = ((i_0·n_1 + i_1)·n_2 + i_2)… A shard K/N holds the
// points with i mod N = K (K counted from 0, as a Slurm array task id), which spreads slow and fast
// regions of the grid evenly over the shards.
#pragma once

#include "aero/app/config.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace aero::app {

/// One swept key and its values.
struct SweepAxis {
  std::string key;            ///< Configuration key, e.g. "scenario.demand_step_N".
  std::string spec;           ///< SPEC as given on the command line.
  std::string unit;           ///< The key's unit ("N", "m/s", "-").
  bool log{false};            ///< Spaced logarithmically (":log").
  bool integer{false};        ///< An integer key: every value is a whole number.
  std::vector<double> values; ///< The grid values, in order.
};

/// Parses "KEY=SPEC". Throws std::invalid_argument naming `--sweep` and the offending part: an
/// unknown or non-numeric key, a malformed SPEC, count < 1, a log range through values ≤ 0,
/// non-finite numbers, a fractional value for an integer key.
[[nodiscard]] SweepAxis parse_sweep(const std::string& text);

/// The `--set` assignment that puts `value` into `axis.key` (exact: shortest round-trip text).
[[nodiscard]] std::string sweep_assignment(const SweepAxis& axis, double value);

/// A slice of the grid: shard `index` of `count`; {0, 1} is the whole grid.
struct Shard {
  int index{0};
  int count{1};
  [[nodiscard]] bool whole() const { return count == 1; }
  [[nodiscard]] bool holds(std::size_t point) const { return point % static_cast<std::size_t>(count) == static_cast<std::size_t>(index); }
};
/// Parses "K/N" with 0 ≤ K < N. Throws std::invalid_argument naming `--shard`.
[[nodiscard]] Shard parse_shard(const std::string& text);

/// Number of grid points (product of the axis sizes); throws std::invalid_argument above 10⁶.
[[nodiscard]] std::size_t grid_size(const std::vector<SweepAxis>& axes);
/// The multi-index of grid point `point` (last axis fastest).
[[nodiscard]] std::vector<std::size_t> grid_index(const std::vector<SweepAxis>& axes, std::size_t point);
/// The point number of a multi-index.
[[nodiscard]] std::size_t grid_point(const std::vector<SweepAxis>& axes, const std::vector<std::size_t>& index);
/// The swept values of grid point `point`, one per axis.
[[nodiscard]] std::vector<double> grid_values(const std::vector<SweepAxis>& axes, std::size_t point);

/// The configuration of one point: `base` with each axis's key set to `values[k]`, read and
/// validated exactly as `--set` assignments are (load_config). Throws ConfigError naming the
/// point's values and the key that is refused.
[[nodiscard]] Config point_config(const Config& base, const std::vector<SweepAxis>& axes,
                                  const std::vector<double>& values);

/// `base`'s value of `axis.key` as a number (NaN for "auto").
[[nodiscard]] double base_value(const Config& base, const SweepAxis& axis);

}  // namespace aero::app

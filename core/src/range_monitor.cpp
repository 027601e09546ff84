#include "aero/core/range_monitor.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {

RangeMonitor::RangeMonitor(const std::vector<RangeRule>& rules, const std::vector<SignalInfo>& signals)
    : signals_(signals), non_finite_seen_(signals.size(), false) {
  for (const RangeRule& rule : rules) {
    const auto it = std::find_if(signals.begin(), signals.end(), [&](const SignalInfo& s) { return s.stem == rule.stem; });
    if (it != signals.end()) checks_.push_back({static_cast<Eigen::Index>(it - signals.begin()), rule});
  }
}

void RangeMonitor::record(const Check& check, const std::string& condition, double t, double value, double limit) {
  const SignalInfo& s = signals_[static_cast<std::size_t>(check.slot)];
  RangeWarning w{s.stem, s.unit, condition, t, value, limit, check.rule.diverges, ""};
  w.message = fmt::format("{} ({}_{}) = {:.6g} {} at t = {:.6g} s, {} the {} limit {:.6g} {} ({}){}", check.rule.what,
                          s.stem, s.unit, value, s.unit, t, condition, condition == "below" ? "lower" : "upper", limit,
                          s.unit, check.rule.why, check.rule.diverges ? "; the model is not valid there" : "");
  warnings_.push_back(std::move(w));
}

bool RangeMonitor::observe(double t, VectorConstRef values) {
  if (values.size() != static_cast<Eigen::Index>(signals_.size())) {
    throw std::invalid_argument("RangeMonitor::observe: one value per signal expected");
  }
  const std::size_t before = warnings_.size();
  for (std::size_t i = 0; i < signals_.size(); ++i) {
    const double v = values[static_cast<Eigen::Index>(i)];
    if (std::isfinite(v) || non_finite_seen_[i]) continue;
    non_finite_seen_[i] = true;
    const SignalInfo& s = signals_[i];
    warnings_.push_back({s.stem, s.unit, "non-finite", t, v, std::nan(""), true,
                         fmt::format("{}_{} is {} at t = {:.6g} s; the run has diverged", s.stem, s.unit, v, t)});
  }
  for (Check& c : checks_) {
    const double v = values[c.slot];
    if (v < c.rule.lower && !c.below_seen) {
      c.below_seen = true;
      record(c, "below", t, v, c.rule.lower);
    } else if (v > c.rule.upper && !c.above_seen) {
      c.above_seen = true;
      record(c, "above", t, v, c.rule.upper);
    }
  }
  return warnings_.size() > before;
}

bool RangeMonitor::diverged() const {
  return std::any_of(warnings_.begin(), warnings_.end(), [](const RangeWarning& w) { return w.diverges; });
}

std::vector<RangeWarning> check_ranges(const std::vector<RangeRule>& rules, const std::vector<SignalInfo>& signals,
                                       const std::vector<double>& t_s, const std::vector<std::vector<double>>& values) {
  RangeMonitor monitor(rules, signals);
  Vector sample(static_cast<Eigen::Index>(signals.size()));
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    for (std::size_t i = 0; i < signals.size(); ++i) sample[static_cast<Eigen::Index>(i)] = values[i][k];
    monitor.observe(t_s[k], sample);
  }
  return monitor.warnings();
}

}  // namespace aero

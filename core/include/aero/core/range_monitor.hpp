// Physical-range monitors: watch a run's output signals for values the model is not valid for.
//
// A RangeRule gives the valid interval [lower, upper] of one signal (by stem) and whether leaving
// it means the model no longer describes the system (`diverges`: the run's status becomes
// "diverged") or only that a limit of the real hardware is exceeded (a warning). Every signal is
// also checked for non-finite values, which always diverge. Each violation — a rule's lower side,
// its upper side, a signal's non-finite value — is recorded once, at the first sample it occurs,
// with that time and value. The monitor knows no physics: which rules apply is the model's to say
// (models::physical_ranges for the vehicle).
#pragma once

#include "aero/core/ode_system.hpp"
#include "aero/core/types.hpp"

#include <limits>
#include <string>
#include <vector>

namespace aero {

struct RangeRule {
  std::string stem;  ///< The signal, e.g. "alpha".
  double lower{-std::numeric_limits<double>::infinity()};  ///< Valid range, inclusive [signal unit].
  double upper{std::numeric_limits<double>::infinity()};
  bool diverges{true};  ///< Leaving the range leaves the model's validity (else: a hardware-limit warning).
  std::string what;     ///< What the signal is, e.g. "flap angle".
  std::string why;      ///< What the range is, e.g. "the travel between the hard stops, which are off".
};

struct RangeWarning {
  std::string stem;
  std::string unit;
  std::string condition;   ///< "below", "above" or "non-finite".
  double first_time_s{0.0};
  double value{0.0};       ///< The signal's value at first_time_s.
  double limit{0.0};       ///< The bound crossed (NaN for non-finite).
  bool diverges{true};
  std::string message;     ///< One line naming all of the above.
};

class RangeMonitor {
 public:
  /// Rules whose signal is not among `signals` are dropped (the extension is off).
  RangeMonitor(const std::vector<RangeRule>& rules, const std::vector<SignalInfo>& signals);
  /// Checks one sample of every signal (values in the order of `signals`); true when it recorded
  /// a new warning.
  bool observe(double t, VectorConstRef values);
  [[nodiscard]] const std::vector<RangeWarning>& warnings() const { return warnings_; }
  [[nodiscard]] bool diverged() const;

 private:
  struct Check {
    Eigen::Index slot;
    RangeRule rule;
    bool below_seen{false}, above_seen{false};
  };
  void record(const Check& check, const std::string& condition, double t, double value, double limit);

  std::vector<SignalInfo> signals_;
  std::vector<Check> checks_;
  std::vector<bool> non_finite_seen_;
  std::vector<RangeWarning> warnings_;
};

/// The warnings of a run on a grid: values[i] is signals[i] at t_s.
[[nodiscard]] std::vector<RangeWarning> check_ranges(const std::vector<RangeRule>& rules,
                                                     const std::vector<SignalInfo>& signals,
                                                     const std::vector<double>& t_s,
                                                     const std::vector<std::vector<double>>& values);

}  // namespace aero

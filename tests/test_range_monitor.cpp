// The physical-range monitor on a signal whose crossings are known in closed form.
#include "aero/core/range_monitor.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

using namespace aero;
using Catch::Matchers::WithinAbs;

namespace {

// y = sin t and z = 2 on t_k = k·0.01 s, k = 0 … 500.
struct Grid {
  std::vector<double> t;
  std::vector<std::vector<double>> values{{}, {}};
  Grid() {
    for (int k = 0; k <= 500; ++k) {
      t.push_back(0.01 * k);
      values[0].push_back(std::sin(0.01 * k));
      values[1].push_back(2.0);
    }
  }
};

const std::vector<SignalInfo> kSignals{{"y", "m"}, {"z", "A"}};

}  // namespace

TEST_CASE("a range violation is reported once per side, at the first sample beyond the bound", "[range-monitor]") {
  const Grid g;
  const std::vector<RangeRule> rules{{"y", -0.5, 0.5, true, "test signal", "test range"}};
  const std::vector<RangeWarning> w = check_ranges(rules, kSignals, g.t, g.values);
  REQUIRE(w.size() == 2);
  // sin t = 0.5 first at t = π/6 = 0.5236 s: the first sample above is 0.53 s; sin t = −0.5 first
  // at 7π/6 = 3.6652 s: the first sample below is 3.67 s.
  CHECK(w[0].condition == "above");
  CHECK_THAT(w[0].first_time_s, WithinAbs(std::ceil(100.0 * std::numbers::pi / 6.0) / 100.0, 1e-12));
  CHECK_THAT(w[0].value, WithinAbs(std::sin(0.53), 1e-15));
  CHECK(w[0].limit == 0.5);
  CHECK(w[1].condition == "below");
  CHECK_THAT(w[1].first_time_s, WithinAbs(std::ceil(700.0 * std::numbers::pi / 6.0) / 100.0, 1e-12));
  CHECK(w[1].limit == -0.5);
  CHECK(w[0].message.find("test signal (y_m) = 0.505") != std::string::npos);
}

TEST_CASE("hardware-limit rules warn without diverging; rules of absent signals are dropped", "[range-monitor]") {
  const Grid g;
  const std::vector<RangeRule> rules{{"z", -1.5, 1.5, false, "current", "drive limit"},
                                     {"speed", 0.0, 1.0, true, "speed", "absent"}};
  RangeMonitor monitor(rules, kSignals);
  Vector sample(2);
  for (std::size_t k = 0; k < g.t.size(); ++k) {
    sample << g.values[0][k], g.values[1][k];
    CHECK(monitor.observe(g.t[k], sample) == (k == 0));  // new only at the first sample
  }
  REQUIRE(monitor.warnings().size() == 1);
  CHECK(monitor.warnings()[0].first_time_s == 0.0);
  CHECK_FALSE(monitor.diverged());
}

TEST_CASE("a non-finite value of any signal diverges, reported once", "[range-monitor]") {
  Grid g;
  g.values[1][100] = std::numeric_limits<double>::quiet_NaN();
  g.values[1][200] = std::numeric_limits<double>::infinity();
  const std::vector<RangeWarning> w = check_ranges({}, kSignals, g.t, g.values);
  REQUIRE(w.size() == 1);
  CHECK(w[0].condition == "non-finite");
  CHECK(w[0].stem == "z");
  CHECK_THAT(w[0].first_time_s, WithinAbs(1.0, 1e-12));
  CHECK(w[0].diverges);
}

// The seed report's design story on the configured loops (seed_model.md, the report's "Control
// Design"): the plant's own locus, the PID's low-gain window, the PID-PD's minimum stable gain, the
// double notch's interval and margins. Each number is checked by a second method: the closed-loop
// roots at each interval boundary lie on the imaginary axis, the rlocus boundary equals the
// frequency-domain gain margin, and the Nyquist count equals Z − P.
#include "aero/app/analyze.hpp"
#include "aero/app/config.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace aero;
using namespace aero::app;
using Catch::Matchers::WithinRel;

namespace {

ConfiguredLoop loop_of(const std::string& type) {
  return configured_loop(load_config(std::nullopt, {"controller.type=" + type}));
}

/// Every finite interval boundary has a closed-loop pole on the imaginary axis (1e-9 relative).
void check_boundaries(const TransferFunction& per_gain, const std::vector<GainInterval>& intervals) {
  for (const GainInterval& i : intervals) {
    for (const double k : {i.low, i.high}) {
      if (!std::isfinite(k) || k == 0.0) continue;
      double closest = std::numeric_limits<double>::infinity(), size = 0.0;
      for (const Complex& r : closed_loop_poles(per_gain, k)) {
        closest = std::min(closest, std::abs(r.real()));
        size = std::max(size, std::abs(r));
      }
      CHECK(closest <= 1e-9 * size);
    }
  }
}

}  // namespace

TEST_CASE("Seed plant alone: unstable in unity feedback at every gain K > 0", "[design]") {
  const ConfiguredLoop c = loop_of("double-notch");
  // The undamped aero pair ±49.68j moves into the right half plane for any K > 0 (report: "never
  // stable for any closed loop gain").
  CHECK(stable_gain_intervals(c.plant).empty());
  const NyquistCount n = nyquist_count(c.plant);
  REQUIRE(n.encirclements.has_value());
  CHECK(*n.encirclements == n.closed_loop_rhp_poles - n.open_loop_rhp_poles);
  CHECK(n.closed_loop_rhp_poles == 2);
}

TEST_CASE("PID: stable only in a low-gain window (0, 7.2e-6)", "[design]") {
  const ConfiguredLoop c = loop_of("pid");
  const std::vector<GainInterval> iv = stable_gain_intervals(c.loop_per_gain);
  REQUIRE(iv.size() == 1);
  CHECK(iv[0].low == 0.0);
  CHECK(iv[0].high > 7.1e-6);  // config.hpp: "stable only for K below ≈ 7e-6 N·m/N"
  CHECK(iv[0].high < 7.3e-6);
  check_boundaries(c.loop_per_gain, iv);
}

TEST_CASE("PID-PD: a minimum stable gain (the report: low gains unstable)", "[design]") {
  const ConfiguredLoop c = loop_of("pid-pd");
  const std::vector<GainInterval> iv = stable_gain_intervals(c.loop_per_gain);
  REQUIRE(iv.size() == 1);
  CHECK(iv[0].low > 0.0);
  check_boundaries(c.loop_per_gain, iv);
  // With the 1000 rad/s derivative filters the window also closes at high gain; with ideal
  // derivatives (filters 100× faster) the upper bound moves out by more than a decade, as the
  // report's unfiltered PID-PD ("high gains were always stable") implies.
  const ConfiguredLoop fast = configured_loop(load_config(
      std::nullopt, {"controller.type=pid-pd", "controller.pid_filter_rad_per_s=1e5", "controller.pd_filter_rad_per_s=1e5"}));
  const std::vector<GainInterval> iv_fast = stable_gain_intervals(fast.loop_per_gain);
  REQUIRE(!iv_fast.empty());
  CHECK(iv_fast.back().high > 10.0 * iv[0].high);
}

TEST_CASE("Double notch: K = 2.80315e-3 inside (0, K_max); GM = K_max/K by both methods; Nyquist agrees",
          "[design]") {
  const ConfiguredLoop c = loop_of("double-notch");
  const std::vector<GainInterval> iv = stable_gain_intervals(c.loop_per_gain);
  REQUIRE(iv.size() == 1);
  CHECK(iv[0].low == 0.0);
  CHECK(c.gain > iv[0].low);
  CHECK(c.gain < iv[0].high);
  check_boundaries(c.loop_per_gain, iv);
  const AllMargins m = allmargin(c.loop);
  CHECK(m.Stable);
  // The upward gain margin from the frequency response is the locus boundary over K.
  REQUIRE(!m.GainMargin.empty());
  double gm_up = 0.0;
  for (const double g : m.GainMargin) gm_up = std::max(gm_up, g);
  CHECK_THAT(gm_up, WithinRel(iv[0].high / c.gain, 1e-9));
  // The hidden aero mode: |L| > 1 only in a sliver around 49.68 rad/s, with a negative PM there.
  REQUIRE(m.PhaseMargin.size() == 2);
  CHECK(m.PMFrequency[0] > 49.6);
  CHECK(m.PMFrequency[1] < 49.8);
  const LoopMargins w = loop_margins(c.loop);
  CHECK(w.phase_margin_deg < 0.0);
  CHECK(w.delay_margin_s < 0.1);
  const NyquistCount n = nyquist_count(c.loop);
  REQUIRE(n.encirclements.has_value());
  CHECK(*n.encirclements == n.closed_loop_rhp_poles - n.open_loop_rhp_poles);
  CHECK(n.closed_loop_rhp_poles == 0);
}

TEST_CASE("analyze refuses an open loop", "[design]") {
  CHECK_THROWS_WITH(configured_loop(load_config(std::nullopt, {"controller.type=none"})),
                    Catch::Contains("controller.type = \"none\""));
}

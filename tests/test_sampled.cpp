// Sampled-data controllers (issue 15, item 3): the loop with its controller as discrete-time code,
// the plant integrated exactly between the sample instants by every back end.
#include "aero/app/analyze.hpp"
#include "aero/app/scenario.hpp"
#include "aero/core/closed_loop.hpp"
#include "aero/core/discretize.hpp"
#include "aero/core/linearize.hpp"
#include "aero/core/lti_response.hpp"
#include "aero/core/plant.hpp"
#include "aero/solvers/registry.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

using namespace aero;
using namespace aero::app;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// The seed loop's plant from torque to ΔF_f, linearised at the trim point.
StateSpace seed_plant(const ScenarioSetup& s) {
  const StateSpace& g = s.linearization.system;
  StateSpace p;
  p.A = g.A;
  p.B = g.B.col(models::vehicle::kTorqueCommand);
  p.C = g.C.row(models::vehicle::kTractionDelta);
  p.D = g.D.block(models::vehicle::kTractionDelta, models::vehicle::kTorqueCommand, 1, 1);
  return p;
}

/// ρ of the seed's sampled loop (plant ZOH-discretised, double notch by c2d) at sample time T.
double seed_sampled_radius(double sample_time_s, Discretization method = Discretization::kZoh) {
  const ScenarioSetup s = make_setup(Config{});
  const DiscreteStateSpace c = c2d(to_state_space(*s.controller), sample_time_s, method);
  return largest_eigenvalue_modulus(sampled_loop_matrix(seed_plant(s), c, s.feedback_gain));
}

/// The sample grid k·T, k = 0 … K.
std::vector<double> sample_grid(double sample_time_s, int samples) {
  std::vector<double> t(static_cast<std::size_t>(samples) + 1);
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) * sample_time_s;
  return t;
}

IntegratorOptions tight(std::vector<double> times, double fixed_step_s) {
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  o.output_times = std::move(times);
  o.fixed_step = fixed_step_s;  // for fixed-step back ends; adaptive ones ignore it
  return o;
}

/// The seed loop (default config) on one plant with the controller sampled every T.
ScenarioProblem seed_sampled(double sample_time_s, PlantSelection plant, double t_end_s = 0.2) {
  Config config;
  config.controller.sample_time_s = sample_time_s;
  config.scenario.t_end_s = t_end_s;
  const ScenarioSetup setup = make_setup(config);
  return build_scenario(config, setup, plant).front();
}

/// x' = −a·x + b·u, y = x.
StateSpace first_order_plant(double a, double b) {
  StateSpace plant;
  plant.A = Matrix::Constant(1, 1, -a);
  plant.B = Matrix::Constant(1, 1, b);
  plant.C = Matrix::Constant(1, 1, 1.0);
  plant.D = Matrix::Zero(1, 1);
  return plant;
}

double traction(const ScenarioProblem& sp, double t, VectorConstRef z) {
  Vector out(static_cast<Eigen::Index>(sp.signals.size()));
  sp.evaluate_signals(t, z, out);
  return out[signal_index(sp.signals, "traction")];
}

}  // namespace

TEST_CASE("first-order plant under a discrete integral controller follows its closed-form recursion", "[sampled]") {
  // x' = −a x + b v, y = x; C(s) = k_i/s by ZOH: x_c[k+1] = x_c[k] + T e[k], v[k] = k_i x_c[k],
  // e[k] = r − y(t_k), v held on [t_k, t_{k+1}). Exactly between samples:
  // x[k+1] = φ x[k] + γ v[k], φ = e^{−aT}, γ = b(1 − φ)/a (hand recursion, std::exp only).
  const double a = 5.0, b = 2.0, ki = 30.0, t = 0.01, r = 1.5;
  const StateSpace plant = first_order_plant(a, b);
  StateSpace integral;
  integral.A = Matrix::Zero(1, 1);
  integral.B = Matrix::Constant(1, 1, 1.0);
  integral.C = Matrix::Constant(1, 1, ki);
  integral.D = Matrix::Zero(1, 1);
  LoopSpec spec;
  spec.plant = make_plant(to_control_system(plant), true);
  spec.x_trim = Vector::Zero(1);
  spec.u_trim = Vector::Zero(1);
  spec.controller = integral;
  spec.reference = [r](double) { return r; };
  spec.sample_time_s = t;
  const ClosedLoop loop = make_closed_loop(spec);
  REQUIRE(loop.problem.sampled.period_s == t);
  REQUIRE(loop.n_controller == 2);  // x_c and the held v

  const int samples = 60;
  std::vector<double> x_ref(samples + 1), xc_ref(samples + 1);
  const double phi = std::exp(-a * t);
  const double gamma = b * (1.0 - phi) / a;
  double x = 0.0, xc = 0.0;
  for (int k = 0; k <= samples; ++k) {
    x_ref[static_cast<std::size_t>(k)] = x;
    const double v = ki * xc;
    xc += t * (r - x);
    xc_ref[static_cast<std::size_t>(k)] = xc;  // outputs at t_k show the state after the update
    x = phi * x + gamma * v;
  }
  for (const IntegratorEntry& entry : solvers::registered_integrators()) {
    if (!unsupported_reason(entry.name, entry.capabilities, loop.problem).empty()) continue;
    INFO(entry.name);
    const IntegratorResult res =
        entry.make()->integrate(loop.problem, 0.0, loop.z0, tight(sample_grid(t, samples), t / 50.0));
    REQUIRE(res.ok());
    REQUIRE(res.t.size() == static_cast<std::size_t>(samples) + 1);
    for (int k = 0; k <= samples; ++k) {
      const auto i = static_cast<std::size_t>(k);
      CHECK_THAT(res.x[i][0], WithinAbs(x_ref[i], 1e-8 * r));
      CHECK_THAT(res.x[i][1], WithinAbs(xc_ref[i], 1e-8 * r * t * samples));
    }
  }
}

TEST_CASE("the simulated seed loop at the samples equals the discrete loop the eigenvalues come from", "[sampled]") {
  // Second method for the stability verdicts below: the recursion of the ZOH-discretised linear
  // plant and the c2d controller, against the sampled loop integrated by the exact back end.
  const double t = 2e-4;
  const int samples = 1000;
  Config config;
  const ScenarioSetup s = make_setup(config);
  const StateSpace p = seed_plant(s);
  const DiscreteStateSpace c = c2d(to_state_space(*s.controller), t, Discretization::kZoh);
  const ZohDiscretization pz = zoh_discretize(p.A, p.B, t);
  const double r = config.scenario.demand_step_N;
  Vector xp = Vector::Zero(p.A.rows());
  Vector xc = Vector::Zero(c.Phi.rows());
  std::vector<double> y_ref;
  for (int k = 0; k <= samples; ++k) {
    const double y = (p.C * xp)(0, 0);
    y_ref.push_back(y);
    const double e = s.prefilter * r - s.feedback_gain * y;
    const double v = (c.C * xc)(0, 0) + c.D(0, 0) * e;
    xc = c.Phi * xc + c.Gamma * e;
    xp = pz.Phi * xp + pz.Gamma * v;
  }
  ScenarioProblem sp = seed_sampled(t, PlantSelection::kLinear);
  const IntegratorResult res =
      solvers::make_integrator("exact-lti")->integrate(sp.problem, 0.0, sp.x0, tight(sample_grid(t, samples), 0.0));
  REQUIRE(res.ok());
  double peak = 0.0;
  for (double y : y_ref) peak = std::max(peak, std::abs(y));
  for (std::size_t k = 0; k < y_ref.size(); k += 50) {
    CHECK_THAT(traction(sp, res.t[k], res.x[k]), WithinAbs(y_ref[k], 1e-9 * peak));
  }
}

TEST_CASE("the seed double notch sampled by ZOH is stable at 5 kHz and unstable at 1 kHz", "[sampled]") {
  // The continuous seed loop keeps the aero mode at -0.0013 +- 49.68j rad/s (the notch nearly
  // cancels it), so the half-sample delay of a ZOH controller is enough to destabilise it.
  // Equivalent continuous growth rate sigma = ln(rho)/T of the slowest mode:
  const auto sigma = [](double hz, Discretization m) { return std::log(seed_sampled_radius(1.0 / hz, m)) * hz; };
  CHECK(sigma(5000.0, Discretization::kZoh) < 0.0);   // measured -7.6e-4 1/s
  CHECK(sigma(1000.0, Discretization::kZoh) > 0.0);   // measured +1.5e-3 1/s: grows by e in ~11 min
  // The slowest stable rates, by bisection on rho = 1 to 1 Hz (the simulation test below confirms
  // the eigenvalue the verdict rests on).
  const auto slowest_stable_hz = [&sigma](double unstable_hz, double stable_hz, Discretization m) {
    while (stable_hz - unstable_hz > 1.0) {
      const double mid = 0.5 * (unstable_hz + stable_hz);
      (sigma(mid, m) < 0.0 ? stable_hz : unstable_hz) = mid;
    }
    return stable_hz;
  };
  const double zoh_hz = slowest_stable_hz(1000.0, 5000.0, Discretization::kZoh);
  INFO("slowest stable ZOH rate of the seed double notch: " << zoh_hz << " Hz");
  CHECK_THAT(zoh_hz, WithinAbs(2136.0, 1.0));  // measured 2135.74 Hz
  // Tustin keeps the mode stable at 1 kHz (measured -1.5e-3 1/s) and down to its own boundary.
  CHECK(sigma(1000.0, Discretization::kTustin) < 0.0);
  CHECK(sigma(50.0, Discretization::kTustin) > 0.0);  // measured +4.2e-3 1/s
  const double tustin_hz = slowest_stable_hz(50.0, 1000.0, Discretization::kTustin);
  INFO("slowest stable Tustin rate of the seed double notch: " << tustin_hz << " Hz");
  CHECK_THAT(tustin_hz, WithinAbs(75.0, 1.0));  // measured 75.05 Hz
}

namespace {

/// ΔF_f on the scenario's output grid (1 ms) of the seed loop sampled every T (0: continuous).
std::vector<double> seed_traction(double sample_time_s, PlantSelection plant, const std::string& solver,
                                  double t_end_s) {
  const ScenarioProblem sp = seed_sampled(sample_time_s, plant, t_end_s);
  const IntegratorResult res =
      solvers::make_integrator(solver)->integrate(sp.problem, 0.0, sp.x0, tight(sp.output_times, 1e-5));
  res.require_success();
  std::vector<double> y;
  for (std::size_t k = 0; k < res.t.size(); ++k) y.push_back(traction(sp, res.t[k], res.x[k]));
  return y;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double d = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return d;
}

}  // namespace

TEST_CASE("the sampled seed loop converges to the continuous loop as T falls, at first order", "[sampled]") {
  // Second method: the continuous loop (exact back end). A ZOH controller acts like a delay of T/2,
  // so the deviation halves with T.
  const double t_end = 0.5;
  const std::vector<double> continuous = seed_traction(0.0, PlantSelection::kLinear, "exact-lti", t_end);
  std::vector<double> deviation;
  for (const double t : {4e-4, 2e-4, 1e-4}) {
    deviation.push_back(max_difference(seed_traction(t, PlantSelection::kLinear, "exact-lti", t_end), continuous));
  }
  INFO("max |y_T - y| [N] at T = 0.4, 0.2, 0.1 ms: " << deviation[0] << ", " << deviation[1] << ", " << deviation[2]);
  CHECK_THAT(deviation[0] / deviation[1], WithinAbs(2.0, 0.2));
  CHECK_THAT(deviation[1] / deviation[2], WithinAbs(2.0, 0.2));
}

TEST_CASE("every back end gives the same samples of the seed loop sampled at 5 kHz", "[sampled][conformance]") {
  const double t = 2e-4;
  const double t_end = 0.3;
  for (const PlantSelection plant : {PlantSelection::kLinear, PlantSelection::kNonlinear}) {
    const bool linear = plant == PlantSelection::kLinear;
    const std::vector<double> ref = seed_traction(t, plant, linear ? "exact-lti" : "cvode-bdf", t_end);
    double peak = 0.0;
    for (double y : ref) peak = std::max(peak, std::abs(y));
    const ScenarioProblem sp = seed_sampled(t, plant, t_end);
    for (const IntegratorEntry& entry : solvers::registered_integrators()) {
      if (!unsupported_reason(entry.name, entry.capabilities, sp.problem).empty()) continue;
      const double d = max_difference(seed_traction(t, plant, entry.name, t_end), ref);
      INFO((linear ? "linear " : "nonlinear ") << entry.name << ": max |dy| = " << d << " N of peak " << peak);
      CHECK(d <= 1e-6 * peak);
    }
  }
}

namespace {

std::string load_error(const std::vector<std::string>& sets) {
  try {
    (void)load_config(std::optional<std::string>{}, sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("the sampling keys: defaults, values read, and what a sampled loop refuses", "[sampled][config]") {
  const Config d = load_config(std::optional<std::string>{}, {});
  CHECK(d.controller.sample_time_s == 0.0);
  CHECK(d.controller.discretization == Discretization::kZoh);
  CHECK(d.controller.prewarp_rad_per_s == 0.0);
  const Config c = load_config(std::optional<std::string>{},
                               {"controller.sample_time_s=0.001", "controller.discretization=\"tustin\"",
                                "controller.prewarp_rad_per_s=50"});
  CHECK(c.controller.sample_time_s == 0.001);
  CHECK(c.controller.discretization == Discretization::kTustin);
  CHECK(c.controller.prewarp_rad_per_s == 50.0);
  CHECK_THAT(load_error({"controller.sample_time_s=-1e-3"}), Catch::Contains("controller.sample_time_s = -0.001"));
  CHECK_THAT(load_error({"controller.discretization=\"foh\""}), Catch::Contains("controller.discretization"));
  CHECK_THAT(load_error({"controller.sample_time_s=1e-3", "controller.prewarp_rad_per_s=50"}),
             Catch::Contains("controller.prewarp_rad_per_s = 50: prewarping applies to controller.discretization = "
                             "\"tustin\" only"));
  CHECK_THAT(load_error({"controller.sample_time_s=0.01", "controller.discretization=\"tustin\"",
                           "controller.prewarp_rad_per_s=400"}),
             Catch::Contains("Nyquist"));
  CHECK_THAT(load_error({"controller.sample_time_s=1e-3", "actuator.torque_limit_N_m=2",
                           "controller.anti_windup=\"clamp\""}),
             Catch::Contains("controller.anti_windup = \"clamp\" is not supported with a sampled controller "
                             "(controller.sample_time_s = 0.001 s)"));
  CHECK_THAT(load_error({"controller.sample_time_s=1e-3", "controller.type=\"none\""}),
             Catch::Contains("controller.sample_time_s = 0.001 s needs a controller"));
}

TEST_CASE("a sampled scheduled controller is interpolated and discretised at each sample", "[sampled]") {
  // Plant x' = −a x + b u_0 with a second input u_1 = 0.5 that only schedules: the schedule's two
  // integral controllers (k_i = 10 at u_1 = 0, 50 at u_1 = 1) at u_1 = 0.5 are the fixed controller
  // controller_at(schedule, 0.5) (k_i = 30), so both sampled loops give the same samples.
  const double a = 5.0, b = 2.0, t = 0.01;
  StateSpace plant;
  plant.A = Matrix::Constant(1, 1, -a);
  plant.B = Matrix(1, 2);
  plant.B << b, 0.0;
  plant.C = Matrix::Constant(1, 1, 1.0);
  plant.D = Matrix::Zero(1, 2);
  const auto integral = [](double ki) {
    ControllerRealization c;
    c.feedback.A = Matrix::Zero(1, 1);
    c.feedback.B = Matrix::Constant(1, 1, 1.0);
    c.feedback.C = Matrix::Constant(1, 1, ki);
    c.feedback.D = Matrix::Zero(1, 1);
    return c;
  };
  ControllerSchedule schedule;
  schedule.input = 1;
  schedule.points = {0.0, 1.0};
  schedule.controllers = {integral(10.0), integral(50.0)};
  LoopSpec spec;
  spec.plant = make_plant(to_control_system(plant), true);
  spec.x_trim = Vector::Zero(1);
  spec.u_trim = Vector::Zero(2);
  spec.reference = [](double) { return 1.0; };
  spec.exogenous = [](double, VectorRef u) { u[1] = 0.5; };
  spec.sample_time_s = t;
  LoopSpec fixed = spec;
  fixed.controller = controller_at(schedule, 0.5).feedback;
  REQUIRE(fixed.controller.C(0, 0) == 30.0);
  spec.schedule = schedule;
  const ClosedLoop scheduled_loop = make_closed_loop(spec);
  const ClosedLoop fixed_loop = make_closed_loop(fixed);
  const auto integrator = solvers::make_integrator("cvode-bdf");
  const IntegratorResult s = integrator->integrate(scheduled_loop.problem, 0.0, scheduled_loop.z0, tight(sample_grid(t, 150), 0.0));
  const IntegratorResult f = integrator->integrate(fixed_loop.problem, 0.0, fixed_loop.z0, tight(sample_grid(t, 150), 0.0));
  REQUIRE(s.ok());
  REQUIRE(f.ok());
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    for (Eigen::Index i = 0; i < 3; ++i) CHECK_THAT(s.x[k][i], WithinAbs(f.x[k][i], 1e-12));
  }
  CHECK(std::abs(s.x[150][0] - 1.0) < 0.05);  // settled near r after 1.5 s: the runs are not trivially zero
}

TEST_CASE("the seed sampled at 1 kHz by ZOH grows at the rate its discrete eigenvalues predict", "[sampled]") {
  // Simulation against the eigenvalues: after 100 s only the slow aero mode is left (the others
  // decay at >= 0.47 1/s, by e^-47), so its amplitude from 100 to 300 s grows by e^{sigma*190 s}.
  const double t = 1e-3;
  const double sigma = std::log(seed_sampled_radius(t)) / t;  // +1.54e-3 1/s
  Config config;
  config.controller.sample_time_s = t;
  config.scenario.t_end_s = 300.0;
  const ScenarioSetup setup = make_setup(config);
  const ScenarioProblem sp = build_scenario(config, setup, PlantSelection::kLinear).front();
  const IntegratorResult res =
      solvers::make_integrator("exact-lti")->integrate(sp.problem, 0.0, sp.x0, tight(sp.output_times, 0.0));
  REQUIRE(res.ok());
  const auto half_swing = [&](double from, double to) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t k = 0; k < res.t.size(); ++k) {
      if (res.t[k] < from || res.t[k] >= to) continue;
      const double y = traction(sp, res.t[k], res.x[k]);
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    return 0.5 * (hi - lo);
  };
  const double growth = half_swing(290.0, 300.0) / half_swing(100.0, 110.0);
  INFO("amplitude growth 100-110 s -> 290-300 s: " << growth << ", predicted " << std::exp(sigma * 190.0));
  CHECK(growth > 1.0);
  // Peaks read off a 1 ms grid of a 126 ms period: each amplitude low by at most 1 − cos(π·1/126) = 3e-4.
  CHECK_THAT(growth, WithinRel(std::exp(sigma * 190.0), 1e-3));
}

TEST_CASE("analyze reports the sampled loop's stability, the same from transfer-function realisations", "[sampled]") {
  // analyze realises G(s) and C(s) from their transfer functions; the tests above use the
  // linearisation's state space: the eigenvalues do not depend on the realisation.
  for (const double t : {1e-3, 2e-4}) {
    Config config;
    config.controller.sample_time_s = t;
    const LoopAnalysis a = analyze_loop(config);
    REQUIRE(a.sampled.has_value());
    const double sigma = std::log(seed_sampled_radius(t)) / t;
    CHECK_THAT(a.sampled->growth_rate_per_s, WithinRel(sigma, 1e-3));
    CHECK((a.sampled->spectral_radius < 1.0) == (t < 1e-3));
    CHECK(analysis_json(a)["sampled"]["stable"].get<bool>() == (t < 1e-3));
  }
  CHECK_FALSE(analyze_loop(Config{}).sampled.has_value());
}

TEST_CASE("a feed-forward adds to the controller's output: continuous, and held mid-interval at the samples", "[sampled][feedforward]") {
  // x' = -a x + b u with a controller whose output is zero: the plant sees ff(t, r) = r·t alone.
  // Continuous: x(t) = b r (t/a - (1 - e^{-at})/a²). Sampled every T: u is held at the
  // feed-forward extrapolated to the middle of the hold from its last two samples, which for the
  // ramp is exact, u_k = r·(t_k + T/2), so x_{k+1} = e^{-aT} x_k + b (1 - e^{-aT})/a · r·(t_k + T/2).
  const double a = 2.0, b = 3.0, r = 0.7, t = 0.05;
  const StateSpace plant = first_order_plant(a, b);
  LoopSpec spec;
  spec.plant = make_plant(to_control_system(plant), true);
  spec.x_trim = Vector::Zero(1);
  spec.u_trim = Vector::Zero(1);
  spec.controller.A = Matrix::Constant(1, 1, -1.0);
  spec.controller.B = Matrix::Constant(1, 1, 1.0);
  spec.controller.C = Matrix::Zero(1, 1);
  spec.controller.D = Matrix::Zero(1, 1);
  spec.reference = [r](double) { return r; };
  spec.feedforward = [](double time, double reference) { return reference * time; };
  const auto integrator = solvers::make_integrator("cvode-bdf");
  const ClosedLoop continuous = make_closed_loop(spec);
  CHECK_FALSE(continuous.problem.system()->linear_structure());  // ff(t) is not an LTI input
  const IntegratorResult c = integrator->integrate(continuous.problem, 0.0, continuous.z0, tight(sample_grid(t, 40), 0.0));
  REQUIRE(c.ok());
  for (std::size_t k = 0; k < c.t.size(); ++k) {
    const double time = c.t[k];
    CHECK_THAT(c.x[k][0], WithinAbs(b * r * (time / a - (1.0 - std::exp(-a * time)) / (a * a)), 1e-9));
  }
  spec.sample_time_s = t;
  const ClosedLoop sampled = make_closed_loop(spec);
  const IntegratorResult s = integrator->integrate(sampled.problem, 0.0, sampled.z0, tight(sample_grid(t, 40), 0.0));
  REQUIRE(s.ok());
  double x = 0.0;
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    CHECK_THAT(s.x[k][0], WithinAbs(x, 1e-8));  // rtol 1e-10 over 40 restarts at the samples
    x = std::exp(-a * t) * x + b * (1.0 - std::exp(-a * t)) / a * r * (s.t[k] + 0.5 * t);
  }
  CHECK(s.x.back()[0] > 1.0);  // the runs are not trivially zero
}

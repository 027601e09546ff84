// A user's own plant on ActiveAero's public API (installed headers only): a mass on a hardening
// spring and a damper, pushed by a force u,
//   m x'' + c x' + k x + k3 x^3 = u,   states (x [m], x' [m/s]), input u [N], output x [m].
// It is trimmed at x0, linearised there, its transfer function's step metrics are taken, and the
// nonlinear and linear plants are integrated with the registry's cvode-bdf for a force step du.
// Every number is checked against its closed form (the program exits 1 if one is off):
//   trim          u0 = k x0 + k3 x0^3
//   linearisation A = [0 1; -k_eff/m -c/m], B = [0; 1/m], k_eff = k + 3 k3 x0^2
//   stepinfo      G(s) = (1/m)/(s^2 + (c/m)s + k_eff/m): Overshoot 100 exp(-pi zeta/sqrt(1 - zeta^2)),
//                 PeakTime pi/omega_d, SteadyStateValue 1/k_eff
//   linear run    x(t) - x0 = du/k_eff (1 - e^{-zeta wn t}(cos wd t + zeta/sqrt(1 - zeta^2) sin wd t))
//   nonlinear run settles on the real root of k x + k3 x^3 = u0 + du (Cardano)
#include <aero/core/linearize.hpp>
#include <aero/core/lti_problem.hpp>
#include <aero/core/step_metrics.hpp>
#include <aero/core/trim.hpp>
#include <aero/solvers/registry.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace {

struct DuffingParameters {
  double mass_kg{2.0};             ///< m [kg]
  double damping_N_s_per_m{6.0};   ///< c [N*s/m]
  double spring_N_per_m{50.0};     ///< k [N/m]
  double cubic_N_per_m3{2000.0};   ///< k3 [N/m^3], hardening
};

/// x' = f(x, u), pure.
void duffing_rhs(const DuffingParameters& p, aero::VectorConstRef x, double u, aero::VectorRef xdot) {
  xdot[0] = x[1];
  xdot[1] = (u - p.damping_N_s_per_m * x[1] - p.spring_N_per_m * x[0] - p.cubic_N_per_m3 * x[0] * x[0] * x[0]) /
            p.mass_kg;
}

aero::ControlSystem control_system(const DuffingParameters& p) {
  aero::ControlSystem s;
  s.n_states = 2;
  s.n_inputs = 1;
  s.n_outputs = 1;
  s.f = [p](aero::VectorConstRef x, aero::VectorConstRef u, aero::VectorRef xdot) { duffing_rhs(p, x, u[0], xdot); };
  s.g = [](aero::VectorConstRef x, aero::VectorConstRef, aero::VectorRef y) { y[0] = x[0]; };
  s.state_names = {"position_m", "velocity_m_per_s"};
  s.input_names = {"force_N"};
  s.output_names = {"position_m"};
  return s;
}

int failures = 0;

/// Counts a failure when |value - expected| > tolerance (absolute, in the value's unit).
void check(const char* what, double value, double expected, double tolerance) {
  const bool ok = std::abs(value - expected) <= tolerance;
  std::printf("%-36s %.12g (closed form %.12g, |diff| %.1e) %s\n", what, value, expected, std::abs(value - expected),
              ok ? "ok" : "FAIL");
  if (!ok) ++failures;
}

/// Output times 0, h, ..., t_end.
std::vector<double> grid(double t_end_s, int intervals) {
  std::vector<double> t;
  for (int k = 0; k <= intervals; ++k) t.push_back(t_end_s * k / intervals);
  return t;
}

}  // namespace

int main() {
  const DuffingParameters p;
  const double x0 = 0.1, du = 0.5;  // trim position [m], force step [N]
  const aero::ControlSystem plant = control_system(p);

  // Trim: hold x = x0, solve for x' and u.
  aero::TrimSpec spec{aero::Vector::Constant(2, 0.0), aero::Vector::Zero(1), {true, false}, {false}, {}};
  spec.x_guess[0] = x0;
  const aero::TrimResult op = aero::trim(plant, spec);
  // Newton stops at |f|_inf <= residual_tolerance [m/s^2], i.e. |u - u0| <= m * residual_tolerance.
  check("trim force u0 [N]", op.u[0], p.spring_N_per_m * x0 + p.cubic_N_per_m3 * x0 * x0 * x0,
        p.mass_kg * spec.newton.residual_tolerance);

  // Linearisation and the transfer function's step metrics.
  const aero::StateSpace lin = aero::linearize(plant, op.x, op.u).system;
  const double k_eff = p.spring_N_per_m + 3.0 * p.cubic_N_per_m3 * x0 * x0;
  // Central differences with h = eps^(1/3) max(1, |z|): truncation h^2 |f'''|/6 ~ 1e-9 relative.
  check("A(1,0) = -k_eff/m [1/s^2]", lin.A(1, 0), -k_eff / p.mass_kg, 1e-8 * k_eff / p.mass_kg);
  check("A(1,1) = -c/m [1/s]", lin.A(1, 1), -p.damping_N_s_per_m / p.mass_kg, 1e-8);
  check("B(1,0) = 1/m [1/kg]", lin.B(1, 0), 1.0 / p.mass_kg, 1e-8);
  const double wn = std::sqrt(k_eff / p.mass_kg);
  const double zeta = p.damping_N_s_per_m / (2.0 * std::sqrt(k_eff * p.mass_kg));
  const double wd = wn * std::sqrt(1.0 - zeta * zeta);
  // stepinfo is exact for the model it is given; what differs is A's 1e-9 from the differences.
  const aero::StepInfo info = aero::stepinfo(lin.to_transfer_function());
  const double overshoot = 100.0 * std::exp(-std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
  check("stepinfo Overshoot [%]", info.Overshoot, overshoot, 1e-8 * overshoot);
  check("stepinfo PeakTime [s]", info.PeakTime, std::numbers::pi / wd, 1e-8 * std::numbers::pi / wd);
  check("stepinfo SteadyStateValue [m/N]", info.SteadyStateValue, 1.0 / k_eff, 1e-8 / k_eff);

  // The force step du at t = 0 on the nonlinear plant and on its linearisation, with cvode-bdf.
  aero::OdeProblem nonlinear;
  nonlinear.n_states = 2;
  nonlinear.rhs = [&](double, aero::VectorConstRef x, aero::VectorRef xdot) { duffing_rhs(p, x, op.u[0] + du, xdot); };
  nonlinear.state_names = plant.state_names;
  const aero::OdeProblem linear = aero::make_lti_problem(lin, [du](double, aero::VectorRef u) { u[0] = du; });
  aero::IntegratorOptions options;
  options.rtol = 1e-10;
  options.atol = 1e-12;
  options.output_times = grid(20.0, 20000);
  const auto cvode = aero::solvers::make_integrator("cvode-bdf");
  const aero::IntegratorResult nl = cvode->integrate(nonlinear, 0.0, op.x, options);
  const aero::IntegratorResult li = cvode->integrate(linear, 0.0, aero::Vector::Zero(2), options);
  nl.require_success();
  li.require_success();

  double worst = 0.0;  // linear run against its closed form
  std::vector<double> y_linear, y_nonlinear;
  for (std::size_t i = 0; i < li.t.size(); ++i) {
    const double t = li.t[i];
    const double exact = du / k_eff *
        (1.0 - std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t)));
    worst = std::max(worst, std::abs(li.x[i][0] - exact));
    y_linear.push_back(li.x[i][0]);
    y_nonlinear.push_back(nl.x[i][0] - x0);
  }
  std::printf("linear run: %ld steps, %ld rhs evaluations\n", li.stats.steps, li.stats.rhs_evals);
  // rtol 1e-10: the global error stays far inside 1e-6 of the step du/k_eff.
  check("linear run: max |x - closed form| [m]", worst, 0.0, 1e-6 * du / k_eff);

  // Cardano for x^3 + P x + Q = 0 with P = k/k3 > 0: one real root.
  const double P = p.spring_N_per_m / p.cubic_N_per_m3, Q = -(op.u[0] + du) / p.cubic_N_per_m3;
  const double root = std::sqrt(Q * Q / 4.0 + P * P * P / 27.0);
  const double x_final = std::cbrt(-Q / 2.0 + root) + std::cbrt(-Q / 2.0 - root);
  // After 20 s the transient is down by e^{-zeta wn 20} ~ e^{-30}; rtol 1e-10 on x.
  check("nonlinear run: x(20 s) [m]", nl.x.back()[0], x_final, 1e-9 * x_final);

  const aero::StepInfo s_nl = aero::stepinfo(options.output_times, y_nonlinear, x_final - x0);
  const aero::StepInfo s_li = aero::stepinfo(options.output_times, y_linear, du / k_eff);
  std::printf("force step %.2f N: overshoot nonlinear %.4f %%, linear %.4f %%; rise time %.4f s, %.4f s\n", du,
              s_nl.Overshoot, s_li.Overshoot, s_nl.RiseTime, s_li.RiseTime);
  // The sampled peak is within (wd dt)^2/2 of the true one: 3e-5 of the step on a 1 ms grid.
  check("linear run: sampled Overshoot [%]", s_li.Overshoot, overshoot, 100.0 * 3e-5);

  std::printf(failures == 0 ? "all checks passed\n" : "%d checks FAILED\n", failures);
  return failures == 0 ? 0 : 1;
}

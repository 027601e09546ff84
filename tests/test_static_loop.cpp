// The fixed-size closed-loop kernel (core/static_loop.hpp, models/src/vehicle_static_loop.cpp)
// against the general loop of closed_loop.cpp, its independent second evaluation: the same
// LoopSpec built once around the vehicle plant (which offers the kernel) and once around the same
// plant behind a forwarding wrapper (which does not, so make_closed_loop evaluates it generally).
#include "aero/app/scenario.hpp"
#include "aero/core/closed_loop.hpp"
#include "aero/core/controllers.hpp"
#include "aero/core/static_loop.hpp"
#include "aero/models/vehicle_system.hpp"
#include "aero/solvers/registry.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

using namespace aero;
using namespace aero::app;
using Catch::Matchers::WithinAbs;

namespace {

/// A plant that forwards everything to the vehicle plant but offers no kernel.
class Forwarding final : public Plant {
 public:
  explicit Forwarding(std::unique_ptr<Plant> inner) : inner_(std::move(inner)) {}
  [[nodiscard]] std::unique_ptr<Plant> clone() const override { return std::make_unique<Forwarding>(inner_->clone()); }
  [[nodiscard]] int n_states() const override { return inner_->n_states(); }
  [[nodiscard]] int n_inputs() const override { return inner_->n_inputs(); }
  [[nodiscard]] int n_outputs() const override { return inner_->n_outputs(); }
  [[nodiscard]] std::vector<std::string> state_names() const override { return inner_->state_names(); }
  void f(VectorConstRef x, VectorConstRef u, VectorRef xdot) override { inner_->f(x, u, xdot); }
  void g(VectorConstRef x, VectorConstRef u, VectorRef y) override { inner_->g(x, u, y); }
  void output(int i, VectorConstRef x, VectorConstRef u, VectorRef y) override { inner_->output(i, x, u, y); }
  [[nodiscard]] bool has_jacobians() const override { return inner_->has_jacobians(); }
  void jacobian(VectorConstRef x, VectorConstRef u, MatrixRef fx, MatrixRef fu) override { inner_->jacobian(x, u, fx, fu); }
  void output_jacobian(VectorConstRef x, VectorConstRef u, MatrixRef gx, MatrixRef gu) override {
    inner_->output_jacobian(x, u, gx, gu);
  }

 private:
  std::unique_ptr<Plant> inner_;
};

/// The default scenario's nonlinear loop (as scenario.cpp builds it), kernel or general, with an
/// optional 2-DOF reference path (B_r, D_r) or schedule.
LoopSpec seed_spec(const Config& config, bool general) {
  const ScenarioSetup setup = make_setup(config);
  auto plant = std::make_unique<models::VehiclePlant>(config.plant, hard_stops(config.actuator));
  LoopSpec spec;
  spec.plant = general ? std::shared_ptr<const Plant>(std::make_shared<Forwarding>(std::move(plant)))
                       : std::shared_ptr<const Plant>(std::move(plant));
  spec.x_trim = setup.trim.x;
  spec.u_trim = setup.trim.u;
  spec.control_input = models::vehicle::kTorqueCommand;
  spec.measured_output = models::vehicle::kTractionDelta;
  spec.controller = to_state_space(*setup.controller);
  spec.prefilter = setup.prefilter;
  spec.feedback_gain = setup.feedback_gain;
  spec.reference = setup.demand_N;
  return spec;
}
ClosedLoop seed_loop(const Config& config, bool general) { return make_closed_loop(seed_spec(config, general)); }

/// States around trim: flap, body and controller off rest by the given amounts.
std::vector<Vector> probe_states(const ClosedLoop& loop) {
  std::vector<Vector> states;
  for (const double scale : {0.0, 1e-3, 0.05, 0.3}) {
    Vector z = loop.z0;
    for (Eigen::Index i = 0; i < z.size(); ++i) z[i] += scale * std::sin(1.0 + 0.7 * static_cast<double>(i));
    states.push_back(z);
  }
  return states;
}

}  // namespace

TEST_CASE("the seed scenario loop runs on the fixed-size kernel, the high-fidelity one does not", "[static-loop]") {
  const Config seed;
  const ScenarioSetup setup = make_setup(seed);
  const std::vector<ScenarioProblem> problems = build_scenario(seed, setup, PlantSelection::kBoth);
  CHECK(uses_static_loop(problems.at(0).problem));   // nonlinear seed loop
  CHECK_FALSE(uses_static_loop(problems.at(1).problem));  // linearised plant: general loop
  const OdeProblem copy = problems.at(0).problem;
  CHECK(uses_static_loop(copy));

  const Config hf = load_config(std::string(AERO_SOURCE_DIR) + "/configs/high-fidelity.toml", {});
  const ScenarioSetup hf_setup = make_setup(hf);
  CHECK_FALSE(uses_static_loop(build_scenario(hf, hf_setup, PlantSelection::kNonlinear).at(0).problem));

  Config stops;
  stops.actuator.hard_stops = true;  // the plant's events need the general loop
  CHECK_FALSE(uses_static_loop(build_scenario(stops, make_setup(stops), PlantSelection::kNonlinear).at(0).problem));
  CHECK_FALSE(uses_static_loop(seed_loop(seed, true).problem));
}

TEST_CASE("the kernel's right-hand side is the general loop's, bit for bit", "[static-loop]") {
  for (const char* model : {"seed", "seed-ar"}) {
    Config config;
    config.plant.base.aero_model = models::parse_aero_model(model);
    const ClosedLoop fast = seed_loop(config, false);
    const ClosedLoop general = seed_loop(config, true);
    REQUIRE(uses_static_loop(fast.problem));
    REQUIRE_FALSE(uses_static_loop(general.problem));
    Vector a(fast.problem.n_states), b(fast.problem.n_states);
    for (const Vector& z : probe_states(fast)) {
      for (const double t : {-1.0, 0.0, 0.5}) {  // before and after the demand step
        fast.problem.rhs(t, z, a);
        general.problem.rhs(t, z, b);
        INFO(model << " t = " << t << "\nkernel  " << a.transpose() << "\ngeneral " << b.transpose());
        CHECK((a.array() == b.array()).all());
      }
    }
  }
}

TEST_CASE("with a 2-DOF reference path the kernel is still the general loop, bit for bit", "[static-loop]") {
  const Config config;
  LoopSpec fast_spec = seed_spec(config, false);
  LoopSpec general_spec = seed_spec(config, true);
  for (LoopSpec* spec : {&fast_spec, &general_spec}) {
    spec->controller_reference_input = Vector::LinSpaced(spec->controller.n_states(), 0.3, -0.2);
    spec->controller_reference_feedthrough = 0.02;
  }
  const ClosedLoop fast = make_closed_loop(fast_spec);
  const ClosedLoop general = make_closed_loop(general_spec);
  REQUIRE(uses_static_loop(fast.problem));
  Vector a(fast.problem.n_states), b(fast.problem.n_states);
  for (const Vector& z : probe_states(fast)) {
    fast.problem.rhs(0.5, z, a);
    general.problem.rhs(0.5, z, b);
    INFO("kernel  " << a.transpose() << "\ngeneral " << b.transpose());
    CHECK((a.array() == b.array()).all());
  }
  // The reference path moves the derivatives (the test above would pass on a kernel ignoring it).
  const ClosedLoop one_dof = seed_loop(config, false);
  one_dof.problem.rhs(0.5, fast.z0, b);
  fast.problem.rhs(0.5, fast.z0, a);
  CHECK((a - b).cwiseAbs().maxCoeff() > 0.0);
}

TEST_CASE("a scheduled controller runs on the general loop", "[static-loop]") {
  LoopSpec spec = seed_spec(Config{}, false);
  ControllerSchedule schedule;
  schedule.input = models::vehicle::kSpeed;
  schedule.points = {30.0, 50.0};
  schedule.controllers = {ControllerRealization{spec.controller, {}, 0.0}, ControllerRealization{spec.controller, {}, 0.0}};
  spec.schedule = schedule;
  CHECK_FALSE(uses_static_loop(make_closed_loop(spec).problem));
}

TEST_CASE("the kernel's Jacobian equals the general loop's and central differences", "[static-loop][jacobian]") {
  const Config config;
  const ClosedLoop fast = seed_loop(config, false);
  const ClosedLoop general = seed_loop(config, true);
  const int n = fast.problem.n_states;
  for (const Vector& z : probe_states(fast)) {
    Matrix jf = Matrix::Zero(n, n), jg = Matrix::Zero(n, n);
    fast.problem.jacobian(0.5, z, jf);
    general.problem.jacobian(0.5, z, jg);
    const double scale = jg.cwiseAbs().maxCoeff();
    CHECK((jf - jg).cwiseAbs().maxCoeff() <= 1e-13 * scale);
    // Central differences of the kernel's own rhs, step √ε-scaled per state.
    Matrix jd(n, n);
    Vector zp = z, fp(n), fm(n);
    for (int j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
      zp[j] = z[j] + h;
      fast.problem.rhs(0.5, zp, fp);
      zp[j] = z[j] - h;
      fast.problem.rhs(0.5, zp, fm);
      zp[j] = z[j];
      jd.col(j) = (fp - fm) / (2.0 * h);
    }
    CHECK((jf - jd).cwiseAbs().maxCoeff() <= 1e-6 * scale);
  }
}

TEST_CASE("kernel and general loop give the same response on every back end", "[static-loop]") {
  const Config config;
  const ClosedLoop fast = seed_loop(config, false);
  const ClosedLoop general = seed_loop(config, true);
  IntegratorOptions options;
  options.rtol = 1e-8;
  options.atol = 1e-8;
  options.output_times = output_grid(0.5, 1e-2);
  for (const char* name : {"cvode-bdf", "odeint-dopri5", "odeint-rosenbrock4"}) {
    const auto integrator = solvers::make_integrator(name);
    const IntegratorResult a = integrator->integrate(fast.problem, 0.0, fast.z0, options);
    const IntegratorResult b = integrator->integrate(general.problem, 0.0, general.z0, options);
    REQUIRE(a.ok());
    REQUIRE(b.ok());
    REQUIRE(a.x.size() == b.x.size());
    // Identical right-hand sides; the Jacobians differ in the last bits, which moves a Newton
    // iteration, so the implicit back ends agree to within the tolerance, dopri5 exactly.
    double worst = 0.0;
    for (std::size_t k = 0; k < a.x.size(); ++k) {
      const Vector d = (a.x[k] - b.x[k]).cwiseAbs().cwiseQuotient((1e-8 + 1e-8 * b.x[k].cwiseAbs().array()).matrix());
      worst = std::max(worst, d.maxCoeff());
    }
    INFO(name);
    if (std::string(name) == "odeint-dopri5") {
      CHECK(worst == 0.0);
    } else {
      CHECK(worst <= 100.0);
    }
  }
}

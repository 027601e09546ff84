// Adapter from odeint's Rosenbrock 4(3) stepper (rosenbrock4 + rosenbrock4_controller) to the
// shared step loop (odeint_driver.hpp). odeint's implicit steppers work on uBLAS vectors and
// matrices; uBLAS stays inside this file.
//
// Each trial step of size h evaluates J = ∂f/∂x and ∂f/∂t at the step's start and LU-factorises
// I/(γh) − J (γ = 0.25, odeint's coefficient set), then takes five stages and an error stage:
// 6 f calls (+1 for ∂f/∂t), 1 Jacobian, 1 factorisation per attempt, whether it is accepted or not (odeint re-evaluates J on every attempt; CVODE re-uses its Newton matrix across
// many steps).
//
// ∂f/∂t is a forward difference inside the step, [f(t + δ, x) − f(t, x)] / δ with
// δ = min(√ε·max(1, |t|), h/2), reusing the f(t, x) the stepper has just computed (one extra f
// call). It is one-sided on purpose: a central difference would sample f at t − δ, before the step
// — before t0, or on the far side of an input switch at an output time or a mode change at an event
// restart — where it belongs to another input or mode and gives a derivative of order Δf/δ that
// wrecks the step. Its error, O(δ·f_tt) + O(ε·|f|/δ) ≈ √ε relative, enters the step only through the
// h²·γ·∂f/∂t term, far below the error test for any rtol ≳ 1e-12; for an autonomous f it is exactly 0.
//
// A correction to Boost 1.74. In the transformed Rosenbrock formulation odeint uses (Hairer &
// Wanner, Solving ODEs II, §IV.7, eq. 7.25) the ∂f/∂t term of stage i is h·γ_i·∂f/∂t with
// γ_i = Σ_j γ_ij, the row sums of Γ = (I/γ − C)⁻¹ built from the method's own c_ij. For the
// coefficients odeint ships these are (0.25, −0.1043, 0.1035, −0.0362, 0, 0); odeint's d4 has the
// wrong sign (+0.0362), which leaves every non-autonomous problem (f depending on t) first-order
// accurate: on x' = cos t − x the error halves with h instead of dropping 16-fold (measured
// 2.5e-3, 1.25e-3, 6.2e-4 at h = 0.1, 0.05, 0.025; with the sign fixed 1.3e-8, 7.7e-10, 4.7e-11).
// Autonomous problems are unaffected. odeint takes its coefficients as a template parameter, so
// the fix is a coefficient set that overrides d4 and nothing else.
//
// The step itself (Rosenbrock4Stepper) is Boost 1.74's rosenbrock4::do_step, operation for
// operation, with one change: the iteration matrix I/(γh) − J is formed in place. odeint writes
// `m_jac *= -1.0; m_jac += 1.0 / γ / dt * identity_matrix(n);` (rosenbrock4.hpp:189–190), and
// uBLAS's matrix::operator+= with an expression argument builds the sum in a new n×n matrix and
// swaps it in (matrix.hpp:365, "self_type temporary (*this + ae)"): one heap allocation per trial
// step, with no way to avoid it from outside since odeint's work matrix is private. The in-place
// loop below computes every element with the same operations, (−1.0·J_ij) + c·δ_ij with
// c = 1.0/γ/dt and δ_ij the identity's 1.0 or 0.0, so the results are bit-identical. Its buffers
// are sized once, at construction; odeint's rosenbrock4_controller still does the error test and
// the step-size control.
//
// uBLAS's debug-mode checks (BOOST_UBLAS_TYPE_CHECK) re-multiply the LU factors on every
// substitution and can fail spuriously on ill-conditioned matrices; they are switched off here
// (BOOST_UBLAS_NDEBUG) in every build type, so Debug and Release integrate identically.
#define BOOST_UBLAS_NDEBUG 1

// Rosenbrock4Stepper is a derivative work of Boost.Odeint's rosenbrock4.hpp (Boost 1.74):
//   Copyright 2011-2013 Karsten Ahnert, Copyright 2011-2012 Mario Mulansky,
//   Copyright 2012 Christoph Koke.
//   Distributed under the Boost Software License, Version 1.0 (solvers/odeint/LICENSE_BOOST_1_0.txt).
#include "aero/solvers/odeint.hpp"

#include "odeint_backend.hpp"
#include "odeint_driver.hpp"
#include "odeint_system.hpp"

#include <boost/numeric/odeint/stepper/rosenbrock4.hpp>
#include <boost/numeric/odeint/stepper/rosenbrock4_controller.hpp>
#include <boost/numeric/ublas/lu.hpp>
#include <boost/numeric/ublas/matrix.hpp>
#include <boost/numeric/ublas/vector.hpp>
#include <boost/version.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace aero::solvers {
namespace {

namespace odeint = boost::numeric::odeint;
namespace ublas = boost::numeric::ublas;
using odeint_detail::NonFiniteValue;
using odeint_detail::OdeintSystem;

/// odeint's default coefficients with γ_4 = Σ_j γ_4j = −0.0362 (see the note at the top).
struct CorrectedRosenbrockCoefficients : odeint::default_rosenbrock_coefficients<double> {
  const double d4{-0.3620000000000023e-01};  // hides the base's +0.0362; rosenbrock4 reads m_coef.d4
};

/// odeint's rosenbrock4 (Boost 1.74) without its per-step allocation (see the note at the top):
/// what rosenbrock4_controller asks of its stepper (the types, do_step with an error estimate)
/// and the dense output, on buffers sized once for n states.
class Rosenbrock4Stepper {
 public:
  using value_type = double;
  using time_type = double;
  using state_type = ublas::vector<double>;
  using deriv_type = state_type;
  using matrix_type = ublas::matrix<double>;
  using pmatrix_type = ublas::permutation_matrix<std::size_t>;
  using wrapped_state_type = odeint::state_wrapper<state_type>;
  using wrapped_deriv_type = odeint::state_wrapper<deriv_type>;
  using resizer_type = odeint::initially_resizer;  // for the controller's own buffers
  using stepper_category = odeint::stepper_tag;
  using order_type = unsigned short;
  static constexpr order_type stepper_order = CorrectedRosenbrockCoefficients::stepper_order;
  [[maybe_unused]] static constexpr order_type error_order = CorrectedRosenbrockCoefficients::error_order;

  explicit Rosenbrock4Stepper(std::size_t n)
      : jac_(n, n), pm_(n), dfdt_(n), dxdt_(n), dxdtnew_(n), g1_(n), g2_(n), g3_(n), g4_(n), g5_(n), cont3_(n),
        cont4_(n), xtmp_(n) {}

  [[nodiscard]] order_type order() const { return stepper_order; }

  /// One step of size dt from (t, x) into xout, with the embedded error estimate in xerr.
  /// `system` is the pair (f, J) of odeint's implicit system concept.
  template <class System>
  void do_step(System system, const state_type& x, time_type t, state_type& xout, time_type dt, state_type& xerr) {
    auto& deriv_func = system.first;
    auto& jacobi_func = system.second;
    const CorrectedRosenbrockCoefficients& c = coef_;
    const std::size_t n = x.size();

    for (std::size_t i = 0; i < n; ++i) pm_(i) = i;

    deriv_func(x, dxdt_, t);
    jacobi_func(x, jac_, t, dfdt_);

    // I/(γ dt) − J in place, element by element exactly as odeint's `jac *= -1.0;
    // jac += 1.0 / γ / dt * identity_matrix(n)` computes it, without uBLAS's temporary.
    const double inv_gamma_dt = 1.0 / c.gamma / dt;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) jac_(i, j) = jac_(i, j) * -1.0 + inv_gamma_dt * (i == j ? 1.0 : 0.0);
    }
    ublas::lu_factorize(jac_, pm_);

    for (std::size_t i = 0; i < n; ++i) g1_[i] = dxdt_[i] + dt * c.d1 * dfdt_[i];
    ublas::lu_substitute(jac_, pm_, g1_);

    for (std::size_t i = 0; i < n; ++i) xtmp_[i] = x[i] + c.a21 * g1_[i];
    deriv_func(xtmp_, dxdtnew_, t + c.c2 * dt);
    for (std::size_t i = 0; i < n; ++i) g2_[i] = dxdtnew_[i] + dt * c.d2 * dfdt_[i] + c.c21 * g1_[i] / dt;
    ublas::lu_substitute(jac_, pm_, g2_);

    for (std::size_t i = 0; i < n; ++i) xtmp_[i] = x[i] + c.a31 * g1_[i] + c.a32 * g2_[i];
    deriv_func(xtmp_, dxdtnew_, t + c.c3 * dt);
    for (std::size_t i = 0; i < n; ++i) {
      g3_[i] = dxdtnew_[i] + dt * c.d3 * dfdt_[i] + (c.c31 * g1_[i] + c.c32 * g2_[i]) / dt;
    }
    ublas::lu_substitute(jac_, pm_, g3_);

    for (std::size_t i = 0; i < n; ++i) xtmp_[i] = x[i] + c.a41 * g1_[i] + c.a42 * g2_[i] + c.a43 * g3_[i];
    deriv_func(xtmp_, dxdtnew_, t + c.c4 * dt);
    for (std::size_t i = 0; i < n; ++i) {
      g4_[i] = dxdtnew_[i] + dt * c.d4 * dfdt_[i] + (c.c41 * g1_[i] + c.c42 * g2_[i] + c.c43 * g3_[i]) / dt;
    }
    ublas::lu_substitute(jac_, pm_, g4_);

    for (std::size_t i = 0; i < n; ++i) {
      xtmp_[i] = x[i] + c.a51 * g1_[i] + c.a52 * g2_[i] + c.a53 * g3_[i] + c.a54 * g4_[i];
    }
    deriv_func(xtmp_, dxdtnew_, t + dt);
    for (std::size_t i = 0; i < n; ++i) {
      g5_[i] = dxdtnew_[i] + (c.c51 * g1_[i] + c.c52 * g2_[i] + c.c53 * g3_[i] + c.c54 * g4_[i]) / dt;
    }
    ublas::lu_substitute(jac_, pm_, g5_);

    for (std::size_t i = 0; i < n; ++i) xtmp_[i] += g5_[i];
    deriv_func(xtmp_, dxdtnew_, t + dt);
    for (std::size_t i = 0; i < n; ++i) {
      xerr[i] = dxdtnew_[i] + (c.c61 * g1_[i] + c.c62 * g2_[i] + c.c63 * g3_[i] + c.c64 * g4_[i] + c.c65 * g5_[i]) / dt;
    }
    ublas::lu_substitute(jac_, pm_, xerr);

    for (std::size_t i = 0; i < n; ++i) xout[i] = xtmp_[i] + xerr[i];
  }

  /// The coefficients of the 3rd-order interpolant of the last step (odeint's prepare_dense_output).
  void prepare_dense_output() {
    const CorrectedRosenbrockCoefficients& c = coef_;
    const std::size_t n = g1_.size();
    for (std::size_t i = 0; i < n; ++i) {
      cont3_[i] = c.d21 * g1_[i] + c.d22 * g2_[i] + c.d23 * g3_[i] + c.d24 * g4_[i] + c.d25 * g5_[i];
      cont4_[i] = c.d31 * g1_[i] + c.d32 * g2_[i] + c.d33 * g3_[i] + c.d34 * g4_[i] + c.d35 * g5_[i];
    }
  }

  /// x(t) on the step from (t_old, x_old) to (t_new, x_new) (odeint's calc_state).
  void calc_state(time_type t, state_type& x, const state_type& x_old, time_type t_old, const state_type& x_new,
                  time_type t_new) const {
    const std::size_t n = g1_.size();
    const time_type dt = t_new - t_old;
    const time_type s = (t - t_old) / dt;
    const time_type s1 = 1.0 - s;
    for (std::size_t i = 0; i < n; ++i) x[i] = x_old[i] * s1 + s * (x_new[i] + s1 * (cont3_[i] + s * cont4_[i]));
  }

 private:
  matrix_type jac_;  // J, then its LU factors of I/(γ dt) − J
  pmatrix_type pm_;
  state_type dfdt_, dxdt_, dxdtnew_;
  state_type g1_, g2_, g3_, g4_, g5_;
  state_type cont3_, cont4_;
  state_type xtmp_;
  CorrectedRosenbrockCoefficients coef_;
};

/// odeint's rosenbrock4_controller (error test, step-size control) with a restart that forgets the
/// error history of the previous segment (after an event) without re-constructing it, so without
/// allocating: it sets the members a newly constructed controller starts with
/// (rosenbrock4_controller.hpp:67–72, Boost 1.74). Nothing else carries over: every work buffer
/// of controller and stepper is written before it is read within a step.
class Rosenbrock4Controller : public odeint::rosenbrock4_controller<Rosenbrock4Stepper> {
 public:
  Rosenbrock4Controller(double atol, double rtol, double max_dt, std::size_t n)
      : rosenbrock4_controller(atol, rtol, max_dt, Rosenbrock4Stepper(n)) {}

  void restart() {
    m_first_step = true;
    m_err_old = 0.0;
    m_dt_old = 0.0;
    m_last_rejected = false;
  }
};

class Rosenbrock4Adapter {
 public:
  using State = ublas::vector<double>;
  using Stepper = Rosenbrock4Stepper;
  using Controller = Rosenbrock4Controller;

  /// f and ∂f/∂x, ∂f/∂t as odeint's implicit system pair wants them, by pointer to the adapter.
  struct Rhs {
    Rosenbrock4Adapter* self;
    void operator()(const State& z, State& zdot, double t) const { self->rhs(z, zdot, t); }
  };
  struct Jacobian {
    Rosenbrock4Adapter* self;
    void operator()(const State& z, ublas::matrix<double>& jac, double t, State& dfdt) const {
      self->jacobian(z, jac, t, dfdt);
    }
  };

  Rosenbrock4Adapter(OdeintSystem& sys, const IntegratorOptions& options)
      : sys_(sys),
        n_(static_cast<std::size_t>(sys.size())),
        max_dt_(std::isfinite(options.max_step) ? options.max_step : 0.0),
        controller_(sys.atol(), sys.rtol(), max_dt_, n_),
        z_(n_),
        z_new_(n_),
        last_z_(n_),
        last_f_(n_),
        f0_(n_),
        f_shift_(n_) {}

  [[nodiscard]] bool adaptive() const { return true; }
  [[nodiscard]] bool dense() const { return true; }
  [[nodiscard]] int order() const { return 4; }

  void start(double t, const State& z) {
    t_ = t;
    z_ = z;
    controller_.restart();  // forget the error history of the previous segment (after an event)
  }
  bool attempt(double dt, double t_new, double& dt_next) {
    double t = t_;
    dt_next = dt;
    h_ = dt;
    if (controller_.try_step(std::make_pair(Rhs{this}, Jacobian{this}), z_, t, z_new_, dt_next) != odeint::success) {
      return false;
    }
    for (std::size_t i = 0; i < n_; ++i) {
      if (!std::isfinite(z_new_[i])) {
        throw NonFiniteValue{fmt::format("the trial step to t = {:.17g} s gave a non-finite state", t_new)};
      }
    }
    controller_.stepper().prepare_dense_output();
    t_new_ = t_new;
    return true;
  }
  [[nodiscard]] const State& z_new() const { return z_new_; }
  [[nodiscard]] const State& z() const { return z_; }
  void state_at(double t, State& out) {
    if (out.size() != n_) out.resize(n_);
    controller_.stepper().calc_state(t, out, z_, t_, z_new_, t_new_);
  }
  void advance() {
    z_.swap(z_new_);
    t_ = t_new_;
  }

  [[nodiscard]] long linear_setups() const { return factorisations_; }

 private:
  void rhs(const State& z, State& zdot, double t) {
    sys_.rhs(&z[0], &zdot[0], t);
    last_t_ = t;
    last_z_ = z;
    last_f_ = zdot;
    have_last_ = true;
  }

  void jacobian(const State& z, ublas::matrix<double>& jac, double t, State& dfdt) {
    ++factorisations_;  // Rosenbrock4Stepper::do_step factorises right after this call
    sys_.jacobian(&z[0], t, jz_);
    for (std::size_t i = 0; i < n_; ++i) {
      for (std::size_t j = 0; j < n_; ++j) jac(i, j) = jz_(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    }
    // f(t, z): Rosenbrock4Stepper::do_step evaluates it at the same (t, z) just before asking for J.
    const bool reuse = have_last_ && last_t_ == t && std::equal(z.begin(), z.end(), last_z_.begin());
    if (!reuse) {
      sys_.rhs(&z[0], &f0_[0], t);
      last_f_ = f0_;
    }
    const double delta_wanted = std::min(std::sqrt(std::numeric_limits<double>::epsilon()) * std::max(1.0, std::abs(t)),
                                          0.5 * h_);
    const double t_shift = t + delta_wanted;
    const double delta = t_shift - t;  // the increment actually representable
    if (delta <= 0.0) {
      std::fill(dfdt.begin(), dfdt.end(), 0.0);
      return;
    }
    sys_.rhs(&z[0], &f_shift_[0], t_shift);
    for (std::size_t i = 0; i < n_; ++i) dfdt[i] = (f_shift_[i] - last_f_[i]) / delta;
  }

  OdeintSystem& sys_;
  std::size_t n_;
  double max_dt_;
  /// Error test on the RMS norm of err_i / (atol + rtol·max(|z_old,i|, |z_new,i|)); max_dt = max_step.
  Controller controller_;
  State z_, z_new_;
  double t_{0.0};
  double t_new_{0.0};
  double h_{0.0};  // the trial step being taken (bounds δ)
  // The last f evaluation, reused for the forward difference in t.
  bool have_last_{false};
  double last_t_{0.0};
  State last_z_, last_f_, f0_, f_shift_;
  Matrix jz_;
  long factorisations_{0};
};

}  // namespace

std::vector<IntegratorEntry> odeint_implicit_backends() {
  IntegratorCapabilities capabilities;  // (C++17 here: no designated initializers)
  capabilities.stiff = true;
  capabilities.adaptive = true;
  capabilities.order = 4;
  capabilities.uses_jacobian = true;
  capabilities.events = true;
  return {detail::register_backend<odeint_detail::OdeintIntegrator<Rosenbrock4Adapter>>(
      {"odeint-rosenbrock4", capabilities,
       fmt::format("Boost.Odeint {}: Rosenbrock 4(3), linearly implicit, stiff, order 4, analytic Jacobian "
                   "(central differences if none), 3rd-order dense output",
                   BOOST_LIB_VERSION)})};
}

}  // namespace aero::solvers

// The explicit Boost.Odeint back ends: Dormand–Prince 5(4) with dense output, Fehlberg 7(8),
// Bulirsch–Stoer, and fixed-step RK4. One adapter (ExplicitAdapter) holds the point a step starts
// from and does what the step loop (odeint_driver.hpp) asks of every explicit stepper; a method
// policy below supplies only what differs: the odeint stepper and how it takes a trial step and
// produces a state inside an accepted one. A new explicit back end is a policy plus one line in
// odeint_explicit_backends().
// States are std::vector<double> with odeint's range_algebra (the odeint default; no allocation
// per step once the steppers have sized their temporaries); dopri5 runs on std::array<double, N>
// (array_algebra) when the problem has one of the sizes SizedExplicitIntegrator lists (issue 11). Bulirsch–Stoer's controlled step is
// odeint's, transcribed (BulirschStoerStepper) because odeint's own allocates on every call.
// BulirschStoerStepper is a derivative work of Boost.Odeint's bulirsch_stoer.hpp (Boost 1.74):
//   Copyright 2011-2013 Mario Mulansky, Copyright 2011-2013 Karsten Ahnert,
//   Copyright 2012 Christoph Koke.
//   Distributed under the Boost Software License, Version 1.0 (solvers/odeint/LICENSE_BOOST_1_0.txt).
#include "aero/solvers/odeint.hpp"

#include "odeint_backend.hpp"
#include "odeint_driver.hpp"
#include "odeint_system.hpp"

#include <boost/numeric/odeint/stepper/controlled_runge_kutta.hpp>
#include <boost/numeric/odeint/stepper/modified_midpoint.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta4.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_dopri5.hpp>
#include <boost/numeric/odeint/stepper/runge_kutta_fehlberg78.hpp>
#include <boost/numeric/odeint/util/detail/less_with_sign.hpp>
#include <boost/version.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

namespace aero::solvers {
namespace {

namespace odeint = boost::numeric::odeint;
using odeint_detail::NonFiniteValue;
using odeint_detail::OdeintSystem;
using State = std::vector<double>;

constexpr const char* kBoostVersion = BOOST_LIB_VERSION;  // e.g. "1_74"

/// The odeint "System" concept, by pointer so odeint's by-value copies cost nothing.
struct SystemRef {
  OdeintSystem* sys;
  template <class S>
  void operator()(const S& z, S& zdot, double t) const {
    sys->rhs(z.data(), zdot.data(), t);
  }
};

template <class S>
void require_finite(const S& z, double t) {
  for (const double v : z) {
    if (!std::isfinite(v)) throw NonFiniteValue{fmt::format("the trial step to t = {:.17g} s gave a non-finite state", t)};
  }
}

/// The point a step starts from, (t, z, f(t, z)), and the end of the trial step, (t_new, z_new, and
/// f there for FSAL methods).
template <class S>
struct Point {
  explicit Point(Eigen::Index n)
      : z(odeint_detail::make_state<S>(n)),
        dz(odeint_detail::make_state<S>(n)),
        z_new(odeint_detail::make_state<S>(n)),
        dz_new(odeint_detail::make_state<S>(n)) {}
  S z, dz, z_new, dz_new;
  double t{0.0};
  double t_new{0.0};
};

// ---- Method policies ----------------------------------------------------------------------------
// Each provides:
//   static constexpr bool kAdaptive; static constexpr int kStartOrder (for the initial step
//   estimate); StateType (the odeint state) and Point (Point<StateType>);
//   optionally static constexpr bool kDense, kFsal (default false); a constructor
//   (OdeintSystem&, const IntegratorOptions&);
//   bool try_step(SystemRef, Point&, double& dt)   one trial step from p.z into p.z_new (p.dz_new
//                                                  for FSAL); dt in: the step, out: the proposal
//   void interpolate(const Point&, double t, State&)          dense methods
//   void restep(SystemRef, const Point&, double t, State&)    the others: from p.z to t
//   optionally void restart()                                 forget the step and order history

/// odeint's controlled_runge_kutta around an error stepper: Dormand–Prince 5(4) (FSAL, with dense
/// output) or Fehlberg 7(8) (neither, so outputs come from re-steps), on the stepper's state type
/// (std::vector<double>, or std::array<double, N> for dopri5 at the sizes below). Error test
/// max_i |err_i| / (atol + rtol·|z_i|) ≤ 1: default_error_checker with a_x = 1, a_dxdt = 0.
template <class Stepper>
class ControlledRungeKutta {
 public:
  using ErrorChecker =
      odeint::default_error_checker<double, typename Stepper::algebra_type, typename Stepper::operations_type>;
  static constexpr bool kAdaptive = true;
  static constexpr bool kFsal =
      std::is_same_v<typename Stepper::stepper_category, odeint::explicit_error_stepper_fsal_tag>;
  static constexpr bool kDense = kFsal;  // dopri5's calc_state; odeint's other error steppers have none
  static constexpr int kStartOrder = Stepper::order_value;
  using StateType = typename Stepper::state_type;
  using Point = ::aero::solvers::Point<StateType>;

  ControlledRungeKutta(const OdeintSystem& sys, const IntegratorOptions& /*options*/)
      : controlled_(ErrorChecker(sys.atol(), sys.rtol(), 1.0, 0.0)) {}

  bool try_step(SystemRef f, Point& p, double& dt) {
    double t = p.t;
    if constexpr (kFsal) {
      return controlled_.try_step(f, p.z, p.dz, t, p.z_new, p.dz_new, dt) == odeint::success;
    } else {
      return controlled_.try_step(f, p.z, p.dz, t, p.z_new, dt) == odeint::success;
    }
  }
  void interpolate(const Point& p, double t, StateType& out) {
    controlled_.stepper().calc_state(t, out, p.z, p.dz, p.t, p.z_new, p.dz_new, p.t_new);
  }
  /// One step of size t − t_old from the start of the accepted step (at most the accepted step, so
  /// at least as accurate).
  void restep(SystemRef f, const Point& p, double t, StateType& out) {
    controlled_.stepper().do_step(f, p.z, p.dz, p.t, out, t - p.t);
  }

 private:
  odeint::controlled_runge_kutta<Stepper, ErrorChecker> controlled_;
};

/// odeint's bulirsch_stoer (Boost 1.74, bulirsch_stoer.hpp), the controlled step operation for
/// operation, without its per-step allocations: odeint's try_step creates two std::vectors of
/// m_k_max + 1 doubles on every call (bulirsch_stoer.hpp:213–214, `time_vector h_opt( m_k_max+1 );
/// inv_time_vector work( m_k_max+1 );`), which cannot be avoided from outside. Here they are
/// zero-initialised arrays on the stack, as odeint's vectors are value-initialised, and the
/// extrapolation table and error buffer are sized once, at construction. The modified midpoint
/// rule, the error checker, the algebra and the operations are odeint's own, so the results are
/// bit-identical. reset() returns the stepper to the state of a freshly constructed one (the
/// buffers are all written before they are read within a step).
class BulirschStoerStepper {
 public:
  using ErrorChecker = odeint::default_error_checker<double, odeint::range_algebra, odeint::default_operations>;
  using Midpoint = odeint::modified_midpoint<State>;
  static constexpr std::size_t kMaxK = 8;  // odeint's m_k_max

  BulirschStoerStepper(std::size_t n, double eps_abs, double eps_rel, double factor_x, double factor_dxdt,
                       double max_dt)
      : error_checker_(eps_abs, eps_rel, factor_x, factor_dxdt), max_dt_(max_dt), err_(n) {
    for (State& row : table_) row.resize(n);
    midpoint_.adjust_size(err_);
    for (unsigned short i = 0; i < kMaxK + 1; i++) {
      interval_sequence_[i] = 2 * (i + 1);
      if (i == 0) {
        cost_[i] = interval_sequence_[i];
      } else {
        cost_[i] = cost_[i - 1] + interval_sequence_[i];
      }
      facmin_table_[i] = std::pow(kStepFac3, static_cast<double>(1) / static_cast<double>(2 * i + 1));
      for (std::size_t k = 0; k < i; ++k) {
        const double r = static_cast<double>(interval_sequence_[i]) / static_cast<double>(interval_sequence_[k]);
        coeff_[i][k] = 1.0 / (r * r - static_cast<double>(1.0));  // coefficients for extrapolation
      }
    }
    reset();
  }

  void reset() {
    first_ = true;
    last_step_rejected_ = false;
    current_k_opt_ = 4;  // odeint's crude estimate of the optimal order
  }

  /// One controlled step from (t, in) with in' = dxdt into out; odeint's try_step(system, in, dxdt,
  /// t, out, dt).
  template <class System>
  odeint::controlled_step_result try_step(System system, const State& in, const State& dxdt, double& t, State& out,
                                          double& dt) {
    if (max_dt_ != 0.0 && odeint::detail::less_with_sign(max_dt_, dt, dt)) {
      dt = max_dt_;  // the step is longer than max_dt: limit it and fail
      return odeint::fail;
    }
    static const double val1(1.0);
    if (dt != dt_last_) reset();  // the step size was changed from outside
    bool reject(true);
    std::array<double, kMaxK + 1> h_opt{};
    std::array<double, kMaxK + 1> work{};
    double new_h = dt;

    // current_k_opt_ is the estimated optimal stage number
    for (std::size_t k = 0; k <= current_k_opt_ + 1; k++) {
      midpoint_.set_steps(static_cast<unsigned short>(interval_sequence_[k]));
      if (k == 0) {
        midpoint_.do_step(system, in, dxdt, t, out, dt);
      } else {
        midpoint_.do_step(system, in, dxdt, t, table_[k - 1], dt);
        extrapolate(k, out);
        algebra_.for_each3(err_, out, table_[0], odeint::default_operations::scale_sum2<double, double>(val1, -val1));
        const double error = error_checker_.error(algebra_, in, dxdt, err_, dt);
        h_opt[k] = calc_h_opt(dt, error, k);
        work[k] = static_cast<double>(cost_[k]) / h_opt[k];

        if ((k == current_k_opt_ - 1) || first_) {  // convergence before k_opt?
          if (error < 1.0) {
            reject = false;
            if ((work[k] < kKFac2 * work[k - 1]) || (current_k_opt_ <= 2)) {
              // leave the order as is (except in the first round)
              current_k_opt_ = static_cast<std::size_t>(
                  std::min(static_cast<int>(kMaxK) - 1, std::max(2, static_cast<int>(k) + 1)));
              new_h = h_opt[k];
              new_h *= static_cast<double>(cost_[k + 1]) / static_cast<double>(cost_[k]);
            } else {
              current_k_opt_ =
                  static_cast<std::size_t>(std::min(static_cast<int>(kMaxK) - 1, std::max(2, static_cast<int>(k))));
              new_h = h_opt[k];
            }
            break;
          } else if (should_reject(error, k) && !first_) {
            reject = true;
            new_h = h_opt[k];
            break;
          }
        }
        if (k == current_k_opt_) {  // convergence at k_opt?
          if (error < 1.0) {
            reject = false;
            if ((work[k - 1] < kKFac2 * work[k])) {
              current_k_opt_ = static_cast<std::size_t>(std::max(2, static_cast<int>(current_k_opt_) - 1));
              new_h = h_opt[current_k_opt_];
            } else if ((work[k] < kKFac2 * work[k - 1]) && !last_step_rejected_) {
              current_k_opt_ =
                  static_cast<std::size_t>(std::min(static_cast<int>(kMaxK - 1), static_cast<int>(current_k_opt_) + 1));
              new_h = h_opt[k];
              new_h *= static_cast<double>(cost_[current_k_opt_]) / static_cast<double>(cost_[k]);
            } else {
              new_h = h_opt[current_k_opt_];
            }
            break;
          } else if (should_reject(error, k)) {
            reject = true;
            new_h = h_opt[current_k_opt_];
            break;
          }
        }
        if (k == current_k_opt_ + 1) {  // convergence at k_opt + 1?
          if (error < 1.0) {
            reject = false;
            if (work[k - 2] < kKFac2 * work[k - 1]) {
              current_k_opt_ = static_cast<std::size_t>(std::max(2, static_cast<int>(current_k_opt_) - 1));
            }
            if ((work[k] < kKFac2 * work[current_k_opt_]) && !last_step_rejected_) {
              current_k_opt_ = static_cast<std::size_t>(std::min(static_cast<int>(kMaxK) - 1, static_cast<int>(k)));
            }
            new_h = h_opt[current_k_opt_];
          } else {
            reject = true;
            new_h = h_opt[current_k_opt_];
          }
          break;
        }
      }
    }

    if (!reject) t += dt;
    if (!last_step_rejected_ || odeint::detail::less_with_sign(new_h, dt, dt)) {
      if (max_dt_ != 0.0) new_h = odeint::detail::min_abs(max_dt_, new_h);  // limit the step size
      dt_last_ = new_h;
      dt = new_h;
    }
    last_step_rejected_ = reject;
    first_ = false;
    return reject ? odeint::fail : odeint::success;
  }

 private:
  /// Polynomial extrapolation of the table to dt → 0 (Numerical Recipes 3rd ed., §17.3), into xest.
  void extrapolate(std::size_t k, State& xest) {
    static const double val1 = static_cast<double>(1.0);
    for (int j = static_cast<int>(k) - 1; j > 0; --j) {
      const auto jj = static_cast<std::size_t>(j);
      algebra_.for_each3(table_[jj - 1], table_[jj], table_[jj - 1],
                         odeint::default_operations::scale_sum2<double, double>(val1 + coeff_[k][jj], -coeff_[k][jj]));
    }
    algebra_.for_each3(xest, table_[0], xest,
                       odeint::default_operations::scale_sum2<double, double>(val1 + coeff_[k][0], -coeff_[k][0]));
  }

  /// The optimal step size for a given error and stage number.
  [[nodiscard]] double calc_h_opt(double h, double error, std::size_t k) const {
    const double expo(1.0 / static_cast<double>(2 * k + 1));
    const double facmin = facmin_table_[k];
    double fac;
    if (error == 0.0) {
      fac = 1.0 / facmin;
    } else {
      fac = kStepFac2 / std::pow(error / kStepFac1, expo);
      fac = std::max(static_cast<double>(facmin / kStepFac4), std::min(static_cast<double>(1.0 / facmin), fac));
    }
    return h * fac;
  }

  [[nodiscard]] bool should_reject(double error, std::size_t k) const {
    if (k == current_k_opt_ - 1) {
      // the step will fail: criterion 17.3.17 in Numerical Recipes (integer arithmetic, as odeint's)
      const auto d = static_cast<double>(interval_sequence_[current_k_opt_] * interval_sequence_[current_k_opt_ + 1] /
                                         (interval_sequence_[0] * interval_sequence_[0]));
      return error > d * d;
    }
    if (k == current_k_opt_) {
      const auto d = static_cast<double>(interval_sequence_[current_k_opt_] / interval_sequence_[0]);
      return error > d * d;
    }
    return error > 1.0;
  }

  static constexpr double kStepFac1 = 0.65;
  static constexpr double kStepFac2 = 0.94;
  static constexpr double kStepFac3 = 0.02;
  static constexpr double kStepFac4 = 4.0;
  static constexpr double kKFac2 = 0.9;

  ErrorChecker error_checker_;
  Midpoint midpoint_;
  odeint::range_algebra algebra_;
  bool last_step_rejected_{false};
  bool first_{true};
  double dt_last_{0.0};
  double max_dt_;
  std::size_t current_k_opt_{4};
  std::array<std::size_t, kMaxK + 1> interval_sequence_{};  // the successive interval counts
  std::array<std::array<double, kMaxK + 1>, kMaxK + 1> coeff_{};
  std::array<std::size_t, kMaxK + 1> cost_{};  // the cost of each interval count
  std::array<double, kMaxK + 1> facmin_table_{};
  std::array<State, kMaxK> table_;  // the sequence of states for the extrapolation
  State err_;
};

/// Bulirsch–Stoer: Richardson extrapolation of the modified midpoint rule, order and step adapted
/// together; no dense output. Error test |err_i| ≤ atol + rtol·|z_i| (factor_x = 1,
/// factor_dxdt = 0), max_dt = max_step.
class BulirschStoer {
 public:
  using Stepper = BulirschStoerStepper;
  static constexpr bool kAdaptive = true;
  static constexpr int kStartOrder = 8;  // a typical working order of the extrapolation
  using StateType = State;
  using Point = ::aero::solvers::Point<State>;

  BulirschStoer(const OdeintSystem& sys, const IntegratorOptions& options)
      : stepper_(make(sys, options)), sub_(make(sys, options)), z_(static_cast<std::size_t>(sys.size())),
        dz_(static_cast<std::size_t>(sys.size())) {}

  void restart() { stepper_.reset(); }  // a restart after an event must not reuse the order/step history
  bool try_step(SystemRef f, Point& p, double& dt) {
    double t = p.t;
    return stepper_.try_step(f, p.z, p.dz, t, p.z_new, dt) == odeint::success;
  }
  /// Bulirsch–Stoer has no fixed-step variant: re-integrate from the start of the accepted step to
  /// t with a controlled stepper in its freshly constructed state (same tolerances), usually in one
  /// step. Stepper and buffers are members, reset here, so a re-step allocates nothing either.
  void restep(SystemRef f, const Point& p, double t, State& out) {
    Stepper& sub = sub_;
    sub.reset();
    State& z = z_;
    State& dz = dz_;
    z = p.z;
    dz = p.dz;
    double tc = p.t;
    double dt = t - p.t;
    for (int attempts = 0; tc < t; ++attempts) {
      if (attempts == 10'000) {
        throw NonFiniteValue{fmt::format("re-integrating to locate an event near t = {:.17g} s did not converge", t)};
      }
      const bool last = t - tc <= dt;
      const double h = last ? t - tc : dt;
      double t_try = tc;
      double dt_io = h;
      if (sub.try_step(f, z, dz, t_try, out, dt_io) == odeint::success) {
        tc = last ? t : tc + h;
        z = out;
        if (tc < t) f(z, dz, tc);
      }
      dt = dt_io;
    }
  }

 private:
  static Stepper make(const OdeintSystem& sys, const IntegratorOptions& options) {
    return Stepper(static_cast<std::size_t>(sys.size()), sys.atol(), sys.rtol(), 1.0, 0.0,
                   std::isfinite(options.max_step) ? options.max_step : 0.0);
  }
  Stepper stepper_;
  Stepper sub_;    // for re-steps, reset before each
  State z_, dz_;   // the re-step's state and derivative
};

/// Classic RK4 with a fixed step: every trial step is accepted.
class FixedStepRk4 {
 public:
  using Stepper = odeint::runge_kutta4<State>;
  static constexpr bool kAdaptive = false;
  static constexpr int kStartOrder = Stepper::order_value;
  using StateType = State;
  using Point = ::aero::solvers::Point<State>;

  FixedStepRk4(const OdeintSystem& /*sys*/, const IntegratorOptions& /*options*/) {}

  bool try_step(SystemRef f, Point& p, double& dt) {
    stepper_.do_step(f, p.z, p.dz, p.t, p.z_new, dt);
    return true;
  }
  void restep(SystemRef f, const Point& p, double t, State& out) { stepper_.do_step(f, p.z, p.dz, p.t, out, t - p.t); }

 private:
  Stepper stepper_;
};

// ---- The adapter the step loop drives ----------------------------------------------------------
/// Method::kDense, false where the policy does not say.
template <class Method>
constexpr bool dense_output() {
  if constexpr (requires { Method::kDense; }) return Method::kDense;
  return false;
}
/// Method::kFsal, false where the policy does not say.
template <class Method>
constexpr bool first_same_as_last() {
  if constexpr (requires { Method::kFsal; }) return Method::kFsal;
  return false;
}

template <class Method>
class ExplicitAdapter {
 public:
  using State = typename Method::StateType;
  static constexpr bool kDense = dense_output<Method>();
  static constexpr bool kFsal = first_same_as_last<Method>();

  ExplicitAdapter(OdeintSystem& sys, const IntegratorOptions& options)
      : sys_(sys), method_(sys, options), p_(sys.size()) {}

  [[nodiscard]] bool adaptive() const { return Method::kAdaptive; }
  [[nodiscard]] bool dense() const { return kDense; }
  [[nodiscard]] int order() const { return Method::kStartOrder; }

  void start(double t, const State& z) {
    p_.t = t;
    p_.z = z;
    if constexpr (requires { method_.restart(); }) method_.restart();
    sys_.rhs(p_.z.data(), p_.dz.data(), p_.t);  // the first stage, shared by every attempt from this point
  }
  bool attempt(double dt, double t_new, double& dt_next) {
    dt_next = dt;
    if (!method_.try_step(SystemRef{&sys_}, p_, dt_next)) return false;
    require_finite(p_.z_new, t_new);
    p_.t_new = t_new;
    return true;
  }
  [[nodiscard]] const State& z_new() const { return p_.z_new; }
  [[nodiscard]] const State& z() const { return p_.z; }
  void state_at(double t, State& out) {
    if constexpr (kDense) {
      method_.interpolate(p_, t, out);
    } else {
      if (t == p_.t_new) {
        out = p_.z_new;
        return;
      }
      method_.restep(SystemRef{&sys_}, p_, t, out);
      require_finite(out, t);
    }
  }
  void advance() {
    p_.z.swap(p_.z_new);
    p_.t = p_.t_new;
    if constexpr (kFsal) {
      p_.dz.swap(p_.dz_new);  // f at the step's end, computed by the step itself
    } else {
      sys_.rhs(p_.z.data(), p_.dz.data(), p_.t);
    }
  }

 private:
  OdeintSystem& sys_;
  Method method_;
  typename Method::Point p_;
};

/// Explicit method MethodOf<S> on a state S = std::array<double, N> when the problem has one of
/// the sizes N listed (a fixed-size state: odeint's array_algebra, loops the compiler unrolls, no
/// indirection), on S = std::vector<double> for any other size. Listed: 8 and 11, the seed and the
/// high-fidelity loops with the default double-notch controller (4 + 4 and 7 + 4 states).
template <template <class> class MethodOf, std::size_t... Sizes>
class SizedExplicitIntegrator final : public detail::Backend {
 public:
  explicit SizedExplicitIntegrator(const detail::BackendInfo& info) : Backend(info) {}

 private:
  IntegratorResult do_integrate(const OdeProblem& problem, double t0, VectorConstRef x0,
                                const IntegratorOptions& options) const override {
    using odeint_detail::run_adapter;
    const auto n = static_cast<std::size_t>(problem.n_states);
    IntegratorResult result;
    const bool fixed =
        ((n == Sizes && (result = run_adapter<ExplicitAdapter<MethodOf<std::array<double, Sizes>>>>(problem, t0, x0,
                                                                                                     options),
                         true)) ||
         ...);
    if (!fixed) result = run_adapter<ExplicitAdapter<MethodOf<State>>>(problem, t0, x0, options);
    return result;
  }
};

template <class S>
using Dopri5 = ControlledRungeKutta<odeint::runge_kutta_dopri5<S>>;

/// The registration of explicit method `Method` of the given order: name, record, description.
template <class Method, class Integrator = odeint_detail::OdeintIntegrator<ExplicitAdapter<Method>>>
IntegratorEntry explicit_backend(const char* name, int order, const std::string& method) {
  return detail::register_backend<Integrator>({name,
                                               {.adaptive = Method::kAdaptive, .order = order, .events = true},
                                               fmt::format("Boost.Odeint {}: {}", kBoostVersion, method)});
}

}  // namespace

std::vector<IntegratorEntry> odeint_explicit_backends() {
  // Bulirsch–Stoer's order: odeint 1.74 extrapolates up to 9 midpoint sequences (n = 2, 4, …, 18;
  // m_k_max = 8), and the extrapolated value from k sequences is of order 2k.
  return {
      explicit_backend<Dopri5<State>, SizedExplicitIntegrator<Dopri5, 8, 11>>(
          "odeint-dopri5", 5, "Dormand-Prince RK5(4), adaptive, order 5, 4th-order dense output for outputs and events"),
      explicit_backend<ControlledRungeKutta<odeint::runge_kutta_fehlberg78<State>>>(
          "odeint-rkf78", 8, "Runge-Kutta-Fehlberg RK7(8), adaptive, order 8, lands on every output time"),
      explicit_backend<BulirschStoer>(
          "odeint-bulirsch-stoer", 18,
          "Bulirsch-Stoer extrapolation (modified midpoint), adaptive order and step, lands on every output time"),
      explicit_backend<FixedStepRk4>(
          "odeint-rk4", 4,
          "classic Runge-Kutta 4, fixed step (fixed_step; 0 = one step per output interval), order 4"),
  };
}

}  // namespace aero::solvers

#include "aero/core/closed_loop.hpp"

#include "aero/core/static_loop.hpp"
#include "aero/core/trim.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace aero {
namespace {

void require_loop(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument("closed loop: " + message);
}

/// The loop's constant structure, checked once: what the loop is, never what it is doing.
struct LoopConstants {
  Matrix Ac, Bc, Cc;
  Vector Br;  ///< B_r (zeros for a one-degree-of-freedom controller).
  double Dc{0.0}, Dr{0.0}, F{1.0}, H{1.0};
  int ci{0}, mo{0}, n{0}, nc{0}, m{0}, p{0};
  double y_trim{0.0};
  Vector u_trim;
  bool limited{false};
  double u_min{0.0}, u_max{0.0};
  AntiWindup anti_windup{AntiWindup::kNone};
  double k_aw{0.0};
  // Back-calculation while saturated: x_c' = A_c x_c + B_c (e + k_aw (const − C_c x_c − D_c e)).
  Vector bc_saturated;   ///< (1 − k_aw·D_c)·B_c
  Matrix ac_saturated;   ///< A_c − k_aw·B_c·C_c
  double margin_high{0.0}, margin_low{0.0};  ///< Clamp release margins (2 % of the headroom).
  std::function<double(double)> reference;
  std::function<void(double, VectorRef)> exogenous;
  std::optional<ControllerSchedule> schedule;
  // Sampled data: T > 0, the method, and the discrete controller of the constant matrices.
  double sample_time_s{0.0};
  Discretization discretization{Discretization::kZoh};
  double prewarp_rad_per_s{0.0};
  DiscreteStateSpace discrete;
  [[nodiscard]] bool sampled() const { return sample_time_s > 0.0; }
  std::optional<InputGainTable> input_gain;
  std::function<double(double, double)> feedforward;
};

/// The controller's matrices now: the constant ones, or the schedule's at the current variable.
struct ControllerMatrices {
  Matrix Ac, Bc, Cc;
  Vector Br;
  double Dc{0.0}, Dr{0.0};
};

void check_schedule(const LoopSpec& spec) {
  if (!spec.schedule) return;
  const ControllerSchedule& s = *spec.schedule;
  require_loop(!s.points.empty() && s.points.size() == s.controllers.size(),
               fmt::format("the schedule has {} points and {} controllers", s.points.size(), s.controllers.size()));
  require_loop(s.input >= 0 && s.input < spec.plant->n_inputs(), fmt::format("schedule input {} is not a plant input", s.input));
  require_loop(spec.anti_windup != AntiWindup::kBackCalculation, "back-calculation anti-windup cannot take a scheduled controller");
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    require_loop(std::isfinite(s.points[i]) && (i == 0 || s.points[i] > s.points[i - 1]),
                 "the schedule's points must be finite and strictly increasing");
    const ControllerRealization& c = s.controllers[i];
    c.feedback.check_dimensions();
    require_loop(c.feedback.n_states() == s.controllers.front().feedback.n_states() && c.feedback.n_inputs() == 1 &&
                     c.feedback.n_outputs() == 1,
                 "every scheduled controller must be SISO with the same number of states");
    require_loop(c.reference_input.size() == 0 || c.reference_input.size() == c.feedback.n_states(),
                 "a scheduled controller's B_r must be empty or have one entry per state");
  }
}

/// (A_c, [B_c, B_r], C_c, [D_c, D_r]): the controller with inputs e and r, for c2d.
StateSpace two_input(const ControllerMatrices& c) {
  StateSpace sys;
  sys.A = c.Ac;
  sys.B.resize(c.Ac.rows(), 2);
  sys.B << c.Bc.col(0), c.Br;
  sys.C = c.Cc;
  sys.D.resize(1, 2);
  sys.D << c.Dc, c.Dr;
  return sys;
}

void check_input_gain(const LoopSpec& spec) {
  if (!spec.input_gain) return;
  const InputGainTable& g = *spec.input_gain;
  require_loop(spec.anti_windup != AntiWindup::kBackCalculation, "back-calculation anti-windup cannot take an input gain");
  require_loop(!g.rows.empty(), "the input gain table has no rows");
  if (g.rows.size() > 1 || !g.schedule_points.empty()) {
    require_loop(g.schedule_points.size() == g.rows.size(),
                 fmt::format("the input gain table has {} rows for {} schedule points", g.rows.size(), g.schedule_points.size()));
    require_loop(spec.schedule.has_value(), "an input gain table with schedule points needs a scheduled controller");
    for (std::size_t i = 1; i < g.schedule_points.size(); ++i) {
      require_loop(std::isfinite(g.schedule_points[i]) && g.schedule_points[i] > g.schedule_points[i - 1],
                   "the input gain table's schedule points must be finite and strictly increasing");
    }
  }
  for (const InputGainTable::Row& row : g.rows) {
    require_loop(!row.points.empty() && row.points.size() == row.gains.size(),
                 fmt::format("an input gain row has {} points and {} gains", row.points.size(), row.gains.size()));
    for (std::size_t i = 0; i < row.points.size(); ++i) {
      require_loop(std::isfinite(row.points[i]) && (i == 0 || row.points[i] > row.points[i - 1]),
                   "the input gain table's points must be finite and strictly increasing");
      require_loop(std::isfinite(row.gains[i]) && row.gains[i] > 0.0, "the input gains must be finite and > 0");
    }
  }
}

ControllerMatrices matrices_of(const ControllerRealization& c) {
  const Eigen::Index n = c.feedback.n_states();
  return {c.feedback.A, c.feedback.B, c.feedback.C,
          c.reference_input.size() ? c.reference_input : Vector(Vector::Zero(n)), c.feedback.D(0, 0),
          c.reference_feedthrough};
}

/// Where x falls among strictly increasing points: the value there is (1 − w)·v[lo] + w·v[lo + 1],
/// or v[lo] alone (`held`) at or beyond an end (and for a single point).
struct Bracket {
  std::size_t lo{0};
  double w{0.0};
  bool held{true};
};

Bracket bracket(const std::vector<double>& p, double x) {
  if (p.size() <= 1 || x <= p.front()) return {0, 0.0, true};
  if (x >= p.back()) return {p.size() - 1, 0.0, true};
  const auto hi = static_cast<std::size_t>(std::upper_bound(p.begin(), p.end(), x) - p.begin());
  return {hi - 1, (x - p[hi - 1]) / (p[hi] - p[hi - 1]), false};
}

/// The schedule at `value`: linear between the bracketing points, held beyond the ends.
void interpolate(const ControllerSchedule& s, double value, ControllerMatrices& out) {
  const Bracket at = bracket(s.points, value);
  if (at.held) return void(out = matrices_of(s.controllers[at.lo]));
  const double w = at.w;
  const ControllerRealization& a = s.controllers[at.lo];
  const ControllerRealization& b = s.controllers[at.lo + 1];
  const auto mix = [w](const auto& x, const auto& y) { return (1.0 - w) * x + w * y; };
  out.Ac = mix(a.feedback.A, b.feedback.A);
  out.Bc = mix(a.feedback.B, b.feedback.B);
  out.Cc = mix(a.feedback.C, b.feedback.C);
  out.Dc = mix(a.feedback.D(0, 0), b.feedback.D(0, 0));
  const Eigen::Index n = a.feedback.n_states();
  const Vector br_a = a.reference_input.size() ? a.reference_input : Vector(Vector::Zero(n));
  const Vector br_b = b.reference_input.size() ? b.reference_input : Vector(Vector::Zero(n));
  out.Br = mix(br_a, br_b);
  out.Dr = mix(a.reference_feedthrough, b.reference_feedthrough);
}

void check_spec(const LoopSpec& spec) {
  require_loop(static_cast<bool>(spec.plant), "no plant given");
  const Plant& plant = *spec.plant;
  require_loop(plant.n_states() > 0, "the plant needs states");
  require_loop(spec.x_trim.size() == plant.n_states(),
               fmt::format("x_trim has {} entries, the plant {} states", spec.x_trim.size(), plant.n_states()));
  require_loop(spec.u_trim.size() == plant.n_inputs(),
               fmt::format("u_trim has {} entries, the plant {} inputs", spec.u_trim.size(), plant.n_inputs()));
  require_loop(spec.control_input >= 0 && spec.control_input < plant.n_inputs(),
               fmt::format("control input {} is not one of the plant's {} inputs", spec.control_input, plant.n_inputs()));
  require_loop(spec.measured_output >= 0 && spec.measured_output < plant.n_outputs(),
               fmt::format("measured output {} is not one of the plant's {} outputs", spec.measured_output,
                           plant.n_outputs()));
  spec.controller.check_dimensions();
  require_loop(spec.controller.n_inputs() == 1 && spec.controller.n_outputs() == 1, "the controller must be SISO");
  require_loop(static_cast<bool>(spec.reference), "no reference r(t) given");
  require_loop(std::isfinite(spec.prefilter) && std::isfinite(spec.feedback_gain), "prefilter and feedback gain must be finite");
  require_loop(spec.controller_reference_input.size() == 0 ||
                   spec.controller_reference_input.size() == spec.controller.n_states(),
               fmt::format("B_r has {} entries, the controller {} states", spec.controller_reference_input.size(),
                           spec.controller.n_states()));
  require_loop(spec.controller_reference_input.allFinite() && std::isfinite(spec.controller_reference_feedthrough),
               "B_r and D_r must be finite");
  require_loop(!plant.is_linear() || plant.has_jacobians(), "a linear plant must carry its Jacobians");
}

/// No algebraic loop: the measured output must not move with the controlled input.
void check_no_feedthrough(const LoopSpec& spec) {
  std::unique_ptr<Plant> plant = spec.plant->clone();
  Vector y_lo(plant->n_outputs()), y_hi(plant->n_outputs());
  Vector u = spec.u_trim;
  const double h = 1e-3 * std::max(1.0, std::abs(u[spec.control_input]));
  u[spec.control_input] -= h;
  plant->g(spec.x_trim, u, y_lo);
  u[spec.control_input] += 2.0 * h;
  plant->g(spec.x_trim, u, y_hi);
  require_loop(y_lo[spec.measured_output] == y_hi[spec.measured_output],
               fmt::format("output {} depends directly on input {} (an algebraic loop)", spec.measured_output,
                           spec.control_input));
}

void set_limits(const LoopSpec& spec, LoopConstants& k) {
  k.limited = spec.input_limits.has_value();
  if (!k.limited) return;
  k.u_min = spec.input_limits->first;
  k.u_max = spec.input_limits->second;
  require_loop(std::isfinite(k.u_min) && std::isfinite(k.u_max) && k.u_min < k.u_max,
               fmt::format("input limits [{}, {}] must be finite with min < max", k.u_min, k.u_max));
  require_loop(k.u_trim[k.ci] > k.u_min && k.u_trim[k.ci] < k.u_max,
               fmt::format("the trim input {} lies outside the limits [{}, {}]", k.u_trim[k.ci], k.u_min, k.u_max));
  k.anti_windup = spec.anti_windup;
  require_loop(k.anti_windup != AntiWindup::kBackCalculation || k.Dc != 0.0,
               "back-calculation anti-windup needs a biproper controller (D_c != 0)");
  require_loop(k.anti_windup != AntiWindup::kClamp || spec.limit_events,
               "clamp anti-windup switches modes at events: it needs limit_events");
  if (k.anti_windup == AntiWindup::kBackCalculation) k.k_aw = 1.0 / k.Dc;
  k.margin_high = 0.02 * (k.u_max - k.u_trim[k.ci]);
  k.margin_low = 0.02 * (k.u_trim[k.ci] - k.u_min);
}

/// The sampled-data settings, checked: T ≥ 0 and, sampled, no anti-windup mode (they switch the
/// controller's continuous dynamics, which a sampled controller does not have).
void set_sampling(const LoopSpec& spec, LoopConstants& k) {
  require_loop(std::isfinite(spec.sample_time_s) && spec.sample_time_s >= 0.0,
               fmt::format("sample time {} s must be finite and >= 0 (0 = continuous)", spec.sample_time_s));
  k.sample_time_s = spec.sample_time_s;
  k.discretization = spec.discretization;
  k.prewarp_rad_per_s = spec.prewarp_rad_per_s;
  if (!k.sampled()) return;
  require_loop(k.anti_windup == AntiWindup::kNone,
               fmt::format("anti-windup \"{}\" is not supported with a sampled controller (sample time {} s); use \"none\"",
                           to_string(k.anti_windup), k.sample_time_s));
  try {
    k.discrete = c2d(two_input(ControllerMatrices{k.Ac, k.Bc, k.Cc, k.Br, k.Dc, k.Dr}), k.sample_time_s,
                     k.discretization, k.prewarp_rad_per_s);
  } catch (const std::invalid_argument& e) {
    require_loop(false, fmt::format("the sampled controller: {}", e.what()));
  }
}

LoopConstants make_constants(const LoopSpec& given) {
  LoopSpec spec = given;
  if (spec.schedule && !spec.schedule->controllers.empty()) {
    // The first point's controller stands for the sizes and the initial matrices.
    const ControllerRealization& first = spec.schedule->controllers.front();
    spec.controller = first.feedback;
    spec.controller_reference_input = first.reference_input;
    spec.controller_reference_feedthrough = first.reference_feedthrough;
  }
  check_spec(spec);
  check_schedule(spec);
  check_input_gain(spec);
  check_no_feedthrough(spec);
  LoopConstants k;
  k.Ac = spec.controller.A;
  k.Bc = spec.controller.B;
  k.Cc = spec.controller.C;
  k.Dc = spec.controller.D(0, 0);
  k.Br = spec.controller_reference_input.size() > 0 ? spec.controller_reference_input
                                                    : Vector(Vector::Zero(spec.controller.n_states()));
  k.Dr = spec.controller_reference_feedthrough;
  k.F = spec.prefilter;
  k.H = spec.feedback_gain;
  k.ci = spec.control_input;
  k.mo = spec.measured_output;
  k.n = spec.plant->n_states();
  k.m = spec.plant->n_inputs();
  k.p = spec.plant->n_outputs();
  k.nc = spec.controller.n_states();
  k.y_trim = spec.output_trim;
  k.u_trim = spec.u_trim;
  k.reference = spec.reference;
  k.exogenous = spec.exogenous;
  k.schedule = spec.schedule;
  k.input_gain = spec.input_gain;
  k.feedforward = spec.feedforward;
  set_limits(spec, k);
  set_sampling(spec, k);
  k.bc_saturated = (1.0 - k.k_aw * k.Dc) * k.Bc.col(0);
  k.ac_saturated = k.Ac - k.k_aw * k.Bc.col(0) * k.Cc.row(0);
  return k;
}

/// The loop: constants, the plant (with its modes), the clamp modes and the work buffers.
class ClosedLoopSystem final : public OdeSystem {
 public:
  ClosedLoopSystem(LoopConstants constants, std::unique_ptr<Plant> plant, bool limit_events)
      : k_(std::move(constants)),
        plant_(std::move(plant)),
        limit_events_(limit_events && k_.limited && !k_.sampled()),
        nz_(k_.nc + (k_.sampled() ? 1 : 0)) {
    c_ = ControllerMatrices{k_.Ac, k_.Bc, k_.Cc, k_.Br, k_.Dc, k_.Dr};
    d_ = k_.discrete;
    w_ = Vector::Zero(2);
    xc_next_ = Vector::Zero(k_.nc);
    u_ = k_.u_trim;
    y_ = Vector::Zero(k_.p);
    fx_ = Matrix::Zero(k_.n, k_.n);
    fu_ = Matrix::Zero(k_.n, k_.m);
    gx_ = Matrix::Zero(k_.p, k_.n);
    gu_ = Matrix::Zero(k_.p, k_.m);
    fu_c_ = Vector::Zero(k_.n);
    fu_scaled_ = Vector::Zero(k_.n);
    de_dx_ = Eigen::RowVectorXd::Zero(k_.n);
    controller_out_ = Vector::Zero(1);
    controller_rate_ = Vector::Zero(k_.nc);
    plant_signals_ = Vector::Zero(static_cast<Eigen::Index>(plant_->signals().size()));
    u_event_ = Vector::Zero(k_.m);
  }
  [[nodiscard]] std::unique_ptr<OdeSystem> clone() const override { return std::make_unique<ClosedLoopSystem>(*this); }
  [[nodiscard]] int n_states() const override { return k_.n + nz_; }
  [[nodiscard]] std::vector<std::string> state_names() const override {
    std::vector<std::string> names = plant_->state_names();
    for (int i = 0; i < k_.nc; ++i) names.push_back(fmt::format("controller_x{}", i + 1));
    if (k_.sampled()) names.push_back("controller_v_held");
    return names;
  }

  /// The schedule's variable (e.g. the measured speed) in the plant inputs u_ now; 0 unscheduled.
  [[nodiscard]] double schedule_value() const {
    return k_.schedule ? u_[k_.schedule->input] + k_.schedule->offset : 0.0;
  }

  /// e, v and the applied input at (t, z); writes the plant input vector into u_. Of the plant's
  /// outputs only the measured one is evaluated (Plant::output).
  LoopSignals loop_signals(double t, VectorConstRef z) {
    if (k_.exogenous) {
      u_ = k_.u_trim;
      k_.exogenous(t, u_);
    }  // without exogenous inputs u_ keeps u_trim (set at construction) but for the controlled one
    u_[k_.ci] = k_.u_trim[k_.ci];
    if (k_.schedule && !k_.sampled()) interpolate(*k_.schedule, schedule_value(), c_);
    plant_->output(k_.mo, z.head(k_.n), u_, y_);
    const double measured = y_[k_.mo] - k_.y_trim;
    const double r = k_.reference(t);
    const double e = k_.F * r - k_.H * measured;
    // Sampled: the output held since the last sample instant (the input gain applied there).
    double v = k_.sampled() ? z[k_.n + k_.nc] : controller_state_output(z) + c_.Dc * e + c_.Dr * r;
    if (k_.input_gain && !k_.sampled()) {
      gain_ = k_.input_gain->at(r, schedule_value());
      v *= gain_;
    }
    if (k_.feedforward && !k_.sampled()) v += k_.feedforward(t, r);
    double applied = v;
    bool saturated = false;
    if (k_.limited) {
      const double demanded = k_.u_trim[k_.ci] + v;
      applied = std::clamp(demanded, k_.u_min, k_.u_max) - k_.u_trim[k_.ci];
      saturated = demanded > k_.u_max || demanded < k_.u_min;
    }
    u_[k_.ci] = k_.u_trim[k_.ci] + applied;
    return LoopSignals{r, e, v, applied, measured, saturated};
  }

  /// Hands rhs and Jacobian to a fixed-size kernel of the same loop (static_loop.hpp).
  void use_kernel(std::unique_ptr<LoopKernel> kernel) { kernel_ = LoopKernelHandle(std::move(kernel)); }
  [[nodiscard]] bool has_kernel() const { return static_cast<bool>(kernel_); }
  [[nodiscard]] RhsFunction direct_rhs() override { return kernel_ ? kernel_->bound_rhs() : nullptr; }
  [[nodiscard]] JacobianFunction direct_jacobian() override { return kernel_ ? kernel_->bound_jacobian() : nullptr; }

  void rhs(double t, VectorConstRef z, VectorRef zdot) override {
    if (kernel_) return kernel_->rhs(t, z.data(), zdot.data());
    const LoopSignals s = loop_signals(t, z);
    plant_->f(z.head(k_.n), u_, zdot.head(k_.n));
    if (k_.sampled()) {
      zdot.tail(nz_).setZero();  // discrete state and held output change only at the samples
      return;
    }
    if (k_.nc == 0) return;
    if (clamped()) {
      zdot.tail(k_.nc).setZero();  // conditional integration: hold the controller while clamped
      return;
    }
    // Back-calculation feeds the limited-minus-demanded input back (zero when not saturated).
    controller_rate(z, s.error + k_.k_aw * (s.applied_output - s.controller_output), s.reference, zdot);
  }

  [[nodiscard]] bool has_jacobian() const override { return plant_->has_jacobians(); }
  void jacobian(double t, VectorConstRef z, MatrixRef J) override;

  [[nodiscard]] std::vector<EventInfo> events() const override;
  [[nodiscard]] double event_value(std::size_t i, double t, VectorConstRef z) override;
  EventResponse event_action(std::size_t i, double t, VectorRef z) override;
  void initialize(double t0, VectorConstRef z0) override;
  [[nodiscard]] std::shared_ptr<const LinearStructure> linear_structure() const override;
  [[nodiscard]] double sample_period_s() const override { return k_.sample_time_s; }
  void sample_update(double t, VectorRef z) override;

  [[nodiscard]] std::vector<SignalInfo> signals() const override;
  void evaluate_signals(double t, VectorConstRef z, VectorRef out) override;

 private:
  /// C_c·x_c, by a plain loop: the controller has a handful of states, too few for a matrix kernel.
  [[nodiscard]] double controller_state_output(VectorConstRef z) const {
    const double* c = c_.Cc.data();
    const double* xc = z.data() + k_.n;
    double sum = 0.0;
    for (int j = 0; j < k_.nc; ++j) sum += c[j] * xc[j];
    return sum;
  }
  /// x_c' = A_c·x_c + B_c·w + B_r·r into the controller part of zdot (A_c column-major).
  void controller_rate(VectorConstRef z, double w, double r, VectorRef zdot) const {
    const int nc = k_.nc;
    const double* a = c_.Ac.data();
    const double* b = c_.Bc.data();
    const double* br = c_.Br.data();
    const double* xc = z.data() + k_.n;
    double* out = zdot.data() + k_.n;
    for (int i = 0; i < nc; ++i) {
      double sum = 0.0;
      for (int j = 0; j < nc; ++j) sum += a[i + j * nc] * xc[j];
      out[i] = sum + b[i] * w + br[i] * r;
    }
  }
  /// Sampled: the feed-forward held over [t_k, t_k + T], extrapolated to the middle of the
  /// interval from its last two samples, ff(t_k) + ½·(ff(t_k) − ff(t_k − T)): the zero-order hold
  /// otherwise delays a changing feed-forward by T/2 on average.
  [[nodiscard]] double held_feedforward(double t, double r) const {
    const double now = k_.feedforward(t, r);
    return now + 0.5 * (now - k_.feedforward(t - k_.sample_time_s, r));
  }
  [[nodiscard]] bool clamped() const {
    return k_.anti_windup == AntiWindup::kClamp && (clamped_high_ || clamped_low_);
  }
  [[nodiscard]] std::size_t n_loop_events() const {
    if (!limit_events_) return 0;
    return k_.anti_windup == AntiWindup::kClamp ? 3 : 2;
  }
  /// The controller's own push on the demanded input, C_c·(A_c x_c + B_c e + B_r r): what it would add to
  /// the demand if it kept integrating. The clamp mode switches on its sign.
  double controller_push(double t, VectorConstRef z) {
    const LoopSignals s = loop_signals(t, z);
    controller_rate_.noalias() = c_.Ac * z.tail(k_.nc);
    controller_rate_ += c_.Bc.col(0) * s.error + c_.Br * s.reference;
    controller_out_.noalias() = c_.Cc * controller_rate_;
    return controller_out_[0];
  }
  double demanded(double t, VectorConstRef z) { return k_.u_trim[k_.ci] + loop_signals(t, z).controller_output; }
  /// The plant input at (t, z) for the plant's events; z is a view, so an action that changes the
  /// plant's part of z is seen by the next call.
  auto plant_input(double t, VectorConstRef z) {
    return PlantInputFrom([this, t, z](VectorRef u) {
      loop_signals(t, z);
      u = u_;
    });
  }
  double loop_event_value(std::size_t i, double t, VectorConstRef z);
  EventResponse loop_event_action(std::size_t i, double t, VectorRef z);

  LoopConstants k_;
  PlantHandle plant_;  ///< Cloned with the loop.
  LoopKernelHandle kernel_;  ///< Cloned with the loop; empty: the general evaluation below.
  bool limit_events_{false};
  int nz_{0};  ///< The loop's states after the plant's: n_c, and the held output when sampled.
  // Conditional-integration mode, switched only by events (so the right-hand side is smooth
  // between events and cannot chatter): set when the demanded input crosses a limit outwards,
  // cleared when the controller's own dynamics C_c·x_c' turn back inwards.
  bool clamped_high_{false};
  bool clamped_low_{false};
  // Work buffers, sized once.
  ControllerMatrices c_;  ///< The controller now (scheduled: at the last evaluation's variable).
  DiscreteStateSpace d_;  ///< Sampled: the discrete controller (scheduled: at the last sample's variable).
  Vector w_, xc_next_;    ///< Sampled: [e; r] at the sample, and Φ x_c + Γ w.
  double gain_{1.0};  ///< Input gain k(r) at the last evaluation.
  Vector u_, y_;
  Matrix fx_, fu_, gx_, gu_;
  Vector fu_c_, fu_scaled_;
  Eigen::RowVectorXd de_dx_;
  Vector controller_out_, controller_rate_, plant_signals_, u_event_;
};

void ClosedLoopSystem::jacobian(double t, VectorConstRef z, MatrixRef J) {
  if (kernel_) return kernel_->jacobian(t, z.data(), J);
  const LoopSignals s = loop_signals(t, z);  // also sets u_ to the input the plant sees
  const int n = k_.n;
  const int nc = k_.nc;
  plant_->jacobian(z.head(n), u_, fx_, fu_);
  plant_->output_jacobian(z.head(n), u_, gx_, gu_);
  de_dx_ = -k_.H * gx_.row(k_.mo);  // ∂e/∂x
  // While saturated the applied input is constant: it no longer depends on x or x_c.
  if (s.saturated) {
    fu_c_.setZero();
  } else {
    fu_c_ = fu_.col(k_.ci);
  }
  // With an input gain v = k(r)·(C_c x_c + D_c e + D_r r): k depends on t only.
  fu_scaled_ = (gain_ * c_.Dc) * fu_c_;
  J.topLeftCorner(n, n) = fx_;
  if (k_.sampled()) {
    J.col(n + nc).head(n) = fu_c_;  // only the held output drives the plant between samples
    return;
  }
  J.topLeftCorner(n, n).noalias() += fu_scaled_ * de_dx_;
  if (nc == 0) return;
  J.topRightCorner(n, nc).noalias() = (gain_ * fu_c_) * c_.Cc.row(0);
  if (clamped()) {
    J.bottomRows(nc).setZero();
  } else if (k_.anti_windup == AntiWindup::kBackCalculation && s.saturated) {
    J.bottomLeftCorner(nc, n).noalias() = k_.bc_saturated * de_dx_;
    J.bottomRightCorner(nc, nc) = k_.ac_saturated;
  } else {
    J.bottomLeftCorner(nc, n).noalias() = c_.Bc.col(0) * de_dx_;
    J.bottomRightCorner(nc, nc) = c_.Ac;
  }
}

std::vector<EventInfo> ClosedLoopSystem::events() const {
  std::vector<EventInfo> infos;
  if (limit_events_) {
    const bool clamp = k_.anti_windup == AntiWindup::kClamp;
    infos.push_back({"input_limit_upper", 0, clamp});
    infos.push_back({"input_limit_lower", 0, clamp});
    if (clamp) infos.push_back({"anti_windup_release", -1, true});
  }
  for (const EventInfo& e : plant_->events()) infos.push_back(e);
  return infos;
}

double ClosedLoopSystem::loop_event_value(std::size_t i, double t, VectorConstRef z) {
  if (i == 0) return demanded(t, z) - k_.u_max;
  if (i == 1) return demanded(t, z) - k_.u_min;
  // Release when the controller's own push C_c·(A_c x_c + B_c e) on the demanded input turns
  // inwards, or when the demand has come back inside the limit by a margin of 2 % of the
  // headroom. The margin turns the sliding motion along a limit (where freeze and release
  // would alternate without end) into a finite sequence of short clamped intervals.
  if (!clamped_high_ && !clamped_low_) return 1.0;
  const double push = controller_push(t, z);
  const double d = demanded(t, z);
  return clamped_high_ ? std::min(push, d - (k_.u_max - k_.margin_high))
                       : std::min(-push, (k_.u_min + k_.margin_low) - d);
}

EventResponse ClosedLoopSystem::loop_event_action(std::size_t i, double t, VectorRef z) {
  if (i == 2) {
    clamped_high_ = false;
    clamped_low_ = false;
    return EventResponse::kContinue;
  }
  // At a limit crossing a free controller is clamped if its own dynamics push the demand
  // outwards (deciding by the push, not by the sign of g at the located root, keeps this
  // exact); releasing is the release event's job.
  const bool upper = i == 0;
  bool& clamped = upper ? clamped_high_ : clamped_low_;
  if (!clamped) {
    const double push = controller_push(t, z);
    clamped = upper ? push > 0.0 : push < 0.0;
  }
  return EventResponse::kContinue;
}

double ClosedLoopSystem::event_value(std::size_t i, double t, VectorConstRef z) {
  const std::size_t nl = n_loop_events();
  if (i < nl) return loop_event_value(i, t, z);
  return plant_->event_value(i - nl, z.head(k_.n), plant_input(t, z));
}

EventResponse ClosedLoopSystem::event_action(std::size_t i, double t, VectorRef z) {
  const std::size_t nl = n_loop_events();
  if (i < nl) return loop_event_action(i, t, z);
  return plant_->event_action(i - nl, z.head(k_.n), plant_input(t, z));
}

void ClosedLoopSystem::initialize(double t0, VectorConstRef z0) {
  plant_->reset_modes(z0.head(k_.n));
  // Each integration starts with the clamp mode the initial state implies.
  clamped_high_ = false;
  clamped_low_ = false;
  if (k_.anti_windup != AntiWindup::kClamp) return;
  const double d = demanded(t0, z0);
  clamped_high_ = d > k_.u_max;
  clamped_low_ = d < k_.u_min;
}

std::shared_ptr<const LinearStructure> ClosedLoopSystem::linear_structure() const {
  // An LTI loop in r alone: a linear plant, no exogenous inputs, no limits.
  if (!plant_->is_linear() || k_.exogenous || k_.limited || k_.schedule || k_.input_gain || k_.feedforward) {
    return nullptr;
  }
  ClosedLoopSystem probe(*this);
  const int n = k_.n;
  const int nc = k_.nc;
  Vector z0 = Vector::Zero(n + nz_);
  Matrix A = Matrix::Zero(n + nz_, n + nz_);
  probe.jacobian(0.0, z0, A);
  if (k_.sampled()) {
    // Between samples r enters nothing (it acts through the updates): B = 0.
    return std::make_shared<const LinearStructure>(
        LinearStructure{A, Matrix::Zero(n + nz_, 1), [](double, VectorRef u) { u[0] = 0.0; }});
  }
  // Input r enters through e = F·r and the 2-DOF terms: ∂z'/∂r = [f_u·e_c·(D_c·F + D_r); B_c·F + B_r].
  Matrix fx(n, n), fu(n, k_.m);
  probe.plant_->jacobian(Vector::Zero(n), k_.u_trim, fx, fu);
  Matrix B(n + nc, 1);
  B.topRows(n) = fu.col(k_.ci) * (k_.Dc * k_.F + k_.Dr);
  if (nc > 0) B.bottomRows(nc) = k_.Bc.col(0) * k_.F + k_.Br;
  return std::make_shared<const LinearStructure>(
      LinearStructure{A, B, [reference = k_.reference](double t, VectorRef u) { u[0] = reference(t); }});
}

void ClosedLoopSystem::sample_update(double t, VectorRef z) {
  const LoopSignals s = loop_signals(t, z);  // e(t_k), r(t_k); also the scheduling variable in u_
  if (k_.schedule) {
    interpolate(*k_.schedule, schedule_value(), c_);
    d_ = c2d(two_input(c_), k_.sample_time_s, k_.discretization, k_.prewarp_rad_per_s);
  }
  w_ << s.error, s.reference;
  const int nc = k_.nc;
  // v[k] = C_d x_c[k] + D_d w[k] from the state before the update, then x_c[k+1] = Φ x_c[k] + Γ w[k].
  double v = d_.D.row(0).dot(w_);
  if (nc > 0) {
    v += d_.C.row(0).dot(z.segment(k_.n, nc));
    xc_next_.noalias() = d_.Phi * z.segment(k_.n, nc);
    xc_next_.noalias() += d_.Gamma * w_;
    z.segment(k_.n, nc) = xc_next_;
  }
  if (k_.input_gain) v *= k_.input_gain->at(s.reference, schedule_value());
  z[k_.n + nc] = k_.feedforward ? v + held_feedforward(t, s.reference) : v;
}

std::vector<SignalInfo> ClosedLoopSystem::signals() const {
  std::vector<SignalInfo> plant = plant_->signals();
  const auto lead = static_cast<std::ptrdiff_t>(std::min(plant_->n_leading_signals(), plant.size()));
  std::vector<SignalInfo> out(plant.begin(), plant.begin() + lead);
  out.push_back({"controller_output", "N_m"});
  out.push_back({"error", "N"});
  out.insert(out.end(), plant.begin() + lead, plant.end());
  return out;
}

void ClosedLoopSystem::evaluate_signals(double t, VectorConstRef z, VectorRef out) {
  const LoopSignals s = loop_signals(t, z);
  plant_->evaluate_signals(z.head(k_.n), u_, plant_signals_);
  const Eigen::Index lead =
      std::min(static_cast<Eigen::Index>(plant_->n_leading_signals()), plant_signals_.size());
  const Eigen::Index rest = plant_signals_.size() - lead;
  out.head(lead) = plant_signals_.head(lead);
  out[lead] = s.controller_output;
  out[lead + 1] = s.error;
  out.tail(rest) = plant_signals_.tail(rest);
}

}  // namespace

LoopSignals ClosedLoop::signals(double t, VectorConstRef z) const {
  auto* loop = dynamic_cast<ClosedLoopSystem*>(problem.system());
  if (!loop) throw std::logic_error("ClosedLoop::signals: the problem is not a closed loop");
  return loop->loop_signals(t, z);
}

ClosedLoop make_closed_loop(const LoopSpec& spec) {
  LoopConstants constants = make_constants(spec);
  ClosedLoop loop;
  loop.n_plant = constants.n;
  loop.n_controller = constants.nc + (constants.sampled() ? 1 : 0);
  loop.z0 = Vector::Zero(constants.n + loop.n_controller);
  loop.z0.head(constants.n) = spec.x_trim;
  auto system = std::make_unique<ClosedLoopSystem>(std::move(constants), spec.plant->clone(), spec.limit_events);
  // A loop without limits, exogenous inputs, schedule and input gain may have a fixed-size kernel from its plant.
  // A sampled loop keeps the general evaluation (its held output and sample updates).
  if (!spec.input_limits && !spec.exogenous && !spec.schedule && !spec.input_gain && !spec.feedforward &&
      !(spec.sample_time_s > 0.0)) {
    system->use_kernel(spec.plant->static_loop(spec));
  }
  loop.problem = make_problem(std::move(system));
  return loop;
}

StateSpace two_input_controller(const ControllerRealization& controller) {
  controller.feedback.check_dimensions();
  return two_input(matrices_of(controller));
}

double InputGainTable::Row::at(double r) const {
  const Bracket b = bracket(points, r);
  return b.held ? gains[b.lo] : (1.0 - b.w) * gains[b.lo] + b.w * gains[b.lo + 1];
}

double InputGainTable::at(double r, double s) const {
  const Bracket b = bracket(schedule_points, s);
  return b.held ? rows[b.lo].at(r) : (1.0 - b.w) * rows[b.lo].at(r) + b.w * rows[b.lo + 1].at(r);
}

InputGainTable InputGainTable::held_at(double schedule_value) const {
  std::vector<double> points;
  for (const Row& row : rows) points.insert(points.end(), row.points.begin(), row.points.end());
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  Row held{points, {}};
  for (const double r : points) held.gains.push_back(at(r, schedule_value));
  return InputGainTable{{held}, {}};
}

ControllerRealization controller_at(const ControllerSchedule& schedule, double value) {
  require_loop(!schedule.controllers.empty() && schedule.points.size() == schedule.controllers.size(),
               "the schedule needs one controller per point");
  ControllerMatrices m;
  interpolate(schedule, value, m);
  ControllerRealization out;
  out.feedback.A = m.Ac;
  out.feedback.B = m.Bc;
  out.feedback.C = m.Cc;
  out.feedback.D = Matrix::Constant(1, 1, m.Dc);
  if (schedule.controllers.front().reference_input.size() > 0) out.reference_input = m.Br;
  out.reference_feedthrough = m.Dr;
  return out;
}

bool uses_static_loop(const OdeProblem& problem) {
  const auto* loop = dynamic_cast<const ClosedLoopSystem*>(problem.system());
  return loop != nullptr && loop->has_kernel();
}

TransferFunction closed_loop_transfer_function(const TransferFunction& controller, const TransferFunction& plant,
                                               double prefilter, double feedback_gain) {
  TransferFunction t = feedback(series(controller, plant), {{feedback_gain}, {1.0}});
  for (double& b : t.num) b *= prefilter;
  return t.normalized();
}

FinalValue final_value(const OdeProblem& problem, double t_end, VectorConstRef z_end,
                       const std::function<double(VectorConstRef z)>& output, const std::vector<double>& samples) {
  FinalValue result{samples.back(), false};
  const NewtonResult eq = solve_nonlinear(
      [&problem, t_end](VectorConstRef z, VectorRef residual) { problem.rhs(t_end, z, residual); }, z_end);
  if (!eq.converged || !problem.has_jacobian()) return result;
  const double y_eq = output(eq.z);
  Matrix J = Matrix::Zero(problem.n_states, problem.n_states);
  problem.jacobian(t_end, eq.z, J);
  const bool stable = (J.eigenvalues().real().array() < 0.0).all();
  double scale = 0.0;
  for (double y : samples) scale = std::max(scale, std::abs(y));
  if (stable && std::abs(y_eq - samples.back()) <= 0.25 * scale) result = {y_eq, true};
  return result;
}

TransferFunction closed_loop_transfer_function(const TransferFunction& controller,
                                               const TransferFunction& reference_path, const TransferFunction& plant,
                                               double prefilter, double feedback_gain) {
  // Over the common denominator d_c·d_r of C = n_c/d_c and C_r = n_r/d_r (d_r = d_c when both come
  // from one realisation, and the factor is then not repeated):
  //   T = n_g·(F·n_c·d_r + n_r·d_c) / ((d_c·d_g + H·n_c·n_g)·d_r).
  const TransferFunction c = controller.normalized();
  const TransferFunction r = reference_path.normalized();
  const bool shared = c.den == r.den;
  Polynomial scaled_nc = c.num;
  for (double& b : scaled_nc) b *= prefilter;
  const Polynomial forward = shared ? poly_add(scaled_nc, r.num)
                                    : poly_add(poly_multiply(scaled_nc, r.den), poly_multiply(r.num, c.den));
  Polynomial loop_num = poly_multiply(c.num, plant.num);
  for (double& b : loop_num) b *= feedback_gain;
  Polynomial den = poly_add(poly_multiply(c.den, plant.den), loop_num);
  if (!shared) den = poly_multiply(den, r.den);
  return TransferFunction{poly_multiply(plant.num, forward), den}.normalized();
}

double closed_loop_dc_gain(const TransferFunction& controller, const TransferFunction& plant, double feedback_gain) {
  const double nc = polyval(controller.num, 0.0).real();
  const double dc = polyval(controller.den, 0.0).real();
  const double ng = polyval(plant.num, 0.0).real();
  const double dg = polyval(plant.den, 0.0).real();
  // T(0) = nc·ng / (dc·dg + H·nc·ng): finite even when dc = 0 (integral action).
  return nc * ng / (dc * dg + feedback_gain * nc * ng);
}

}  // namespace aero

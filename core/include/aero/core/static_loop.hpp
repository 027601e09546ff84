// The closed loop of closed_loop.hpp evaluated at compile-time size, for a plant whose model and
// state count are known where the loop is built (issue 11: "a model and controller known at
// compile time behind the type-erased interface, used whenever the problem is one of ours").
//
// It covers the loop without input limits, exogenous inputs (the plant's other inputs stay at
// u_trim) or schedule, around an LTI controller with NC states and its optional 2-DOF reference
// path (B_r, D_r; zero when absent):
//   e = F·r(t) − H·(y_m(x) − y_trim),   v = C_c x_c + D_c e + D_r r,   u_c = u_c,trim + v,
//   x' = f(x, u_c),   x_c' = A_c x_c + B_c e + B_r r,
//   ∂z'/∂z = [[f_x + f_u·D_c·(−H·g_x), f_u·C_c], [B_c·(−H·g_x), A_c]],
// the same equations as the general loop with the limit off. Everything is fixed size (plant
// N + controller NC states), the constants are copied in once, nothing is allocated, and no
// output but the measured one is computed.
//
// make_closed_loop asks the plant for a kernel (Plant::static_loop) when the loop has no limits,
// no exogenous inputs and no schedule; the general loop then hands its right-hand side and
// Jacobian to the kernel and keeps everything else (signals, events, linear structure). A plant answers with
// StaticLoopKernel<Model, NC> for a Model that repeats its own floating-point operations, so the
// kernel's derivatives are the general loop's bit for bit (tests/test_static_loop.cpp).
//
// A Model provides, allocation-free:
//   static constexpr int kStates;                                        N
//   void rhs(const double* x, double u_c, double* xdot) const;          x' = f(x, u_c)
//   double measured(const double* x) const;                              y_m (no direct u_c term)
//   void jacobian(const double* x, double u_c, MatrixN<N, N>& fx, VectorN<N>& fu) const;
//   Eigen::Matrix<double, 1, N> measured_gradient(const double* x) const;   g_x of y_m
#pragma once

#include "aero/core/lti.hpp"
#include "aero/core/ode_problem.hpp"
#include "aero/core/types.hpp"

#include <functional>
#include <memory>
#include <stdexcept>
#include <utility>

namespace aero {

/// The fixed-size right-hand side and Jacobian of one closed loop (state z = [x; x_c]).
class LoopKernel {
 public:
  virtual ~LoopKernel() = default;
  [[nodiscard]] virtual std::unique_ptr<LoopKernel> clone() const = 0;
  [[nodiscard]] virtual int n_states() const = 0;
  /// z' = F(t, z); z and zdot point at n_states() contiguous doubles.
  virtual void rhs(double t, const double* z, double* zdot) = 0;
  /// J = ∂z'/∂z at (t, z), every entry written.
  virtual void jacobian(double t, const double* z, MatrixRef J) = 0;
  /// rhs and jacobian bound to this kernel, calling its concrete type directly (no virtual call).
  [[nodiscard]] virtual RhsFunction bound_rhs() = 0;
  [[nodiscard]] virtual JacobianFunction bound_jacobian() = 0;
};

/// The controller and loop constants a kernel is built from (checked by make_closed_loop).
struct StaticLoopConstants {
  const StateSpace* controller{nullptr};  ///< SISO, proper.
  const Vector* reference_input{nullptr};  ///< B_r (NC entries), or empty / null for none.
  double reference_feedthrough{0.0};       ///< D_r.
  double prefilter{1.0};                   ///< F.
  double feedback_gain{1.0};               ///< H.
  double output_trim{0.0};                 ///< y_trim.
  double control_trim{0.0};                ///< u_c,trim.
  std::function<double(double t)> reference;  ///< r(t).
};

template <class Model, int NC>
class StaticLoopKernel final : public LoopKernel {
 public:
  static constexpr int N = Model::kStates;

  StaticLoopKernel(Model model, const StaticLoopConstants& k)
      : model_(std::move(model)),
        reference_(k.reference),
        F_(k.prefilter),
        H_(k.feedback_gain),
        y_trim_(k.output_trim),
        u_trim_(k.control_trim) {
    const StateSpace& c = *k.controller;
    if (c.n_states() != NC || c.n_inputs() != 1 || c.n_outputs() != 1) {
      throw std::invalid_argument("StaticLoopKernel: the controller does not have the kernel's size");
    }
    Ac_ = c.A;
    Bc_ = c.B.col(0);
    Cc_ = c.C.row(0).transpose();
    Dc_ = c.D(0, 0);
    Br_.setZero();
    if (k.reference_input != nullptr && k.reference_input->size() != 0) {
      if (k.reference_input->size() != NC) throw std::invalid_argument("StaticLoopKernel: B_r does not have NC entries");
      Br_ = *k.reference_input;
    }
    Dr_ = k.reference_feedthrough;
  }

  [[nodiscard]] std::unique_ptr<LoopKernel> clone() const override {
    return std::make_unique<StaticLoopKernel>(*this);
  }
  [[nodiscard]] int n_states() const override { return N + NC; }
  [[nodiscard]] RhsFunction bound_rhs() override {
    return [this](double t, VectorConstRef z, VectorRef zdot) { evaluate_rhs(t, z.data(), zdot.data()); };
  }
  [[nodiscard]] JacobianFunction bound_jacobian() override {
    return [this](double t, VectorConstRef z, MatrixRef J) { evaluate_jacobian(t, z.data(), J); };
  }
  void rhs(double t, const double* z, double* zdot) override { evaluate_rhs(t, z, zdot); }
  void jacobian(double t, const double* z, MatrixRef J) override { evaluate_jacobian(t, z, J); }

 private:
  void evaluate_rhs(double t, const double* z, double* zdot) {
    const double* xc = z + N;
    const double r = reference_(t);
    const double e = error(r, z);
    model_.rhs(z, u_trim_ + controller_output(xc, e, r), zdot);
    double* out = zdot + N;
    for (int i = 0; i < NC; ++i) {
      double sum = 0.0;
      for (int j = 0; j < NC; ++j) sum += Ac_(i, j) * xc[j];
      out[i] = sum + Bc_[i] * e + Br_[i] * r;
    }
  }

  void evaluate_jacobian(double t, const double* z, MatrixRef J) {
    const double* xc = z + N;
    const double r = reference_(t);
    model_.jacobian(z, u_trim_ + controller_output(xc, error(r, z), r), fx_, fu_);
    const Eigen::Matrix<double, 1, N> de_dx = -H_ * model_.measured_gradient(z);
    J.template topLeftCorner<N, N>() = fx_;
    J.template topLeftCorner<N, N>().noalias() += (Dc_ * fu_) * de_dx;
    if constexpr (NC > 0) {
      J.template topRightCorner<N, NC>().noalias() = fu_ * Cc_.transpose();
      J.template bottomLeftCorner<NC, N>().noalias() = Bc_ * de_dx;
      J.template bottomRightCorner<NC, NC>() = Ac_;
    }
  }

  /// v = C_c x_c + D_c e + D_r r, summed in the general loop's order.
  [[nodiscard]] double controller_output(const double* xc, double e, double r) const {
    double sum = 0.0;
    for (int j = 0; j < NC; ++j) sum += Cc_[j] * xc[j];
    return sum + Dc_ * e + Dr_ * r;
  }
  /// e = F·r − H·(y_m − y_trim).
  [[nodiscard]] double error(double r, const double* z) const {
    const double measured = model_.measured(z) - y_trim_;
    return F_ * r - H_ * measured;
  }

  Model model_;
  std::function<double(double)> reference_;
  double F_, H_, y_trim_, u_trim_;
  MatrixN<NC, NC> Ac_;
  VectorN<NC> Bc_, Cc_, Br_;
  double Dc_{0.0}, Dr_{0.0};
  MatrixN<N, N> fx_;  ///< Work buffers of the Jacobian.
  VectorN<N> fu_;
};

/// A StaticLoopKernel<Model, NC> for the controller's state count NC = 1…kMaxStaticControllerStates,
/// or null for a larger (or static-gain) controller.
inline constexpr int kMaxStaticControllerStates = 6;
template <class Model>
[[nodiscard]] std::unique_ptr<LoopKernel> make_static_loop_kernel(const Model& model, const StaticLoopConstants& k) {
  const int nc = k.controller->n_states();
  std::unique_ptr<LoopKernel> kernel;
  [&]<int... I>(std::integer_sequence<int, I...>) {
    static_cast<void>(((nc == I + 1 ? (kernel = std::make_unique<StaticLoopKernel<Model, I + 1>>(model, k), true)
                                    : false) ||
                       ...));
  }(std::make_integer_sequence<int, kMaxStaticControllerStates>{});
  return kernel;
}

/// Owns a kernel (or none) and copies it by clone(), so that the loop holding it keeps the
/// compiler's copy constructor.
class LoopKernelHandle {
 public:
  LoopKernelHandle() = default;
  explicit LoopKernelHandle(std::unique_ptr<LoopKernel> kernel) : kernel_(std::move(kernel)) {}
  LoopKernelHandle(const LoopKernelHandle& other) : kernel_(other.kernel_ ? other.kernel_->clone() : nullptr) {}
  LoopKernelHandle& operator=(const LoopKernelHandle& other) {
    if (this != &other) kernel_ = other.kernel_ ? other.kernel_->clone() : nullptr;
    return *this;
  }
  LoopKernelHandle(LoopKernelHandle&&) noexcept = default;
  LoopKernelHandle& operator=(LoopKernelHandle&&) noexcept = default;
  ~LoopKernelHandle() = default;
  explicit operator bool() const { return static_cast<bool>(kernel_); }
  LoopKernel* operator->() const { return kernel_.get(); }

 private:
  std::unique_ptr<LoopKernel> kernel_;
};

/// True when `problem` is a closed loop (make_closed_loop) evaluated by a LoopKernel.
[[nodiscard]] bool uses_static_loop(const OdeProblem& problem);

}  // namespace aero

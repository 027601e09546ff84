// Linear-quadratic design: the continuous-time algebraic Riccati equation, the LQ regulator and
// the Kalman–Bucy (LQ estimator) gain.
//
//   CARE   AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q = 0,  X = Xᵀ ≥ 0 stabilising
//   lqr    K = R⁻¹(BᵀX + Nᵀ):  u = −K x minimises ∫ xᵀQx + uᵀRu + 2xᵀNu dt; A − BK is stable
//   lqe    L = P Cᵀ V⁻¹ with A P + P Aᵀ − P Cᵀ V⁻¹ C P + W = 0 (the dual CARE): the observer
//          x̂' = A x̂ + B u + L (y − C x̂) for process noise intensity W and measurement noise V;
//          A − LC is stable
// The CARE is solved by SLICOT's SB02OD (generalised Schur vectors of the extended Hamiltonian
// pencil, the method of MATLAB's care/lqr and python-control's lqr through Slycot).
#pragma once

#include "aero/core/types.hpp"

namespace aero {

struct RiccatiSolution {
  Matrix X;                    ///< The stabilising solution (n×n, symmetric).
  Matrix K;                    ///< R⁻¹(BᵀX + Nᵀ) (m×n).
  ComplexVector closed_loop_poles;  ///< eig(A − BK).
  double rcond{0.0};           ///< SB02OD's reciprocal condition number of the linear system giving X.
};

/// Solves the CARE. Throws std::invalid_argument for mismatched sizes, non-finite entries or an R
/// that is not symmetric positive definite, and std::runtime_error with SLICOT's reason when no
/// stabilising solution exists ((A, B) not stabilisable, a Hamiltonian eigenvalue on the
/// imaginary axis: (Q, A) with an unobservable mode on it).
[[nodiscard]] RiccatiSolution care(const Matrix& a, const Matrix& b, const Matrix& q, const Matrix& r,
                                   const Matrix& n = Matrix());

/// The LQ regulator gain K (m×n) and the rest of the CARE's solution.
[[nodiscard]] RiccatiSolution lqr(const Matrix& a, const Matrix& b, const Matrix& q, const Matrix& r,
                                  const Matrix& n = Matrix());

/// The steady-state Kalman–Bucy gain L (n×p) for x' = Ax + Bu + w, y = Cx + v, E[wwᵀ] = W δ,
/// E[vvᵀ] = V δ: L = P Cᵀ V⁻¹, P from the dual CARE (Aᵀ, Cᵀ, W, V). Throws as care does.
[[nodiscard]] Matrix lqe(const Matrix& a, const Matrix& c, const Matrix& w, const Matrix& v);

}  // namespace aero

// Compiled serial N_Vector operations for CVODE's hot path (issue 11).
//
// CVODE does all its vector arithmetic through the N_Vector ops table: for the loop's 8 to 11
// states every step makes dozens of calls into Debian's libsundials, each a short loop, and the
// profile of cvode-bdf on the seed loop had 87 % of the run inside the library (the right-hand
// side ≈ 3 %). These replacements are the same operations, written here and compiled with the
// project's flags, installed into a serial vector's ops table (clones copy the table, so every
// vector CVODE makes from the template vector uses them too):
//   linear sum       z = a·x + b·y            scale       z = c·x
//   const            z = c                    prod, div   z = x·y, z = x/y
//   abs, inv         z = |x|, z = 1/x         add const   z = x + b
//   WRMS norm        √(Σ (x·w)² / n)          max norm    max |x|
//   weighted sum of squares Σ (x·w)² (the local reduction)
//   linear combination   z = Σ_i c_i·X_i      (z may be X_0)
//   scale-add multi      Z_i = a_i·x + Y_i    (Z_i may be Y_i)
// Element by element and in index order, so aliasing of z with an input at the same index is safe
// (the linear combination at fixed length sums into a local buffer first, for the same reason).
// Linear sum, scale, linear combination and scale-add multi run at compile-time length for the
// lengths 1…12 (with_fixed_length), the same operations in the same order as at run-time length.
// The results equal SUNDIALS' to rounding (its special cases, e.g. c·(x − y) for a = −b, round
// differently from a·x + b·y), which moves CVODE's trajectories by far less than its tolerance.
//
// Private to solvers/cvode/.
#pragma once

#include <nvector/nvector_serial.h>
#include <sundials/sundials_nvector.h>

#include <cmath>
#include <type_traits>
#include <utility>

namespace aero::solvers::sundials {
namespace serial_kernels {

inline sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }
inline sunrealtype* data(N_Vector v) { return NV_DATA_S(v); }

/// Lengths with fixed-size kernels: those of the compiled dense solver (1…12). At run-time length
/// the loops below carry vectorisation prologues and remainders (and the linear combination
/// reloaded X[k]'s data pointer for every element, as a store to z might alias it): 67
/// instructions per linear sum of 8 and 458 per linear combination of 6 vectors of 8, on the seed
/// loop 20 000 of the one (the Nordsieck predictions) and 3 000 of the other (CVodeGetDky, at
/// every output) per run. At compile-time length the loops unroll.
inline constexpr int kMaxFixedLength = 12;

/// Calls body(std::integral_constant<int, n>{}) when 1 ≤ n ≤ kMaxFixedLength; false otherwise.
template <class Body>
bool with_fixed_length(sunindextype n, Body&& body) {
  bool done = false;
  [&]<int... I>(std::integer_sequence<int, I...>) {
    static_cast<void>(((n == I + 1 ? (body(std::integral_constant<int, I + 1>{}), done = true) : false) || ...));
  }(std::make_integer_sequence<int, kMaxFixedLength>{});
  return done;
}

/// z = a·x + b·y over n elements (n a compile-time constant or not).
template <class Length>
void linear_sum_n(Length n, sunrealtype a, const sunrealtype* xd, sunrealtype b, const sunrealtype* yd, sunrealtype* zd) {
  if (a == 1.0) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + b * yd[i];
  } else if (b == 1.0) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + yd[i];
  } else {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

inline void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  if (!with_fixed_length(n, [&](auto fixed_n) { linear_sum_n(fixed_n, a, xd, b, yd, zd); })) {
    linear_sum_n(n, a, xd, b, yd, zd);
  }
}

inline void constant(sunrealtype c, N_Vector z) {
  const sunindextype n = length(z);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = c;
}

inline void product(N_Vector x, N_Vector y, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

inline void quotient(N_Vector x, N_Vector y, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

inline void scale(sunrealtype c, N_Vector x, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  const auto body = [&](auto len) {
    for (sunindextype i = 0; i < len; ++i) zd[i] = c * xd[i];
  };
  if (!with_fixed_length(n, body)) body(n);
}

inline void absolute(N_Vector x, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = std::abs(xd[i]);
}

inline void inverse(N_Vector x, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

inline void add_constant(N_Vector x, sunrealtype b, N_Vector z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

inline sunrealtype weighted_square_sum(N_Vector x, N_Vector w) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  const sunrealtype* wd = data(w);
  sunrealtype sum = 0.0;
  for (sunindextype i = 0; i < n; ++i) {
    const sunrealtype p = xd[i] * wd[i];
    sum += p * p;
  }
  return sum;
}

inline sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  return std::sqrt(weighted_square_sum(x, w) / static_cast<sunrealtype>(length(x)));
}

inline sunrealtype max_norm(N_Vector x) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  sunrealtype largest = 0.0;
  for (sunindextype i = 0; i < n; ++i) largest = std::fmax(largest, std::abs(xd[i]));
  return largest;
}

/// z = Σ_k c_k X_k for vectors of compile-time length N, summed vector by vector into a local
/// buffer (so z may alias any X_k) and copied to z at the end; each element gets
/// (((c_0 x_0 + c_1 x_1) + c_2 x_2) + …), the order of the general loop below.
template <int N>
void linear_combination_fixed(int nvec, const sunrealtype* c, N_Vector* X, sunrealtype* zd) {
  sunrealtype sum[N];
  const sunrealtype* x0 = data(X[0]);
  for (int i = 0; i < N; ++i) sum[i] = c[0] * x0[i];
  for (int k = 1; k < nvec; ++k) {
    const sunrealtype* xk = data(X[k]);
    const sunrealtype ck = c[k];
    for (int i = 0; i < N; ++i) sum[i] += ck * xk[i];
  }
  for (int i = 0; i < N; ++i) zd[i] = sum[i];
}

inline int linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  const sunindextype n = length(z);
  sunrealtype* zd = data(z);
  if (with_fixed_length(n, [&](auto fixed_n) { linear_combination_fixed<decltype(fixed_n)::value>(nvec, c, X, zd); })) return 0;
  const sunrealtype* x0 = data(X[0]);
  for (sunindextype i = 0; i < n; ++i) {
    sunrealtype s = c[0] * x0[i];
    for (int k = 1; k < nvec; ++k) s += c[k] * data(X[k])[i];
    zd[i] = s;
  }
  return 0;
}

inline int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunindextype n = length(x);
  const sunrealtype* xd = data(x);
  const auto body = [&](auto len) {
    for (int k = 0; k < nvec; ++k) {
      const sunrealtype* yd = data(Y[k]);
      sunrealtype* zd = data(Z[k]);
      const sunrealtype ak = a[k];
      for (sunindextype i = 0; i < len; ++i) zd[i] = ak * xd[i] + yd[i];
    }
  };
  if (!with_fixed_length(n, body)) body(n);
  return 0;
}

}  // namespace serial_kernels

/// Installs the kernels above into the ops table of serial vector v (and so of its clones).
inline void use_compiled_serial_kernels(N_Vector v) {
  namespace k = serial_kernels;
  N_Vector_Ops ops = v->ops;
  ops->nvlinearsum = &k::linear_sum;
  ops->nvconst = &k::constant;
  ops->nvprod = &k::product;
  ops->nvdiv = &k::quotient;
  ops->nvscale = &k::scale;
  ops->nvabs = &k::absolute;
  ops->nvinv = &k::inverse;
  ops->nvaddconst = &k::add_constant;
  ops->nvwrmsnorm = &k::wrms_norm;
  ops->nvwsqrsumlocal = &k::weighted_square_sum;
  ops->nvmaxnorm = &k::max_norm;
  ops->nvmaxnormlocal = &k::max_norm;
  ops->nvlinearcombination = &k::linear_combination;
  ops->nvscaleaddmulti = &k::scale_add_multi;
}

}  // namespace aero::solvers::sundials

// RAII holders for the SUNDIALS 6 C objects the CVODE back end uses.
//
// Every SUNDIALS object is created through one of the factories below and owned by a
// `std::unique_ptr` whose deleter calls the matching SUNDIALS destructor, so nothing leaks when
// an exception (for instance one rethrown from a user's right-hand side) unwinds the stack. The
// factories throw std::bad_alloc when SUNDIALS returns NULL. Private to solvers/cvode/: this is the
// only header that includes SUNDIALS, and no public header includes it.
//
// Lifetime rule: a `Context` must outlive every object created with it. Declare the context
// first and the CVODE memory last, so destruction runs in the reverse (correct) order.
#pragma once

#include "compiled_dense_solver.hpp"
#include "serial_kernels.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cstdlib>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace aero::solvers::sundials {

/// Owns a SUNContext (SUNContext_Create / SUNContext_Free). Neither copyable nor movable: the
/// objects created with it keep its raw handle.
class Context {
 public:
  Context() {
    if (SUNContext_Create(nullptr, &context_) != 0 || context_ == nullptr) {
      throw std::runtime_error("SUNContext_Create failed");
    }
  }
  ~Context() { SUNContext_Free(&context_); }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  Context(Context&&) = delete;
  Context& operator=(Context&&) = delete;

  [[nodiscard]] SUNContext get() const { return context_; }

 private:
  SUNContext context_{nullptr};
};

struct NVectorDeleter {
  void operator()(N_Vector v) const noexcept { N_VDestroy(v); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix a) const noexcept { SUNMatDestroy(a); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver ls) const noexcept { SUNLinSolFree(ls); }
};
struct CvodeMemoryDeleter {
  void operator()(void* cvode_mem) const noexcept { CVodeFree(&cvode_mem); }
};

using NVectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, NVectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using CvodeMemoryPtr = std::unique_ptr<void, CvodeMemoryDeleter>;

namespace detail {
template <typename Pointer>
Pointer require_allocated(Pointer p) {
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace detail

/// Serial N_Vector of length n (uninitialised contents).
/// The vector has SUNDIALS' fused operations enabled (N_VEnableFusedOps_Serial), as have the
/// vectors CVODE clones from it: N_VLinearCombination and N_VScaleAddMulti, which CVODE uses to
/// predict, interpolate (CVodeGetDky) and rescale its Nordsieck history, then run as one loop
/// instead of one N_VLinearSum call per history vector — the same multiplications and additions in
/// the same order (results bit-identical), a fraction of the calls. The hot-path operations are
/// then replaced by compiled ones (serial_kernels.hpp).
inline NVectorPtr make_serial_vector(sunindextype n, const Context& context) {
  NVectorPtr v = detail::require_allocated(NVectorPtr(N_VNew_Serial(n, context.get())));
  if (N_VEnableFusedOps_Serial(v.get(), SUNTRUE) != 0) throw std::runtime_error("N_VEnableFusedOps_Serial failed");
  use_compiled_serial_kernels(v.get());
  return v;
}

/// Dense rows×cols SUNMatrix, column-major storage (SUNDenseMatrix_Data).
inline MatrixPtr make_dense_matrix(sunindextype rows, sunindextype cols, const Context& context) {
  return detail::require_allocated(MatrixPtr(SUNDenseMatrix(rows, cols, context.get())));
}

/// Dense direct (LU) linear solver for template vector y and matrix a: the compiled fixed-size
/// one (compiled_dense_solver.hpp) for up to kMaxCompiledDenseSize states, SUNLinSol_Dense beyond.
inline LinearSolverPtr make_dense_linear_solver(const NVectorPtr& y, const MatrixPtr& a, const Context& context) {
  if (SUNLinearSolver compiled = new_compiled_dense_solver(N_VGetLength(y.get()), context.get())) {
    return LinearSolverPtr(compiled);
  }
  return detail::require_allocated(LinearSolverPtr(SUNLinSol_Dense(y.get(), a.get(), context.get())));
}

/// CVODE memory for linear multistep method `lmm` (CV_BDF or CV_ADAMS).
inline CvodeMemoryPtr make_cvode_memory(int lmm, const Context& context) {
  return detail::require_allocated(CvodeMemoryPtr(CVodeCreate(lmm, context.get())));
}

/// The symbolic name of a CVODE return flag, e.g. "CV_TOO_MUCH_WORK" for -1.
/// (CVodeGetReturnFlagName returns a malloc'd string; the caller must free it.)
inline std::string return_flag_name(int flag) {
  struct FreeDeleter {
    void operator()(char* p) const noexcept { std::free(p); }
  };
  const std::unique_ptr<char, FreeDeleter> name(CVodeGetReturnFlagName(flag));
  return name ? std::string(name.get()) : std::string("CVODE flag ") + std::to_string(flag);
}

}  // namespace aero::solvers::sundials

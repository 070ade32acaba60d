// CVODE and ARKODE behind the Integrator interface: what the two solvers do
// alike is written once, over a table of the functions each offers with the
// same signature. Every SUNDIALS call is checked; a failure names the call
// and the simulated time. Callbacks are noexcept and turn exceptions into a
// non-zero status.
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <fmt/format.h>

#include <algorithm>
#include <iterator>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "base/errors.hpp"
#include "plant/sundials_integrators.hpp"

namespace arcmas {

namespace {

void check_flag(int flag, const char* call, double t) {
  if (flag < 0) throw RunError(fmt::format("{} failed with flag {} at t = {} s", call, flag, t));
}

template <class T>
T* check_ptr(T* p, const char* call) {
  if (!p) throw RunError(fmt::format("{} returned NULL", call));
  return p;
}

struct Callbacks {
  OdeSystem* system;
  std::string error;             // the message of an exception caught in a callback
  std::vector<double> jacobian;  // row-major size() x size(), sized before the run
};

// SUNDIALS' own messages go into our error instead of to stderr.
void error_cb(int, const char* module, const char* function, char* message, void* user) noexcept {
  auto* cb = static_cast<Callbacks*>(user);
  try {
    if (cb->error.empty())
      cb->error = fmt::format("{} {}: {}", module ? module : "", function ? function : "", message ? message : "");
  } catch (...) {
  }
}

int rhs_cb(sunrealtype t, N_Vector y, N_Vector ydot, void* user) noexcept {
  auto* cb = static_cast<Callbacks*>(user);
  try {
    cb->system->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    return 0;
  } catch (const std::exception& e) {
    cb->error = e.what();
  } catch (...) {
    cb->error = "unknown exception in the right-hand side";
  }
  return -1;
}

int jac_cb(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector,
           N_Vector) noexcept {
  auto* cb = static_cast<Callbacks*>(user);
  try {
    const auto n = static_cast<sunindextype>(cb->system->size());
    std::vector<double>& row_major = cb->jacobian;
    std::fill(row_major.begin(), row_major.end(), 0.0);
    cb->system->jacobian(t, N_VGetArrayPointer(y), row_major.data());
    for (sunindextype i = 0; i < n; ++i)
      for (sunindextype j = 0; j < n; ++j) SM_ELEMENT_D(J, i, j) = row_major[static_cast<std::size_t>(i * n + j)];
    return 0;
  } catch (const std::exception& e) {
    cb->error = e.what();
  } catch (...) {
    cb->error = "unknown exception in the Jacobian";
  }
  return -1;
}

// The system's root functions (a plant's event indicators), for CVODE's and
// ARKODE's own root-finding.
int root_cb(sunrealtype t, N_Vector y, sunrealtype* g, void* user) noexcept {
  auto* cb = static_cast<Callbacks*>(user);
  try {
    cb->system->roots(t, N_VGetArrayPointer(y), g);
    return 0;
  } catch (const std::exception& e) {
    cb->error = e.what();
  } catch (...) {
    cb->error = "unknown exception in the event indicators";
  }
  return -1;
}

// One SUNDIALS function and the name its errors quote.
template <class F>
struct SunCall {
  F* f;
  const char* name;
};
#define ARCMAS_SUN_CALL(fn) \
  { &fn, #fn }

// The two solvers' callback types are the same C types under two names.
using ErrHandlerFn = void (*)(int, const char*, const char*, char*, void*);
using RootFn = int (*)(sunrealtype, N_Vector, sunrealtype*, void*);
static_assert(std::is_same_v<ErrHandlerFn, CVErrHandlerFn> && std::is_same_v<ErrHandlerFn, ARKErrHandlerFn>);
static_assert(std::is_same_v<RootFn, CVRootFn> && std::is_same_v<RootFn, ARKRootFn>);

// The functions CVODE and ARKODE's ERKStep both offer with the same
// signature, and the return values and tasks they share in meaning.
struct SolverCalls {
  SunCall<int(void*, void*)> set_user_data;
  SunCall<int(void*, ErrHandlerFn, void*)> set_err_handler_fn;
  SunCall<int(void*, long)> set_max_num_steps;
  SunCall<int(void*, int, RootFn)> root_init;
  SunCall<int(void*, sunrealtype, sunrealtype)> ss_tolerances;
  SunCall<int(void*, sunrealtype)> set_max_step;
  SunCall<int(void*, sunrealtype)> set_init_step;
  SunCall<int(void*, sunrealtype*)> get_current_step;
  SunCall<int(void*, sunrealtype)> set_stop_time;
  SunCall<int(void*, sunrealtype, N_Vector, sunrealtype*, int)> evolve;
  SunCall<int(void*, long*)> get_num_rhs_evals;
  SunCall<int(void*, long*)> get_num_steps;
  int success, root_return, tstop_return;  // return values
  int normal, one_step;                    // tasks
};

const SolverCalls cvode_calls{
    .set_user_data = ARCMAS_SUN_CALL(CVodeSetUserData),
    .set_err_handler_fn = ARCMAS_SUN_CALL(CVodeSetErrHandlerFn),
    .set_max_num_steps = ARCMAS_SUN_CALL(CVodeSetMaxNumSteps),
    .root_init = ARCMAS_SUN_CALL(CVodeRootInit),
    .ss_tolerances = ARCMAS_SUN_CALL(CVodeSStolerances),
    .set_max_step = ARCMAS_SUN_CALL(CVodeSetMaxStep),
    .set_init_step = ARCMAS_SUN_CALL(CVodeSetInitStep),
    .get_current_step = ARCMAS_SUN_CALL(CVodeGetCurrentStep),
    .set_stop_time = ARCMAS_SUN_CALL(CVodeSetStopTime),
    .evolve = ARCMAS_SUN_CALL(CVode),
    .get_num_rhs_evals = ARCMAS_SUN_CALL(CVodeGetNumRhsEvals),
    .get_num_steps = ARCMAS_SUN_CALL(CVodeGetNumSteps),
    .success = CV_SUCCESS,
    .root_return = CV_ROOT_RETURN,
    .tstop_return = CV_TSTOP_RETURN,
    .normal = CV_NORMAL,
    .one_step = CV_ONE_STEP,
};

const SolverCalls erkstep_calls{
    .set_user_data = ARCMAS_SUN_CALL(ERKStepSetUserData),
    .set_err_handler_fn = ARCMAS_SUN_CALL(ERKStepSetErrHandlerFn),
    .set_max_num_steps = ARCMAS_SUN_CALL(ERKStepSetMaxNumSteps),
    .root_init = ARCMAS_SUN_CALL(ERKStepRootInit),
    .ss_tolerances = ARCMAS_SUN_CALL(ERKStepSStolerances),
    .set_max_step = ARCMAS_SUN_CALL(ERKStepSetMaxStep),
    .set_init_step = ARCMAS_SUN_CALL(ERKStepSetInitStep),
    .get_current_step = ARCMAS_SUN_CALL(ERKStepGetCurrentStep),
    .set_stop_time = ARCMAS_SUN_CALL(ERKStepSetStopTime),
    .evolve = ARCMAS_SUN_CALL(ERKStepEvolve),
    .get_num_rhs_evals = ARCMAS_SUN_CALL(ERKStepGetNumRhsEvals),
    .get_num_steps = ARCMAS_SUN_CALL(ERKStepGetNumSteps),
    .success = ARK_SUCCESS,
    .root_return = ARK_ROOT_RETURN,
    .tstop_return = ARK_TSTOP_RETURN,
    .normal = ARK_NORMAL,
    .one_step = ARK_ONE_STEP,
};

#undef ARCMAS_SUN_CALL

// RAII for the SUNDIALS objects shared by the solvers, and what the two
// solvers do alike through their SolverCalls. The solver's memory mem_ is
// the derived class's to create and free. With @p fused, the state vector
// (and every vector a solver clones from it) uses the fused vector
// operations: one pass over the data for a linear combination.
class SundialsBase : public Integrator {
 protected:
  SundialsBase(const SolverCalls& calls, OdeSystem& system, const double* x0, bool fused = false)
      : calls_(calls), cb_{&system, {}, std::vector<double>(system.size() * system.size(), 0.0)} {
    check_flag(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create", 0.0);
    y_ = check_ptr(N_VNew_Serial(static_cast<sunindextype>(system.size()), ctx_), "N_VNew_Serial");
    if (fused) check_flag(N_VEnableFusedOps_Serial(y_, SUNTRUE), "N_VEnableFusedOps_Serial", 0.0);
    copy_in(x0);
  }
  ~SundialsBase() override {
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }
  void copy_in(const double* x) {
    double* d = N_VGetArrayPointer(y_);
    for (std::size_t i = 0; i < cb_.system->size(); ++i) d[i] = x[i];
  }
  void copy_out(double* x) const {
    const double* d = N_VGetArrayPointer(y_);
    for (std::size_t i = 0; i < cb_.system->size(); ++i) x[i] = d[i];
  }
  void check(int flag, const char* call, double t) {
    if (flag < 0 && !cb_.error.empty())
      throw RunError(fmt::format("{} failed with flag {} at t = {} s: {}", call, flag, t, cb_.error));
    check_flag(flag, call, t);
  }
  /** @p fn on the solver's memory with @p args, checked; @p t is the time
   *  an error names. */
  template <class F, class... A>
  int call(double t, const SunCall<F>& fn, A... args) {
    const int flag = fn.f(mem_, args...);
    check(flag, fn.name, t);
    return flag;
  }

  // Set-up steps of the same shape in both solvers.
  void attach_callbacks(double t0) {
    call(t0, calls_.set_user_data, static_cast<void*>(&cb_));
    call(t0, calls_.set_err_handler_fn, error_cb, static_cast<void*>(&cb_));
  }
  void init_roots(double t0) { call(t0, calls_.root_init, static_cast<int>(cb_.system->root_count()), root_cb); }
  void set_step_bounds(const SolverConfig& c, double t0) {
    if (c.max_step_s > 0) call(t0, calls_.set_max_step, c.max_step_s);
    fixed_initial_step_ = c.initial_step_s > 0;
    if (fixed_initial_step_) call(t0, calls_.set_init_step, c.initial_step_s);
  }
  /** Before a re-init, which resets the solver's counters: keep the run
   *  totals, and restart with the last step size unless the user fixed an
   *  initial step (the solution is smooth across an input jump, only its
   *  derivative is not). */
  void keep_totals_and_warm_start(double t) {
    base_ = stats();
    sunrealtype h_last = 0;
    if (!fixed_initial_step_ && calls_.get_current_step.f(mem_, &h_last) == calls_.success && h_last > 0)
      call(t, calls_.set_init_step, h_last);
  }
  /** The rhs and step counts since the last re-init. */
  void count(long& rhs_evals, long& steps) const {
    check_flag(calls_.get_num_rhs_evals.f(mem_, &rhs_evals), calls_.get_num_rhs_evals.name, 0.0);
    check_flag(calls_.get_num_steps.f(mem_, &steps), calls_.get_num_steps.name, 0.0);
  }

 public:
  void advance(double t_out, double* x) override {
    cb_.error.clear();  // a warning of an earlier call is not this call's reason
    call(t_out, calls_.set_stop_time, t_out);
    sunrealtype t_ret = 0;
    int flag = calls_.root_return;
    while (flag == calls_.root_return)  // roots asked for only through advance_to_root
      flag = call(t_out, calls_.evolve, t_out, y_, &t_ret, calls_.normal);
    copy_out(x);
  }
  double step_toward(double t_out, double* x, bool& root) override {
    cb_.error.clear();
    call(t_out, calls_.set_stop_time, t_out);
    sunrealtype t_ret = 0;
    const int flag = call(t_out, calls_.evolve, t_out, y_, &t_ret, calls_.one_step);
    copy_out(x);
    root = flag == calls_.root_return;
    return flag == calls_.tstop_return ? t_out : static_cast<double>(t_ret);
  }
  double advance_to_root(double t_out, double* x, bool& root) override {
    cb_.error.clear();
    call(t_out, calls_.set_stop_time, t_out);
    sunrealtype t_ret = 0;
    const int flag = call(t_out, calls_.evolve, t_out, y_, &t_ret, calls_.normal);
    copy_out(x);
    root = flag == calls_.root_return;
    return root ? t_ret : t_out;
  }

 protected:
  const SolverCalls& calls_;
  SUNContext ctx_{nullptr};
  N_Vector y_{nullptr};
  void* mem_{nullptr};
  Callbacks cb_;
  SolverStats base_;  // counters summed over the segments before the last re-init
  bool fixed_initial_step_{false};
};

class CvodeIntegrator final : public SundialsBase {
 public:
  CvodeIntegrator(const SolverConfig& c, OdeSystem& system, double t0, const double* x0)
      : SundialsBase(cvode_calls, system, x0) {
    try {
      setup(c, system, t0);
    } catch (...) {
      release();  // the destructor does not run for a half-built object
      throw;
    }
  }
  ~CvodeIntegrator() override { release(); }

 private:
  void setup(const SolverConfig& c, OdeSystem& system, double t0) {
    mem_ = check_ptr(CVodeCreate(CV_BDF, ctx_), "CVodeCreate");
    check(CVodeInit(mem_, rhs_cb, t0, y_), "CVodeInit", t0);
    attach_callbacks(t0);
    call(t0, calls_.ss_tolerances, c.rtol, c.atol);
    const auto n = static_cast<sunindextype>(system.size());
    A_ = check_ptr(SUNDenseMatrix(n, n, ctx_), "SUNDenseMatrix");
    ls_ = check_ptr(SUNLinSol_Dense(y_, A_, ctx_), "SUNLinSol_Dense");
    check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver", t0);
    if (system.has_jacobian()) check(CVodeSetJacFn(mem_, jac_cb), "CVodeSetJacFn", t0);
    set_step_bounds(c, t0);
    call(t0, calls_.set_max_num_steps, 100000L);
    // Root-finding is kept across CVodeReInit.
    if (system.root_count() > 0) init_roots(t0);
  }
  void release() noexcept {
    if (mem_) CVodeFree(&mem_);
    if (ls_) SUNLinSolFree(ls_);
    if (A_) SUNMatDestroy(A_);
    mem_ = nullptr;
    ls_ = nullptr;
    A_ = nullptr;
  }

 public:
  void reinit(double t, const double* x) override {
    keep_totals_and_warm_start(t);
    copy_in(x);
    check(CVodeReInit(mem_, t, y_), "CVodeReInit", t);
  }
  bool finds_roots() const override { return cb_.system->root_count() > 0; }
  SolverStats stats() const override {
    long nf = 0, nj = 0, ns = 0;
    count(nf, ns);
    check_flag(CVodeGetNumJacEvals(mem_, &nj), "CVodeGetNumJacEvals", 0.0);
    return {base_.rhs_evals + nf, base_.jac_evals + nj, base_.steps + ns};
  }

 private:
  SUNMatrix A_{nullptr};
  SUNLinearSolver ls_{nullptr};
};

// ERKStep: adaptive, or with @p fixed a fixed step c.step_s with the table
// c.tableau and fused vector operations (no error control, no step-size
// history). A fixed-step stepper keeps the right-hand side at the end of its
// last step for the next one; after an input change that value is stale,
// so reinit resets it.
class ArkodeErkIntegrator final : public SundialsBase {
 public:
  ArkodeErkIntegrator(const SolverConfig& c, OdeSystem& system, double t0, const double* x0, bool fixed)
      : SundialsBase(erkstep_calls, system, x0, fixed), fixed_(fixed) {
    try {
      setup(c, t0);
    } catch (...) {
      if (mem_) ERKStepFree(&mem_);
      throw;
    }
  }
  ~ArkodeErkIntegrator() override {
    if (mem_) ERKStepFree(&mem_);
  }

 private:
  void setup(const SolverConfig& c, double t0) {
    if (fixed_ && !(c.step_s > 0))
      throw RunError(fmt::format("arkode_erk_fixed: the step must be > 0, got {} s", c.step_s));
    mem_ = check_ptr(ERKStepCreate(rhs_cb, t0, y_, ctx_), "ERKStepCreate");
    attach_callbacks(t0);
    call(t0, calls_.set_max_num_steps, 100000L);
    // With a fixed step the event integrator bisects instead (the same
    // method as for rk4), so both fixed-step methods locate events alike.
    roots_ = !fixed_ && cb_.system->root_count() > 0;
    if (roots_) init_roots(t0);
    if (fixed_) {
      if (c.tableau.empty())
        check(ERKStepSetOrder(mem_, 4), "ERKStepSetOrder", t0);
      else
        check(ERKStepSetTableName(mem_, c.tableau.c_str()), "ERKStepSetTableName", t0);
      check(ERKStepSetFixedStep(mem_, c.step_s), "ERKStepSetFixedStep", t0);
      return;
    }
    call(t0, calls_.ss_tolerances, c.rtol, c.atol);
    set_step_bounds(c, t0);
  }

 public:
  void reinit(double t, const double* x) override {
    copy_in(x);
    if (fixed_) {
      check(ERKStepReset(mem_, t, y_), "ERKStepReset", t);  // keeps the counters
      return;
    }
    keep_totals_and_warm_start(t);
    check(ERKStepReInit(mem_, rhs_cb, t, y_), "ERKStepReInit", t);
  }
  bool finds_roots() const override { return roots_; }
  double step_toward(double t_out, double* x, bool& root) override {
    if (fixed_) return Integrator::step_toward(t_out, x, root);
    return SundialsBase::step_toward(t_out, x, root);
  }
  double advance_to_root(double t_out, double* x, bool& root) override {
    if (!roots_) return Integrator::advance_to_root(t_out, x, root);
    return SundialsBase::advance_to_root(t_out, x, root);
  }
  SolverStats stats() const override {
    long nf = 0, ns = 0;
    count(nf, ns);
    return {base_.rhs_evals + nf, 0, base_.steps + ns};
  }

 private:
  const bool fixed_;
  bool roots_{false};
};

}  // namespace

std::unique_ptr<Integrator> make_cvode_bdf(const SolverConfig& c, OdeSystem& system, double t0, const double* x0) {
  return std::make_unique<CvodeIntegrator>(c, system, t0, x0);
}

std::unique_ptr<Integrator> make_arkode_erk(const SolverConfig& c, OdeSystem& system, double t0, const double* x0) {
  return std::make_unique<ArkodeErkIntegrator>(c, system, t0, x0, false);
}

std::unique_ptr<Integrator> make_arkode_erk_fixed(const SolverConfig& c, OdeSystem& system, double t0,
                                                  const double* x0) {
  return std::make_unique<ArkodeErkIntegrator>(c, system, t0, x0, true);
}

}  // namespace arcmas

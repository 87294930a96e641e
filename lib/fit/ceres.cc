// lugrefit — the Ceres backend of the bounded least-squares problem
// (fit/lsq.h): Levenberg–Marquardt, trust region, dense QR, analytic
// Jacobian from the C callback.
//
// This is the only C++ file of the library.  It is built as a module of its
// own, lugrefit-ceres.so (core/module.h), so that only what fits loads
// Ceres and its dependencies; its C face is the table lf_module_table at the
// end (fit/lsq.c's lf_lsq_ceres calls through it).  No exception escapes it.
//
// Quiet operation.  Ceres logs through glog, and glog writes to stderr
// (preceded by "WARNING: Logging before InitGoogleLogging() is written to
// STDERR") whenever a message at or above FLAGS_minloglevel is emitted.  We
// do not call google::InitGoogleLogging (a host program that uses glog
// would then abort with "called InitGoogleLogging() twice") and we do not
// change any glog flag (that would change the host's logging).  Instead we
// keep Ceres away from every path that logs:
//   - num_threads is bounded by the hardware concurrency (Ceres warns
//     beyond it);
//   - logging_type = SILENT and minimizer_progress_to_stdout = false: the
//     minimizer's per-iteration and "step failed to evaluate" messages are
//     off (they are guarded by !is_silent);
//   - the options and the problem (sizes, bounds, start inside the bounds)
//     are checked here before Solve (Solve would LOG(ERROR) "Terminating");
//   - the start point is evaluated here first, so Ceres' iteration zero
//     cannot fail (it would LOG(ERROR));
//   - non-finite residuals or Jacobian entries are caught here and treated
//     as a rejected point (Ceres' own check LOG(WARNING)s a long report), and
//     so is a Σ r² above kMaxSsr (it overflows the line search, which logs);
//   - a failure of the Jacobian evaluation at an accepted point (a fatal
//     callback, or a callback that rejects the Jacobian) would be fatal for
//     Ceres and LOG(ERROR); there we return a finite placeholder (one huge
//     residual, zero Jacobian, so Ceres never takes that point as its best)
//     and stop the solver from the iteration callback at the end of that
//     same iteration.
// tests/test_lsq.c captures stdout and stderr around solves that take each
// of these paths and checks that nothing was written.
//
// Threads.  The problem has one residual block, so Ceres calls Evaluate
// from one thread at a time; opt->threads only reaches Ceres' linear
// algebra.  The mutable state below needs no locking.
#include "fit/lsq.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <thread>
#include <vector>

namespace {

// A Σ r² above this is treated as a rejected point, like a non-finite one:
// such costs overflow the cubic interpolation of Ceres' projected line
// search (which then logs "Unable to find the critical points..." at
// Σ r² ~ 1e280), and no fit can mean them.  The NLopt backend uses the same
// limit.
constexpr double kMaxSsr = 1e200;

// The cost of the placeholder evaluation (½ (1e150)²), far above any real
// cost.
constexpr double kPlaceholderCost = 1e299;

// Why the run was stopped from inside (beyond Ceres' own reasons).
enum class Stop { none, fatal, jacobian_rejected };

class LsqCost final : public ceres::CostFunction {
 public:
  // start: where Ceres' iteration zero evaluates the Jacobian.
  LsqCost(const lf_lsq_problem* pb, const double* start)
      : pb_(pb), last_u_(start, start + pb->nu) {
    set_num_residuals(static_cast<int>(pb->nres));
    mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(pb->nu));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* u = parameters[0];
    double* J = (jacobians != nullptr) ? jacobians[0] : nullptr;

    if (stop_ != Stop::none)  // wind down without calling back
      return (J != nullptr && at_accepted(u)) ? placeholder(residuals, J) : false;

    ++calls_;
    if (J != nullptr)
      ++jacobian_calls_;
    int rc = pb_->eval(pb_->ctx, u, residuals, J);
    if (rc == 0 && !all_finite(residuals, J))
      rc = 1;  // the callback missed a non-finite value: reject the point
    if (rc < 0) {
      stop_ = Stop::fatal;
      status_ = rc;
    }

    if (J == nullptr) {
      // Cost only (a trust-region candidate): a failure is a rejected
      // step for Ceres, which is what we want.
      last_ok_ = (rc == 0);
      if (last_ok_)
        std::memcpy(last_u_.data(), u, pb_->nu * sizeof *u);
      return rc == 0;
    }
    if (rc == 0)
      return true;
    // The Jacobian was asked for and the callback failed.  At the point
    // Ceres has just accepted (or the start) returning false would be fatal
    // for Ceres and logged: hand it the placeholder and stop at the end of
    // this iteration.  Elsewhere (the projected line search of a bounded
    // problem evaluates gradients too) false is an ordinary failed trial,
    // which the line search meets by bisection.
    if (!at_accepted(u))
      return false;
    if (stop_ == Stop::none)
      stop_ = Stop::jacobian_rejected;
    return placeholder(residuals, J);
  }

  Stop stop() const { return stop_; }
  int status() const { return status_; }
  int calls() const { return calls_; }
  int jacobian_calls() const { return jacobian_calls_; }

 private:
  bool at_accepted(const double* u) const {
    return last_ok_ && std::memcmp(last_u_.data(), u, pb_->nu * sizeof *u) == 0;
  }

  bool all_finite(const double* r, const double* J) const {
    double ss = 0.0;
    for (size_t i = 0; i < pb_->nres; i++)
      ss += r[i] * r[i];
    if (!(ss <= kMaxSsr))  // also false for NaN
      return false;
    if (J != nullptr) {
      const size_t n = pb_->nres * pb_->nu;
      for (size_t k = 0; k < n; k++)
        if (!std::isfinite(J[k]))
          return false;
    }
    return true;
  }

  // One huge finite residual (cost 5e299, far above any real cost) and a
  // zero Jacobian: Ceres accepts the evaluation, never records the point
  // as its best, and the iteration callback then stops the run.
  bool placeholder(double* r, double* J) const {
    if (r != nullptr) {
      std::fill(r, r + pb_->nres, 0.0);
      r[0] = 1e150;
    }
    if (J != nullptr)
      std::fill(J, J + pb_->nres * pb_->nu, 0.0);
    return r != nullptr || J != nullptr;
  }

  const lf_lsq_problem* pb_;
  // The point whose Jacobian Ceres asks for next if it accepts the step:
  // the last point whose cost-only evaluation succeeded (at first, the
  // start).
  mutable std::vector<double> last_u_;
  mutable bool last_ok_ = true;
  mutable Stop stop_ = Stop::none;
  mutable int status_ = 0;
  mutable int calls_ = 0;           // callback invocations
  mutable int jacobian_calls_ = 0;  // ... of which with J requested
};

// Stops the minimizer at the end of the iteration in which Evaluate asked
// for it.  A rejected Jacobian ends the run with the best point so far
// (USER_SUCCESS: Ceres copies its best point out); a fatal error aborts.
class StopCallback final : public ceres::IterationCallback {
 public:
  explicit StopCallback(const LsqCost* cost) : cost_(cost) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    switch (cost_->stop()) {
      case Stop::none:
        return ceres::SOLVER_CONTINUE;
      case Stop::jacobian_rejected:
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      case Stop::fatal:
        break;
    }
    return ceres::SOLVER_ABORT;
  }

 private:
  const LsqCost* cost_;
};

// Converged when the last `window` accepted steps together lowered the
// cost (½ Σ r²) by less than `variances` residual variances' worth
// (½·variances·Σ r²/dof at the current point).
class StallCallback final : public ceres::IterationCallback {
 public:
  StallCallback(double variances, int window, size_t dof)
      : variances_(variances), window_(window > 0 ? window : 1), dof_(dof > 0 ? dof : 1) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    if (!(variances_ > 0.0) || !it.step_is_successful || !std::isfinite(it.cost))
      return ceres::SOLVER_CONTINUE;
    costs_.push_back(it.cost);
    if (costs_.size() <= static_cast<size_t>(window_))
      return ceres::SOLVER_CONTINUE;
    const double fell = costs_[costs_.size() - 1 - window_] - it.cost;
    const double variance = 2.0 * it.cost / static_cast<double>(dof_);
    if (2.0 * fell < variances_ * variance) {
      stalled_ = true;
      fell_in_variances_ = 2.0 * fell / variance;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool stalled() const { return stalled_; }
  double fell_in_variances() const { return fell_in_variances_; }

 private:
  double variances_;
  int window_;
  size_t dof_;
  std::vector<double> costs_;
  bool stalled_ = false;
  double fell_in_variances_ = 0.0;
};

void summary_clear(lf_lsq_summary* s) {
  std::memset(s, 0, sizeof *s);
  s->initial_cost = NAN;
  s->final_cost = NAN;
}

int check_problem(const lf_lsq_problem* pb, const lf_lsq_options* opt, const double* u,
                  lf_error* err) {
  if (!pb || !opt || !u || !pb->eval)
    return lf_error_set(err, LF_EUSAGE, "Ceres: NULL argument");
  if (pb->nres == 0 || pb->nu == 0 || pb->nres > INT_MAX || pb->nu > INT_MAX ||
      pb->nu > SIZE_MAX / sizeof(double) / pb->nres)
    return lf_error_set(err, LF_EUSAGE,
                        "Ceres: bad problem size (%zu residuals, %zu variables)",
                        pb->nres, pb->nu);
  for (size_t j = 0; j < pb->nu; j++) {
    const double lo = pb->lo ? pb->lo[j] : -HUGE_VAL;
    const double hi = pb->hi ? pb->hi[j] : HUGE_VAL;
    if (std::isnan(lo) || std::isnan(hi) || !(lo <= hi))
      return lf_error_set(err, LF_EUSAGE,
                          "Ceres: variable %zu: bad bounds [%g, %g]", j, lo, hi);
    if (!std::isfinite(u[j]) || u[j] < lo || u[j] > hi)
      return lf_error_set(err, LF_EUSAGE,
                          "Ceres: variable %zu: the start %g is not within [%g, %g]",
                          j, u[j], lo, hi);
  }
  if (opt->max_iterations < 0 || !(opt->function_tolerance >= 0.0) ||
      !(opt->gradient_tolerance >= 0.0) || !(opt->parameter_tolerance >= 0.0) ||
      std::isnan(opt->max_seconds) || !(opt->stall_variances >= 0.0))
    return lf_error_set(err, LF_EUSAGE,
                        "Ceres: bad options (iterations %d, tolerances %g %g %g, "
                        "time %g)",
                        opt->max_iterations, opt->function_tolerance,
                        opt->gradient_tolerance, opt->parameter_tolerance, opt->max_seconds);
  return LF_OK;
}

int solve(const lf_lsq_problem* pb, const lf_lsq_options* opt, double* u,
          lf_lsq_summary* summary, lf_error* err) {
  const size_t nres = pb->nres, nu = pb->nu;

  // Iteration zero, done here so that Ceres cannot fail (and log) on it.
  {
    std::vector<double> r(nres), J(nres * nu);
    int rc = pb->eval(pb->ctx, u, r.data(), J.data());
    double ss = 0.0;
    for (double v : r)
      ss += v * v;
    bool ok = ss <= kMaxSsr;
    for (size_t k = 0; ok && k < J.size(); k++)
      ok = std::isfinite(J[k]);
    summary->evaluations = 1;
    summary->jacobian_evaluations = 1;
    if (rc < 0)
      return lf_error_set(err, LF_EINTERNAL,
                          "Ceres: the residual callback failed (%d) at the start point",
                          rc);
    if (rc > 0 || !ok)
      return lf_error_set(err, LF_EUSAGE,
                          "Ceres: the start point is unusable (the residual callback "
                          "%s)",
                          rc > 0 ? "rejected it"
                                 : "returned non-finite values, or a sum of squares > 1e200");
    summary->initial_cost = summary->final_cost = 0.5 * ss;
  }

  std::vector<double> x(u, u + nu);
  LsqCost cost(pb, u);
  StopCallback stop(&cost);
  StallCallback stall(opt->stall_variances, opt->stall_window, nres > nu ? nres - nu : 1);

  ceres::Problem::Options popt;
  popt.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  popt.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  problem.AddResidualBlock(&cost, nullptr, x.data());
  // Ceres wants lower < upper (Solve logs and fails on lower == upper): a
  // variable pinned by its bounds is held constant by a SubsetManifold.
  std::vector<int> fixed;
  for (size_t j = 0; j < nu; j++) {
    const int jj = static_cast<int>(j);
    if (pb->lo && pb->hi && pb->lo[j] == pb->hi[j]) {
      fixed.push_back(jj);
      continue;
    }
    if (pb->lo && std::isfinite(pb->lo[j]))
      problem.SetParameterLowerBound(x.data(), jj, pb->lo[j]);
    if (pb->hi && std::isfinite(pb->hi[j]))
      problem.SetParameterUpperBound(x.data(), jj, pb->hi[j]);
  }
  if (fixed.size() == nu) {  // nothing to solve for
    summary->converged = 1;
    std::snprintf(summary->message, sizeof summary->message,
                  "nothing to solve: every variable is fixed by its bounds");
    return LF_OK;
  }
  if (!fixed.empty())
    problem.SetManifold(x.data(), new ceres::SubsetManifold(static_cast<int>(nu), fixed));

  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.max_num_iterations = opt->max_iterations;
  so.function_tolerance = opt->function_tolerance;
  so.gradient_tolerance = opt->gradient_tolerance;
  so.parameter_tolerance = opt->parameter_tolerance;
  if (opt->max_seconds > 0.0)
    so.max_solver_time_in_seconds = opt->max_seconds;
  // Ceres logs a warning when asked for more threads than it can run
  // (std::thread::hardware_concurrency() for its C++ threads): bound here.
  {
    const unsigned hw = std::thread::hardware_concurrency();
    int threads = opt->threads > 1 ? opt->threads : 1;
    if (hw == 0)
      threads = 1;
    else if (static_cast<unsigned>(threads) > hw)
      threads = static_cast<int>(hw);
    so.num_threads = threads;
  }
  so.callbacks.push_back(&stop);
  so.callbacks.push_back(&stall);
  // Ceres then copies its best point into x after every iteration, so x is
  // the best point however the run ends (on FAILURE and USER_FAILURE Ceres
  // would otherwise leave the start in x).
  so.update_state_every_iteration = true;

  std::string why;
  if (!so.IsValid(&why))
    return lf_error_set(err, LF_EUSAGE, "Ceres: bad options: %s", why.c_str());

  ceres::Solver::Summary cs;
  ceres::Solve(so, &problem, &cs);

  // Iteration 0 is Ceres' evaluation of the start; count the steps.
  summary->iterations = (cs.num_successful_steps > 0 ? cs.num_successful_steps - 1 : 0) +
                        (cs.num_unsuccessful_steps > 0 ? cs.num_unsuccessful_steps : 0);
  // Callback invocations, ours at the start included (Ceres' own counts
  // leave out the trials it could not evaluate).
  summary->evaluations = cost.calls() + 1;
  summary->jacobian_evaluations = cost.jacobian_calls() + 1;
  summary->converged = cs.termination_type == ceres::CONVERGENCE || stall.stalled();
  // initial_cost stays ours (the same number unless the callback is not
  // deterministic).  final_cost: the lowest cost of an accepted step, i.e.
  // the cost at Ceres' best point x.  (Ceres' own final_cost is the lowest
  // cost of any iteration, a step rejected for too small a decrease
  // included, so it can be a hair below the cost at x.)
  for (const ceres::IterationSummary& it : cs.iterations)
    if (it.step_is_successful && it.cost < kPlaceholderCost && it.cost < summary->final_cost)
      summary->final_cost = it.cost;

  if (cost.stop() == Stop::fatal) {
    std::snprintf(summary->message, sizeof summary->message,
                  "stopped: the residual callback failed (%d)", cost.status());
    return lf_error_set(err, LF_EINTERNAL,
                        "Ceres: the residual callback failed (%d) after %d "
                        "iterations",
                        cost.status(), summary->iterations);
  }
  if (stall.stalled() && cost.stop() == Stop::none)
    std::snprintf(summary->message, sizeof summary->message,
                  "converged: the last %d steps lowered the sum of squares by %.2g residual "
                  "variances in all (below %g)",
                  opt->stall_window > 0 ? opt->stall_window : 1, stall.fell_in_variances(),
                  opt->stall_variances);
  else if (cost.stop() == Stop::jacobian_rejected)
    std::snprintf(summary->message, sizeof summary->message,
                  "stopped at the best point so far: the residual callback rejected the "
                  "Jacobian at an accepted point (%s)",
                  ceres::TerminationTypeToString(cs.termination_type));
  else
    std::snprintf(summary->message, sizeof summary->message, "%s (%s)", cs.message.c_str(),
                  ceres::TerminationTypeToString(cs.termination_type));

  // x is Ceres' best point (update_state_every_iteration), final_cost its
  // cost.
  std::memcpy(u, x.data(), nu * sizeof *u);
  return LF_OK;
}

}  // namespace

static int lsq_ceres(const lf_lsq_problem* pb, const lf_lsq_options* opt, double* u,
                     lf_lsq_summary* summary, lf_error* err) {
  lf_lsq_summary local;
  if (!summary)
    summary = &local;
  summary_clear(summary);
  lf_error_clear(err);
  try {
    int status = check_problem(pb, opt, u, err);
    if (status != LF_OK)
      return status;
    return solve(pb, opt, u, summary, err);
  } catch (const std::bad_alloc&) {
    return lf_error_set(err, LF_EINTERNAL, "Ceres: out of memory");
  } catch (const std::exception& e) {
    return lf_error_set(err, LF_EINTERNAL, "Ceres: %s", e.what());
  } catch (...) {
    return lf_error_set(err, LF_EINTERNAL, "Ceres: unknown C++ exception");
  }
}

// The module's one exported object (core/module.h).
extern "C" LF_MODULE_EXPORT const lf_lsq_ceres_module lf_module_table = {
    LF_MODULE_HEAD("ceres", lf_lsq_ceres_module), lsq_ceres};

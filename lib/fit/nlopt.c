/* lugrefit — the NLopt backend of the bounded least-squares problem
 * (fit/lsq.h): any NLopt algorithm by name on f(u) = Σ r², gradient 2·Jᵀr.
 * Built as the module lugrefit-nlopt.so (core/module.h): its face is the
 * table lf_module_table at the end, called by fit/lsq.c's lf_lsq_nlopt.
 *
 * Choices made here (the header leaves them open):
 *  - Names: case-insensitive, with or without the "NLOPT_" prefix, looked up
 *    with nlopt_algorithm_from_string (NLopt >= 2.7), so the list cannot
 *    drift from the installed NLopt.  Algorithms the installed NLopt was
 *    built without ("(NOT COMPILED)" in nlopt_algorithm_name: StoGO,
 *    LD_LBFGS_NOCEDAL, AGS on Debian) are a usage error.
 *  - Global algorithms (names starting with G: GN_, GD_, G_MLSL*) need
 *    finite bounds on every variable and a budget (max_evaluations > 0 or
 *    max_seconds > 0), else LF_EUSAGE.
 *  - Algorithms that run a local optimiser get one: LD_LBFGS for the
 *    derivative-based and generic ones (AUGLAG, AUGLAG_EQ, G_MLSL,
 *    G_MLSL_LDS, GD_MLSL*, LD_AUGLAG*), LN_BOBYQA for LN_AUGLAG*, LN_SBPLX
 *    for GN_MLSL*, with the same ftol_rel / xtol_rel.  (GN_MLSL* is global,
 *    so rejected points are HUGE_VAL, see below, which BOBYQA cannot take;
 *    with NLopt's default local optimiser, COBYLA, GN_MLSL_LDS ended 30 %
 *    off on Misra1a after 20000 evaluations; with SBPLX it is exact.)
 *  - Stopping: ftol_rel = function_tolerance, xtol_rel =
 *    parameter_tolerance, maxeval = max_evaluations (<= 0: none), maxtime =
 *    max_seconds (if > 0).  A global algorithm gets the budget only (its
 *    local optimiser, if any, gets the tolerances): DIRECT-L stopped on
 *    ftol_rel after 690 of 20000 evaluations on BoxBOD, 0.7 % from the
 *    optimum, because its iterations often improve nothing.
 *    max_iterations and gradient_tolerance have no NLopt counterpart and
 *    are ignored; threads too.
 *  - The callback contract: > 0 (or non-finite residuals / gradient, or
 *    Σ r² > 1e200, the Ceres backend's limit) makes
 *    the point "infinitely bad": f = HUGE_VAL with a zero gradient for the
 *    global (G*) and gradient-based algorithms, which back off from it; for
 *    the derivative-free local ones (LN_*) a finite penalty, 10 × the worst
 *    accepted f so far, instead — BOBYQA's quadratic model breaks on
 *    HUGE_VAL (it stopped at once, far from the optimum, in our tests),
 *    while a finite penalty only bends it.  (Globals keep HUGE_VAL: a finite
 *    penalty set early could undercut costs met later elsewhere in the box.)
 *    < 0 calls nlopt_force_stop (which also stops a running local
 *    optimiser) and the run returns LF_EINTERNAL with u unchanged.
 *  - The returned u is the best accepted point we saw (tracked here rather
 *    than trusting each algorithm), final_cost = ½ Σ r² there.  The
 *    callback only sees points inside the bounds (NLopt's DIRECT steps an
 *    ulp outside; such points are clamped).  The start is evaluated first:
 *    a local algorithm cannot start from a rejected point (LF_EUSAGE); a
 *    global one can (initial_cost is then INFINITY).
 *  - summary->converged = 1 when NLopt stopped on a tolerance (SUCCESS,
 *    STOPVAL_REACHED, FTOL_REACHED, XTOL_REACHED); 0 for MAXEVAL_REACHED /
 *    MAXTIME_REACHED (a budget ran out — the normal end of a global search,
 *    so a global run reports converged = 0; its best point is returned
 *    with LF_OK, to be polished by a local run), ROUNDOFF_LIMITED and
 *    FAILURE (LF_OK too: the best point so far is usable).  INVALID_ARGS is
 *    LF_EUSAGE, OUT_OF_MEMORY LF_EINTERNAL.  summary->iterations =
 *    evaluations (NLopt has no iteration count); message = the nlopt_result
 *    name and the algorithm.
 *  - Randomised algorithms (CRS2, MLSL, ISRES, ESCH, *_RAND) are seeded
 *    with a fixed seed (nlopt_srand, thread-local state in NLopt) on every
 *    run, so a fit is reproducible.  The options struct has no seed field.
 */
#include "fit/lsq.h"

#include <ctype.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <nlopt.h>

#define LSQ_NLOPT_SEED 5489UL /* the Mersenne Twister's reference seed */
/* A Σ r² above this is a rejected point, as in the Ceres backend. */
#define LSQ_MAX_SSR 1e200

typedef struct {
    const lf_lsq_problem *pb;
    nlopt_opt opt;  /* the outer optimiser, for nlopt_force_stop */
    double *r;      /* [nres] */
    double *J;      /* [nres*nu] */
    const double *lb, *ub; /* [nu] the bounds (±HUGE_VAL when none) */
    double *x;      /* [nu] the trial point, clamped into the bounds */
    double *best_u; /* [nu] the best accepted point */
    double best_f;  /* Σ r² there (HUGE_VAL: none yet) */
    double worst_f; /* the largest accepted Σ r² */
    int finite_penalty; /* rejected points get 10 × worst_f, not HUGE_VAL */
    int calls, jacobian_calls;
    int fatal;      /* the callback's status when it was < 0, else 0 */
} nl_state;

/* Σ r² of n values; not finite when one is not (or the sum overflows). */
static double sum_sq(const double *r, size_t n)
{
    double s = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        s += r[i] * r[i];
    return s;
}

static double nl_objective(unsigned n, const double *x, double *grad, void *data)
{
    nl_state *s = data;
    const lf_lsq_problem *pb = s->pb;
    const size_t nres = pb->nres, nu = pb->nu;
    size_t i, j;
    double f;
    int rc;

    if (s->fatal)
        goto reject;
    /* NLopt may step an ulp outside a bound (DIRECT does): the callback
     * only ever sees points inside the box. */
    for (j = 0; j < nu; j++)
        s->x[j] = fmin(fmax(x[j], s->lb[j]), s->ub[j]);
    x = s->x;
    s->calls++;
    if (grad)
        s->jacobian_calls++;
    rc = pb->eval(pb->ctx, x, s->r, grad ? s->J : NULL);
    if (rc < 0) {
        s->fatal = rc;
        nlopt_force_stop(s->opt);
        goto reject;
    }
    if (rc > 0)
        goto reject;
    f = sum_sq(s->r, nres);
    if (!(f <= LSQ_MAX_SSR)) /* also NaN */
        goto reject;
    if (grad) {
        for (j = 0; j < nu; j++)
            grad[j] = 0.0;
        for (i = 0; i < nres; i++) {
            const double *Ji = s->J + i * nu;
            const double ri2 = 2.0 * s->r[i];
            for (j = 0; j < nu; j++)
                grad[j] += Ji[j] * ri2;
        }
        for (j = 0; j < nu; j++)
            if (!isfinite(grad[j]))
                goto reject;
    }
    if (f > s->worst_f)
        s->worst_f = f;
    if (f < s->best_f) {
        s->best_f = f;
        memcpy(s->best_u, x, nu * sizeof *x);
    }
    return f;

reject:
    if (grad)
        memset(grad, 0, n * sizeof *grad);
    return s->finite_penalty ? (s->worst_f > 0.0 ? 10.0 * s->worst_f : 1.0) : HUGE_VAL;
}

/* The names of the algorithms this NLopt has, ", "-separated. */
static void nl_algorithm_list(char *buf, size_t size)
{
    size_t used = 0;
    int a;
    buf[0] = '\0';
    for (a = 0; a < NLOPT_NUM_ALGORITHMS && used + 1 < size; a++) {
        const char *name = nlopt_algorithm_name((nlopt_algorithm)a);
        int k;
        if (!name || strstr(name, "NOT COMPILED"))
            continue;
        k = snprintf(buf + used, size - used, "%s%s", used ? ", " : "",
                     nlopt_algorithm_to_string((nlopt_algorithm)a));
        if (k < 0)
            break;
        used += (size_t)k;
    }
}

static int nl_parse_algorithm(const char *name, nlopt_algorithm *alg, lf_error *err)
{
    char buf[64], list[768];
    const char *p = buf;
    size_t i, n;
    int a = -1;

    if (!name)
        return lf_error_set(err, LF_EUSAGE, "NLopt: no algorithm name");
    n = strlen(name);
    if (n < sizeof buf) {
        for (i = 0; i <= n; i++)
            buf[i] = (char)toupper((unsigned char)name[i]);
        if (strncmp(buf, "NLOPT_", 6) == 0)
            p = buf + 6;
        a = (int)nlopt_algorithm_from_string(p);
    }
    if (a < 0 || a >= NLOPT_NUM_ALGORITHMS) {
        nl_algorithm_list(list, sizeof list);
        return lf_error_set(err, LF_EUSAGE,
                            "unknown NLopt algorithm '%.64s' (this NLopt has: %s)", name, list);
    }
    if (strstr(nlopt_algorithm_name((nlopt_algorithm)a), "NOT COMPILED")) {
        nl_algorithm_list(list, sizeof list);
        return lf_error_set(err, LF_EUSAGE,
                            "NLopt algorithm '%s' is not compiled into this NLopt "
                            "(it has: %s)",
                            p, list);
    }
    *alg = (nlopt_algorithm)a;
    return LF_OK;
}

/* The local optimiser an algorithm runs, if it runs one. */
static int nl_local_algorithm(nlopt_algorithm a, nlopt_algorithm *local)
{
    switch (a) {
    case NLOPT_AUGLAG:
    case NLOPT_AUGLAG_EQ:
    case NLOPT_G_MLSL:
    case NLOPT_G_MLSL_LDS:
    case NLOPT_GD_MLSL:
    case NLOPT_GD_MLSL_LDS:
    case NLOPT_LD_AUGLAG:
    case NLOPT_LD_AUGLAG_EQ:
        *local = NLOPT_LD_LBFGS;
        return 1;
    case NLOPT_GN_MLSL:
    case NLOPT_GN_MLSL_LDS:
        *local = NLOPT_LN_SBPLX; /* copes with HUGE_VAL; see above */
        return 1;
    case NLOPT_LN_AUGLAG:
    case NLOPT_LN_AUGLAG_EQ:
        *local = NLOPT_LN_BOBYQA;
        return 1;
    default:
        return 0;
    }
}

static int nl_check(const lf_lsq_problem *pb, const lf_lsq_options *opt, const double *u,
                    const char *alg_name, int global, lf_error *err)
{
    size_t j;
    if (pb->nres == 0 || pb->nu == 0 || pb->nu > UINT_MAX ||
        pb->nu > SIZE_MAX / sizeof(double) / pb->nres)
        return lf_error_set(err, LF_EUSAGE,
                            "NLopt: bad problem size (%zu residuals, %zu variables)",
                            pb->nres, pb->nu);
    for (j = 0; j < pb->nu; j++) {
        const double lo = pb->lo ? pb->lo[j] : -HUGE_VAL;
        const double hi = pb->hi ? pb->hi[j] : HUGE_VAL;
        if (isnan(lo) || isnan(hi) || !(lo <= hi))
            return lf_error_set(err, LF_EUSAGE,
                                "NLopt: variable %zu: bad bounds [%g, %g]", j, lo, hi);
        if (global && !(isfinite(lo) && isfinite(hi)))
            return lf_error_set(err, LF_EUSAGE,
                                "NLopt %s is a global algorithm: it needs finite bounds, but "
                                "variable %zu has [%g, %g]",
                                alg_name, j, lo, hi);
        if (!isfinite(u[j]) || u[j] < lo || u[j] > hi)
            return lf_error_set(err, LF_EUSAGE,
                                "NLopt: variable %zu: the start %g is not within "
                                "[%g, %g]",
                                j, u[j], lo, hi);
    }
    if (isnan(opt->function_tolerance) || isnan(opt->parameter_tolerance) ||
        isnan(opt->max_seconds))
        return lf_error_set(err, LF_EUSAGE, "NLopt: NaN in the options");
    if (global && opt->max_evaluations <= 0 && !(opt->max_seconds > 0.0))
        return lf_error_set(err, LF_EUSAGE,
                            "NLopt %s is a global algorithm: it needs a budget "
                            "(max_evaluations or max_seconds)",
                            alg_name);
    return LF_OK;
}

static nlopt_result nl_set_stopping(nlopt_opt o, const lf_lsq_options *opt)
{
    nlopt_result res = nlopt_set_ftol_rel(o, opt->function_tolerance);
    if (res > 0)
        res = nlopt_set_xtol_rel(o, opt->parameter_tolerance);
    return res;
}

static int lsq_nlopt(const lf_lsq_problem *pb, const char *algorithm, const lf_lsq_options *opt,
                     double *u, lf_lsq_summary *summary, lf_error *err)
{
    lf_lsq_summary local_summary;
    nl_state st;
    nlopt_algorithm alg = NLOPT_LN_BOBYQA, local_alg = NLOPT_LN_BOBYQA;
    nlopt_opt o = NULL, lo = NULL;
    nlopt_result res;
    const char *alg_name;
    double *lb = NULL, *ub = NULL, *x = NULL;
    double minf = HUGE_VAL, f0;
    size_t j, nu;
    unsigned n;
    int status, global, rc;

    memset(&st, 0, sizeof st);
    if (!summary)
        summary = &local_summary;
    memset(summary, 0, sizeof *summary);
    summary->initial_cost = summary->final_cost = NAN;
    lf_error_clear(err);

    if (!pb || !opt || !u || !pb->eval)
        return lf_error_set(err, LF_EUSAGE, "NLopt: NULL argument");
    status = nl_parse_algorithm(algorithm, &alg, err);
    if (status != LF_OK)
        return status;
    alg_name = nlopt_algorithm_to_string(alg);
    global = alg_name[0] == 'G';
    status = nl_check(pb, opt, u, alg_name, global, err);
    if (status != LF_OK)
        return status;
    nu = pb->nu;
    n = (unsigned)nu;

    st.pb = pb;
    st.best_f = HUGE_VAL;
    st.r = malloc(pb->nres * sizeof *st.r);
    st.J = malloc(pb->nres * nu * sizeof *st.J);
    st.best_u = malloc(nu * sizeof *st.best_u);
    st.x = malloc(nu * sizeof *st.x);
    lb = malloc(nu * sizeof *lb);
    ub = malloc(nu * sizeof *ub);
    x = malloc(nu * sizeof *x);
    if (!st.r || !st.J || !st.best_u || !st.x || !lb || !ub || !x) {
        status = lf_error_set(err, LF_EINTERNAL, "NLopt: out of memory");
        goto fail;
    }
    for (j = 0; j < nu; j++) {
        lb[j] = pb->lo ? pb->lo[j] : -HUGE_VAL;
        ub[j] = pb->hi ? pb->hi[j] : HUGE_VAL;
        x[j] = u[j];
    }

    st.lb = lb;
    st.ub = ub;

    /* The start: its cost for the summary; a local search cannot start
     * from a point the model rejects. */
    st.calls = 1;
    summary->evaluations = 1;
    rc = pb->eval(pb->ctx, u, st.r, NULL);
    f0 = rc == 0 ? sum_sq(st.r, pb->nres) : HUGE_VAL;
    if (!(f0 <= LSQ_MAX_SSR))
        f0 = HUGE_VAL;
    if (rc < 0) {
        status = lf_error_set(err, LF_EINTERNAL,
                              "NLopt: the residual callback failed (%d) at the start "
                              "point",
                              rc);
        goto fail;
    }
    summary->initial_cost = summary->final_cost = 0.5 * f0;
    if (f0 == HUGE_VAL && !global) {
        status = lf_error_set(err, LF_EUSAGE,
                              "NLopt: the start point is unusable (the residual "
                              "callback %s)",
                              rc > 0 ? "rejected it"
                                     : "returned non-finite values, or a sum of squares > "
                                       "1e200");
        goto fail;
    }
    if (f0 < HUGE_VAL) {
        st.best_f = st.worst_f = f0;
        memcpy(st.best_u, u, nu * sizeof *u);
    }
    st.finite_penalty = strncmp(alg_name, "LN_", 3) == 0;

    o = nlopt_create(alg, n);
    if (!o) {
        status = lf_error_set(err, LF_EINTERNAL, "NLopt: nlopt_create(%s) failed",
                              alg_name);
        goto fail;
    }
    st.opt = o;
    res = nlopt_set_min_objective(o, nl_objective, &st);
    if (res > 0)
        res = nlopt_set_lower_bounds(o, lb);
    if (res > 0)
        res = nlopt_set_upper_bounds(o, ub);
    if (res > 0 && !global)
        res = nl_set_stopping(o, opt);
    if (res > 0 && opt->max_evaluations > 0)
        res = nlopt_set_maxeval(o, opt->max_evaluations);
    if (res > 0 && opt->max_seconds > 0.0)
        res = nlopt_set_maxtime(o, opt->max_seconds);
    if (res > 0 && nl_local_algorithm(alg, &local_alg)) {
        lo = nlopt_create(local_alg, n);
        res = lo ? nl_set_stopping(lo, opt) : NLOPT_OUT_OF_MEMORY;
        if (res > 0)
            res = nlopt_set_local_optimizer(o, lo); /* NLopt copies it */
    }
    if (res <= 0) {
        status = lf_error_set(err, res == NLOPT_OUT_OF_MEMORY ? LF_EINTERNAL : LF_EUSAGE,
                              "NLopt: setting up NLopt %s failed (%s)", alg_name,
                              nlopt_result_to_string(res));
        goto fail;
    }

    nlopt_srand(LSQ_NLOPT_SEED);
    res = nlopt_optimize(o, x, &minf);

    summary->evaluations = st.calls;
    summary->jacobian_evaluations = st.jacobian_calls;
    summary->iterations = st.calls;
    summary->converged = res == NLOPT_SUCCESS || res == NLOPT_STOPVAL_REACHED ||
                         res == NLOPT_FTOL_REACHED || res == NLOPT_XTOL_REACHED;
    snprintf(summary->message, sizeof summary->message, "%s (NLopt %s)",
             nlopt_result_to_string(res), alg_name);
    if (st.fatal) {
        summary->converged = 0;
        snprintf(summary->message, sizeof summary->message,
                 "stopped: the residual callback failed (%d) (NLopt %s)", st.fatal, alg_name);
        status = lf_error_set(err, LF_EINTERNAL,
                              "NLopt: the residual callback failed (%d) after %d "
                              "evaluations (NLopt %s)",
                              st.fatal, st.calls, alg_name);
        goto fail;
    }
    if (res == NLOPT_INVALID_ARGS || res == NLOPT_OUT_OF_MEMORY) {
        status = lf_error_set(err, res == NLOPT_OUT_OF_MEMORY ? LF_EINTERNAL : LF_EUSAGE,
                              "NLopt: NLopt %s refused to run (%s%s)", alg_name,
                              nlopt_result_to_string(res),
                              res == NLOPT_INVALID_ARGS
                                  ? ": it does not take this problem, e.g. LN_NEWUOA needs "
                                    "two or more variables"
                                  : "");
        goto fail;
    }
    if (st.best_f < HUGE_VAL) {
        memcpy(u, st.best_u, nu * sizeof *u);
        summary->final_cost = 0.5 * st.best_f;
    } else {
        summary->converged = 0;
        snprintf(summary->message, sizeof summary->message,
                 "%s (NLopt %s): no point was accepted by the residual callback",
                 nlopt_result_to_string(res), alg_name);
    }
    status = LF_OK;

fail:
    nlopt_destroy(lo);
    nlopt_destroy(o);
    free(x);
    free(ub);
    free(lb);
    free(st.best_u);
    free(st.x);
    free(st.J);
    free(st.r);
    return status;
}

/* The module's one exported object (core/module.h). */
LF_MODULE_EXPORT const lf_lsq_nlopt_module lf_module_table = {
    LF_MODULE_HEAD("nlopt", lf_lsq_nlopt_module), lsq_nlopt};

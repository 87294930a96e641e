/* lugrefit — the fit pipeline (fit.h), in named stages:
 *
 *   check_input → choose_method → setup (the objective, its map from the
 *   data's ranges) → apply_start → global_stage (the grid's starts) →
 *   local_stage (the starts refined) → finish (bounds, stages 4-5 of
 *   fit/uncertainty.c, the summary).
 *
 * Every evaluation is the objective's (objective.h), every solver a
 * fitter type (fit/fitter.c). */
#include "lugrefit/fit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fit/priv.h"
#include "lugrefit/modules.h"
#include "lugrefit/replay.h"

#define MAXP LF_MODEL_MAX_PARAMS
#define LF_FIT_SHORT_BUDGET 8 /* iterations for a start that is not (yet) the best */
/* The local solver has converged once ten accepted steps together lower
 * the SSR by less than this many residual variances: what remains could
 * move the estimate by about √0.01 = 0.1 of a standard error (the crawl
 * along the Fc–vs valley of a test that never slides past the Stribeck
 * range: 335 steps, 1.3 s, for 0.06 variances in all on a 12,000-sample
 * steps test). */
#define LF_FIT_STALL_VARIANCES 1e-2

#define LF_FIT_DEFAULT_STARTS 3
#define LF_FIT_DEFAULT_ITERATIONS 1000
/* a start is at the model-free noise floor when its rms is within this
 * factor of the noise: no other basin can then be materially better */
#define LF_FIT_FLOOR_FACTOR 1.05
/* the data-derived bounds (setup): the presliding distance Fc/σ0 within
 * [1e-8, 1] of the stroke amplitude, Fc and Fs within a factor 50 of the
 * sliding level, vs within [1e-5, 1e2] of the fastest |v| */
#define LF_FIT_PRESLIDE_MIN 1e-8
#define LF_FIT_LEVEL_FACTOR 50.0
#define LF_FIT_VS_MIN 1e-5
#define LF_FIT_VS_MAX 1e2
/* the reference point (before any start): Fs/Fc, presliding distance
 * relative to the stroke amplitude, vs relative to the fastest |v| */
#define LF_FIT_REF_FS 1.1
#define LF_FIT_REF_PRESLIDE 1e-3
#define LF_FIT_REF_VS 0.1
/* The local stage stops once an iteration lowers the SSR by less than this
 * fraction of the residual variance σ² = SSR/(n − p): the estimates then
 * move by far less than a standard error (what is left of a linearly
 * converging run is a few times the last step: ~2 % of one), and a
 * large-residual fit (a model far from the data, whose Gauss-Newton steps
 * converge only linearly) does not crawl on for dozens of iterations that
 * change nothing the data can tell.  The relative tolerance is this over
 * n − p, never below 1e-12. */
#define LF_FIT_SSR_RESOLUTION 1e-4
#define LF_FIT_MIN_FTOL 1e-12
/* a parameter ends on a bound when it is within this fraction of its range */
#define LF_FIT_AT_BOUND 1e-6

void lf_fit_default_options(lf_fit_options *opt)
{
    size_t j;
    memset(opt, 0, sizeof *opt);
    opt->method = "auto";
    opt->max_iterations = LF_FIT_DEFAULT_ITERATIONS;
    opt->starts = LF_FIT_DEFAULT_STARTS;
    for (j = 0; j < MAXP; j++)
        opt->lo[j] = opt->hi[j] = NAN;
}

/* One run of the pipeline. */
typedef struct fitrun {
    const lf_model *m;
    const lf_history *const *h;
    size_t nh;
    lf_fit_options opt;
    const lf_fitter_type *global; /* NULL: no global stage */
    const lf_fitter_type *local;  /* NULL: none (method grid) */
    const char *variant;
    lf_objective *o;
    lf_data_ranges ds;
    lf_fitter_options fopt;
    lf_fit_result *res;
    /* the starts (u) and the best point found */
    double start[LF_FITTER_MAX_STARTS][MAXP];
    size_t nstart;
    double ubest[MAXP], best_cost;
    int any_ok;
} fitrun;

/* ---- stages -------------------------------------------------------------- */

static int check_input(const lf_history *const *h, size_t nh, lf_error *err)
{
    size_t f, i;
    for (f = 0; f < nh; f++) {
        if (!h[f] || !h[f]->f || h[f]->n < 3)
            return lf_error_set(err, LF_EDATA, "data set %zu has no force or too few samples",
                                f + 1);
        for (i = 0; i < h[f]->n; i++)
            if (!isfinite(h[f]->f[i]) || !isfinite(h[f]->v[i]) || !isfinite(h[f]->t[i]))
                return lf_error_set(err, LF_EDATA,
                                    "%s: sample %zu is not finite (NaN or Inf); nothing is fitted",
                                    h[f]->source ? h[f]->source : "data", i + 1);
    }
    return LF_OK;
}

/* auto = grid → ceres; a local type alone starts from the grid's best
 * unless there is a start; grid alone returns its best point. */
static int choose_method(fitrun *fr, lf_error *err)
{
    const char *method = fr->opt.method && *fr->opt.method ? fr->opt.method : "auto";
    const lf_fitter_type *t;
    if (strcmp(method, "auto") == 0)
        t = lf_fitter_ceres;
    else if (!(t = lf_fitter_find(method, &fr->variant)))
        return lf_error_set(err, LF_EUSAGE,
                            "--method '%s': expected auto, grid, ceres or nlopt:ALGORITHM "
                            "(e.g. nlopt:LN_BOBYQA, nlopt:GN_CRS2_LM)",
                            method);
    if (t == lf_fitter_grid) {
        fr->global = t;
        fr->local = NULL;
    } else {
        fr->local = t;
        fr->global = fr->opt.start ? NULL : lf_fitter_grid;
        /* the local type's module (lugrefit/modules.h) loads while the grid
         * runs; a missing one is reported before the local stage */
        if (t == lf_fitter_ceres)
            lf_module_prefetch("ceres");
        else if (t == lf_fitter_nlopt)
            lf_module_prefetch("nlopt");
    }
    return LF_OK;
}

/* Held values (--fix) must be physical: a caller's error (LF_EUSAGE), not a
 * failed fit. */
static int check_fixed(const fitrun *fr, lf_error *err)
{
    const lf_model *m = fr->m;
    double pv[MAXP];
    size_t j;
    int anyfix = 0;
    lf_model_typical(m, pv);
    for (j = 0; j < m->np; j++)
        if (fr->opt.fixed[j]) {
            pv[j] = fr->opt.fix_value[j];
            anyfix = 1;
        }
    if (anyfix && lf_model_check(m, pv, err) != LF_OK) {
        lf_error_prefix(err, "--fix");
        if (err)
            err->status = LF_EUSAGE;
        return LF_EUSAGE;
    }
    return LF_OK;
}

/* The reference point and the bounds from the data (θ; NaN = the
 * parameter's own), the user's --bounds over them. */
static void data_bounds(const lf_model *m, const lf_data_ranges *ds, const lf_fit_options *opt,
                        double *ref, double *lo, double *hi)
{
    size_t j;
    lf_model_typical(m, ref);
    ref[LF_P_FC] = ds->fc0;
    ref[LF_P_FS] = LF_FIT_REF_FS * ds->fc0;
    ref[LF_P_SIGMA2] = ds->s2_0;
    ref[LF_P_SIGMA0] = ds->fc0 / (LF_FIT_REF_PRESLIDE * ds->xamp);
    ref[LF_P_SIGMA1] = 0.0;
    ref[LF_P_VS] = LF_FIT_REF_VS * ds->vmax;
    for (j = 0; j < m->np; j++) {
        lo[j] = hi[j] = NAN;
        switch ((int)j) {
        case LF_P_SIGMA0:
            lo[j] = ds->fc0 / ds->xamp;
            hi[j] = ds->fc0 / (LF_FIT_PRESLIDE_MIN * ds->xamp);
            break;
        case LF_P_FC:
        case LF_P_FS:
            lo[j] = ds->fc0 / LF_FIT_LEVEL_FACTOR;
            hi[j] = ds->fc0 * LF_FIT_LEVEL_FACTOR;
            break;
        case LF_P_VS:
            lo[j] = ds->vmax * LF_FIT_VS_MIN;
            hi[j] = ds->vmax * LF_FIT_VS_MAX;
            break;
        case LF_P_SIGMA1:
        case LF_P_SIGMA2:
            lo[j] = 0.0;
            hi[j] = INFINITY;
            break;
        default:
            break; /* an effect's own bounds */
        }
        if (!isnan(opt->lo[j]))
            lo[j] = opt->lo[j];
        if (!isnan(opt->hi[j]))
            hi[j] = opt->hi[j];
        if (opt->fixed[j])
            ref[j] = opt->fix_value[j];
    }
}

static int setup(fitrun *fr, lf_error *err)
{
    double ref[MAXP], lo[MAXP], hi[MAXP];
    int rc;
    if (!(fr->o = lf_objective_alloc(fr->m, fr->h, fr->nh, fr->opt.weights, err)))
        return err ? err->status : LF_EINTERNAL;
    if ((rc = lf_objective_data_ranges(fr->o, &fr->ds, err)) != LF_OK)
        return rc;
    data_bounds(fr->m, &fr->ds, &fr->opt, ref, lo, hi);
    if ((rc = lf_objective_map(fr->o, ref, fr->opt.fixed, lo, hi, err)) != LF_OK)
        return rc;
    if (lf_objective_nfree(fr->o) == 0)
        return lf_error_set(err, LF_EUSAGE,
                            "every parameter of %s is held (--fix): nothing is left to fit "
                            "(lugrefit replay evaluates a fixed set)",
                            fr->m->name);
    if (lf_objective_nres(fr->o) <= lf_objective_nfree(fr->o))
        return lf_error_set(err, LF_EDATA, "%zu samples cannot determine %zu parameters",
                            lf_objective_nres(fr->o), lf_objective_nfree(fr->o));
    lf_fitter_default_options(&fr->fopt);
    fr->fopt.max_iterations =
        fr->opt.max_iterations > 0 ? fr->opt.max_iterations : LF_FIT_DEFAULT_ITERATIONS;
    fr->fopt.function_tolerance =
        fmax(LF_FIT_MIN_FTOL, LF_FIT_SSR_RESOLUTION / (double)(lf_objective_nres(fr->o) -
                                                               lf_objective_nfree(fr->o)));
    fr->fopt.stall_variances = LF_FIT_STALL_VARIANCES;
    fr->fopt.variant = fr->variant;
    fr->fopt.progress = fr->opt.progress;
    fr->fopt.progress_ctx = fr->opt.progress_ctx;
    fr->best_cost = INFINITY;
    return LF_OK;
}

/* --start: by name (a start of a simpler model leaves the new effects at
 * their null values). */
static int apply_start(fitrun *fr, lf_error *err)
{
    const lf_model *m = fr->m;
    double th[MAXP];
    size_t j;
    if (!fr->opt.start)
        return LF_OK;
    for (j = 0; j < m->np; j++) {
        int q = lf_model_index(fr->opt.start->model, m->param[j].name);
        th[j] = q >= 0 ? fr->opt.start->value[q] : m->param[j].null_value;
        if (fr->opt.fixed[j])
            th[j] = fr->opt.fix_value[j];
    }
    if (lf_model_check(m, th, err) != LF_OK) {
        lf_error_prefix(err, "--start");
        return err ? err->status : LF_EDATA;
    }
    lf_objective_theta_to_u(fr->o, th, fr->start[0]);
    lf_objective_clamp(fr->o, fr->start[0]);
    fr->nstart = 1;
    return LF_OK;
}

static int global_stage(fitrun *fr, lf_error *err)
{
    lf_fitter_summary s;
    double u[MAXP];
    size_t k, want;
    int rc;
    if (!fr->global)
        return LF_OK;
    if ((rc = fr->global->minimise(fr->o, &fr->fopt, u, &s, err)) != LF_OK)
        return rc;
    fr->res->grid_points = (size_t)s.evaluations;
    want = fr->opt.starts > 0 ? (size_t)fr->opt.starts : LF_FIT_DEFAULT_STARTS;
    if (want > LF_FITTER_MAX_STARTS)
        want = LF_FITTER_MAX_STARTS;
    for (k = 0; k < s.nstarts && k < want; k++)
        memcpy(fr->start[k], s.starts[k], sizeof s.starts[k]);
    fr->nstart = k;
    if (!fr->local) {
        memcpy(fr->ubest, u, sizeof u);
        fr->best_cost = s.final_cost;
        fr->any_ok = 1;
        fr->res->converged = 1;
    }
    return LF_OK;
}

/* the model-free noise floor's SSR (NaN when no history has an estimate) */
static double floor_ssr_of(const fitrun *fr)
{
    const double e = lf_force_noise_pooled(fr->h, fr->nh, fr->opt.weights);
    return e * e * (double)lf_objective_nres(fr->o);
}

/* Keeps u if it is the best point so far. */
static void keep_best(fitrun *fr, const double *u, const lf_fitter_summary *s)
{
    if (!(isfinite(s->final_cost) && s->final_cost < fr->best_cost))
        return;
    fr->best_cost = s->final_cost;
    memcpy(fr->ubest, u, lf_objective_nfree(fr->o) * sizeof *u);
    fr->res->converged = s->converged;
    snprintf(fr->res->solver_message, sizeof fr->res->solver_message, "%s", s->message);
    fr->any_ok = 1;
}

/* One more run of the local type from u with the full budget. */
static int continue_local(fitrun *fr, double *u, lf_fitter_summary *s)
{
    lf_error e2;
    if (fr->local->minimise(fr->o, &fr->fopt, u, s, &e2) != LF_OK)
        return 0;
    fr->res->iterations += (size_t)s->iterations;
    return 1;
}

/* The starts: the best runs to convergence; the others get a short budget
 * in the straight-line between-sample model (the cheapest: away from the
 * optimum the smooth one may sub-step every interval) and are continued
 * in the histories' own when they overtake the best point there; none
 * once a start has reached the model-free noise floor.  An effect whose
 * null value is a flat spot of the SSR (a lag of 0, a fade at infinity)
 * is also started from its typical value, from the best point found. */
static int local_stage(fitrun *fr, lf_error *err)
{
    const lf_model *m = fr->m;
    const size_t nfree = lf_objective_nfree(fr->o);
    const double floor_ssr = floor_ssr_of(fr);
    double bar_lin = NAN;
    size_t g, e, j, extra = 0;
    int smooth_any = 0, have_first = 0;
    lf_error first;
    if (!fr->local)
        return LF_OK;
    if (fr->nstart == 0) { /* a local type with neither start nor grid */
        double ref[MAXP];
        memcpy(ref, lf_objective_reference(fr->o), m->np * sizeof *ref);
        lf_objective_theta_to_u(fr->o, ref, fr->start[0]);
        lf_objective_clamp(fr->o, fr->start[0]);
        fr->nstart = 1;
    }
    for (e = LF_P_NBASE; e < m->np; e++)
        if (!fr->opt.fixed[e] && m->param[e].typical != m->param[e].null_value)
            extra = 1;
    for (j = 0; j < fr->nh; j++)
        smooth_any |= fr->h[j]->between == LF_BETWEEN_SMOOTH;
    for (g = 0; g < fr->nstart + extra; g++) {
        double u[MAXP];
        lf_fitter_options o2 = fr->fopt;
        lf_fitter_summary s;
        lf_error e2;
        int rc, cheap = g > 0 && smooth_any;
        if (g > 0 && fr->any_ok && isfinite(floor_ssr) &&
            2.0 * fr->best_cost <= LF_FIT_FLOOR_FACTOR * LF_FIT_FLOOR_FACTOR * floor_ssr)
            break;
        if (g == fr->nstart) {
            double th[MAXP];
            if (!fr->any_ok)
                break;
            lf_objective_u_to_theta(fr->o, fr->ubest, th);
            for (e = LF_P_NBASE; e < m->np; e++)
                if (m->param[e].typical != m->param[e].null_value && !fr->opt.fixed[e])
                    th[e] = m->param[e].typical;
            lf_objective_theta_to_u(fr->o, th, u);
            lf_objective_clamp(fr->o, u);
        } else {
            memcpy(u, fr->start[g], nfree * sizeof *u);
        }
        if (g > 0 && o2.max_iterations > LF_FIT_SHORT_BUDGET)
            o2.max_iterations = LF_FIT_SHORT_BUDGET;
        if (cheap) {
            if (isnan(bar_lin)) {
                double tb[MAXP];
                int old = lf_objective_set_between(fr->o, LF_BETWEEN_LINEAR);
                lf_objective_u_to_theta(fr->o, fr->ubest, tb);
                bar_lin = 0.5 * lf_objective_ssr(fr->o, tb);
                lf_objective_set_between(fr->o, old);
            }
            lf_objective_set_between(fr->o, LF_BETWEEN_LINEAR);
        }
        rc = fr->local->minimise(fr->o, &o2, u, &s, &e2);
        lf_objective_set_between(fr->o, LF_OBJECTIVE_OWN);
        if (rc == LF_EUSAGE) {
            if (err)
                *err = e2;
            return rc;
        }
        if (rc != LF_OK) {
            /* the first reason is the one reported if no start succeeds
             * (a module that cannot be loaded fails every start alike) */
            if (!have_first) {
                first = e2;
                have_first = 1;
            }
            continue;
        }
        fr->res->iterations += (size_t)s.iterations;
        if (cheap) {
            /* promising in the cheap model: continue in the own one */
            if (!(isfinite(s.final_cost) && s.final_cost < bar_lin))
                continue;
            if (!continue_local(fr, u, &s))
                continue;
        } else if (g > 0 && !s.converged && isfinite(s.final_cost) &&
                   s.final_cost < fr->best_cost) {
            if (!continue_local(fr, u, &s))
                continue;
        }
        if (isfinite(s.final_cost) && s.final_cost < fr->best_cost)
            bar_lin = NAN;
        keep_best(fr, u, &s);
    }
    if (!fr->any_ok) {
        if (have_first) {
            if (err)
                *err = first;
            return first.status != LF_OK ? first.status : LF_EINTERNAL;
        }
        return lf_error_set(err, LF_EINTERNAL, "the local solver failed from every start");
    }
    return LF_OK;
}

/* The result at the best point: its SSR, bound warnings, stages 4-5, the
 * summary of the parameter file. */
static int finish(fitrun *fr, double t0, lf_error *err)
{
    const lf_model *m = fr->m;
    lf_fit_result *res = fr->res;
    const size_t nfree = lf_objective_nfree(fr->o), n = lf_objective_nres(fr->o);
    double th[MAXP], lo[MAXP], hi[MAXP], ff = 0.0;
    size_t j, k, f, i;
    int rc;
    lf_objective_u_to_theta(fr->o, fr->ubest, th);
    memcpy(res->params->value, th, m->np * sizeof(double));
    for (j = 0; j < m->np; j++)
        res->params->fixed[j] = fr->opt.fixed[j];
    res->ssr = lf_objective_ssr(fr->o, th);
    if (!isfinite(res->ssr))
        return lf_error_set(err, LF_EINTERNAL, "the fit ended on a non-finite residual (NaN)");
    res->rms = sqrt(res->ssr / (double)n);
    if (fr->local && !res->converged)
        return lf_error_set(err, LF_EINTERNAL,
                            "the fit did not converge within %d iterations (solver: %s); rerun "
                            "with --max-iterations N, or --start from a nearby parameter set",
                            fr->fopt.max_iterations, res->solver_message);
    lf_objective_bounds(fr->o, lo, hi);
    for (k = 0; k < nfree; k++) {
        double span = hi[k] - lo[k], tol = LF_FIT_AT_BOUND * (isfinite(span) ? span : 1.0);
        if (fr->ubest[k] <= lo[k] + tol || fr->ubest[k] >= hi[k] - tol) {
            const int a = lf_objective_free_index(fr->o, k);
            const lf_param_info *pi = &m->param[a];
            const int low = fr->ubest[k] <= lo[k] + tol;
            res->at_bound[a] = 1;
            lf_fit_warn(res, "%s ended on its %s bound (%g %s): the data would push it %s.",
                        pi->name, low ? "lower" : "upper", th[a], pi->unit,
                        low ? "lower still" : "higher still");
        }
    }
    if ((rc = lf_fit_uncertainty(fr->o, fr->ubest, res, err)) != LF_OK)
        return rc;
    for (f = 0; f < fr->nh; f++)
        for (i = 0; i < fr->h[f]->n; i++)
            if (!fr->h[f]->mask || fr->h[f]->mask[i])
                ff += lf_objective_weight(fr->o, f) * fr->h[f]->f[i] * fr->h[f]->f[i];
    {
        lf_fit_info *fs = &res->params->fit;
        const double dn = (double)n, lnr = log(res->ssr / dn);
        fs->present = 1;
        fs->n = n;
        fs->ssr = res->ssr;
        fs->rms = res->rms;
        fs->rel_rms = ff > 0 ? sqrt(res->ssr / ff) : NAN;
        fs->aic = dn * lnr + 2.0 * (double)nfree;
        fs->bic = dn * lnr + (double)nfree * log(dn);
        snprintf(fs->method, sizeof fs->method, "%s", res->method);
        res->evaluations = lf_objective_evaluations(fr->o) + res->grid_points;
        fs->evaluations = res->evaluations;
    }
    for (f = 0; f < fr->nh; f++)
        if (fr->h[f]->source &&
            (rc = lf_paramset_add_data(res->params, fr->h[f]->source, fr->h[f]->sha256,
                                       lf_history_count(fr->h[f]), err)) != LF_OK)
            return rc;
    res->seconds = lf_clock_seconds() - t0;
    res->params->fit.seconds = res->seconds;
    return LF_OK;
}

static int new_result(fitrun *fr, lf_error *err)
{
    lf_fit_result *res = calloc(1, sizeof *res);
    const char *why;
    size_t j, k;
    fr->res = res;
    if (!res || !(res->params = lf_paramset_alloc(fr->m, err)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    res->np = fr->m->np;
    res->nfree = lf_objective_nfree(fr->o);
    res->n = lf_objective_nres(fr->o);
    res->between = (int)fr->h[0]->between;
    res->between_rms = NAN;
    res->between_dchi = NAN;
    for (j = 0; j < MAXP; j++)
        res->between_value[j] = NAN;
    for (k = 0; k < res->nfree; k++)
        res->free_index[k] = lf_objective_free_index(fr->o, k);
    snprintf(res->method, sizeof res->method, "%s%s%s%s%s", fr->global ? "grid" : "start",
             fr->local ? "+" : "", fr->local ? fr->local->name : "", fr->variant ? ":" : "",
             fr->variant ? fr->variant : "");
    if (lf_objective_jacobian_analytic(fr->o, &why))
        snprintf(res->jacobian, sizeof res->jacobian, "analytic (forward sensitivities)");
    else
        snprintf(res->jacobian, sizeof res->jacobian, "central differences: %s", why);
    return LF_OK;
}

static void run_clear(fitrun *fr)
{
    lf_objective_free(fr->o);
    fr->o = NULL;
}

/* Stages up to the best point (no uncertainty): lf_fit and the profile. */
static int solve(fitrun *fr, lf_error *err)
{
    int rc;
    if ((rc = choose_method(fr, err)) != LF_OK || (rc = check_fixed(fr, err)) != LF_OK ||
        (rc = setup(fr, err)) != LF_OK ||
        (rc = new_result(fr, err)) != LF_OK || (rc = apply_start(fr, err)) != LF_OK ||
        (rc = global_stage(fr, err)) != LF_OK || (rc = local_stage(fr, err)) != LF_OK)
        return rc;
    return LF_OK;
}

int lf_fit(const lf_model *m, const lf_history *const *h, size_t nh, const lf_fit_options *opt,
           lf_fit_result **out, lf_error *err)
{
    fitrun fr;
    const double t0 = lf_clock_seconds();
    int rc;
    if (out)
        *out = NULL;
    if (!m || !h || !nh || !out)
        return lf_error_set(err, LF_EINTERNAL, "lf_fit: NULL argument");
    memset(&fr, 0, sizeof fr);
    fr.m = m;
    fr.h = h;
    fr.nh = nh;
    if (opt)
        fr.opt = *opt;
    else
        lf_fit_default_options(&fr.opt);
    if ((rc = check_input(h, nh, err)) != LF_OK)
        return rc;
    if ((rc = solve(&fr, err)) == LF_OK && (rc = finish(&fr, t0, err)) == LF_OK) {
        run_clear(&fr);
        *out = fr.res;
        return LF_OK;
    }
    run_clear(&fr);
    lf_fit_result_free(fr.res);
    return rc ? rc : LF_EINTERNAL;
}

void lf_fit_result_free(lf_fit_result *r)
{
    size_t j;
    if (!r)
        return;
    lf_paramset_free(r->params);
    free(r->cov);
    free(r->corr);
    free(r->null_vector);
    for (j = 0; j < MAXP; j++)
        free(r->explain[j]);
    free(r);
}

/* Each point: the local type (ceres) from the previous point's optimum,
 * the parameter held, the others free as in the base fit. */
int lf_fit_profile(const lf_model *m, const lf_history *const *h, size_t nh,
                   const lf_fit_result *base, const char *name, double lo, double hi, size_t npts,
                   int logsp, double *values, double *ssr, lf_error *err)
{
    lf_paramset *start;
    int j = m && name ? lf_model_index(m, name) : -1;
    size_t k;
    if (j < 0 || !base || !values || !ssr || npts < 2 || !h || !nh)
        return lf_error_set(err, LF_EUSAGE, "--profile: unknown parameter '%s'",
                            name ? name : "(null)");
    if (!(lo < hi) || (logsp && !(lo > 0)))
        return lf_error_set(err, LF_EUSAGE, "--profile %s: need 0 < LO < HI (log) or LO < HI",
                            name);
    if (check_input(h, nh, err) != LF_OK)
        return err ? err->status : LF_EDATA;
    start = lf_paramset_alloc(m, err);
    if (!start)
        return LF_EINTERNAL;
    memcpy(start->value, base->params->value, m->np * sizeof(double));
    for (k = 0; k < npts; k++) {
        const double x = logsp ? lo * pow(hi / lo, (double)k / (double)(npts - 1))
                               : lo + (hi - lo) * (double)k / (double)(npts - 1);
        fitrun fr;
        size_t q;
        values[k] = x;
        ssr[k] = NAN;
        memset(&fr, 0, sizeof fr);
        fr.m = m;
        fr.h = h;
        fr.nh = nh;
        lf_fit_default_options(&fr.opt);
        fr.opt.method = "ceres";
        fr.opt.start = start;
        for (q = 0; q < m->np; q++)
            if (base->params->fixed[q]) {
                fr.opt.fixed[q] = 1;
                fr.opt.fix_value[q] = base->params->value[q];
            }
        fr.opt.fixed[j] = 1;
        fr.opt.fix_value[j] = x;
        if (solve(&fr, NULL) == LF_OK && fr.res->converged) {
            double th[MAXP];
            lf_objective_u_to_theta(fr.o, fr.ubest, th);
            ssr[k] = lf_objective_ssr(fr.o, th);
            if (isfinite(ssr[k]))
                memcpy(start->value, th, m->np * sizeof(double));
        }
        run_clear(&fr);
        lf_fit_result_free(fr.res);
    }
    lf_paramset_free(start);
    return LF_OK;
}

/* lugrefit — the fit pipeline: data ranges, variable-projection grid,
 * local refinement (Ceres / NLopt), uncertainty and identifiability. */
#include "lugrefit/fit.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "fit/lsq.h"
#include "lugrefit/modules.h"
#include "lugrefit/replay.h"

static const lf_fitter_type grid_type = {"grid", "log grid over sigma0 x vs x Fs/Fc with "
                                                 "sigma1, sigma2 solved in closed form"};
static const lf_fitter_type ceres_type = {"ceres", "Levenberg-Marquardt (Ceres) with the "
                                                   "analytic Jacobian of the replay"};
static const lf_fitter_type nlopt_type = {"nlopt", "any NLopt algorithm on the SSR"};
const lf_fitter_type *const lf_fitter_grid = &grid_type;
const lf_fitter_type *const lf_fitter_ceres = &ceres_type;
const lf_fitter_type *const lf_fitter_nlopt = &nlopt_type;

#define MAXP LF_MODEL_MAX_PARAMS
/* χ²₁ at p = 0.001: the data decide between the between-sample models */
#define LF_FIT_BETWEEN_DECISIVE 10.83
#define LF_FIT_SHORT_BUDGET 8 /* iterations for a start that is not (yet) the best */
/* The local solver has converged once ten accepted steps together lower
 * the SSR by less than this many residual variances: what remains could
 * move the estimate by about √0.01 = 0.1 of a standard error (the crawl
 * along the Fc–vs valley of a test that never slides past the Stribeck
 * range: 335 steps, 1.3 s, for 0.06 variances in all on a 12,000-sample
 * steps test). */
#define LF_FIT_STALL_VARIANCES 1e-2

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void lf_fit_default_options(lf_fit_options *opt)
{
    size_t j;
    memset(opt, 0, sizeof *opt);
    opt->method = "auto";
    opt->max_iterations = 1000;
    opt->starts = 3;
    for (j = 0; j < MAXP; j++)
        opt->lo[j] = opt->hi[j] = NAN;
}

/* ---- the objective ------------------------------------------------------ */

typedef struct fitctx {
    const lf_model *m;
    const lf_history *const *h;
    size_t nh, n, np, nfree, nmax;
    int idx[MAXP];       /* model index of free variable k */
    int logp[MAXP];      /* u = log θ (1) or u = θ / scale (0) */
    double scale[MAXP];  /* θ per unit of u for linear variables */
    double theta[MAXP];  /* full parameter vector (fixed values kept) */
    double *F, *dF;      /* scratch: nmax, nmax × np */
    double *rp, *rm;     /* scratch for finite differences: n each (effects only) */
    size_t evals, jevals;
    const lf_replay_options *ro; /* replay options (NULL: the histories' own) */
} fitctx;

static void u_to_theta(const fitctx *c, const double *u, double *th)
{
    size_t k;
    memcpy(th, c->theta, c->np * sizeof *th);
    for (k = 0; k < c->nfree; k++)
        th[c->idx[k]] = c->logp[k] ? exp(u[k]) : u[k] * c->scale[k];
}

static void theta_to_u(const fitctx *c, const double *th, double *u)
{
    size_t k;
    for (k = 0; k < c->nfree; k++)
        u[k] = c->logp[k] ? log(th[c->idx[k]]) : th[c->idx[k]] / c->scale[k];
}

/* dθ/du for free variable k at θ */
static double dtheta_du(const fitctx *c, size_t k, const double *th)
{
    return c->logp[k] ? th[c->idx[k]] : c->scale[k];
}

static int eval_cb(void *ctx, const double *u, double *r, double *J);

/* Residuals only, into r (all files). 0 ok, 1 unusable point. */
static int residuals_at(fitctx *c, const double *u, double *r)
{
    double th[MAXP];
    size_t f, i, row = 0;
    u_to_theta(c, u, th);
    if (lf_model_check(c->m, th, NULL) != LF_OK)
        return 1;
    for (f = 0; f < c->nh; f++) {
        const lf_history *h = c->h[f];
        if (lf_replay_opt(c->m, th, h, c->ro, c->F, NULL, NULL) != LF_OK)
            return 1;
        for (i = 0; i < h->n; i++) {
            if (h->mask && !h->mask[i])
                continue;
            r[row] = h->f[i] - c->F[i];
            if (!isfinite(r[row]))
                return 1;
            row++;
        }
    }
    return 0;
}

/* A model with effects: central differences in u (the analytic
 * sensitivities cover the base model only). */
static int eval_fd(fitctx *c, const double *u, double *r, double *J)
{
    double up[MAXP];
    size_t k, i;
    if (r && residuals_at(c, u, r) != 0)
        return 1;
    if (J) {
        if (!c->rp || !c->rm)
            return -1;
        memcpy(up, u, c->nfree * sizeof *up);
        for (k = 0; k < c->nfree; k++) {
            double d = 1e-6 * fmax(1.0, fabs(u[k]));
            up[k] = u[k] + d;
            if (residuals_at(c, up, c->rp) != 0) {
                /* one-sided at a domain edge */
                up[k] = u[k];
                if (residuals_at(c, up, c->rp) != 0)
                    return 1;
                d *= 0.5;
            }
            up[k] = u[k] - d;
            if (residuals_at(c, up, c->rm) != 0) {
                up[k] = u[k];
                if (residuals_at(c, up, c->rm) != 0)
                    return 1;
                d *= 0.5;
            }
            up[k] = u[k];
            for (i = 0; i < c->n; i++)
                J[i * c->nfree + k] = (c->rp[i] - c->rm[i]) / (2.0 * d);
        }
        c->jevals++;
    }
    c->evals++;
    return 0;
}

static int eval_cb(void *ctx, const double *u, double *r, double *J)
{
    fitctx *c = ctx;
    if (c->m->n_effects)
        return eval_fd(c, u, r, J);
    double th[MAXP], d[MAXP];
    size_t f, i, k, row = 0;
    u_to_theta(c, u, th);
    if (lf_model_check(c->m, th, NULL) != LF_OK)
        return 1;
    for (k = 0; k < c->nfree; k++)
        d[k] = dtheta_du(c, k, th);
    for (f = 0; f < c->nh; f++) {
        const lf_history *h = c->h[f];
        int rc = J ? lf_replay_jacobian_opt(c->m, th, h, c->ro, c->F, c->dF, NULL)
                   : lf_replay_opt(c->m, th, h, c->ro, c->F, NULL, NULL);
        if (rc != LF_OK)
            return 1;
        for (i = 0; i < h->n; i++) {
            if (h->mask && !h->mask[i])
                continue;
            if (r) {
                r[row] = h->f[i] - c->F[i];
                if (!isfinite(r[row]))
                    return 1;
            }
            if (J)
                for (k = 0; k < c->nfree; k++)
                    J[row * c->nfree + k] = -c->dF[i * c->np + (size_t)c->idx[k]] * d[k];
            row++;
        }
    }
    c->evals++;
    if (J)
        c->jevals++;
    return 0;
}

static double ssr_at(fitctx *c, const double *th)
{
    double s = 0.0, x;
    size_t f;
    for (f = 0; f < c->nh; f++) {
        if (lf_replay_ssr(c->m, th, c->h[f], &x, NULL, NULL) != LF_OK)
            return NAN;
        s += x;
    }
    return s;
}

/* The SSR at θ under replay options ro (all files), NaN if unusable. */
static double ssr_opt(fitctx *c, const double *th, const lf_replay_options *ro)
{
    double s = 0.0, x;
    size_t f, i;
    for (f = 0; f < c->nh; f++) {
        const lf_history *h = c->h[f];
        if (lf_replay_opt(c->m, th, h, ro, c->F, NULL, NULL) != LF_OK)
            return NAN;
        for (i = 0; i < h->n; i++)
            if (!h->mask || h->mask[i]) {
                x = h->f[i] - c->F[i];
                s += x * x;
            }
    }
    return s;
}

/* ---- what the data say -------------------------------------------------- */

typedef struct datasum {
    double vmax;  /* [m/s] largest |v| */
    double vmed;  /* [m/s] median |v| of moving samples */
    double xamp;  /* [m] largest |x − mean| */
    double fc0;   /* [N] sliding force intercept */
    double s2_0;  /* [N·s/m] sliding slope */
    double frms;  /* [N] rms measured force */
} datasum;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int summarise(const lf_history *const *h, size_t nh, datasum *ds, lf_error *err)
{
    size_t f, i, cnt = 0, nv = 0, ntot = 0;
    double sx = 0, sy = 0, sxx = 0, sxy = 0, ff = 0, *va;
    memset(ds, 0, sizeof *ds);
    for (f = 0; f < nh; f++) {
        double mean = 0.0;
        for (i = 0; i < h[f]->n; i++) {
            ds->vmax = fmax(ds->vmax, fabs(h[f]->v[i]));
            mean += h[f]->x[i];
        }
        mean /= (double)h[f]->n;
        for (i = 0; i < h[f]->n; i++)
            ds->xamp = fmax(ds->xamp, fabs(h[f]->x[i] - mean));
        ntot += h[f]->n;
    }
    if (!(ds->vmax > 0.0) || !(ds->xamp > 0.0))
        return lf_error_set(err, LF_EDATA, "the stroke never moves: nothing to fit");
    va = malloc(ntot * sizeof *va);
    if (!va)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    /* the sliding line uses samples fast against the fastest of all the
     * files: a slow test's sliding may sit on the Stribeck curve */
    for (f = 0; f < nh; f++) {
        const double vm = ds->vmax;
        for (i = 0; i < h[f]->n; i++) {
            double v = h[f]->v[i];
            if (h[f]->mask && !h[f]->mask[i])
                continue;
            ff += h[f]->f[i] * h[f]->f[i];
            if (v != 0.0)
                va[nv++] = fabs(v);
            if (fabs(v) > 0.3 * vm) {
                double y = (v > 0 ? 1.0 : -1.0) * h[f]->f[i], x = fabs(v);
                sx += x;
                sy += y;
                sxx += x * x;
                sxy += x * y;
                cnt++;
            }
        }
    }
    if (nv) {
        qsort(va, nv, sizeof *va, cmp_double);
        ds->vmed = va[nv / 2];
    } else {
        ds->vmed = ds->vmax;
    }
    free(va);
    ds->frms = sqrt(ff / (double)(ntot ? ntot : 1));
    if (cnt >= 10) {
        double den = (double)cnt * sxx - sx * sx;
        ds->s2_0 = den > 0 ? ((double)cnt * sxy - sx * sy) / den : 0.0;
        if (ds->s2_0 < 0)
            ds->s2_0 = 0.0;
        ds->fc0 = (sy - ds->s2_0 * sx) / (double)cnt;
    }
    if (!(ds->fc0 > 0.0)) {
        ds->fc0 = ds->frms;
        ds->s2_0 = 0.0;
    }
    if (!(ds->fc0 > 0.0))
        return lf_error_set(err, LF_EDATA, "the measured force is zero: nothing to fit");
    return LF_OK;
}

/* ---- the variable-projection grid ------------------------------------- */

/* Best σ1, σ2 >= 0 for the sums; returns the SSR. fix1/fix2: NaN = free. */
static double vp_solve(const double *S, double fix1, double fix2, double *s1, double *s2)
{
    double best = INFINITY, c1[4], c2[4];
    int k, nc = 0;
    const double Sww = S[0], Swv = S[1], Svv = S[2], Swy = S[3], Svy = S[4], Syy = S[5];
    if (!isnan(fix1) && !isnan(fix2)) {
        c1[nc] = fix1, c2[nc++] = fix2;
    } else if (!isnan(fix1)) {
        c1[nc] = fix1, c2[nc++] = Svv > 0 ? fmax(0.0, (Svy - fix1 * Swv) / Svv) : 0.0;
    } else if (!isnan(fix2)) {
        c2[nc] = fix2, c1[nc++] = Sww > 0 ? fmax(0.0, (Swy - fix2 * Swv) / Sww) : 0.0;
    } else {
        double det = Sww * Svv - Swv * Swv;
        if (det > 1e-12 * Sww * Svv) {
            double a = (Swy * Svv - Svy * Swv) / det, b = (Svy * Sww - Swy * Swv) / det;
            if (a >= 0 && b >= 0)
                c1[nc] = a, c2[nc++] = b;
        }
        c1[nc] = 0.0, c2[nc++] = Svv > 0 ? fmax(0.0, Svy / Svv) : 0.0;
        c2[nc] = 0.0, c1[nc++] = Sww > 0 ? fmax(0.0, Swy / Sww) : 0.0;
    }
    for (k = 0; k < nc; k++) {
        double a = c1[k], b = c2[k];
        double q = Syy - 2 * a * Swy - 2 * b * Svy + a * a * Sww + 2 * a * b * Swv + b * b * Svv;
        if (q < best) {
            best = q;
            *s1 = a;
            *s2 = b;
        }
    }
    return best;
}

typedef struct gridpt {
    double th[MAXP];
    double ssr;
    int i0, i1, i2; /* grid indices (σ0, vs, Fs ratio) */
} gridpt;

static int cmp_gridpt(const void *a, const void *b)
{
    double x = ((const gridpt *)a)->ssr, y = ((const gridpt *)b)->ssr;
    if (isnan(x))
        return isnan(y) ? 0 : 1;
    if (isnan(y))
        return -1;
    return (x > y) - (x < y);
}

#define N_S0 7
#define N_VS 7
#define N_FS 4

static int run_grid(fitctx *c, const datasum *ds, const lf_fit_options *opt, gridpt **out,
                    size_t *nout, lf_error *err)
{
    static const double fs_ratio[N_FS] = {1.0, 1.1, 1.25, 1.5};
    const int fixed0 = opt->fixed[LF_P_SIGMA0], fixedv = opt->fixed[LF_P_VS];
    const int fixedfs = opt->fixed[LF_P_FS];
    const size_t n0 = fixed0 ? 1 : N_S0, nv = fixedv ? 1 : N_VS, nf = fixedfs ? 1 : N_FS;
    const size_t total = n0 * nv * nf;
    const double fc = opt->fixed[LF_P_FC] ? opt->fix_value[LF_P_FC] : ds->fc0;
    const double fix1 = opt->fixed[LF_P_SIGMA1] ? opt->fix_value[LF_P_SIGMA1] : NAN;
    const double fix2 = opt->fixed[LF_P_SIGMA2] ? opt->fix_value[LF_P_SIGMA2] : NAN;
    gridpt *g = calloc(total, sizeof *g);
    lf_replay_options gro;
    long k;
    size_t done = 0;
    int cancelled = 0;
    /* The grid only ranks starting points on a coarse lattice (σ0 and vs a
     * factor 3-5 apart): the straight-line between-sample model, which costs
     * least, ranks them as well; the solver then uses the history's own. */
    lf_replay_default_options(&gro);
    gro.between = LF_BETWEEN_LINEAR;
    if (!g)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
#pragma omp parallel for schedule(dynamic, 1)
    for (k = 0; k < (long)total; k++) {
        gridpt *q = &g[k];
        size_t i0 = (size_t)k / (nv * nf), i1 = ((size_t)k / nf) % nv, i2 = (size_t)k % nf, f;
        double S[6] = {0, 0, 0, 0, 0, 0}, Sf[6];
        int j, bad = 0;
        memcpy(q->th, c->theta, c->np * sizeof(double));
        q->i0 = (int)i0;
        q->i1 = (int)i1;
        q->i2 = (int)i2;
        /* presliding distance Fc/σ0 from 1e-5 to 0.3 of the stroke amplitude */
        if (!fixed0)
            q->th[LF_P_SIGMA0] =
                fc / (ds->xamp * 1e-5 * pow(0.3 / 1e-5, (double)i0 / (double)(N_S0 - 1)));
        if (!fixedv)
            q->th[LF_P_VS] = ds->vmax * 2e-3 * pow(1.0 / 2e-3, (double)i1 / (double)(N_VS - 1));
        q->th[LF_P_FC] = fc;
        if (!fixedfs)
            q->th[LF_P_FS] = fs_ratio[i2] * fc;
        q->th[LF_P_SIGMA1] = 0.0;
        q->th[LF_P_SIGMA2] = 0.0;
        for (f = 0; f < c->nh && !bad; f++) {
            if (lf_replay_vp_sums_opt(c->m, q->th, c->h[f], &gro, Sf, NULL) != LF_OK)
                bad = 1;
            for (j = 0; j < 6; j++)
                S[j] += Sf[j];
        }
        q->ssr = bad ? NAN
                     : vp_solve(S, fix1, fix2, &q->th[LF_P_SIGMA1], &q->th[LF_P_SIGMA2]);
#pragma omp atomic
        done++;
#ifdef _OPENMP
        if (omp_get_thread_num() == 0)
#endif
        {
            size_t d;
#pragma omp atomic read
            d = done;
            if (opt->progress && opt->progress(opt->progress_ctx, d, total)) {
#pragma omp atomic write
                cancelled = 1;
            }
        }
    }
    if (cancelled) {
        free(g);
        return lf_error_set(err, LF_EINTERNAL, "cancelled");
    }
    qsort(g, total, sizeof *g, cmp_gridpt);
    if (isnan(g[0].ssr)) {
        free(g);
        return lf_error_set(err, LF_EINTERNAL, "no grid point gave a finite residual");
    }
    *out = g;
    *nout = total;
    return LF_OK;
}

/* ---- uncertainty and identifiability ------------------------------------ */

static char *dupfmt(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;
#include <stdarg.h>
static char *dupfmt(const char *fmt, ...)
{
    va_list ap;
    char buf[1024], *s;
    size_t n;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    n = strlen(buf) + 1;
    s = malloc(n);
    if (s)
        memcpy(s, buf, n);
    return s;
}

static const char *pin_advice(int j, const double *th, char *buf, size_t size)
{
    double d = th[LF_P_FC] / th[LF_P_SIGMA0];
    switch (j) {
    case LF_P_SIGMA0:
        snprintf(buf, size,
                 "The stiffness shows only in the first ~2·Fc/sigma0 = %.3g m of stroke after each "
                 "reversal: more reversals, sampled faster, would pin it.",
                 2 * d);
        break;
    case LF_P_SIGMA1:
        snprintf(buf, size,
                 "A test with small-amplitude, high-frequency motion inside the presliding range "
                 "(stroke amplitude below Fc/sigma0 = %.3g m, e.g. a 20-50 Hz dither about a held "
                 "position) would pin it: there F = sigma0*x + (sigma1+sigma2)*v and the damping "
                 "shows in the force's phase.",
                 d);
        break;
    case LF_P_SIGMA2:
        snprintf(buf, size, "It is the slope of the sliding force against velocity: a test "
                            "sliding at several higher constant velocities would pin it.");
        break;
    case LF_P_FC:
    case LF_P_FS:
        snprintf(buf, size,
                 "Fs shows just after breakaway and Fc well above vs = %.3g m/s: a test with "
                 "holds (sticking) and with fast sliding would separate them.",
                 th[LF_P_VS]);
        break;
    case LF_P_VS:
        snprintf(buf, size,
                 "A test that slides at constant velocities between 0.3*vs and 3*vs (%.3g to "
                 "%.3g m/s, e.g. the ramps of a 'steps' program) would pin it.",
                 0.3 * th[LF_P_VS], 3 * th[LF_P_VS]);
        break;
    default:
        snprintf(buf, size, "A test that exercises it more strongly would pin it.");
    }
    return buf;
}

static void warn(lf_fit_result *res, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The residuals r (counted rows of all files) and their sum of squares *ss
 * at θ in each history's other between-sample model (ro->between is set
 * per file).  0 when the model cannot be replayed there. */
static int alt_residuals(fitctx *c, const double *th, lf_replay_options *ro, double *r,
                         double *ss)
{
    size_t f, i, row = 0;
    double s = 0.0;
    for (f = 0; f < c->nh; f++) {
        const lf_history *h = c->h[f];
        ro->between = h->between == LF_BETWEEN_SMOOTH ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
        if (lf_replay_opt(c->m, th, h, ro, c->F, NULL, NULL) != LF_OK)
            return 0;
        for (i = 0; i < h->n; i++) {
            if (h->mask && !h->mask[i])
                continue;
            r[row] = h->f[i] - c->F[i];
            s += r[row] * r[row];
            row++;
        }
    }
    *ss = s;
    return isfinite(s);
}

/* Step 5 (fit.h): the fit under the other between-sample assumption,
 * linearised.  U (n × p, the left singular vectors of the relative
 * sensitivities), S, V and colscale come from the SVD of uncertainty();
 * thlo/thhi: the free parameters' bounds in θ.  The chord iteration
 *     w ← w + V·S⁻¹·Uᵀ·(f − F_alt(θ(w))),   θ_k(w) = θ̂_k·e^{w_k} (log)
 *                                          or θ̂_k + w_k·colscale_k,
 * held inside the bounds, from w = 0, eight times at most, a step that
 * raises the sum of squares halved (one replay of every file per try).
 * A rejection of the other model is claimed only when it survives what a
 * further step could still gain, ‖Uᵀr‖². */
static void between_dependence(fitctx *c, const double *th, const gsl_matrix *U,
                               const gsl_vector *S, const gsl_matrix *V,
                               const double *colscale, const double *thlo,
                               const double *thhi, lf_fit_result *res)
{
    const size_t n = c->n, p = c->nfree, np = c->np;
    lf_paramset *ps = res->params;
    lf_replay_options ro;
    double ta[MAXP], w[MAXP], g[MAXP], *r = malloc(n * sizeof *r), *r2 = malloc(n * sizeof *r2);
    double smax, rms = NAN, dchi, ss = 0.0, pred;
    double worst = 0.0;
    int kworst = -1, settled;
    size_t i, k;
    int it, alt;
    if (!r || !r2 || p == 0)
        goto done;
    alt = c->h[0]->between == LF_BETWEEN_SMOOTH ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
    res->between = (int)c->h[0]->between;
    snprintf(ps->fit.between, sizeof ps->fit.between, "%s", lf_between_name(c->h[0]->between));
    snprintf(ps->fit.between_alt, sizeof ps->fit.between_alt, "%s",
             lf_between_name((lf_between)alt));
    lf_replay_default_options(&ro);
    smax = gsl_vector_get(S, 0);
    memcpy(ta, th, np * sizeof *ta);
    memset(w, 0, sizeof w);
    if (!alt_residuals(c, ta, &ro, r, &ss))
        goto done;
    for (it = 0; it < 8; it++) {
        double dw[MAXP], lam = 1.0, wmax = 0.0;
        int bt, accepted = 0;
        /* g = S⁻¹·Uᵀ·r, then dw = V·g */
        for (k = 0; k < p; k++) {
            double sk = gsl_vector_get(S, k), d = 0.0;
            for (i = 0; i < n; i++)
                d += gsl_matrix_get(U, i, k) * r[i];
            g[k] = sk > 1e-13 * smax ? d / sk : 0.0;
        }
        for (k = 0; k < p; k++) {
            dw[k] = 0.0;
            for (i = 0; i < p; i++)
                dw[k] += gsl_matrix_get(V, k, i) * g[i];
        }
        /* a step that raises the sum of squares is halved (the other
         * model's SSR can be rough, e.g. with a clearance), at most 4 times */
        for (bt = 0; bt < 5 && !accepted; bt++, lam *= 0.5) {
            double tt[MAXP], st;
            memcpy(tt, ta, np * sizeof *tt);
            for (k = 0; k < p; k++) {
                const int a = c->idx[k];
                double wk = w[k] + lam * dw[k];
                double v = c->logp[k] ? th[a] * exp(fmax(fmin(wk, 50.0), -50.0))
                                      : th[a] + wk * colscale[k];
                tt[a] = fmin(fmax(v, thlo[k]), thhi[k]);
            }
            if (!alt_residuals(c, tt, &ro, r2, &st) || !(st <= ss))
                continue;
            accepted = 1;
            for (k = 0; k < p; k++) {
                w[k] += lam * dw[k];
                wmax = fmax(wmax, fabs(lam * dw[k]));
            }
            memcpy(ta, tt, np * sizeof *ta);
            memcpy(r, r2, n * sizeof *r);
            ss = st;
        }
        if (!accepted || wmax < 1e-6)
            break;
    }
    /* what a further Gauss-Newton step could still gain, ‖Uᵀr‖² (first
     * order): a rejection of the other model must survive it */
    pred = 0.0;
    for (k = 0; k < p; k++) {
        double sk = gsl_vector_get(S, k), d = 0.0;
        if (!(sk > 1e-13 * smax))
            continue;
        for (i = 0; i < n; i++)
            d += gsl_matrix_get(U, i, k) * r[i];
        pred += d * d;
    }
    rms = sqrt(ss / (double)n);
    res->between_rms = rms;
    ps->fit.between_alt_rms = rms;
    /* which assumption the data prefer: ΔSSR in units of σ²; beyond
     * χ²₁(0.999) = 10.83 the data reject the other.  The linearised refit
     * can only overstate the other's SSR: a preference for the other is
     * safe, a rejection of it only once the refit has settled. */
    dchi = (rms * rms - res->rms * res->rms) * (double)n / (res->sigma * res->sigma);
    res->between_dchi = dchi;
    settled = dchi - pred / (res->sigma * res->sigma) >= LF_FIT_BETWEEN_DECISIVE ||
              pred < res->sigma * res->sigma;
    for (k = 0; k < p; k++) {
        const int a = c->idx[k];
        double shift = ta[a] - th[a], se = ps->stderr_[a];
        res->between_value[a] = ta[a];
        ps->between_shift[a] = shift;
        ps->between_sensitive[a] = (signed char)(isfinite(se) && fabs(shift) > se &&
                                                 fabs(dchi) < LF_FIT_BETWEEN_DECISIVE);
        if (isfinite(se) && fabs(shift) / se > fabs(worst))
            worst = fabs(shift) / se, kworst = (int)k;
    }
    if (dchi <= -LF_FIT_BETWEEN_DECISIVE)
        warn(res,
             "The data fit a %s stroke between samples better than the %s one fitted (a sum "
             "of squares lower by %.3g times the noise variance): refit with --between %s.",
             lf_between_name((lf_between)alt), lf_between_name(c->h[0]->between), -dchi,
             lf_between_name((lf_between)alt));
    if (dchi >= LF_FIT_BETWEEN_DECISIVE && !settled) {
        snprintf(res->between_summary, sizeof res->between_summary,
                 "The refit under a %s stroke between samples, linearised, did not settle far "
                 "enough to compare the two: refit with --between %s to see how far the "
                 "estimates depend on what the stroke does between samples.",
                 alt == LF_BETWEEN_LINEAR ? "straight-line" : "smooth",
                 lf_between_name((lf_between)alt));
    } else if (dchi >= LF_FIT_BETWEEN_DECISIVE && kworst >= 0 && worst > 1.0) {
        const int a = c->idx[kworst];
        snprintf(res->between_summary, sizeof res->between_summary,
                 "Under a %s stroke between samples the estimates would move by up to %.2g "
                 "standard errors (%s: %.4g instead of %.4g %s), but the data reject that "
                 "assumption: it leaves a sum of squares higher by %.3g times the noise "
                 "variance.",
                 alt == LF_BETWEEN_LINEAR ? "straight-line" : "smooth", worst,
                 c->m->param[a].name, ta[a], th[a], c->m->param[a].unit, dchi);
    }
    for (k = 0; k < p; k++) {
        const int a = c->idx[k];
        const lf_param_info *pi = &c->m->param[a];
        double shift = ta[a] - th[a], se = ps->stderr_[a], ratio = fabs(shift) / se;
        if (ps->between_sensitive[a] > 0 && !ps->between_note[a]) {
            /* the interval between samples; the shift, a discretisation's,
             * falls with it while the standard error falls with its square
             * root (at a fixed test length): ratio ∝ √h */
            double dt = c->h[0]->n > 1 ? (c->h[0]->t[c->h[0]->n - 1] - c->h[0]->t[0]) /
                                             (double)(c->h[0]->n - 1)
                                       : NAN;
            double rate = 1.0 / dt, pin = rate * ratio * ratio;
            ps->between_note[a] = dupfmt(
                "%s depends on what the stroke does between samples, and these data cannot "
                "tell: refitted with a %s stroke between samples (instead of %s) it moves from "
                "%.4g to %.4g %s, %.1f standard errors, while the fit is as good (the sums of "
                "squares differ by %.2g times the noise variance). It is set by what happens "
                "inside one %.3g ms sample interval (the presliding range Fc/sigma0 = %.3g m "
                "takes a few ms to cross): sample faster — about %.3g Hz instead of %.3g Hz "
                "would bring the difference below one standard error, if it falls in "
                "proportion to the sample interval — or use a test designed for it.",
                pi->name, alt == LF_BETWEEN_LINEAR ? "straight-line" : "smooth",
                alt == LF_BETWEEN_LINEAR ? "a smooth one" : "a straight line", th[a], ta[a],
                pi->unit, ratio, fabs(dchi), 1e3 * dt, th[LF_P_FC] / th[LF_P_SIGMA0], pin, rate);
        }
    }
done:
    free(r);
    free(r2);
}

/* The 95 % interval of free parameter j, corrected along its profile: the
 * linearised interval moves θ_j by ±tq·se with the other parameters on
 * their conditional optimum (the covariance column: the profile's path to
 * first order), which should raise the SSR by tq²·s².  The SSR actually
 * reached there, a·s², says how far the quadratic picture is off on each
 * side; the half-widths are scaled by √(tq²/a) (in [0.5, 3]: the
 * correction of a mildly curved SSR, not a search).  *cl, *ch: the
 * factors below and above (1 when the step leaves the bounds or the model
 * cannot be evaluated).  2 replays of every file. */
static void profile_corrections(fitctx *c, const double *th, const lf_fit_result *res,
                                size_t j, double tq, const double *colscale, const double *ulo,
                                const double *uhi, double *cl, double *ch)
{
    const size_t p = c->nfree, np = c->np;
    const int a = c->idx[j];
    const double se = sqrt(res->cov[(size_t)a * np + (size_t)a]), s2 = res->sigma * res->sigma;
    int side;
    *cl = *ch = 1.0;
    if (!(se > 0.0) || !isfinite(se) || !(s2 > 0.0))
        return;
    for (side = -1; side <= 1; side += 2) {
        double t2[MAXP], ssr, f;
        size_t k;
        int ok = 1;
        memcpy(t2, th, np * sizeof *t2);
        for (k = 0; k < p; k++) {
            const int b = c->idx[k];
            /* Δθ_b = side·tq·cov_bj/se_j; in the fitted variable u */
            double d = side * tq * res->cov[(size_t)b * np + (size_t)a] / se, du;
            if (!isfinite(d)) {
                ok = 0;
                break;
            }
            du = c->logp[k] ? d / colscale[k] : d / c->scale[k];
            if (c->logp[k]) {
                double uu = log(th[b]) + du;
                if (uu < ulo[k] || uu > uhi[k])
                    ok = 0;
                t2[b] = exp(uu);
            } else {
                double uu = th[b] / c->scale[k] + du;
                if (uu < ulo[k] || uu > uhi[k])
                    ok = 0;
                t2[b] = uu * c->scale[k];
            }
        }
        if (!ok)
            continue;
        ssr = ssr_at(c, t2);
        if (!isfinite(ssr) || !(ssr > res->ssr))
            continue;
        f = sqrt(tq * tq * s2 / (ssr - res->ssr));
        f = f < 0.5 ? 0.5 : (f > 3.0 ? 3.0 : f);
        if (side < 0)
            *cl = f;
        else
            *ch = f;
    }
}

static int uncertainty(fitctx *c, const double *u, const double *ulo, const double *uhi,
                       lf_fit_result *res, lf_error *err)
{
    const size_t n = c->n, p = c->nfree, np = c->np;
    double th[MAXP], *J = NULL, *r = NULL, colscale[MAXP], tq;
    gsl_matrix *A = NULL, *V = NULL, *U = NULL;
    gsl_vector *S = NULL, *work = NULL;
    size_t i, j, k;
    int rc = LF_OK;
    lf_paramset *ps = res->params;

    u_to_theta(c, u, th);
    J = malloc(n * p * sizeof *J);
    r = malloc(n * sizeof *r);
    res->cov = malloc(np * np * sizeof(double));
    res->corr = malloc(np * np * sizeof(double));
    res->null_vector = calloc(p ? p : 1, sizeof(double));
    if (!J || !r || !res->cov || !res->corr || !res->null_vector) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (i = 0; i < np * np; i++)
        res->cov[i] = res->corr[i] = NAN;
    if (eval_cb(c, u, r, J) != 0) {
        rc = lf_error_set(err, LF_EINTERNAL, "the model cannot be evaluated at the optimum");
        goto done;
    }
    res->sigma = n > p ? sqrt(res->ssr / (double)(n - p)) : NAN;
    if (p == 0)
        goto done;
    A = gsl_matrix_alloc(n, p);
    V = gsl_matrix_alloc(p, p);
    S = gsl_vector_alloc(p);
    work = gsl_vector_alloc(p);
    if (!A || !V || !S || !work) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    /* relative sensitivities: ∂F/∂ln θ (∂F/∂θ · θ), or · scale at θ = 0 */
    for (k = 0; k < p; k++) {
        double d = dtheta_du(c, k, th), t = th[c->idx[k]];
        colscale[k] = t != 0.0 ? fabs(t) : c->scale[k];
        for (i = 0; i < n; i++)
            gsl_matrix_set(A, i, k, -J[i * p + k] / d * colscale[k]);
    }
    for (k = 0; k < p; k++) {
        double s = 0.0;
        for (i = 0; i < n; i++)
            s += gsl_matrix_get(A, i, k) * gsl_matrix_get(A, i, k);
        res->rel_effect[c->idx[k]] = sqrt(s / (double)n);
    }
    if (gsl_linalg_SV_decomp(A, V, S, work) != GSL_SUCCESS) {
        rc = lf_error_set(err, LF_EINTERNAL, "SVD of the Jacobian failed");
        goto done;
    }
    {
        double smax = gsl_vector_get(S, 0);
        for (k = 0; k < p; k++)
            res->singular[k] = gsl_vector_get(S, k) / res->sigma;
        for (k = 0; k < p; k++)
            res->null_vector[k] = gsl_matrix_get(V, k, p - 1);
        /* covariance of the relative parameters: s²·V·Σ⁻²·Vᵀ */
        for (j = 0; j < p; j++)
            for (k = 0; k < p; k++) {
                double cjk = 0.0;
                for (i = 0; i < p; i++) {
                    double si = gsl_vector_get(S, i);
                    if (si > 1e-13 * smax)
                        cjk += gsl_matrix_get(V, j, i) * gsl_matrix_get(V, k, i) / (si * si);
                    else if (j == k && fabs(gsl_matrix_get(V, j, i)) > 1e-6)
                        cjk = INFINITY;
                }
                res->cov[(size_t)c->idx[j] * np + (size_t)c->idx[k]] =
                    res->sigma * res->sigma * cjk * colscale[j] * colscale[k];
            }
    }
    /* A now holds U */
    U = A;
    tq = n > p + 1 ? gsl_cdf_tdist_Pinv(0.975, (double)(n - p)) : 1.96;
    for (j = 0; j < p; j++) {
        const int a = c->idx[j];
        double var = res->cov[(size_t)a * np + (size_t)a], se = sqrt(var), rel;
        for (k = 0; k < p; k++) {
            const int b = c->idx[k];
            double vb = res->cov[(size_t)b * np + (size_t)b];
            res->corr[(size_t)a * np + (size_t)b] =
                res->cov[(size_t)a * np + (size_t)b] / sqrt(var * vb);
        }
        ps->stderr_[a] = se;
        /* relative precision; a value of exactly 0 (on its bound) cannot be
         * told from zero at all */
        rel = th[a] != 0.0 ? se / fabs(th[a]) : INFINITY;
        {
            double cl, ch;
            profile_corrections(c, th, res, j, tq, colscale, ulo, uhi, &cl, &ch);
            if (c->logp[j]) {
                ps->ci_lo[a] = th[a] * exp(-cl * tq * se / colscale[j]);
                ps->ci_hi[a] = th[a] * exp(ch * tq * se / colscale[j]);
            } else {
                ps->ci_lo[a] = th[a] - cl * tq * se;
                ps->ci_hi[a] = th[a] + ch * tq * se;
            }
        }
        /* identifiable: the 95 % interval is narrower than the value itself */
        ps->identifiable[a] = (signed char)(isfinite(rel) && tq * rel < 1.0);
        if (!ps->identifiable[a]) {
            char adv[512], conf[160] = "";
            double best = 0.0;
            int bk = -1;
            for (k = 0; k < p; k++) {
                double cc = res->corr[(size_t)a * np + (size_t)c->idx[k]];
                if (k != j && isfinite(cc) && fabs(cc) > fabs(best)) {
                    best = cc;
                    bk = c->idx[k];
                }
            }
            if (bk >= 0 && fabs(best) > 0.9)
                snprintf(conf, sizeof conf, " It trades off against %s (correlation %+.2f).",
                         c->m->param[bk].name, best);
            if (th[a] == 0.0) {
                /* the linearised effect of a value as large as the interval allows */
                double reach = tq * se, eff = res->rel_effect[a] * reach / colscale[j];
                res->explain[a] = dupfmt(
                    "%s cannot be told from zero in this test: the fit puts it at 0 (its lower "
                    "bound) and the data only bound it below %.3g %s; even that much would move "
                    "the force by %.3g N rms, against a residual of %.3g N.%s %s",
                    c->m->param[a].name, reach, c->m->param[a].unit, eff, res->sigma, conf,
                    pin_advice(a, th, adv, sizeof adv));
            } else {
                res->explain[a] = dupfmt(
                    "%s cannot be determined from this test: changing it by 100%% moves the "
                    "force by only %.3g N rms, against a residual of %.3g N, so its 95%% "
                    "interval (%.3g to %.3g %s) is wider than the value itself.%s %s",
                    c->m->param[a].name, res->rel_effect[a], res->sigma, ps->ci_lo[a],
                    ps->ci_hi[a], c->m->param[a].unit, conf, pin_advice(a, th, adv, sizeof adv));
            }
        }
    }
    {
        double thlo[MAXP], thhi[MAXP];
        for (k = 0; k < p; k++) {
            thlo[k] = c->logp[k] ? exp(ulo[k]) : ulo[k] * c->scale[k];
            thhi[k] = c->logp[k] ? exp(uhi[k]) : uhi[k] * c->scale[k];
        }
        between_dependence(c, th, U, S, V, colscale, thlo, thhi, res);
    }
done:
    free(J);
    free(r);
    gsl_matrix_free(A);
    gsl_matrix_free(V);
    gsl_vector_free(S);
    gsl_vector_free(work);
    return rc;
}

/* ---- the driver ----------------------------------------------------------- */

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

static void warn(lf_fit_result *res, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void warn(lf_fit_result *res, const char *fmt, ...)
{
    va_list ap;
    size_t len = strlen(res->warnings);
    if (len + 2 >= sizeof res->warnings)
        return;
    if (len)
        res->warnings[len++] = ' ';
    va_start(ap, fmt);
    vsnprintf(res->warnings + len, sizeof res->warnings - len, fmt, ap);
    va_end(ap);
}

/* Sets up the variable map; bounds in u space into lo/hi. */
static int setup(fitctx *c, const lf_model *m, const lf_history *const *h, size_t nh,
                 const lf_fit_options *opt, const datasum *ds, double *lo, double *hi,
                 lf_error *err)
{
    size_t f, j, k = 0;
    memset(c, 0, sizeof *c);
    c->m = m;
    c->h = h;
    c->nh = nh;
    c->np = m->np;
    for (f = 0; f < nh; f++) {
        c->n += lf_history_count(h[f]);
        if (h[f]->n > c->nmax)
            c->nmax = h[f]->n;
    }
    lf_model_typical(m, c->theta);
    c->theta[LF_P_FC] = ds->fc0;
    c->theta[LF_P_FS] = 1.1 * ds->fc0;
    c->theta[LF_P_SIGMA2] = ds->s2_0;
    c->theta[LF_P_SIGMA0] = ds->fc0 / (1e-3 * ds->xamp);
    c->theta[LF_P_SIGMA1] = 0.0;
    c->theta[LF_P_VS] = 0.1 * ds->vmax;
    for (j = 0; j < m->np; j++) {
        double dlo, dhi, sc = 1.0;
        if (opt->fixed[j]) {
            c->theta[j] = opt->fix_value[j];
            continue;
        }
        switch ((int)j) {
        case LF_P_SIGMA0:
            dlo = ds->fc0 / ds->xamp;
            dhi = ds->fc0 / (1e-8 * ds->xamp);
            break;
        case LF_P_FC:
        case LF_P_FS:
            dlo = ds->fc0 / 50.0;
            dhi = ds->fc0 * 50.0;
            break;
        case LF_P_VS:
            dlo = ds->vmax * 1e-5;
            dhi = ds->vmax * 1e2;
            break;
        case LF_P_SIGMA1:
        case LF_P_SIGMA2:
            sc = ds->fc0 / ds->vmax;
            dlo = 0.0;
            dhi = INFINITY;
            break;
        default: {
            /* an effect's parameter: its own bounds; a scale from the data
             * for forces, else from its typical value */
            const lf_param_info *pi = &m->param[j];
            dlo = pi->lo;
            dhi = pi->hi;
            if (strcmp(pi->unit, "N") == 0)
                sc = 0.01 * ds->fc0;
            else if (pi->typical != pi->null_value)
                sc = fabs(pi->typical - pi->null_value);
            else
                sc = 1.0;
            break;
        }
        }
        if (!isnan(opt->lo[j]))
            dlo = opt->lo[j];
        if (!isnan(opt->hi[j]))
            dhi = opt->hi[j];
        if (!(dlo < dhi))
            return lf_error_set(err, LF_EUSAGE, "bounds for %s: the lower (%g) must be below "
                                                "the upper (%g)", m->param[j].name, dlo, dhi);
        c->idx[k] = (int)j;
        c->logp[k] = m->param[j].positive;
        c->scale[k] = sc;
        if (c->logp[k]) {
            if (!(dlo > 0))
                dlo = dhi * 1e-12;
            lo[k] = log(dlo);
            hi[k] = isfinite(dhi) ? log(dhi) : INFINITY;
        } else {
            lo[k] = dlo / sc;
            hi[k] = dhi / sc;
        }
        k++;
    }
    c->nfree = k;
    c->F = malloc(c->nmax * sizeof(double));
    c->dF = malloc(c->nmax * c->np * sizeof(double));
    if (m->n_effects) {
        c->rp = malloc(c->n * sizeof(double));
        c->rm = malloc(c->n * sizeof(double));
        if (!c->rp || !c->rm)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    if (!c->F || !c->dF)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    return LF_OK;
}

static void clamp_u(const fitctx *c, const double *lo, const double *hi, double *u)
{
    size_t k;
    for (k = 0; k < c->nfree; k++) {
        if (u[k] < lo[k])
            u[k] = lo[k];
        if (u[k] > hi[k])
            u[k] = hi[k];
    }
}

int lf_fit(const lf_model *m, const lf_history *const *h, size_t nh, const lf_fit_options *opt_in,
           lf_fit_result **out, lf_error *err)
{
    lf_fit_options opt;
    fitctx c;
    datasum ds;
    lf_fit_result *res = NULL;
    gridpt *grid = NULL;
    size_t ngrid = 0, f, k, j;
    double lo[MAXP], hi[MAXP], ubest[MAXP], th[MAXP], best_cost = INFINITY, t0 = now_s();
    const char *method;
    const char *alg = NULL;
    int use_grid, local, rc = LF_OK, any_ok = 0;
    lf_lsq_options lopt;
    lf_lsq_summary lsum;

    memset(&c, 0, sizeof c);
    if (out)
        *out = NULL;
    if (!m || !h || !nh || !out)
        return lf_error_set(err, LF_EINTERNAL, "lf_fit: NULL argument");
    if (opt_in)
        opt = *opt_in;
    else
        lf_fit_default_options(&opt);
    for (f = 0; f < nh; f++) {
        size_t i;
        if (!h[f] || !h[f]->f || h[f]->n < 3)
            return lf_error_set(err, LF_EDATA, "data set %zu has no force or too few samples",
                                f + 1);
        for (i = 0; i < h[f]->n; i++)
            if (!isfinite(h[f]->f[i]) || !isfinite(h[f]->v[i]) || !isfinite(h[f]->t[i]))
                return lf_error_set(err, LF_EDATA,
                                    "%s: sample %zu is not finite (NaN or Inf); nothing is fitted",
                                    h[f]->source ? h[f]->source : "data", i + 1);
    }
    method = opt.method && *opt.method ? opt.method : "auto";
    if (strcmp(method, "auto") == 0) {
        use_grid = !opt.start;
        local = 1;
    } else if (strcmp(method, "grid") == 0) {
        use_grid = 1;
        local = 0;
    } else if (strcmp(method, "ceres") == 0) {
        use_grid = !opt.start;
        local = 1;
    } else if (strncmp(method, "nlopt:", 6) == 0 && method[6]) {
        alg = method + 6;
        use_grid = !opt.start;
        local = 2;
    } else {
        return lf_error_set(err, LF_EUSAGE,
                            "--method '%s': expected auto, grid, ceres or nlopt:ALGORITHM "
                            "(e.g. nlopt:LN_BOBYQA, nlopt:GN_CRS2_LM)",
                            method);
    }
    {
        /* held values must be physical: a caller's error, not a failed fit */
        double pv[LF_MODEL_MAX_PARAMS];
        int anyfix = 0;
        lf_model_typical(m, pv);
        for (j = 0; j < m->np; j++)
            if (opt.fixed[j]) {
                pv[j] = opt.fix_value[j];
                anyfix = 1;
            }
        if (anyfix && lf_model_check(m, pv, err) != LF_OK) {
            lf_error_prefix(err, "--fix");
            if (err)
                err->status = LF_EUSAGE;
            return LF_EUSAGE;
        }
    }
    /* the local solver's module (lugrefit/modules.h) loads while the grid
     * runs; a missing one is reported before the local stage */
    if (local)
        lf_module_prefetch(local == 1 ? "ceres" : "nlopt");
    if ((rc = summarise(h, nh, &ds, err)) != LF_OK)
        return rc;
    if ((rc = setup(&c, m, h, nh, &opt, &ds, lo, hi, err)) != LF_OK)
        goto fail;
    if (c.nfree == 0) {
        rc = lf_error_set(err, LF_EUSAGE, "every parameter of %s is held (--fix): nothing is left "
                                          "to fit (lugrefit replay evaluates a fixed set)",
                          m->name);
        goto fail;
    }
    if (c.n <= c.nfree) {
        rc = lf_error_set(err, LF_EDATA, "%zu samples cannot determine %zu parameters", c.n,
                          c.nfree);
        goto fail;
    }
    res = calloc(1, sizeof *res);
    if (!res || !(res->params = lf_paramset_alloc(m, err))) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto fail;
    }
    res->np = m->np;
    res->nfree = c.nfree;
    res->n = c.n;
    res->between = (int)h[0]->between;
    res->between_rms = NAN;
    res->between_dchi = NAN;
    for (j = 0; j < MAXP; j++)
        res->between_value[j] = NAN;
    for (k = 0; k < c.nfree; k++)
        res->free_index[k] = c.idx[k];
    snprintf(res->method, sizeof res->method, "%s%s%s", use_grid ? "grid" : "start",
             local ? "+" : "", local == 1 ? "ceres" : (local == 2 ? method : ""));
    if (opt.start) {
        /* by name: a start of a simpler model leaves the new effects at
         * their null values */
        for (j = 0; j < m->np; j++) {
            int q = lf_model_index(opt.start->model, m->param[j].name);
            c.theta[j] = q >= 0 ? opt.start->value[q] : m->param[j].null_value;
        }
        for (j = 0; j < m->np; j++)
            if (opt.fixed[j])
                c.theta[j] = opt.fix_value[j];
        if (lf_model_check(m, c.theta, err) != LF_OK) {
            rc = err ? err->status : LF_EDATA;
            lf_error_prefix(err, "--start");
            goto fail;
        }
    }

    lf_lsq_default_options(&lopt);
    lopt.max_iterations = opt.max_iterations > 0 ? opt.max_iterations : 1000;
    lopt.stall_variances = LF_FIT_STALL_VARIANCES;
    if (use_grid) {
        if ((rc = run_grid(&c, &ds, &opt, &grid, &ngrid, err)) != LF_OK)
            goto fail;
        res->grid_points = ngrid;
    }
    if (local && (rc = lf_module_check(local == 1 ? "ceres" : "nlopt", err)) != LF_OK) {
        lf_error_prefix(err, "the fit's local solver");
        goto fail;
    }
    if (!local) {
        memcpy(th, grid[0].th, m->np * sizeof(double));
        theta_to_u(&c, th, ubest);
        best_cost = 0.5 * grid[0].ssr;
        any_ok = 1;
        res->converged = 1;
    } else {
        /* the starts: the best grid points that are not grid neighbours */
        size_t chosen[16], nch = 0, want = opt.starts > 0 ? (size_t)opt.starts : 3, g;
        if (want > 16)
            want = 16;
        if (use_grid) {
            for (g = 0; g < ngrid && nch < want; g++) {
                size_t q;
                int close = 0;
                if (isnan(grid[g].ssr))
                    break;
                for (q = 0; q < nch; q++) {
                    const gridpt *a = &grid[g], *b = &grid[chosen[q]];
                    if (abs(a->i0 - b->i0) <= 1 && abs(a->i1 - b->i1) <= 1 &&
                        abs(a->i2 - b->i2) <= 1)
                        close = 1;
                }
                if (!close)
                    chosen[nch++] = g;
            }
        } else {
            nch = 1;
        }
        /* An effect whose null value is a flat spot of the SSR (a lag of 0,
         * a fade at infinity) is also started from its typical value, from
         * the best point found. */
        size_t extra = 0, e;
        for (e = LF_P_NBASE; e < m->np; e++)
            if (!opt.fixed[e] && m->param[e].typical != m->param[e].null_value)
                extra = 1;
        /* The best start runs to convergence; the others get a short
         * budget and are continued only if they overtake it. */
        /* the model-free noise floor: once a start reaches it, no other
         * basin can be materially better, and the remaining starts are
         * skipped */
        double floor_ssr = 0.0;
        for (f = 0; f < nh; f++) {
            double nf = lf_force_noise_estimate(h[f]);
            floor_ssr = isfinite(floor_ssr) && isfinite(nf)
                            ? floor_ssr + nf * nf * (double)lf_history_count(h[f])
                            : NAN;
        }
        /* The other starts' short budget runs in the straight-line
         * between-sample model, the cheapest (away from the optimum the
         * smooth one may sub-step every interval); a start whose cost there
         * beats the best point's cost in that model is then continued in
         * the histories' own. */
        lf_replay_options lin;
        double bar_lin = NAN;
        int smooth_any = 0;
        lf_replay_default_options(&lin);
        lin.between = LF_BETWEEN_LINEAR;
        for (f = 0; f < nh; f++)
            smooth_any |= h[f]->between == LF_BETWEEN_SMOOTH;
        for (g = 0; g < nch + extra; g++) {
            double u[MAXP];
            if (g > 0 && any_ok && isfinite(floor_ssr) &&
                2.0 * best_cost <= 1.05 * 1.05 * floor_ssr)
                break;
            lf_lsq_problem pb = {c.n, c.nfree, lo, hi, eval_cb, &c};
            lf_lsq_options o2 = lopt;
            lf_error e2;
            if (g == nch) {
                if (!any_ok)
                    break;
                u_to_theta(&c, ubest, th);
                for (e = LF_P_NBASE; e < m->np; e++)
                    if (m->param[e].typical != m->param[e].null_value)
                        th[e] = m->param[e].typical;
            } else if (use_grid)
                memcpy(th, grid[chosen[g]].th, m->np * sizeof(double));
            else
                memcpy(th, c.theta, m->np * sizeof(double));
            for (j = 0; j < m->np; j++)
                if (opt.fixed[j])
                    th[j] = opt.fix_value[j];
            theta_to_u(&c, th, u);
            clamp_u(&c, lo, hi, u);
            if (g > 0 && o2.max_iterations > LF_FIT_SHORT_BUDGET)
                o2.max_iterations = LF_FIT_SHORT_BUDGET;
            if (g > 0 && smooth_any) {
                if (isnan(bar_lin)) {
                    double tb[MAXP];
                    u_to_theta(&c, ubest, tb);
                    bar_lin = 0.5 * ssr_opt(&c, tb, &lin);
                }
                c.ro = &lin;
            }
            rc = local == 1 ? lf_lsq_ceres(&pb, &o2, u, &lsum, &e2)
                            : lf_lsq_nlopt(&pb, alg, &o2, u, &lsum, &e2);
            c.ro = NULL;
            if (rc == LF_EUSAGE) {
                if (err)
                    *err = e2;
                goto fail;
            }
            if (rc != LF_OK)
                continue;
            res->iterations += (size_t)lsum.iterations;
            if (g > 0 && smooth_any) {
                /* promising in the cheap model: continue in the own one */
                if (!(isfinite(lsum.final_cost) && lsum.final_cost < bar_lin))
                    continue;
                rc = local == 1 ? lf_lsq_ceres(&pb, &lopt, u, &lsum, &e2)
                                : lf_lsq_nlopt(&pb, alg, &lopt, u, &lsum, &e2);
                if (rc != LF_OK)
                    continue;
                res->iterations += (size_t)lsum.iterations;
            } else if (g > 0 && !lsum.converged && isfinite(lsum.final_cost) &&
                       lsum.final_cost < best_cost) {
                rc = local == 1 ? lf_lsq_ceres(&pb, &lopt, u, &lsum, &e2)
                                : lf_lsq_nlopt(&pb, alg, &lopt, u, &lsum, &e2);
                if (rc != LF_OK)
                    continue;
                res->iterations += (size_t)lsum.iterations;
            }
            if (isfinite(lsum.final_cost) && lsum.final_cost < best_cost) {
                best_cost = lsum.final_cost;
                bar_lin = NAN;
                memcpy(ubest, u, c.nfree * sizeof(double));
                res->converged = lsum.converged;
                snprintf(res->solver_message, sizeof res->solver_message, "%s", lsum.message);
                any_ok = 1;
            }
        }
        if (!any_ok) {
            rc = lf_error_set(err, LF_EINTERNAL, "the local solver failed from every start");
            goto fail;
        }
    }
    u_to_theta(&c, ubest, th);
    memcpy(res->params->value, th, m->np * sizeof(double));
    for (j = 0; j < m->np; j++)
        res->params->fixed[j] = opt.fixed[j];
    res->ssr = ssr_at(&c, th);
    if (!isfinite(res->ssr)) {
        rc = lf_error_set(err, LF_EINTERNAL, "the fit ended on a non-finite residual (NaN)");
        goto fail;
    }
    res->rms = sqrt(res->ssr / (double)c.n);
    if (local && !res->converged) {
        rc = lf_error_set(err, LF_EINTERNAL,
                          "the fit did not converge within %d iterations (solver: %s); rerun "
                          "with --max-iterations N, or --start from a nearby parameter set",
                          lopt.max_iterations, res->solver_message);
        goto fail;
    }
    for (k = 0; k < c.nfree; k++) {
        double span = hi[k] - lo[k], tol = 1e-6 * (isfinite(span) ? span : 1.0);
        if (ubest[k] <= lo[k] + tol || ubest[k] >= hi[k] - tol) {
            const lf_param_info *pi = &m->param[c.idx[k]];
            res->at_bound[c.idx[k]] = 1;
            warn(res, "%s ended on its %s bound (%g %s): the data would push it %s.", pi->name,
                 ubest[k] <= lo[k] + tol ? "lower" : "upper", th[c.idx[k]], pi->unit,
                 ubest[k] <= lo[k] + tol ? "lower still" : "higher still");
        }
    }
    if ((rc = uncertainty(&c, ubest, lo, hi, res, err)) != LF_OK)
        goto fail;
    {
        double ff = 0.0;
        size_t i;
        for (f = 0; f < nh; f++)
            for (i = 0; i < h[f]->n; i++)
                if (!h[f]->mask || h[f]->mask[i])
                    ff += h[f]->f[i] * h[f]->f[i];
        res->params->fit.present = 1;
        res->params->fit.n = c.n;
        res->params->fit.ssr = res->ssr;
        res->params->fit.rms = res->rms;
        res->params->fit.rel_rms = ff > 0 ? sqrt(res->ssr / ff) : NAN;
        res->params->fit.aic = (double)c.n * log(res->ssr / (double)c.n) + 2.0 * (double)c.nfree;
        res->params->fit.bic = (double)c.n * log(res->ssr / (double)c.n) +
                               (double)c.nfree * log((double)c.n);
        snprintf(res->params->fit.method, sizeof res->params->fit.method, "%s", res->method);
        res->evaluations = c.evals + ngrid;
        res->params->fit.evaluations = res->evaluations;
    }
    for (f = 0; f < nh; f++)
        if (h[f]->source &&
            (rc = lf_paramset_add_data(res->params, h[f]->source, h[f]->sha256,
                                       lf_history_count(h[f]), err)) != LF_OK)
            goto fail;
    res->seconds = now_s() - t0;
    res->params->fit.seconds = res->seconds;
    free(grid);
    free(c.F);
    free(c.dF);
    free(c.rp);
    free(c.rm);
    *out = res;
    return LF_OK;
fail:
    free(grid);
    free(c.F);
    free(c.dF);
    free(c.rp);
    free(c.rm);
    lf_fit_result_free(res);
    return rc ? rc : LF_EINTERNAL;
}

int lf_fit_profile(const lf_model *m, const lf_history *const *h, size_t nh,
                   const lf_fit_result *base, const char *name, double lo, double hi, size_t npts,
                   int logsp, double *values, double *ssr, lf_error *err)
{
    lf_fit_options opt;
    lf_paramset *start;
    int j = m && name ? lf_model_index(m, name) : -1;
    size_t k;
    if (j < 0 || !base || !values || !ssr || npts < 2)
        return lf_error_set(err, LF_EUSAGE, "--profile: unknown parameter '%s'",
                            name ? name : "(null)");
    if (!(lo < hi) || (logsp && !(lo > 0)))
        return lf_error_set(err, LF_EUSAGE, "--profile %s: need 0 < LO < HI (log) or LO < HI",
                            name);
    start = lf_paramset_alloc(m, err);
    if (!start)
        return LF_EINTERNAL;
    memcpy(start->value, base->params->value, m->np * sizeof(double));
    for (k = 0; k < npts; k++) {
        lf_fit_result *r = NULL;
        double x = logsp ? lo * pow(hi / lo, (double)k / (double)(npts - 1))
                         : lo + (hi - lo) * (double)k / (double)(npts - 1);
        size_t q;
        values[k] = x;
        lf_fit_default_options(&opt);
        opt.method = "ceres";
        opt.start = start;
        for (q = 0; q < m->np; q++)
            if (base->params->fixed[q]) {
                opt.fixed[q] = 1;
                opt.fix_value[q] = base->params->value[q];
            }
        opt.fixed[j] = 1;
        opt.fix_value[j] = x;
        if (lf_fit(m, h, nh, &opt, &r, NULL) == LF_OK) {
            ssr[k] = r->ssr;
            memcpy(start->value, r->params->value, m->np * sizeof(double));
        } else {
            ssr[k] = NAN;
        }
        lf_fit_result_free(r);
    }
    lf_paramset_free(start);
    return LF_OK;
}

double lf_force_noise_estimate(const lf_history *h)
{
    size_t i, m = 0;
    double *w, *tmp, cap, ms = 0.0;
    if (!h || !h->f || h->n < 5)
        return NAN;
    w = malloc(h->n * sizeof *w);
    tmp = malloc(h->n * sizeof *tmp);
    if (!w || !tmp) {
        free(w);
        free(tmp);
        return NAN;
    }
    for (i = 2; i + 2 < h->n; i++) {
        const double *f = h->f;
        double d4 = f[i - 2] - 4 * f[i - 1] + 6 * f[i] - 4 * f[i + 1] + f[i + 2];
        w[m++] = d4 * d4;
    }
    memcpy(tmp, w, m * sizeof *tmp);
    qsort(tmp, m, sizeof *tmp, cmp_double);
    cap = 25.0 * tmp[m / 2];
    for (i = 0; i < m; i++)
        ms += (cap > 0 && w[i] > cap) ? cap : w[i];
    free(w);
    free(tmp);
    return sqrt(ms / (double)m / 70.0);
}

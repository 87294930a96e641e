/* lugrefit — which effect is missing: score-test screening of every
 * candidate, likelihood-ratio tests with refits of the promising ones,
 * ranking by ΔBIC, indistinguishable pairs (see diagnose.h). */
#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/priv.h"

#define GS_TOL_BASE 1e-9 /* a base column this close to the others is dropped */
#define GS_TOL_EFF 1e-7  /* an effect column this close to the base span is dropped */
#define DG_MAXSTARTS 20

/* ---- one candidate -------------------------------------------------------- */

typedef struct cand_work {
    const lf_effect_type *type;
    lf_model *m;              /* the extended model */
    size_t ke;                /* effect parameters */
    size_t rank;              /* rank of the effect columns outside the base span */
    double lm;                /* score statistic */
    double ssr_lin;           /* linearised SSR (best of null / typical) */
    double th_null[DG_MAXP];
    double starts[DG_MAXSTARTS][DG_MAXP];
    size_t nstarts;
    double th_fit[DG_MAXP];
    double ssr_fit;
    int refit, failed;
    double *dF;               /* refit: F_E − F_0 over counted rows */
    double screen_bic;
} cand_work;

/* The base: orthonormal basis of J0 and its R factor. */
typedef struct base_work {
    size_t n, p0;             /* counted rows, free base variables */
    double *Q0;               /* n × p0 */
    double R0[DG_MAXP * DG_MAXP];
    unsigned char keep0[DG_MAXP];
    size_t rank0;
    double *r0;               /* residual at theta0, counted rows */
    double ssr0, sigma2;
} base_work;

static void residual_rows(const lf_history *h, const double *F, double *r)
{
    size_t i, row = 0;
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i))
            r[row++] = h->f[i] - F[i];
}

/* Linearisation of candidate cw at theta (base + effect values): the
 * residual there, the effect columns orthogonalised against the base, the
 * SSR after the Gauss–Newton step, and the step itself (u of the extended
 * model's free variables) into step.  lm_out (may be NULL): rᵀPr/σ².
 * Returns 0 ok, 1 unusable point, -1 out of memory. */
static int linearise(const base_work *bw, cand_work *cw, const lf_history *h,
                     const double *theta, const unsigned char *fixed, int forward,
                     double *ssr_lin, double *lm_out, size_t *rank_out, double *step)
{
    dg_fit f;
    size_t n = bw->n, ke = 0, j, k, i;
    double *cols = NULL, *r = NULL, *tmp = NULL, ssr = 0.0;
    double R[DG_MAXP * DG_MAXP], g[DG_MAXP], be[DG_MAXP], g0[DG_MAXP], b0[DG_MAXP];
    unsigned char keep[DG_MAXP];
    int rc = 0;
    if (dg_fit_init(&f, cw->m, h, theta, fixed, NULL) != LF_OK)
        return -1;
    f.nthreads = 1;
    ke = f.nfree - bw->p0;
    cols = malloc((f.nfree * n + 2 * n) * sizeof *cols);
    if (!cols) {
        rc = -1;
        goto done;
    }
    r = cols + f.nfree * n;
    tmp = r + n;
    if (dg_force(cw->m, h, theta, f.F, &ssr) != 0) {
        rc = 1;
        goto done;
    }
    residual_rows(h, f.F, r);
    if (ke == 0) {
        *ssr_lin = ssr;
        if (lm_out)
            *lm_out = 0.0;
        if (rank_out)
            *rank_out = 0;
        memset(step, 0, f.nfree * sizeof *step);
        goto done;
    }
    if (!forward) {
        if (dg_fit_jacobian(&f, theta, bw->p0, cols) != 0) {
            rc = 1;
            goto done;
        }
    } else {
        /* forward differences from the force at theta (screening points
         * away from the null: accuracy matters less than replays) */
        double u[DG_MAXP], up[DG_MAXP], th[DG_MAXP], *Fp = f.fd;
        dg_fit_theta_to_u(&f, theta, u);
        for (k = bw->p0; k < f.nfree; k++) {
            double dd = 1e-7 * fmax(1.0, fabs(u[k]));
            size_t row = 0;
            memcpy(up, u, f.nfree * sizeof *up);
            if (u[k] + dd > f.hi[k])
                dd = -dd;
            up[k] = u[k] + dd;
            dg_fit_u_to_theta(&f, up, th);
            if (dg_force(cw->m, h, th, Fp, NULL) != 0) {
                rc = 1;
                goto done;
            }
            for (i = 0; i < h->n; i++)
                if (dg_counted(h, i))
                    cols[k * n + row++] = (Fp[i] - f.F[i]) / dd;
        }
    }
    {
        double *E = cols + bw->p0 * n;
        double *Ecopy = malloc(ke * n * sizeof *Ecopy);
        size_t rk;
        double red = 0.0, redb = 0.0;
        if (!Ecopy) {
            rc = -1;
            goto done;
        }
        memcpy(Ecopy, E, ke * n * sizeof *E);
        rk = dg_gs_orth(bw->Q0, bw->rank0 ? bw->p0 : 0, E, n, ke, GS_TOL_EFF, R, keep);
        dg_gs_project(E, n, ke, keep, r, g);
        for (j = 0; j < ke; j++)
            red += g[j] * g[j];
        dg_gs_solve(R, ke, keep, g, be);
        /* the base part of the step: β0 = R0⁻¹ Q0ᵀ (r − Je·βe) */
        memcpy(tmp, r, n * sizeof *tmp);
        for (j = 0; j < ke; j++)
            if (be[j] != 0.0)
                for (i = 0; i < n; i++)
                    tmp[i] -= Ecopy[j * n + i] * be[j];
        dg_gs_project(bw->Q0, n, bw->p0, bw->keep0, tmp, g0);
        dg_gs_solve(bw->R0, bw->p0, bw->keep0, g0, b0);
        /* the residual's own component in the base span (zero at an exact
         * optimum of the null model) */
        dg_gs_project(bw->Q0, n, bw->p0, bw->keep0, r, g0);
        for (j = 0; j < bw->p0; j++)
            redb += g0[j] * g0[j];
        free(Ecopy);
        *ssr_lin = fmax(ssr - red - redb, 1e-12 * ssr);
        if (lm_out)
            *lm_out = bw->sigma2 > 0 ? red / bw->sigma2 : 0.0;
        if (rank_out)
            *rank_out = rk;
        for (k = 0; k < bw->p0; k++)
            step[k] = b0[k];
        for (k = 0; k < ke; k++)
            step[bw->p0 + k] = be[k];
    }
done:
    free(cols);
    dg_fit_clear(&f);
    return rc;
}

/* theta + step (u space of the extended model), clamped into the bounds. */
static int apply_step(const cand_work *cw, const lf_history *h, const double *theta,
                      const unsigned char *fixed, const double *step, size_t from, double frac,
                      double *out)
{
    dg_fit f;
    double u[DG_MAXP];
    size_t k;
    if (dg_fit_init(&f, cw->m, h, theta, fixed, NULL) != LF_OK)
        return -1;
    dg_fit_theta_to_u(&f, theta, u);
    for (k = from; k < f.nfree; k++) {
        u[k] += frac * step[k];
        if (u[k] < f.lo[k])
            u[k] = f.lo[k];
        if (u[k] > f.hi[k])
            u[k] = f.hi[k];
    }
    dg_fit_u_to_theta(&f, u, out);
    dg_fit_clear(&f);
    return 0;
}

/* Screening of one candidate.
 *   1. The score test at the null (central differences), and the
 *      Gauss–Newton step it implies (two starts: with and without the
 *      base parameters' share of the step).
 *   2. A ladder of strengths along the effect's typical direction,
 *      null + f·(typical − null), f = 1e-4 … 10 in half decades (and −f for a parameter
 *      that may take either sign), at the base parameters: one replay
 *      each.  It catches what a derivative at the null cannot: a null that
 *      is a flat spot (a fade with no heating yet), or an effect that does
 *      not switch on continuously.  The best rung is linearised (forward
 *      differences) and gives further starts. */
static const double LADDER[] = {1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0};
#define NLADDER (sizeof LADDER / sizeof *LADDER)

static void add_start(cand_work *cw, const double *th)
{
    if (cw->nstarts < DG_MAXSTARTS)
        memcpy(cw->starts[cw->nstarts++], th, cw->m->np * sizeof *th);
}

/* th = null + f·(typical − null) over the effect's free parameters, clamped
 * into the bounds.  Returns 0 when no parameter moves. */
static int rung(const cand_work *cw, const lf_model *m0, const unsigned char *fixed, double f,
                double *th)
{
    size_t j;
    int any = 0;
    memcpy(th, cw->th_null, cw->m->np * sizeof *th);
    for (j = 0; j < cw->ke; j++) {
        const lf_param_info *pi = &cw->type->param[j];
        double v;
        if (pi->typical == pi->null_value || (fixed && fixed[m0->np + j]))
            continue;
        v = pi->null_value + f * (pi->typical - pi->null_value);
        v = fmin(fmax(v, pi->lo), pi->hi);
        if ((pi->positive && !(v > 0)) || v == pi->null_value)
            continue;
        th[m0->np + j] = v;
        any = 1;
    }
    return any;
}

static int two_sided(const cand_work *cw)
{
    size_t j;
    for (j = 0; j < cw->ke; j++) {
        const lf_param_info *pi = &cw->type->param[j];
        if (pi->typical != pi->null_value && pi->lo < pi->null_value && pi->null_value < pi->hi)
            return 1;
    }
    return 0;
}

static int screen_one(const base_work *bw, cand_work *cw, const lf_history *h,
                      const lf_model *m0, const double *theta0, const unsigned char *fixed)
{
    double step[DG_MAXP], th[DG_MAXP], best_th[DG_MAXP], tmp[DG_MAXP], ssr_null, ssr_t;
    double best = INFINITY, *F = NULL;
    size_t j, rank = 0, q;
    int rc, sides, sd;
    memcpy(cw->th_null, theta0, m0->np * sizeof *theta0);
    for (j = 0; j < cw->ke; j++)
        cw->th_null[m0->np + j] = cw->type->param[j].null_value;
    cw->nstarts = 0;
    add_start(cw, cw->th_null);
    rc = linearise(bw, cw, h, cw->th_null, fixed, 0, &ssr_null, &cw->lm, &rank, step);
    if (rc < 0)
        return -1;
    cw->rank = rc == 0 ? rank : 0;
    cw->ssr_lin = rc == 0 ? ssr_null : bw->ssr0;
    if (rc == 0) {
        if (apply_step(cw, h, cw->th_null, fixed, step, 0, 1.0, tmp) == 0)
            add_start(cw, tmp);
        if (apply_step(cw, h, cw->th_null, fixed, step, bw->p0, 1.0, tmp) == 0)
            add_start(cw, tmp);
    }
    if (!(F = malloc(h->n * sizeof *F)))
        return -1;
    sides = two_sided(cw) ? 2 : 1;
    for (sd = 0; sd < sides; sd++)
        for (q = 0; q < NLADDER; q++) {
            if (!rung(cw, m0, fixed, (sd ? -1.0 : 1.0) * LADDER[q], th))
                continue;
            if (dg_force(cw->m, h, th, F, &ssr_t) != 0)
                continue;
            if (ssr_t < best) {
                best = ssr_t;
                memcpy(best_th, th, cw->m->np * sizeof *th);
            }
        }
    free(F);
    if (best < bw->ssr0) {
        add_start(cw, best_th);
        if (best < cw->ssr_lin)
            cw->ssr_lin = best;
        rc = linearise(bw, cw, h, best_th, fixed, 1, &ssr_t, NULL, NULL, step);
        if (rc < 0)
            return -1;
        if (rc == 0) {
            if (ssr_t < cw->ssr_lin)
                cw->ssr_lin = ssr_t;
            if (apply_step(cw, h, best_th, fixed, step, 0, 1.0, tmp) == 0)
                add_start(cw, tmp);
            if (apply_step(cw, h, best_th, fixed, step, bw->p0, 1.0, tmp) == 0)
                add_start(cw, tmp);
        }
    }
    return 0;
}

/* The deep search, for a model that is clearly off the noise floor when
 * no candidate explained it cheaply: a ladder of starts for each effect,
 * its parameters set to 1e-4 ... 100 times their typical distance from the
 * null (decades), the base parameters carried from the previous rung, and
 * at each rung DEEP_ITER Levenberg–Marquardt iterations over all the
 * parameters (finite differences); it stops where the SSR has risen twice
 * in a row beyond four times the null's.  The best point found starts a
 * full refit.  A lag, a delay or a gap
 * far beyond its typical size sits behind a local minimum at the null
 * that neither the score test nor a refit from the null can see past. */
static const double DEEP_FACTORS[] = {1e-4, 1e-3, 1e-2, 0.1, 1.0, 10.0, 100.0};
#define NDEEP (sizeof DEEP_FACTORS / sizeof *DEEP_FACTORS)
#define DEEP_ITER 3

static int deep_one(cand_work *cw, const lf_history *h, const lf_model *m0,
                    const unsigned char *fixed, double ssr0, double *best_ssr)
{
    double th[DG_MAXP], best_th[DG_MAXP], s, best = INFINITY, last = INFINITY;
    int rising = 0;
    unsigned char fx[DG_MAXP];
    size_t q, j;
    int found = 0;
    memcpy(th, cw->th_null, cw->m->np * sizeof *th);
    memcpy(fx, fixed, DG_MAXP);
    for (q = 0; q < NDEEP; q++) {
        dg_fit f;
        int any = 0, rc;
        for (j = 0; j < cw->ke; j++) {
            const lf_param_info *pi = &cw->type->param[j];
            double v;
            if (pi->typical == pi->null_value || (fixed && fixed[m0->np + j]))
                continue;
            v = pi->null_value + DEEP_FACTORS[q] * (pi->typical - pi->null_value);
            v = fmin(fmax(v, pi->lo), pi->hi);
            if (pi->positive && !(v > 0))
                continue;
            th[m0->np + j] = v;
            any = 1;
        }
        if (!any)
            break;
        if (dg_fit_init(&f, cw->m, h, th, fx, NULL) != LF_OK)
            return -1;
        f.nthreads = 1;
        rc = dg_fit_run(&f, th, DEEP_ITER, &s, NULL);
        dg_fit_clear(&f);
        if (rc == LF_EINTERNAL)
            return -1;
        if (rc != LF_OK || !isfinite(s))
            break;
        if (s < best) {
            best = s;
            memcpy(best_th, th, cw->m->np * sizeof *th);
            found = 1;
        }
        /* rising twice and already twice the null's rms: larger is worse */
        rising = s > last ? rising + 1 : 0;
        last = s;
        if (rising >= 2 && s > 4.0 * ssr0)
            break;
    }
    if (found) {
        add_start(cw, best_th);
        *best_ssr = best;
    } else
        *best_ssr = INFINITY;
    return 0;
}

/* The refit of one candidate from the best of its starts. */
static int refit_one(const base_work *bw, cand_work *cw, const lf_history *h,
                     const unsigned char *fixed, int max_iter, const double *F0)
{
    dg_fit f;
    double best = INFINITY, th[DG_MAXP], s;
    size_t k, i, row = 0;
    int rc;
    if (dg_fit_init(&f, cw->m, h, cw->th_null, fixed, NULL) != LF_OK)
        return -1;
    free(cw->dF);
    cw->dF = NULL;
    cw->refit = 0;
    memcpy(th, cw->th_null, cw->m->np * sizeof *th);
    for (k = 0; k < cw->nstarts; k++)
        if (dg_force(cw->m, h, cw->starts[k], f.F, &s) == 0 && s < best) {
            best = s;
            memcpy(th, cw->starts[k], cw->m->np * sizeof *th);
        }
    rc = dg_fit_run(&f, th, max_iter, &s, NULL);
    if (rc != LF_OK || !isfinite(s)) {
        dg_fit_clear(&f);
        cw->failed = 1;
        return 0;
    }
    if (s > bw->ssr0) { /* the null itself is a point of the extended model */
        memcpy(th, cw->th_null, cw->m->np * sizeof *th);
        s = bw->ssr0;
    }
    memcpy(cw->th_fit, th, cw->m->np * sizeof *th);
    cw->ssr_fit = s;
    cw->dF = malloc(bw->n * sizeof *cw->dF);
    if (!cw->dF || dg_force(cw->m, h, th, f.F, NULL) != 0) {
        dg_fit_clear(&f);
        return cw->dF ? 0 : -1;
    }
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i)) {
            cw->dF[row] = f.F[i] - F0[i];
            row++;
        }
    cw->refit = 1;
    dg_fit_clear(&f);
    return 0;
}

/* ---- the candidate list ----------------------------------------------------- */

static int in_model(const lf_model *m, const char *name)
{
    size_t k;
    for (k = 0; k < m->n_effects; k++)
        if (strcmp(m->effect[k], name) == 0)
            return 1;
    return 0;
}

/* The effects to test, in registry order. */
static int choose_effects(const lf_registry *reg, const lf_model *m0, const char *list,
                          const lf_effect_type **out, size_t *nout, lf_error *err)
{
    size_t i, n = 0, cnt = lf_registry_count(reg);
    if (!list || !*list || strcmp(list, "all") == 0) {
        for (i = 0; i < cnt && n < 64; i++) {
            const lf_effect_type *e = lf_registry_get(reg, i);
            if (e && !in_model(m0, e->name) && m0->np + e->np <= LF_MODEL_MAX_PARAMS &&
                m0->n_effects < LF_MODEL_MAX_EFFECTS)
                out[n++] = e;
        }
        *nout = n;
        return LF_OK;
    }
    {
        const char *s = list;
        while (*s) {
            char name[64];
            size_t len = strcspn(s, ",");
            const lf_effect_type *e;
            if (len == 0 || len >= sizeof name)
                return lf_error_set(err, LF_EUSAGE, "--candidates '%s': expected all or "
                                                    "EFFECT[,EFFECT...]",
                                    list);
            memcpy(name, s, len);
            name[len] = '\0';
            e = lf_registry_find(reg, name);
            if (!e) {
                char known[1024] = "";
                size_t l = 0;
                for (i = 0; i < cnt && l + 2 < sizeof known; i++) {
                    int w = snprintf(known + l, sizeof known - l, "%s%s", i ? ", " : "",
                                     lf_registry_get(reg, i)->name);
                    if (w < 0)
                        break;
                    l += (size_t)w;
                }
                return lf_error_set(err, LF_EUSAGE, "--candidates: unknown effect '%s' "
                                                    "(known: %s)",
                                    name, known);
            }
            if (in_model(m0, name))
                return lf_error_set(err, LF_EUSAGE, "--candidates: model '%s' already has "
                                                    "effect '%s'",
                                    m0->name, name);
            for (i = 0; i < n; i++)
                if (out[i] == e)
                    break;
            if (i == n && n < 64)
                out[n++] = e;
            s += len;
            if (*s == ',')
                s++;
        }
    }
    *nout = n;
    return LF_OK;
}

/* ---- indistinguishable pairs ------------------------------------------------ */

static const char *regime_test(const char *group, const char *name)
{
    if (strcmp(name, "sticking") == 0)
        return "holds at rest between moves (a ramp-and-hold 'steps' test), and a rest with "
               "the device unloaded before the first motion";
    if (strcmp(group, "reversal") == 0)
        return "many reversals at different amplitudes (the presliding transitions)";
    if (strcmp(group, "motion") == 0)
        return "sliding over a wider range of velocities in both directions";
    if (strcmp(group, "acceleration") == 0)
        return "a chirp or random test (accelerations at many frequencies)";
    if (strcmp(group, "time") == 0)
        return "a longer test, or tests repeated after cooling (slow changes over time)";
    if (strcmp(group, "stroke") == 0)
        return "tests about different mean positions and amplitudes of the stroke";
    return "a test with a different stroke program";
}

/* The offset / asymmetry pair has a physical reason worth spelling out. */
static void pair_sentence_offset_asymmetry(lf_diag_pair *pr)
{
    snprintf(pr->separate, sizeof pr->separate,
             "While sliding, a force-sensor offset and a friction level that differs with "
             "direction shift the force alike; a rest period with the device unloaded before "
             "the first motion separates them (an offset reads there, asymmetric friction does "
             "not); here they differ most in the '%s' samples.",
             pr->where);
}

static int find_pairs(lf_diagnosis *d, const lf_history *h, cand_work *cw, const size_t *order,
                      size_t nc, double ssr0, size_t n, lf_error *err)
{
    unsigned char *fl = NULL;
    char names[64][48], groups[64][16];
    double lo[64], hi[64];
    size_t nreg, a, b, i;
    int rc = LF_OK;
    nreg = dg_regime_masks(h, d->opt.stroke_bins, &fl, names, groups, lo, hi, 64);
    if (nreg && !fl)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    for (a = 0; a < nc; a++) {
        cand_work *A = &cw[order[a]];
        lf_diag_candidate *ca = &d->cand[a];
        if (!A->refit || !A->dF || !ca->significant)
            continue;
        for (b = a + 1; b < nc; b++) {
            cand_work *B = &cw[order[b]];
            lf_diag_candidate *cb = &d->cand[b];
            double saa = 0, sbb = 0, sab = 0, ga, gb, cosv, ratio;
            if (!B->refit || !B->dF || !cb->significant)
                continue;
            for (i = 0; i < n; i++) {
                saa += A->dF[i] * A->dF[i];
                sbb += B->dF[i] * B->dF[i];
                sab += A->dF[i] * B->dF[i];
            }
            if (!(saa > 0) || !(sbb > 0))
                continue;
            cosv = sab / sqrt(saa * sbb);
            ga = ssr0 - A->ssr_fit;
            gb = ssr0 - B->ssr_fit;
            if (!(ga > 0) || !(gb > 0))
                continue;
            ratio = fmin(ga, gb) / fmax(ga, gb);
            if (fabs(cosv) <= d->opt.indistinct_corr || ratio < 1.0 - d->opt.indistinct_gain)
                continue;
            /* ... and neither leaves a materially larger residual than the other */
            if (isfinite(d->noise_estimate) &&
                fabs(ca->predicted_rms - cb->predicted_rms) >
                    d->opt.material_fraction * d->noise_estimate)
                continue;
            {
                lf_diag_pair *np = realloc(d->pair, (d->npair + 1) * sizeof *np), *pr;
                size_t k, row, best = (size_t)-1;
                double bestv = -1.0;
                if (!np) {
                    rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
                    goto done;
                }
                d->pair = np;
                pr = &d->pair[d->npair++];
                memset(pr, 0, sizeof *pr);
                pr->a = a;
                pr->b = b;
                pr->cosine = cosv;
                pr->gain_ratio = ratio;
                pr->delta_bic = cb->delta_bic - ca->delta_bic;
                /* where do the two force changes differ most (rms of the
                 * difference per regime)? */
                for (k = 0; k < nreg; k++) {
                    double s = 0.0;
                    size_t cnt = 0;
                    row = 0;
                    for (i = 0; i < h->n; i++) {
                        if (!dg_counted(h, i))
                            continue;
                        if (fl[i * nreg + k]) {
                            double dd = A->dF[row] - B->dF[row];
                            s += dd * dd;
                            cnt++;
                        }
                        row++;
                    }
                    if (cnt >= 10 && sqrt(s / (double)cnt) > bestv) {
                        bestv = sqrt(s / (double)cnt);
                        best = k;
                    }
                }
                snprintf(pr->where, sizeof pr->where, "%s",
                         best != (size_t)-1 ? names[best] : "all");
                if ((strcmp(ca->effect, "offset") == 0 && strcmp(cb->effect, "asymmetry") == 0) ||
                    (strcmp(ca->effect, "asymmetry") == 0 && strcmp(cb->effect, "offset") == 0))
                    pair_sentence_offset_asymmetry(pr);
                else
                    snprintf(pr->separate, sizeof pr->separate,
                             "%s and %s change the force alike on this test (cosine %.3f, SSR "
                             "reductions within %.0f %%); they differ most in the '%s' samples, "
                             "so a test with more of those - %s - would separate them.",
                             ca->effect, cb->effect, cosv, 100.0 * (1.0 - ratio), pr->where,
                             best != (size_t)-1 ? regime_test(groups[best], names[best])
                                                : "a different stroke program");
                if (ca->nindist < 8)
                    ca->indist[ca->nindist++] = b;
                if (cb->nindist < 8)
                    cb->indist[cb->nindist++] = a;
            }
        }
    }
done:
    free(fl);
    return rc;
}

/* ---- the driver ---------------------------------------------------------- */

int dg_candidates(lf_diagnosis *d, const lf_history *h, const lf_paramset *ps,
                  const lf_registry *reg, const double *theta0, double ssr0, const double *F0,
                  lf_error *err)
{
    const lf_model *m0 = ps->model;
    const lf_effect_type *eff[64];
    size_t ne = 0, c, i, j, nrefit, want;
    cand_work *cw = NULL;
    base_work bw;
    dg_fit f0;
    size_t order[64];
    unsigned char fixed[DG_MAXP];
    double t0 = dg_now(), thr, noise = d->noise_estimate, lnn;
    int rc = LF_OK, oom = 0;

    memset(&bw, 0, sizeof bw);
    memset(&f0, 0, sizeof f0);
    memset(fixed, 0, sizeof fixed);
    for (j = 0; j < m0->np; j++)
        fixed[j] = ps->fixed ? ps->fixed[j] : 0;
    if ((rc = choose_effects(reg, m0, d->opt.candidates, eff, &ne, err)) != LF_OK)
        return rc;
    d->ntested = ne;
    if (ne == 0)
        return LF_OK;
    if (!(cw = calloc(ne, sizeof *cw)) ||
        !(d->cand = calloc(ne, sizeof *d->cand))) {
        free(cw);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    for (c = 0; c < ne; c++) {
        cw[c].type = eff[c];
        cw[c].ke = eff[c]->np;
        if (!(cw[c].m = lf_model_extend(m0, eff[c], err))) {
            rc = err ? err->status : LF_EINTERNAL;
            goto done;
        }
    }

    /* the base: residual and the orthonormal basis of its Jacobian */
    if ((rc = dg_fit_init(&f0, m0, h, theta0, fixed, err)) != LF_OK)
        goto done;
    bw.n = f0.n;
    bw.p0 = f0.nfree;
    bw.ssr0 = ssr0;
    bw.sigma2 = ssr0 / (double)bw.n;
    bw.Q0 = malloc((bw.p0 ? bw.p0 : 1) * bw.n * sizeof *bw.Q0);
    bw.r0 = malloc(bw.n * sizeof *bw.r0);
    if (!bw.Q0 || !bw.r0) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    residual_rows(h, F0, bw.r0);
    if (bw.p0) {
        if (dg_fit_jacobian(&f0, theta0, 0, bw.Q0) != 0) {
            rc = lf_error_set(err, LF_EDATA, "the model's Jacobian at the given parameters is "
                                             "not finite");
            goto done;
        }
        bw.rank0 = dg_gs_orth(NULL, 0, bw.Q0, bw.n, bw.p0, GS_TOL_BASE, bw.R0, bw.keep0);
    }
    for (j = 0; j < DG_MAXP; j++)
        if (j >= m0->np)
            fixed[j] = 0;

    /* screening, in parallel over the candidates */
#pragma omp parallel for schedule(dynamic, 1)
    for (c = 0; c < ne; c++) {
        if (screen_one(&bw, &cw[c], h, m0, theta0, fixed) < 0) {
#pragma omp atomic write
            oom = 1;
        }
    }
    if (oom) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    d->seconds_screen = dg_now() - t0;

    /* which to refit: the screening ΔBIC, best first */
    lnn = log((double)bw.n);
    for (c = 0; c < ne; c++) {
        cw[c].screen_bic = (double)bw.n * log(cw[c].ssr_lin / ssr0) + (double)cw[c].ke * lnn;
        order[c] = c;
    }
    for (i = 1; i < ne; i++) /* insertion sort: ne <= 64 */
        for (j = i; j > 0 && cw[order[j]].screen_bic < cw[order[j - 1]].screen_bic; j--) {
            size_t t = order[j];
            order[j] = order[j - 1];
            order[j - 1] = t;
        }
    thr = d->opt.alpha / (double)ne;
    want = 0;
    for (c = 0; c < ne; c++) {
        cand_work *w = &cw[order[c]];
        double lr = (double)bw.n * log(ssr0 / w->ssr_lin);
        double p = lr > 0 ? gsl_cdf_chisq_Q(lr, (double)w->ke) : 1.0;
        if (p < thr)
            want++;
    }
    if (want < d->opt.refit_min)
        want = d->opt.refit_min;
    if (want > d->opt.refit_max)
        want = d->opt.refit_max;
    if (want > ne)
        want = ne;
    t0 = dg_now();
    for (c = 0; c < want; c++)
        if (refit_one(&bw, &cw[order[c]], h, fixed, d->opt.max_iterations, F0) < 0) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
    /* a screened-only candidate whose linearised ΔBIC beats every refitted
     * one is refitted too (the linearisation can be pessimistic), within
     * two more refits */
    nrefit = want;
    while (nrefit < ne && nrefit < d->opt.refit_max + 2 && want > 0) {
        double best = INFINITY;
        size_t pick = (size_t)-1;
        for (c = 0; c < ne; c++) {
            const cand_work *w = &cw[order[c]];
            if (w->refit) {
                double b = (double)bw.n * log(w->ssr_fit / ssr0) + (double)w->ke * lnn;
                if (b < best)
                    best = b;
            }
        }
        for (c = 0; c < ne && pick == (size_t)-1; c++) {
            const cand_work *w = &cw[order[c]];
            if (!w->refit && !w->failed && w->screen_bic < best && w->screen_bic < 0)
                pick = order[c];
        }
        if (pick == (size_t)-1)
            break;
        if (refit_one(&bw, &cw[pick], h, fixed, d->opt.max_iterations, F0) < 0) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        if (!cw[pick].refit)
            cw[pick].failed = 1;
        nrefit++;
    }
    /* The model is clearly off the floor: the deep search (see deep_one),
     * in parallel, for every candidate when no candidate so far brings the
     * residual to the floor, else for the refitted candidates whose refit
     * stayed at the null (a local minimum there can hide an effect beyond
     * it); then a refit of those it improves. */
    {
        /* the floor: the force noise, or after --smooth the transducer's */
        const double fl = isfinite(d->transducer_floor) ? d->transducer_floor : noise;
        double need = isfinite(fl) && fl > 0 ? d->base_rms / fl : 0.0;
        double best1 = ssr0;
        int material = 0, flag[64], any = 0;
        for (c = 0; c < ne; c++) {
            const cand_work *w = &cw[c];
            double ssr1 = w->refit ? w->ssr_fit : w->ssr_lin;
            double lr = (double)bw.n * log(ssr0 / ssr1);
            double p = lr > 0 ? gsl_cdf_chisq_Q(lr, (double)w->ke) : 1.0;
            if (p < thr && ssr1 < best1)
                best1 = ssr1;
        }
        /* "material" here: the best candidate brings the residual to the
         * floor, within 2.5 times the material fraction of the noise (what
         * is left beyond that is itself material); if it does not, every
         * candidate gets the deep search */
        if (isfinite(fl) && fl > 0)
            material = sqrt(best1 / (double)bw.n) / fl < 1.0 + 2.5 * d->opt.material_fraction;
        for (c = 0; c < ne; c++) {
            flag[c] = 0;
            if (need < d->opt.adequate_ratio)
                continue;
            if (!material)
                flag[c] = 1;
            else if (cw[c].refit) {
                int at_null = 1, has_dir = 0;
                for (j = 0; j < cw[c].ke; j++) {
                    const lf_param_info *pi = &cw[c].type->param[j];
                    double span = fabs(pi->typical - pi->null_value);
                    if (span == 0.0)
                        continue;
                    has_dir = 1;
                    if (fabs(cw[c].th_fit[m0->np + j] - pi->null_value) > 1e-6 * span)
                        at_null = 0;
                }
                flag[c] = has_dir && at_null;
            }
            any |= flag[c];
        }
        if (any) {
            /* in screening order, a pair at a time (the two threads), each
             * improved candidate refitted at once; stop as soon as one
             * brings the residual to the floor */
            const double floor_rms = (1.0 + 2.5 * d->opt.material_fraction) * fl;
            size_t list[64], nl = 0, pos, deep_refits = 0;
            long q;
            int stop = 0;
            d->deep_search = 1;
            for (c = 0; c < ne; c++)
                if (flag[order[c]])
                    list[nl++] = order[c];
            for (pos = 0; pos < nl && !stop; pos += 2) {
                double deep[2] = {INFINITY, INFINITY};
                long cnt = nl - pos >= 2 ? 2 : 1;
#pragma omp parallel for schedule(static, 1) num_threads(2)
                for (q = 0; q < cnt; q++)
                    if (deep_one(&cw[list[pos + (size_t)q]], h, m0, fixed, ssr0, &deep[q]) < 0) {
#pragma omp atomic write
                        oom = 1;
                    }
                if (oom) {
                    rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
                    goto done;
                }
                for (q = 0; q < cnt; q++) {
                    cand_work *w = &cw[list[pos + (size_t)q]];
                    double cur = w->refit ? w->ssr_fit : w->ssr_lin;
                    if (!(deep[q] < (1.0 - 1e-6) * cur) || deep_refits >= d->opt.refit_max)
                        continue;
                    if (deep[q] < w->ssr_lin)
                        w->ssr_lin = deep[q];
                    if (refit_one(&bw, w, h, fixed, d->opt.max_iterations, F0) < 0) {
                        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
                        goto done;
                    }
                    deep_refits++;
                    if (w->refit && sqrt(w->ssr_fit / (double)bw.n) <= floor_rms)
                        stop = 1;
                }
            }
        }
    }
    d->seconds_refit = dg_now() - t0;

    /* statistics */
    for (c = 0; c < ne; c++) {
        cand_work *w = &cw[c];
        lf_diag_candidate *cd = &d->cand[c];
        double ssr1;
        snprintf(cd->effect, sizeof cd->effect, "%s", w->type->name);
        cd->type = w->type;
        cd->k = w->ke;
        cd->explanation = w->type->explanation ? w->type->explanation : w->type->summary;
        snprintf(cd->model, sizeof cd->model, "%s", w->m->name);
        cd->np = w->m->np;
        memcpy(cd->theta, w->refit ? w->th_fit : (w->nstarts > 1 ? w->starts[1] : w->th_null),
               w->m->np * sizeof(double));
        cd->score = w->lm;
        cd->score_df = (double)w->rank;
        cd->score_p = w->rank && w->lm > 0 ? gsl_cdf_chisq_Q(w->lm, (double)w->rank) : 1.0;
        cd->screen_reduction = ssr0 - w->ssr_lin;
        cd->refit = w->refit;
        cd->error = w->failed;
        if (w->refit) {
            ssr1 = w->ssr_fit;
            cd->statistic = ssr1 < ssr0 ? (double)bw.n * log(ssr0 / ssr1) : 0.0;
            cd->df = (double)w->ke;
            cd->p_value = cd->statistic > 0 ? gsl_cdf_chisq_Q(cd->statistic, cd->df) : 1.0;
            for (j = 0; j < w->ke; j++)
                cd->value[j] = w->th_fit[m0->np + j];
        } else {
            /* score test only: the statistic is LM; the predicted rms is
             * the linearised one */
            ssr1 = w->ssr_lin;
            cd->statistic = w->lm;
            cd->df = (double)w->rank;
            cd->p_value = cd->score_p;
            for (j = 0; j < w->ke; j++)
                cd->value[j] = w->nstarts > 1 ? w->starts[1][m0->np + j] : w->th_null[m0->np + j];
        }
        cd->ssr = ssr1;
        cd->predicted_rms = sqrt(ssr1 / (double)bw.n);
        cd->delta_aic = (double)bw.n * log(ssr1 / ssr0) + 2.0 * (double)w->ke;
        cd->delta_bic = (double)bw.n * log(ssr1 / ssr0) + (double)w->ke * lnn;
        cd->significant = cd->p_value < thr;
        cd->material = isfinite(noise) && noise > 0
                           ? cd->predicted_rms <= d->base_rms - d->opt.material_fraction * noise
                           : cd->predicted_rms < d->base_rms;
        /* after --smooth: more than the transducer's error could account for */
        if (cd->material && isfinite(d->stroke_force_error_hi) &&
            d->base_rms * d->base_rms - cd->predicted_rms * cd->predicted_rms <=
                d->stroke_force_error_hi * d->stroke_force_error_hi) {
            cd->material = 0;
            snprintf(cd->note, sizeof cd->note,
                     "it lowers the rms by less than the %.4g N the smoothed stroke's "
                     "quantisation leaves in the model force could account for: not a finding "
                     "at the floor this transducer allows",
                     d->stroke_force_error_hi);
        }
    }
    /* rank: refitted first, by ΔBIC */
    for (c = 0; c < ne; c++)
        order[c] = c;
    for (i = 1; i < ne; i++)
        for (j = i; j > 0; j--) {
            const lf_diag_candidate *x = &d->cand[order[j]], *y = &d->cand[order[j - 1]];
            int before = x->refit != y->refit ? x->refit > y->refit : x->delta_bic < y->delta_bic;
            if (!before)
                break;
            {
                size_t t = order[j];
                order[j] = order[j - 1];
                order[j - 1] = t;
            }
        }
    {
        lf_diag_candidate *sorted = malloc(ne * sizeof *sorted);
        if (!sorted) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        for (c = 0; c < ne; c++)
            sorted[c] = d->cand[order[c]];
        free(d->cand);
        d->cand = sorted;
        d->ncand = ne;
    }
    rc = find_pairs(d, h, cw, order, ne, ssr0, bw.n, err);
done:
    if (cw)
        for (c = 0; c < ne; c++) {
            lf_model_free(cw[c].m);
            free(cw[c].dF);
        }
    free(cw);
    free(bw.Q0);
    free(bw.r0);
    dg_fit_clear(&f0);
    return rc;
}

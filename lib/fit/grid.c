/* lugrefit — the grid fitter type: a log lattice over σ0 × vs × Fs/Fc
 * with σ1 and σ2 solved in closed form at every point (the force is
 * linear in them: variable projection).  See fit/grid.h. */
#include "fit/grid.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/replay.h"

#define MAXP LF_MODEL_MAX_PARAMS
#define N_S0 7 /* presliding distance Fc/σ0 from 1e-5 to 0.3 of the stroke amplitude */
#define N_VS 7 /* vs from 2e-3 to 1 times the fastest |v| */
#define N_FS 4 /* Fs/Fc */
#define GRID_PRESLIDE_LO 1e-5
#define GRID_PRESLIDE_HI 0.3
#define GRID_VS_LO 2e-3
static const double FS_RATIO[N_FS] = {1.0, 1.1, 1.25, 1.5};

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
    int i0, i1, i2; /* lattice indices (σ0, vs, Fs ratio) */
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

/* The grid's one call into the batched kernel: the variable-projection
 * sums of every lattice point over every history (lf_replay_vp_sums_batch:
 * eight points at a time in SIMD lanes, in parallel; each point's sums are
 * lf_replay_vp_sums_opt's, bit for bit), weighted and added file by file in
 * file order, then σ1 and σ2 solved per point. */
static int grid_sums(const lf_objective *o, gridpt *g, size_t total, const lf_replay_options *ro,
                     double fix1, double fix2, lf_error *err)
{
    const lf_model *m = lf_objective_model(o);
    const size_t nh = lf_objective_nhist(o);
    double *P = malloc(total * m->np * sizeof *P), *S = calloc(total * 6, sizeof *S);
    double *Sf = malloc(total * 6 * sizeof *Sf);
    size_t k, f, j;
    int rc = LF_OK;
    if (!P || !S || !Sf) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (k = 0; k < total; k++)
        memcpy(P + k * m->np, g[k].th, m->np * sizeof *P);
    for (f = 0; f < nh && rc == LF_OK; f++) {
        const double w = lf_objective_weight(o, f);
        rc = lf_replay_vp_sums_batch(m, P, total, lf_objective_history(o, f), ro, Sf, err);
        for (k = 0; k < 6 * total && rc == LF_OK; k++)
            S[k] += w * Sf[k];
    }
    for (k = 0; k < total && rc == LF_OK; k++) {
        int bad = 0;
        for (j = 0; j < 6; j++)
            bad |= !isfinite(S[6 * k + j]);
        g[k].ssr = bad ? NAN
                       : vp_solve(S + 6 * k, fix1, fix2, &g[k].th[LF_P_SIGMA1],
                                  &g[k].th[LF_P_SIGMA2]);
    }
done:
    free(P);
    free(S);
    free(Sf);
    return rc;
}

int lf_grid_minimise(lf_objective *o, const lf_fitter_options *opt, double *u,
                     lf_fitter_summary *s, lf_error *err)
{
    const lf_model *m = lf_objective_model(o);
    const double *ref = lf_objective_reference(o);
    const size_t nfree = lf_objective_nfree(o);
    unsigned char freep[MAXP];
    lf_data_ranges ds;
    size_t k, total, n0, nv, nf;
    double fc, fix1, fix2;
    gridpt *g;
    lf_replay_options gro;
    int cancelled = 0, rc;

    memset(s, 0, sizeof *s);
    s->initial_cost = s->final_cost = NAN;
    if (m->np < LF_P_NBASE)
        return lf_error_set(err, LF_EUSAGE, "grid: '%s' is not a LuGre-family model", m->name);
    if ((rc = lf_objective_data_ranges(o, &ds, err)) != LF_OK)
        return rc;
    memset(freep, 0, sizeof freep);
    for (k = 0; k < nfree; k++)
        freep[lf_objective_free_index(o, k)] = 1;
    n0 = freep[LF_P_SIGMA0] ? N_S0 : 1;
    nv = freep[LF_P_VS] ? N_VS : 1;
    nf = freep[LF_P_FS] ? N_FS : 1;
    total = n0 * nv * nf;
    fc = freep[LF_P_FC] ? ds.fc0 : ref[LF_P_FC];
    fix1 = freep[LF_P_SIGMA1] ? NAN : ref[LF_P_SIGMA1];
    fix2 = freep[LF_P_SIGMA2] ? NAN : ref[LF_P_SIGMA2];
    if (!(g = calloc(total, sizeof *g)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    lf_replay_default_options(&gro);
    gro.between = LF_BETWEEN_LINEAR;
    for (k = 0; k < total; k++) {
        gridpt *pt = &g[k];
        size_t i0 = k / (nv * nf), i1 = (k / nf) % nv, i2 = k % nf;
        memcpy(pt->th, ref, m->np * sizeof(double));
        pt->i0 = (int)i0;
        pt->i1 = (int)i1;
        pt->i2 = (int)i2;
        if (freep[LF_P_SIGMA0])
            pt->th[LF_P_SIGMA0] =
                fc / (ds.xamp * GRID_PRESLIDE_LO *
                      pow(GRID_PRESLIDE_HI / GRID_PRESLIDE_LO, (double)i0 / (double)(N_S0 - 1)));
        if (freep[LF_P_VS])
            pt->th[LF_P_VS] =
                ds.vmax * GRID_VS_LO * pow(1.0 / GRID_VS_LO, (double)i1 / (double)(N_VS - 1));
        pt->th[LF_P_FC] = fc;
        if (freep[LF_P_FS])
            pt->th[LF_P_FS] = FS_RATIO[i2] * fc;
        pt->th[LF_P_SIGMA1] = 0.0;
        pt->th[LF_P_SIGMA2] = 0.0;
    }
    if (opt && opt->progress && opt->progress(opt->progress_ctx, 0, total))
        cancelled = 1;
    if (!cancelled) {
        rc = grid_sums(o, g, total, &gro, fix1, fix2, err);
        if (rc != LF_OK) {
            free(g);
            return rc;
        }
        if (opt && opt->progress && opt->progress(opt->progress_ctx, total, total))
            cancelled = 1;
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
    /* the best points that are not lattice neighbours of a better one */
    {
        size_t chosen[LF_FITTER_MAX_STARTS], nch = 0, gi, c;
        for (gi = 0; gi < total && nch < LF_FITTER_MAX_STARTS; gi++) {
            int close = 0;
            if (isnan(g[gi].ssr))
                break;
            for (c = 0; c < nch; c++) {
                const gridpt *a = &g[gi], *b = &g[chosen[c]];
                if (abs(a->i0 - b->i0) <= 1 && abs(a->i1 - b->i1) <= 1 && abs(a->i2 - b->i2) <= 1)
                    close = 1;
            }
            if (!close)
                chosen[nch++] = gi;
        }
        for (c = 0; c < nch; c++) {
            lf_objective_theta_to_u(o, g[chosen[c]].th, s->starts[c]);
            lf_objective_clamp(o, s->starts[c]);
            s->start_cost[c] = 0.5 * g[chosen[c]].ssr;
        }
        s->nstarts = nch;
    }
    memcpy(u, s->starts[0], nfree * sizeof *u);
    s->final_cost = s->start_cost[0];
    s->converged = 1;
    s->evaluations = (int)total;
    s->iterations = 0;
    snprintf(s->message, sizeof s->message, "%zu grid points", total);
    free(g);
    return LF_OK;
}

/* lugrefit — the batched replay: many parameter sets over one history.
 *
 * The valid sets are packed into groups of LF_LANES and each group runs the
 * lane kernels (kernel.c, smooth.c) — one group per OpenMP task, so the
 * result of a set depends only on the set, never on the grouping or the
 * thread that ran it.  A group of one or two sets runs the one-set kernel
 * instead (the lanes would idle); a model with effects runs set by set.
 * Either way a set's result is the one-set kernel's, bit for bit. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lugrefit/replay.h"
#include "replay/between.h"
#include "replay/generic.h"
#include "replay/kernel.h"

#if LF_LANES != LF_BATCH_LANES
#error "LF_BATCH_LANES must equal LF_LANES"
#endif

#define LF_LANES_MIN 3 /* a group smaller than this runs the one-set kernel */
#define LF_SHARE_MIN 4 /* sets sharing a trajectory: from this many, one replay for all */

static int nthreads_of(const lf_replay_options *o, size_t tasks)
{
    int nt = 1;
#ifdef _OPENMP
    nt = o && o->threads > 0 ? o->threads : omp_get_max_threads();
#else
    (void)o;
#endif
    if ((size_t)nt > tasks)
        nt = tasks ? (int)tasks : 1;
    return nt;
}

/* Packs P's valid rows (by index) into *idx (the checks in parallel, nt
 * threads); returns their number, or (size_t)-1 when memory runs out. */
static size_t valid_sets(const lf_model *m, const double *P, size_t nsets, int nt, size_t **idx)
{
    unsigned char *ok = malloc(nsets ? nsets : 1);
    size_t k, nv = 0;
    long q;
    *idx = malloc((nsets ? nsets : 1) * sizeof **idx);
    if (!*idx || !ok) {
        free(ok);
        return (size_t)-1;
    }
#pragma omp parallel for schedule(static) num_threads(nt) if (nsets > 4096)
    for (q = 0; q < (long)nsets; q++)
        ok[q] = lf_model_check(m, P + (size_t)q * m->np, NULL) == LF_OK;
    (void)nt;
    for (k = 0; k < nsets; k++)
        if (ok[k])
            (*idx)[nv++] = k;
    free(ok);
    return nv;
}

/* The base-model rows of group g (sets idx[g·L .. ]) into Q (LF_LANES × LF_P_NBASE). */
static size_t group_rows(const lf_model *m, const double *P, const size_t *idx, size_t nv,
                         size_t g, double *Q)
{
    size_t l, cnt = nv - g * LF_LANES < LF_LANES ? nv - g * LF_LANES : LF_LANES;
    for (l = 0; l < cnt; l++)
        memcpy(Q + l * LF_P_NBASE, P + idx[g * LF_LANES + l] * m->np,
               LF_P_NBASE * sizeof *Q);
    return cnt;
}

/* The runs of consecutive valid sets (by index into P) that share a
 * trajectory — the same σ0, Fc, Fs and vs, differing only in σ1, σ2 (a
 * scan puts those axes innermost, so its chunks come in such runs) — at
 * least LF_SHARE_MIN long: *shared gets their sets in run order, runs[r]
 * the start of run r (runs[nruns] = the end); the others go to *rest. */
static int same_traj(const double *a, const double *b)
{
    return a[LF_P_SIGMA0] == b[LF_P_SIGMA0] && a[LF_P_FC] == b[LF_P_FC] &&
           a[LF_P_FS] == b[LF_P_FS] && a[LF_P_VS] == b[LF_P_VS];
}

static void share_runs(const lf_model *m, const double *P, const size_t *idx, size_t nv,
                       size_t *shared, size_t *runs, size_t *nruns, size_t *rest, size_t *nrest)
{
    size_t i, j, ns = 0, nr = 0, nq = 0;
    for (i = 0; i < nv; i = j) {
        const double *pi = P + idx[i] * m->np;
        for (j = i + 1; j < nv && same_traj(pi, P + idx[j] * m->np); j++)
            ;
        if (j - i >= LF_SHARE_MIN) {
            runs[nr++] = ns;
            for (; i < j; i++)
                shared[ns++] = idx[i];
        } else {
            for (; i < j; i++)
                rest[nq++] = idx[i];
        }
    }
    runs[nr] = ns;
    *nruns = nr;
    *nrest = nq;
}

/* One run of sets sharing a trajectory: one replay for z and w, then every
 * set's sum (lf_kernel_cells_ssr).  Returns -1 when memory runs out. */
static int run_shared(const lf_model *m, const double *P, const size_t *sets, size_t cnt,
                      const lf_history *h, const lf_replay_mode *rm, double *ssr)
{
    const double *p0 = P + sets[0] * m->np;
    double *zw = malloc(2 * h->n * sizeof *zw), *s12 = malloc(3 * cnt * sizeof *s12);
    size_t k;
    if (!zw || !s12) {
        free(zw);
        free(s12);
        return -1;
    }
    for (k = 0; k < cnt; k++) {
        s12[k] = P[sets[k] * m->np + LF_P_SIGMA1];
        s12[cnt + k] = P[sets[k] * m->np + LF_P_SIGMA2];
    }
    if (rm->smooth)
        lf_kernel_s_zw(p0, h->t, h->v, h->u, h->n, &rm->bt, zw, zw + h->n);
    else
        lf_kernel_zw(p0, h->t, h->v, h->n, zw, zw + h->n);
    lf_kernel_cells_ssr(zw, zw + h->n, rm->smooth ? h->u : h->v, h->f, h->mask, h->n,
                        p0[LF_P_SIGMA0], s12, s12 + cnt, cnt, s12 + 2 * cnt);
    for (k = 0; k < cnt; k++)
        ssr[sets[k]] = s12[2 * cnt + k];
    free(zw);
    free(s12);
    return 0;
}

int lf_replay_ssr_batch_opt(const lf_model *m, const double *P, size_t nsets,
                            const lf_history *h, const lf_replay_options *opt, double *ssr,
                            lf_error *err)
{
    lf_replay_mode rm;
    size_t *idx = NULL, *shared = NULL, *runs = NULL, *rest = NULL, nv, ngroups, k, nruns = 0;
    size_t nrest = 0;
    long g;
    int nt, oom = 0;
    if (!m || (!P && nsets) || !h || (!ssr && nsets))
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_ssr_batch: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    if (!h->v)
        return lf_error_set(err, LF_EUSAGE, "lf_replay_ssr_batch: a lean history (no v)");
    lf_replay_resolve(h, opt, &rm);
    for (k = 0; k < nsets; k++)
        ssr[k] = NAN;
    if ((nv = valid_sets(m, P, nsets, nthreads_of(opt, nsets), &idx)) == (size_t)-1)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    if (m->n_effects) {
        nt = nthreads_of(opt, nv);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
        for (g = 0; g < (long)nv; g++)
            ssr[idx[g]] = lf_replay_ssr_one(m, P + idx[g] * m->np, h, &rm);
        free(idx);
        return LF_OK;
    }
    /* sets that share a trajectory (a grid over σ1 and σ2) run together;
     * the rest in groups of LF_LANES in the lanes */
    shared = malloc((nv + 1) * sizeof *shared);
    runs = malloc((nv + 1) * sizeof *runs);
    rest = malloc((nv + 1) * sizeof *rest);
    if (!shared || !runs || !rest) {
        free(idx);
        free(shared);
        free(runs);
        free(rest);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    share_runs(m, P, idx, nv, shared, runs, &nruns, rest, &nrest);
    ngroups = (nrest + LF_LANES - 1) / LF_LANES;
    nt = nthreads_of(opt, ngroups + nruns);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
    for (g = 0; g < (long)(ngroups + nruns); g++) {
        double Q[LF_LANES * LF_P_NBASE], s[LF_LANES];
        size_t l, cnt;
        if ((size_t)g >= ngroups) {
            size_t r = (size_t)g - ngroups;
            if (run_shared(m, P, shared + runs[r], runs[r + 1] - runs[r], h, &rm, ssr) != 0) {
#pragma omp atomic write
                oom = 1;
            }
            continue;
        }
        cnt = group_rows(m, P, rest, nrest, (size_t)g, Q);
        if (cnt < LF_LANES_MIN) {
            for (l = 0; l < cnt; l++)
                ssr[rest[(size_t)g * LF_LANES + l]] =
                    lf_replay_ssr_one(m, Q + l * LF_P_NBASE, h, &rm);
            continue;
        }
        {
            lf_lanes L;
            lf_lanes_make(&L, Q, LF_P_NBASE, cnt);
            if (rm.smooth)
                lf_kernel_s_ssr_lanes(&L, h->t, h->v, h->u, h->f, h->mask, h->n, &rm.bt, s);
            else
                lf_kernel_ssr_lanes(&L, h->t, h->v, h->f, h->mask, h->n, s);
        }
        for (l = 0; l < cnt; l++)
            ssr[rest[(size_t)g * LF_LANES + l]] = s[l];
    }
    (void)nt; /* unused without OpenMP */
    free(idx);
    free(shared);
    free(runs);
    free(rest);
    if (oom)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    return LF_OK;
}

int lf_replay_ssr_batch(const lf_model *m, const double *P, size_t nsets, const lf_history *h,
                        double *ssr, lf_error *err)
{
    return lf_replay_ssr_batch_opt(m, P, nsets, h, NULL, ssr, err);
}

int lf_replay_vp_sums_batch(const lf_model *m, const double *P, size_t nsets,
                            const lf_history *h, const lf_replay_options *opt, double *sums,
                            lf_error *err)
{
    lf_replay_mode rm;
    size_t *idx = NULL, nv, ngroups, k;
    long g;
    int nt;
    if (!m || (!P && nsets) || !h || (!sums && nsets))
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_vp_sums_batch: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    if (!h->v)
        return lf_error_set(err, LF_EUSAGE, "lf_replay_vp_sums_batch: a lean history (no v)");
    lf_replay_resolve(h, opt, &rm);
    for (k = 0; k < 6 * nsets; k++)
        sums[k] = NAN;
    if ((nv = valid_sets(m, P, nsets, nthreads_of(opt, nsets), &idx)) == (size_t)-1)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    ngroups = (nv + LF_LANES - 1) / LF_LANES;
    nt = nthreads_of(opt, ngroups);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
    for (g = 0; g < (long)ngroups; g++) {
        double Q[LF_LANES * LF_P_NBASE], S[6 * LF_LANES];
        size_t l, cnt = group_rows(m, P, idx, nv, (size_t)g, Q);
        if (cnt < LF_LANES_MIN) {
            for (l = 0; l < cnt; l++) {
                const double *q = Q + l * LF_P_NBASE;
                double *out = sums + 6 * idx[(size_t)g * LF_LANES + l];
                if (rm.smooth)
                    lf_kernel_s_vp_sums(q, h->t, h->v, h->u, h->f, h->mask, h->n, &rm.bt, out);
                else
                    lf_kernel_vp_sums(q, h->t, h->v, h->f, h->mask, h->n, out);
            }
            continue;
        }
        {
            lf_lanes L;
            lf_lanes_make(&L, Q, LF_P_NBASE, cnt);
            if (rm.smooth)
                lf_kernel_s_vp_sums_lanes(&L, h->t, h->v, h->u, h->f, h->mask, h->n, &rm.bt, S);
            else
                lf_kernel_vp_sums_lanes(&L, h->t, h->v, h->f, h->mask, h->n, S);
        }
        for (l = 0; l < cnt; l++)
            memcpy(sums + 6 * idx[(size_t)g * LF_LANES + l], S + 6 * l, 6 * sizeof *S);
    }
    (void)nt;
    free(idx);
    return LF_OK;
}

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

/* Packs P's valid rows (by index) into *idx; returns their number, or
 * (size_t)-1 when memory runs out. */
static size_t valid_sets(const lf_model *m, const double *P, size_t nsets, size_t **idx)
{
    size_t k, nv = 0;
    *idx = malloc((nsets ? nsets : 1) * sizeof **idx);
    if (!*idx)
        return (size_t)-1;
    for (k = 0; k < nsets; k++)
        if (lf_model_check(m, P + k * m->np, NULL) == LF_OK)
            (*idx)[nv++] = k;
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

int lf_replay_ssr_batch_opt(const lf_model *m, const double *P, size_t nsets,
                            const lf_history *h, const lf_replay_options *opt, double *ssr,
                            lf_error *err)
{
    lf_replay_mode rm;
    size_t *idx = NULL, nv, ngroups, k;
    long g;
    int nt;
    if (!m || (!P && nsets) || !h || (!ssr && nsets))
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_ssr_batch: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    lf_replay_resolve(h, opt, &rm);
    for (k = 0; k < nsets; k++)
        ssr[k] = NAN;
    if ((nv = valid_sets(m, P, nsets, &idx)) == (size_t)-1)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    if (m->n_effects) {
        nt = nthreads_of(opt, nv);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
        for (g = 0; g < (long)nv; g++)
            ssr[idx[g]] = lf_replay_ssr_one(m, P + idx[g] * m->np, h, &rm);
        free(idx);
        return LF_OK;
    }
    ngroups = (nv + LF_LANES - 1) / LF_LANES;
    nt = nthreads_of(opt, ngroups);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
    for (g = 0; g < (long)ngroups; g++) {
        double Q[LF_LANES * LF_P_NBASE], s[LF_LANES];
        size_t l, cnt = group_rows(m, P, idx, nv, (size_t)g, Q);
        if (cnt < LF_LANES_MIN) {
            for (l = 0; l < cnt; l++)
                ssr[idx[(size_t)g * LF_LANES + l]] = lf_replay_ssr_one(m, Q + l * LF_P_NBASE, h, &rm);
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
            ssr[idx[(size_t)g * LF_LANES + l]] = s[l];
    }
    free(idx);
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
    lf_replay_resolve(h, opt, &rm);
    for (k = 0; k < 6 * nsets; k++)
        sums[k] = NAN;
    if ((nv = valid_sets(m, P, nsets, &idx)) == (size_t)-1)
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
    free(idx);
    return LF_OK;
}

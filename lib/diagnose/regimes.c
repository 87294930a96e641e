/* lugrefit — where the model fails: the residual by regime, its
 * whiteness and its correlations (see diagnose.h). */
#include <gsl/gsl_cdf.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/priv.h"


size_t dg_regime_masks(const lf_history *h, size_t bins, unsigned char **flp,
                       char (*names)[48], char (*groups)[16], double *lo, double *hi,
                       size_t maxreg)
{
    size_t n = h->n, i, k, nreg, b;
    double xmin = INFINITY, xmax = -INFINITY, t0 = h->t[0], t1 = h->t[n - 1];
    unsigned char *fl, *base;
    enum { STICK, SLP, SLM, ACC, DEC, REV, EARLY, MID, LATE, NFIXED };
    static const char *const nm[NFIXED] = {"sticking",     "sliding +",     "sliding -",
                                           "accelerating", "decelerating",  "near reversal",
                                           "early",        "middle",        "late"};
    static const char *const gr[NFIXED] = {"motion",       "motion", "motion", "acceleration",
                                           "acceleration", "reversal", "time", "time", "time"};
    *flp = NULL;
    if (bins > 20)
        bins = 20;
    nreg = NFIXED + bins;
    if (nreg > maxreg)
        nreg = maxreg;
    fl = calloc(n * nreg, 1);
    if (!fl)
        return nreg;
    for (i = 0; i < n; i++)
        if (dg_counted(h, i)) {
            xmin = fmin(xmin, h->x[i]);
            xmax = fmax(xmax, h->x[i]);
        }
    for (k = 0; k < nreg; k++) {
        lo[k] = hi[k] = NAN;
        if (k < NFIXED) {
            snprintf(names[k], 48, "%s", nm[k]);
            snprintf(groups[k], 16, "%s", gr[k]);
        } else {
            b = k - NFIXED;
            snprintf(names[k], 48, "stroke %zu/%zu", b + 1, bins);
            snprintf(groups[k], 16, "stroke");
            lo[k] = xmin + (xmax - xmin) * (double)b / (double)bins;
            hi[k] = xmin + (xmax - xmin) * (double)(b + 1) / (double)bins;
        }
    }
    for (k = EARLY; k <= LATE && k < nreg; k++) {
        lo[k] = t0 + (t1 - t0) * (double)(k - EARLY) / 3.0;
        hi[k] = t0 + (t1 - t0) * (double)(k - EARLY + 1) / 3.0;
    }
    if (!(base = malloc(n))) {
        free(fl);
        return nreg;
    }
    lf_history_regimes(h, base); /* the motion regimes' one definition */
    for (i = 0; i < n; i++) {
        unsigned char *f = fl + i * nreg;
        const unsigned char r = base[i];
        double frac;
        if (!dg_counted(h, i))
            continue;
        f[STICK] = (r & LF_REGIME_STICKING) != 0;
        f[SLP] = (r & LF_REGIME_SLIDING_POS) != 0;
        f[SLM] = (r & LF_REGIME_SLIDING_NEG) != 0;
        f[ACC] = (r & LF_REGIME_ACCELERATING) != 0;
        f[DEC] = (r & LF_REGIME_DECELERATING) != 0;
        f[REV] = (r & LF_REGIME_REVERSAL) != 0;
        frac = t1 > t0 ? (h->t[i] - t0) / (t1 - t0) : 0.0;
        f[frac < 1.0 / 3.0 ? EARLY : (frac < 2.0 / 3.0 ? MID : LATE)] = 1;
        if (bins && nreg > NFIXED && xmax > xmin) {
            b = (size_t)((h->x[i] - xmin) / (xmax - xmin) * (double)bins);
            if (b >= bins)
                b = bins - 1;
            if (NFIXED + b < nreg)
                f[NFIXED + b] = 1;
        }
    }
    free(base);
    *flp = fl;
    return nreg;
}

int dg_regimes(lf_diagnosis *d, const lf_history *h, const double *resid, lf_error *err)
{
    unsigned char *fl = NULL;
    char names[64][48], groups[64][16];
    double lo[64], hi[64], *ss = NULL, *sm = NULL;
    size_t nreg, i, k, *cnt = NULL, minn, best = (size_t)-1;
    double bestv = -1.0;
    nreg = dg_regime_masks(h, d->opt.stroke_bins, &fl, names, groups, lo, hi, 64);
    d->worst = (size_t)-1;
    ss = calloc(nreg, sizeof *ss);
    sm = calloc(nreg, sizeof *sm);
    cnt = calloc(nreg, sizeof *cnt);
    d->regime = calloc(nreg, sizeof *d->regime);
    if (!fl || !ss || !sm || !cnt || !d->regime) {
        free(fl);
        free(ss);
        free(sm);
        free(cnt);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    for (i = 0; i < h->n; i++) {
        if (!dg_counted(h, i))
            continue;
        for (k = 0; k < nreg; k++)
            if (fl[i * nreg + k]) {
                cnt[k]++;
                ss[k] += resid[i] * resid[i];
                sm[k] += resid[i];
            }
    }
    d->nregime = nreg;
    minn = d->n / 100 > 20 ? d->n / 100 : 20;
    for (k = 0; k < nreg; k++) {
        lf_diag_regime *g = &d->regime[k];
        snprintf(g->name, sizeof g->name, "%s", names[k]);
        snprintf(g->group, sizeof g->group, "%s", groups[k]);
        g->n = cnt[k];
        g->rms = cnt[k] ? sqrt(ss[k] / (double)cnt[k]) : NAN;
        g->mean = cnt[k] ? sm[k] / (double)cnt[k] : NAN;
        g->lo = lo[k];
        g->hi = hi[k];
        if (cnt[k] >= minn && g->rms > bestv) {
            bestv = g->rms;
            best = k;
        }
    }
    d->worst = best;
    if (best == (size_t)-1) {
        snprintf(d->worst_text, sizeof d->worst_text,
                 "No regime has enough samples to be judged on its own.");
    } else {
        const lf_diag_regime *g = &d->regime[best];
        double ratio = d->rms > 0 ? g->rms / d->rms : NAN;
        char where[128], bias[160] = "";
        if (strcmp(g->group, "stroke") == 0)
            snprintf(where, sizeof where, "at stroke %.3g..%.3g mm (%s)", 1e3 * g->lo,
                     1e3 * g->hi, g->name);
        else if (strcmp(g->group, "time") == 0)
            snprintf(where, sizeof where, "in the %s part of the test (%.3g..%.3g s)", g->name,
                     g->lo, g->hi);
        else if (strcmp(g->name, "sticking") == 0)
            snprintf(where, sizeof where, "while sticking (|v| < %.0f %% of the peak velocity)",
                     100.0 * LF_REGIME_STICK_FRACTION);
        else if (strcmp(g->name, "near reversal") == 0)
            snprintf(where, sizeof where, "near reversals");
        else if (strcmp(g->group, "acceleration") == 0)
            snprintf(where, sizeof where, "while sliding and %s", g->name);
        else
            snprintf(where, sizeof where, "while %s", g->name);
        if (fabs(g->mean) > 0.5 * g->rms)
            snprintf(bias, sizeof bias,
                     "; the residual there is biased (mean %+.4g N: the model %s the measured "
                     "force)",
                     g->mean, g->mean > 0 ? "under-predicts" : "over-predicts");
        if (ratio < 1.1 && !(fabs(g->mean) > 0.5 * g->rms))
            snprintf(d->worst_text, sizeof d->worst_text,
                     "The residual is spread evenly: no regime's rms exceeds the overall %.4g N "
                     "by more than 10 %% (the largest, %.4g N, is %s).",
                     d->rms, g->rms, where);
        else
            snprintf(d->worst_text, sizeof d->worst_text,
                     "The model misses most %s: rms %.4g N over %zu samples, %.2f times the "
                     "overall %.4g N%s.",
                     where, g->rms, g->n, ratio, d->rms, bias);
    }
    free(fl);
    free(ss);
    free(sm);
    free(cnt);
    return LF_OK;
}

void dg_whiteness(lf_diagnosis *d, const lf_history *h, const double *resid)
{
    size_t i, k, m = d->opt.ljung_box_lags, n = 0, row;
    double mean = 0.0, c0 = 0.0, q = 0.0, *r;
    d->lag1 = d->ljung_box = d->ljung_box_p = NAN;
    d->lags = 0;
    r = malloc(h->n * sizeof *r);
    if (!r)
        return;
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i))
            r[n++] = resid[i];
    if (n < 10) {
        free(r);
        return;
    }
    if (m == 0)
        m = 20;
    if (m > n / 4)
        m = n / 4;
    for (i = 0; i < n; i++)
        mean += r[i];
    mean /= (double)n;
    for (i = 0; i < n; i++) {
        r[i] -= mean;
        c0 += r[i] * r[i];
    }
    if (!(c0 > 0)) {
        free(r);
        return;
    }
    for (k = 1; k <= m; k++) {
        double ck = 0.0, rho;
        for (row = 0; row + k < n; row++)
            ck += r[row] * r[row + k];
        rho = ck / c0;
        if (k == 1)
            d->lag1 = rho;
        q += rho * rho / (double)(n - k);
    }
    q *= (double)n * (double)(n + 2);
    d->ljung_box = q;
    d->lags = m;
    d->ljung_box_p = gsl_cdf_chisq_Q(q, (double)m);
    d->white = d->ljung_box_p >= 0.01;
    free(r);
}

static double corr_x(const lf_diagnosis *d, const lf_history *h, size_t q, size_t i)
{
    switch (q) {
    case 0: return h->v[i];
    case 1: case 5: return h->x[i];
    case 2: case 6: return h->t[i];
    case 3: case 7: return d->energy ? d->energy[i] : 0.0;
    default: return fabs(h->v[i]);
    }
}

void dg_correlations(lf_diagnosis *d, const lf_history *h, const double *resid)
{
    static const char *const nm[LF_DIAG_NCORR] = {"velocity",     "stroke",     "time",
                                                  "energy",       "speed",      "level~stroke",
                                                  "level~time",   "level~energy"};
    size_t q, i;
    double vmax = 0.0;
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i))
            vmax = fmax(vmax, fabs(h->v[i]));
    for (q = 0; q < LF_DIAG_NCORR; q++) {
        double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0, nn = 0, r, thr;
        int level = q >= 5;
        /* the level residual: sign(v)·r while clearly sliding */
#define DG_USE(i) (dg_counted(h, i) && (!level || fabs(h->v[i]) > 0.3 * vmax))
#define DG_Y(i) (level ? (h->v[i] > 0 ? resid[i] : -resid[i]) : resid[i])
        for (i = 0; i < h->n; i++)
            if (DG_USE(i)) {
                mx += corr_x(d, h, q, i);
                my += DG_Y(i);
                nn += 1.0;
            }
        d->corr[q].name = nm[q];
        d->corr[q].n = (size_t)nn;
        if (nn < 3) {
            d->corr[q].r = NAN;
            d->corr[q].notable = 0;
            continue;
        }
        mx /= nn;
        my /= nn;
        for (i = 0; i < h->n; i++)
            if (DG_USE(i)) {
                double x = corr_x(d, h, q, i) - mx, y = DG_Y(i) - my;
                sxx += x * x;
                syy += y * y;
                sxy += x * y;
            }
#undef DG_USE
#undef DG_Y
        r = sxx > 0 && syy > 0 ? sxy / sqrt(sxx * syy) : NAN;
        thr = fmax(0.1, 3.0 / sqrt(nn));
        d->corr[q].r = r;
        d->corr[q].notable = isfinite(r) && fabs(r) > thr;
    }
}

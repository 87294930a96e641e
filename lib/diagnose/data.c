/* lugrefit — the data judged before the model (see diagnose.h): nothing
 * here replays the model, so a data problem is named as one and is never
 * mistaken for a missing physical effect. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/priv.h"

#define GAP_FACTOR 3.0      /* an interval above this × the median is a gap */
#define DRIFT_WINDOWS 5     /* time windows of the sliding-force regression */
#define SLIDE_FRACTION 0.3  /* |v| above this × max|v|: clearly sliding */

lf_diag_finding *dg_add_finding(lf_diagnosis *d, const char *kind, lf_diag_severity sev,
                                double value)
{
    lf_diag_finding *nf = realloc(d->data, (d->ndata + 1) * sizeof *nf), *f;
    if (!nf)
        return NULL;
    d->data = nf;
    f = &d->data[d->ndata++];
    memset(f, 0, sizeof *f);
    snprintf(f->kind, sizeof f->kind, "%s", kind);
    f->severity = sev;
    f->value = value;
    return f;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* ---- sampling gaps ---------------------------------------------------- */

static int gaps(lf_diagnosis *d, const lf_history *h)
{
    size_t n = h->n, i, cnt = 0, where = 0;
    double *dt = malloc((n - 1) * sizeof *dt), med, worst = 0.0;
    lf_diag_finding *f;
    if (!dt)
        return LF_EINTERNAL;
    for (i = 1; i < n; i++)
        dt[i - 1] = h->t[i] - h->t[i - 1];
    qsort(dt, n - 1, sizeof *dt, cmp_double);
    med = dt[(n - 1) / 2];
    free(dt);
    for (i = 1; i < n; i++) {
        double s = h->t[i] - h->t[i - 1];
        if (s > GAP_FACTOR * med) {
            if (s > worst) {
                worst = s;
                where = i;
            }
            cnt++;
        }
    }
    if (!cnt)
        return LF_OK;
    if (!(f = dg_add_finding(d, "sampling-gaps", LF_DIAG_WARNING, worst)))
        return LF_EINTERNAL;
    snprintf(f->message, sizeof f->message,
             "%zu sampling interval%s longer than %.0f times the median %.4g ms; the longest is "
             "%.4g ms at t = %.6g s. The replay holds the velocity constant over a gap, so "
             "the force there is not a test of the model.",
             cnt, cnt == 1 ? " is" : "s are", GAP_FACTOR, 1e3 * med, 1e3 * worst,
             h->t[where - 1]);
    snprintf(f->action, sizeof f->action,
             "cut the record around the gap%s (--window T0:T1) or re-export the test at its "
             "full rate",
             cnt == 1 ? "" : "s");
    return LF_OK;
}

/* ---- stroke quantisation and noise ------------------------------------ */

/* The white part of the stroke's recording error [m], from the median of
 * its squared fourth differences (var(d4) = 70·σ², median of χ²₁ =
 * 0.4549): a median, because the reversals, the corners of a
 * ramp-and-hold program and spikes are few, and an exact (synthetic or
 * clean) stroke gives 0 however regular its increments are. */
static double stroke_white_error(const lf_history *h)
{
    size_t n = h->n, i, m = 0;
    double *w, med;
    if (n < 9 || !(w = malloc(n * sizeof *w)))
        return 0.0;
    for (i = 2; i + 2 < n; i++) {
        const double *x = h->x_raw;
        double d4 = x[i - 2] - 4 * x[i - 1] + 6 * x[i] - 4 * x[i + 1] + x[i + 2];
        w[m++] = d4 * d4;
    }
    qsort(w, m, sizeof *w, cmp_double);
    med = w[m / 2];
    free(w);
    return sqrt(med / (0.4549 * 70.0));
}

void dg_stroke_analyse(const lf_history *h, dg_stroke *st)
{
    double sx, qpart = 0.0;
    memset(st, 0, sizeof *st);
    if (lf_history_stroke_quality(h, &st->q, NULL) != LF_OK)
        return;
    st->ok = 1;
    sx = stroke_white_error(h);
    /* a detected step counts only if the record's own scatter shows it (a
     * constant-velocity ramp has equal increments without being quantised) */
    if (st->q.quantum > 0.0 && sx >= 0.5 * st->q.quantum / sqrt(12.0)) {
        qpart = st->q.quantum / sqrt(12.0);
        st->quantum = st->q.quantum;
    }
    st->white = sqrt(fmax(sx * sx - qpart * qpart, 0.0));
    st->scatter = sx;
}

static int stroke(lf_diagnosis *d, const lf_history *h, const double *p, const dg_stroke *st)
{
    const lf_stroke_quality q = st->q;
    double noise = d->noise_estimate, s0 = p[LF_P_SIGMA0], fq, fn, sx, qpart, npart;
    lf_diag_finding *f;
    if (!st->ok)
        return LF_OK;
    sx = st->scatter;
    npart = st->white;
    qpart = st->quantum / sqrt(12.0);
    fq = s0 * qpart;
    fn = s0 * npart;
    if (h->smooth_width > 0.0) {
        if (!(f = dg_add_finding(d, "smoothed", LF_DIAG_INFO, h->smooth_width)))
            return LF_EINTERNAL;
        snprintf(f->message, sizeof f->message,
                 "The stroke was smoothed over %.3g ms before differencing (raw stroke: step "
                 "%.3g um, white error %.3g um, %.1f %% of moving intervals with a zero "
                 "velocity).",
                 1e3 * h->smooth_width, 1e6 * (qpart > 0 ? q.quantum : 0.0), 1e6 * sx,
                 100.0 * q.chatter);
        snprintf(f->action, sizeof f->action, "none");
        return LF_OK;
    }
    if (!(isfinite(noise) && noise > 0))
        noise = 0.0;
    if (qpart > 0.0 && (noise == 0.0 || fq > 0.2 * noise)) {
        lf_diag_severity sev = noise == 0.0 || fq >= 0.5 * noise ? LF_DIAG_WARNING : LF_DIAG_INFO;
        if (!(f = dg_add_finding(d, "stroke-quantisation", sev, q.quantum)))
            return LF_EINTERNAL;
        snprintf(f->message, sizeof f->message,
                 "The stroke is quantised in steps of q = %.3g um; differenced, it makes the "
                 "velocity chatter (%.1f %% of moving intervals read v = 0). While sticking the "
                 "model force follows the stroke, F = sigma0*x, so the step alone is worth "
                 "sigma0*q/sqrt(12) = %.4g N of force noise, %.2f times the force channel's own "
                 "%.4g N.",
                 1e6 * q.quantum, 100.0 * q.chatter, fq, noise > 0 ? fq / noise : INFINITY,
                 noise);
        snprintf(f->action, sizeof f->action,
                 "rerun with --smooth auto (it would smooth over %.3g ms) before reading the "
                 "candidates",
                 1e3 * q.width);
    } else if (q.chatter > 0.2 && sx > 0.0) {
        if (!(f = dg_add_finding(d, "velocity-chatter", LF_DIAG_WARNING, q.chatter)))
            return LF_EINTERNAL;
        snprintf(f->message, sizeof f->message,
                 "%.1f %% of the moving intervals have a differenced velocity of exactly 0: the "
                 "stroke record stalls between samples.",
                 100.0 * q.chatter);
        snprintf(f->action, sizeof f->action, "rerun with --smooth auto");
    }
    if (npart > 0.0 && (noise == 0.0 || fn > 0.2 * noise)) {
        lf_diag_severity sev = noise == 0.0 || fn >= 0.5 * noise ? LF_DIAG_WARNING : LF_DIAG_INFO;
        if (!(f = dg_add_finding(d, "stroke-noise", sev, npart)))
            return LF_EINTERNAL;
        snprintf(f->message, sizeof f->message,
                 "The stroke carries %.3g um of white noise; while sticking it becomes "
                 "sigma0*noise = %.4g N of model-force noise, %.2f times the force channel's "
                 "%.4g N.",
                 1e6 * npart, fn, noise > 0 ? fn / noise : INFINITY, noise);
        snprintf(f->action, sizeof f->action,
                 "rerun with --smooth auto (it would smooth over %.3g ms)", 1e3 * q.width);
    }
    return LF_OK;
}

/* ---- clipped channels ---------------------------------------------------- */

/* Runs of >= 3 identical samples at the channel's extreme values, against
 * such runs elsewhere (holds of a ramp-and-hold test, a quantised record
 * at every reversal): only extremes that are special count. */
static int clipped(lf_diagnosis *d, const lf_history *h, const double *x, const char *kind,
                   const char *what, const char *unit, double scale)
{
    size_t n = h->n, i = 0, ext_runs = 0, ext_samples = 0, int_runs = 0;
    double mn = INFINITY, mx = -INFINITY;
    lf_diag_finding *f;
    for (i = 0; i < n; i++) {
        mn = fmin(mn, x[i]);
        mx = fmax(mx, x[i]);
    }
    if (!(mx > mn))
        return LF_OK;
    for (i = 0; i < n;) {
        size_t j = i + 1;
        while (j < n && x[j] == x[i])
            j++;
        if (j - i >= 3) {
            if (x[i] == mx || x[i] == mn) {
                ext_runs++;
                ext_samples += j - i;
            } else
                int_runs++;
        }
        i = j;
    }
    if (ext_runs == 0 || ext_samples < 4 || int_runs >= ext_runs)
        return LF_OK;
    if (!(f = dg_add_finding(d, kind, LF_DIAG_WARNING, (double)ext_samples)))
        return LF_EINTERNAL;
    snprintf(f->message, sizeof f->message,
             "The %s channel sits at exactly its extreme values (%.6g / %.6g %s) for %zu samples "
             "in %zu flat run%s, and nowhere else stays flat: it looks clipped (the transducer "
             "or the recorder saturated).",
             what, mn * scale, mx * scale, unit, ext_samples, ext_runs, ext_runs == 1 ? "" : "s");
    snprintf(f->action, sizeof f->action,
             "exclude the clipped samples (--window, --max-stroke) or re-record with a larger "
             "range; the model cannot follow a saturated channel");
    return LF_OK;
}

/* ---- force at rest before the first motion --------------------------- */

/* A stroke that reads constant may still move below its resolution (and
 * in presliding a micrometre is kilonewtons): the force over samples
 * a..b-1 must be flat too — no trend beyond 3 standard errors. */
static int flat_force(const lf_history *h, size_t a, size_t b, double noise)
{
    size_t i, m = b - a;
    double tm = 0.0, st = 0.0, sf = 0.0, fm = 0.0, slope, se;
    for (i = a; i < b; i++) {
        tm += h->t[i];
        fm += h->f[i];
    }
    tm /= (double)m;
    fm /= (double)m;
    for (i = a; i < b; i++) {
        st += (h->t[i] - tm) * (h->t[i] - tm);
        sf += (h->t[i] - tm) * (h->f[i] - fm);
    }
    if (!(st > 0))
        return 0;
    slope = sf / st;
    se = noise / sqrt(st);
    return fabs(slope) <= 3.0 * se;
}

static int offset_at_rest(lf_diagnosis *d, const lf_history *h)
{
    lf_stroke_quality q;
    size_t n = h->n, i, m = 0, m_end = 0;
    double xmin = INFINITY, xmax = -INFINITY, tol, mean = 0.0, mean_end = 0.0, noise;
    lf_diag_finding *f;
    if (lf_history_stroke_quality(h, &q, NULL) != LF_OK)
        return LF_OK;
    noise = d->noise_estimate;
    if (!(isfinite(noise) && noise > 0))
        return LF_OK;
    for (i = 0; i < n; i++) {
        xmin = fmin(xmin, h->x_raw[i]);
        xmax = fmax(xmax, h->x_raw[i]);
    }
    tol = fmax(fmax(3.0 * q.noise, 1.01 * q.quantum), 1e-6 * (xmax - xmin));
    while (m < n && fabs(h->x_raw[m] - h->x_raw[0]) <= tol)
        m++;
    while (m_end < n && fabs(h->x_raw[n - 1 - m_end] - h->x_raw[n - 1]) <= tol)
        m_end++;
    if (m >= 10 && m < n / 2 && flat_force(h, 0, m, noise)) {
        double se;
        for (i = 0; i < m; i++)
            mean += h->f[i];
        mean /= (double)m;
        se = noise / sqrt((double)m);
        if (fabs(mean) > 4.0 * se && fabs(mean) > 0.5 * noise) {
            if (!(f = dg_add_finding(d, "offset-at-rest", LF_DIAG_INFO, mean)))
                return LF_EINTERNAL;
            snprintf(f->message, sizeof f->message,
                     "Before the first motion (%zu samples, %.3g s at rest) the force reads %+.4g "
                     "N (+/- %.2g N), not 0: with the device unloaded at the start that is a "
                     "force-sensor offset.",
                     m, h->t[m - 1] - h->t[0], mean, se);
            snprintf(f->action, sizeof f->action,
                     "re-zero the force channel, or fit the offset effect (--model %s+offset); "
                     "this rest period is also what tells an offset from asymmetric friction",
                     d->model);
        }
    }
    if (m_end >= 10 && m_end < n / 2 && flat_force(h, n - m_end, n, noise)) {
        double fmove = 0.0, se;
        for (i = 0; i < n - m_end; i++)
            fmove = fmax(fmove, fabs(h->f[i]));
        for (i = n - m_end; i < n; i++)
            mean_end += h->f[i];
        mean_end /= (double)m_end;
        se = noise / sqrt((double)m_end);
        /* at rest the bristles can hold any force the element reached while
         * moving, so only a force beyond every force of the motion says the
         * zero has moved */
        if (fabs(mean_end) > fmove + 3.0 * noise + 4.0 * se) {
            if (!(f = dg_add_finding(d, "offset-at-rest", LF_DIAG_WARNING, mean_end)))
                return LF_EINTERNAL;
            snprintf(f->message, sizeof f->message,
                     "After the last motion (%zu samples at rest) the force reads %+.4g N, more "
                     "than any force of the motion (%.4g N): the force zero has moved.",
                     m_end, mean_end, fmove);
            snprintf(f->action, sizeof f->action,
                     "check the force channel's zero and drift; re-zero or detrend it");
        }
    }
    return LF_OK;
}

/* ---- the sliding force's mid-line and its drift --------------------------
 *
 * Over clearly sliding samples (|v| > 0.3 max|v|) the friction force is
 * about sign(v)·level + c·v.  Fitted per time window w as
 *     F = c·v + a_w + b_w·sign(v),
 * a_w is the mid-line between the two directions: 0 for friction that is
 * the same both ways and a clean sensor; constant for an offset or
 * direction-dependent friction; moving for a drifting force zero (a data
 * problem — a friction fade changes b_w, not a_w). */

/* Solves the P × P system A·x = y in place (partial pivoting) and leaves
 * the inverse's diagonal in dinv.  Returns 0, or 1 if singular. */
static int small_solve(double *A, double *y, size_t P, double *dinv)
{
    double inv[(1 + 2 * DRIFT_WINDOWS) * (1 + 2 * DRIFT_WINDOWS)];
    size_t i, j, k;
    for (i = 0; i < P; i++)
        for (j = 0; j < P; j++)
            inv[i * P + j] = i == j;
    for (k = 0; k < P; k++) {
        size_t piv = k;
        double mx = fabs(A[k * P + k]);
        for (i = k + 1; i < P; i++)
            if (fabs(A[i * P + k]) > mx) {
                mx = fabs(A[i * P + k]);
                piv = i;
            }
        if (!(mx > 0))
            return 1;
        if (piv != k) {
            for (j = 0; j < P; j++) {
                double t = A[k * P + j];
                A[k * P + j] = A[piv * P + j];
                A[piv * P + j] = t;
                t = inv[k * P + j];
                inv[k * P + j] = inv[piv * P + j];
                inv[piv * P + j] = t;
            }
            {
                double t = y[k];
                y[k] = y[piv];
                y[piv] = t;
            }
        }
        for (i = 0; i < P; i++) {
            double fct;
            if (i == k)
                continue;
            fct = A[i * P + k] / A[k * P + k];
            if (fct == 0.0)
                continue;
            for (j = 0; j < P; j++) {
                A[i * P + j] -= fct * A[k * P + j];
                inv[i * P + j] -= fct * inv[k * P + j];
            }
            y[i] -= fct * y[k];
        }
    }
    for (k = 0; k < P; k++) {
        double dk = A[k * P + k];
        y[k] /= dk;
        for (j = 0; j < P; j++)
            inv[k * P + j] /= dk;
    }
    for (k = 0; k < P; k++)
        dinv[k] = inv[k * P + k];
    return 0;
}

static int midline(lf_diagnosis *d, const lf_history *h)
{
    enum { W = DRIFT_WINDOWS, P = 1 + 2 * DRIFT_WINDOWS };
    double A[P * P], y[P], dinv[P], vmax = 0.0, t0 = h->t[0], t1 = h->t[h->n - 1], ssr = 0.0;
    double noise = d->noise_estimate, a[W], se[W], abar = 0.0, wsum = 0.0;
    size_t i, j, cntp[W] = {0}, cntm[W] = {0}, nuse = 0, w, first = W, last = W;
    lf_diag_finding *f;
    if (!(isfinite(noise) && noise > 0) || !(t1 > t0))
        return LF_OK;
    for (i = 0; i < h->n; i++)
        if (dg_counted(h, i))
            vmax = fmax(vmax, fabs(h->v[i]));
    if (!(vmax > 0))
        return LF_OK;
    memset(A, 0, sizeof A);
    memset(y, 0, sizeof y);
    for (i = 0; i < h->n; i++) {
        double v = h->v[i];
        if (!dg_counted(h, i) || fabs(v) <= SLIDE_FRACTION * vmax)
            continue;
        w = (size_t)((h->t[i] - t0) / (t1 - t0) * W);
        if (w >= W)
            w = W - 1;
        if (v > 0)
            cntp[w]++;
        else
            cntm[w]++;
    }
    for (i = 0; i < h->n; i++) {
        double v = h->v[i], x[P], s;
        if (!dg_counted(h, i) || fabs(v) <= SLIDE_FRACTION * vmax)
            continue;
        w = (size_t)((h->t[i] - t0) / (t1 - t0) * W);
        if (w >= W)
            w = W - 1;
        if (cntp[w] < 20 || cntm[w] < 20)
            continue;
        s = v > 0 ? 1.0 : -1.0;
        memset(x, 0, sizeof x);
        x[0] = v;
        x[1 + w] = 1.0;
        x[1 + W + w] = s;
        for (j = 0; j < P; j++) {
            size_t k;
            if (x[j] == 0.0)
                continue;
            y[j] += x[j] * h->f[i];
            for (k = 0; k < P; k++)
                A[j * P + k] += x[j] * x[k];
        }
        nuse++;
    }
    /* windows without both directions: pin their (empty) columns */
    for (w = 0; w < W; w++)
        if (cntp[w] < 20 || cntm[w] < 20) {
            A[(1 + w) * P + 1 + w] = A[(1 + W + w) * P + 1 + W + w] = 1.0;
            y[1 + w] = y[1 + W + w] = 0.0;
        } else {
            if (first == W)
                first = w;
            last = w;
        }
    if (first == W || nuse < 100 || small_solve(A, y, P, dinv) != 0)
        return LF_OK;
    /* residual scatter of this crude sliding model */
    for (i = 0; i < h->n; i++) {
        double v = h->v[i], r;
        if (!dg_counted(h, i) || fabs(v) <= SLIDE_FRACTION * vmax)
            continue;
        w = (size_t)((h->t[i] - t0) / (t1 - t0) * W);
        if (w >= W)
            w = W - 1;
        if (cntp[w] < 20 || cntm[w] < 20)
            continue;
        r = h->f[i] - (y[0] * v + y[1 + w] + y[1 + W + w] * (v > 0 ? 1.0 : -1.0));
        ssr += r * r;
    }
    {
        double s2 = ssr / (double)(nuse > P ? nuse - P : 1);
        for (w = 0; w < W; w++) {
            a[w] = y[1 + w];
            se[w] = sqrt(fmax(dinv[1 + w], 0.0) * s2);
            if (cntp[w] >= 20 && cntm[w] >= 20 && se[w] > 0) {
                abar += a[w] / (se[w] * se[w]);
                wsum += 1.0 / (se[w] * se[w]);
            }
        }
    }
    if (!(wsum > 0))
        return LF_OK;
    abar /= wsum;
    /* a drift: a straight trend of the mid-line over the windows, steep
     * (4 standard errors) and large (half the noise over the test), that
     * explains the windows' scatter (their rms about the line below a fifth
     * of the trend: a mid-line that jumps about instead, as the direction
     * history of a ramp-and-hold program can make it, is not a drifting
     * zero) */
    if (last > first + 1) {
        double sw = 0, st = 0, sa = 0, stt = 0, sta = 0, tc[W], b, a0, seb, chi2 = 0.0, span;
        size_t nw = 0;
        for (w = first; w <= last; w++) {
            double wt;
            if (cntp[w] < 20 || cntm[w] < 20 || !(se[w] > 0))
                continue;
            tc[w] = t0 + (t1 - t0) * ((double)w + 0.5) / W;
            wt = 1.0 / (se[w] * se[w]);
            sw += wt;
            st += wt * tc[w];
            sa += wt * a[w];
            stt += wt * tc[w] * tc[w];
            sta += wt * tc[w] * a[w];
            nw++;
        }
        if (nw >= 3 && sw * stt - st * st > 0) {
            double den = sw * stt - st * st;
            b = (sw * sta - st * sa) / den;
            a0 = (sa - b * st) / sw;
            seb = sqrt(sw / den);
            for (w = first; w <= last; w++)
                if (cntp[w] >= 20 && cntm[w] >= 20 && se[w] > 0) {
                    double e = a[w] - a0 - b * tc[w];
                    chi2 += e * e;
                }
            chi2 = sqrt(chi2 / (double)nw); /* rms of the windows about the line [N] */
            span = b * (tc[last] - tc[first]);
            if (fabs(b) > 4.0 * seb && fabs(span) > 0.5 * noise && chi2 < 0.2 * fabs(span)) {
                double total = b * (t1 - t0);
                if (!(f = dg_add_finding(d, "force-drift", LF_DIAG_WARNING, total)))
                    return LF_EINTERNAL;
                snprintf(f->message, sizeof f->message,
                         "The mid-line between the forward and backward sliding force moves "
                         "steadily, %+.4g N/s (+/- %.2g), %+.4g N over the %.4g s of the test "
                         "(%+.4g N in the first fifth, %+.4g N in the last): the force zero "
                         "drifts. Friction that fades changes both directions alike and leaves "
                         "the mid-line where it is; a drift is the sensor.",
                         b, seb, total, t1 - t0, a[first], a[last]);
                snprintf(f->action, sizeof f->action,
                         "re-zero or detrend the force channel (a drift is not a friction "
                         "effect; 'offset' or 'thermal' would only partly absorb it)");
            }
        }
    }
    {
        double sab = 1.0 / sqrt(wsum);
        if (fabs(abar) > 4.0 * sab && fabs(abar) > 0.5 * noise) {
            if (!(f = dg_add_finding(d, "force-midline", LF_DIAG_INFO, abar)))
                return LF_EINTERNAL;
            snprintf(f->message, sizeof f->message,
                     "While sliding, the force is centred on %+.4g N (+/- %.2g N) instead of 0: "
                     "either the force sensor reads an offset or the friction level differs "
                     "between the two directions; while sliding the two look alike.",
                     abar, sab);
            snprintf(f->action, sizeof f->action,
                     "see the offset and asymmetry candidates; a rest with the device unloaded "
                     "before the first motion tells them apart");
        }
    }
    return LF_OK;
}

int dg_data_findings(lf_diagnosis *d, const lf_history *h, const lf_model *m, const double *p,
                     const dg_stroke *st, lf_error *err)
{
    int rc = LF_OK;
    (void)m;
    if ((rc = gaps(d, h)) != LF_OK || (rc = stroke(d, h, p, st)) != LF_OK ||
        (rc = clipped(d, h, h->f, "clipped-force", "force", "N", 1.0)) != LF_OK ||
        (rc = clipped(d, h, h->x_raw, "clipped-stroke", "stroke", "mm", 1e3)) != LF_OK ||
        (rc = offset_at_rest(d, h)) != LF_OK || (rc = midline(d, h)) != LF_OK)
        return lf_error_set(err, LF_EINTERNAL, "out of memory while judging the data");
    return LF_OK;
}

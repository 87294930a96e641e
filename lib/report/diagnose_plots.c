/* lugrefit — the figures of `diagnose --plots DIR`: the residual against
 * velocity, and the friction level the model misses (sign(v)·residual
 * while clearly sliding) against time, stroke and the cumulative
 * dissipated energy, each with its binned mean and rms (see
 * lugrefit/diagnose.h). */
#include "report/priv.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "report/pl.h"

#include "lugrefit/diagnose.h"

#define NBINS 41

/* mkdir -p */
static int make_dirs(const char *dir, lf_error *err)
{
    char *buf;
    size_t n, k;
    struct stat st;
    int rc = LF_OK;
    if (!dir || !*dir)
        return lf_error_set(err, LF_ECANTCREAT, "no figure directory given");
    n = strlen(dir);
    if (!(buf = malloc(n + 1)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    memcpy(buf, dir, n + 1);
    for (k = 1; k <= n; k++) {
        char c = buf[k];
        if (c != '/' && c != '\0')
            continue;
        buf[k] = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
            rc = lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the directory: %s", buf,
                              strerror(errno));
            break;
        }
        buf[k] = c;
    }
    if (rc == LF_OK && (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)))
        rc = lf_error_set(err, LF_ECANTCREAT, "%s: not a directory", dir);
    free(buf);
    return rc;
}

typedef struct series {
    const char *file;   /* diagnose-residual-WHAT.png */
    const char *xlabel;
    const char *what;   /* for the title */
} series;

static const series SERIES[4] = {
    {"diagnose-residual-time.png", "time [s]", "time"},
    {"diagnose-residual-velocity.png", "velocity [mm/s]", "velocity"},
    {"diagnose-residual-stroke.png", "stroke [mm]", "stroke"},
    {"diagnose-residual-energy.png", "cumulative dissipated energy [kJ]", "dissipated energy"},
};

static double xvalue(size_t which, const lf_diagnosis *d, const lf_history *h, size_t i)
{
    switch (which) {
    case 0: return h->t[i];
    case 1: return 1e3 * h->v[i];
    case 2: return 1e3 * h->x[i];
    default: return 1e-3 * d->energy[i];
    }
}

static int plot_one(const char *path, size_t which, const lf_diagnosis *d, const lf_history *h,
                    lf_error *err)
{
    rp_figure *fig = NULL;
    PLFLT *x = NULL, *y = NULL;
    size_t n = 0, i, b, cnt[NBINS];
    double xmin = INFINITY, xmax = -INFINITY, ym = 0.0, fscale, sum[NBINS], sq[NBINS];
    double vmax = 0.0;
    const int level = which != 1; /* all but the velocity figure */
    char lab[96], sub[256], title[320];
    const char *funit;
    int rc;

    x = malloc(h->n * sizeof *x);
    y = malloc(h->n * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
    }
    for (i = 0; i < h->n; i++)
        if (!h->mask || h->mask[i])
            vmax = fmax(vmax, fabs(h->v[i]));
    for (i = 0; i < h->n; i++) {
        double xv = xvalue(which, d, h, i), rr = d->residual[i];
        if ((h->mask && !h->mask[i]) || !isfinite(xv) || !isfinite(rr))
            continue;
        if (level) {
            /* the friction level the model misses: sign(v)·residual while
             * clearly sliding (a fade or a wear track shows as a trend) */
            if (!(fabs(h->v[i]) > 0.3 * vmax))
                continue;
            rr = h->v[i] > 0 ? rr : -rr;
        }
        x[n] = xv;
        y[n] = rr;
        xmin = fmin(xmin, xv);
        xmax = fmax(xmax, xv);
        ym = fmax(ym, fabs(rr));
        n++;
    }
    fscale = ym >= 1000.0 ? 1e-3 : 1.0;
    funit = fscale < 1.0 ? "kN" : "N";
    for (i = 0; i < n; i++)
        y[i] *= fscale;
    ym *= fscale;
    if (!(ym > 0))
        ym = 1.0;
    if (!(xmax > xmin)) {
        xmin -= 1.0;
        xmax += 1.0;
    }
    for (b = 0; b < NBINS; b++)
        sum[b] = sq[b] = 0.0, cnt[b] = 0;
    for (i = 0; i < n; i++) {
        double u = (x[i] - xmin) / (xmax - xmin) * NBINS;
        b = u <= 0 ? 0 : (u >= NBINS ? NBINS - 1 : (size_t)u);
        sum[b] += y[i];
        sq[b] += y[i] * y[i];
        cnt[b]++;
    }
    if (level) {
        snprintf(title, sizeof title, "Friction level missed by %s, against %s", d->model,
                 SERIES[which].what);
        snprintf(sub, sizeof sub,
                 "sign(v)·residual, %zu samples with |v| > 0.3 max|v| · rms %.4g N, noise %.4g N · "
                 "red: binned mean, ± rms",
                 n, d->rms, d->noise_estimate);
    } else {
        snprintf(title, sizeof title, "Residual of %s against %s", d->model,
                 SERIES[which].what);
        snprintf(sub, sizeof sub,
                 "%zu samples · rms %.4g N, noise %.4g N (rms/noise %.3f) · red: binned mean, "
                 "± rms",
                 n, d->rms, d->noise_estimate, d->rms_over_noise);
    }
    if ((rc = rp_figure_begin(&fig, path, 1100, 700, err)) != LF_OK)
        goto done;
    {
        double pad = 0.02 * (xmax - xmin);
        double x0 = xmin - pad, x1 = xmax + pad;
        plvpor(0.11, 0.96, 0.12, 0.85);
        plwind(x0, x1, -1.08 * ym, 1.08 * ym);
        rp_figure_axes(fig, 0, x0, x1, 0, -1.08 * ym, 1.08 * ym, 1, 1);
        snprintf(lab, sizeof lab, "%s [%s]",
                 level ? "sign(v)·(measured − model)" : "residual = measured − model", funit);
        rp_figure_labels(fig, SERIES[which].xlabel, lab, NULL);
        rp_figure_titles(title, sub);
        {
            PLFLT zx[2] = {x0, x1}, zy[2] = {0.0, 0.0};
            plcol0(RP_C_ZERO);
            plline(2, zx, zy);
        }
    }
    plcol0(RP_C_MEAS);
    plschr(0.0, 0.6);
    if (n)
        plstring((PLINT)n, x, y, "·");
    plschr(0.0, 1.0);
    {
        double xc[NBINS], mu[NBINS], rm[NBINS];
        for (b = 0; b < NBINS; b++) {
            xc[b] = xmin + (xmax - xmin) * ((double)b + 0.5) / NBINS;
            mu[b] = cnt[b] ? sum[b] / (double)cnt[b] : 0.0;
            rm[b] = cnt[b] ? sqrt(sq[b] / (double)cnt[b]) : 0.0;
        }
        rp_binned_lines(NBINS, xc, mu, rm, cnt);
    }
    rc = LF_OK;
done:
    rc = fig ? rp_figure_end(fig, path, rc, err) : rc;
    free(x);
    free(y);
    return rc;
}

int lf_diagnosis_plots(const char *dir, const lf_diagnosis *d, const lf_history *h,
                       lf_error *err)
{
    size_t k;
    int rc;
    if (!dir || !d || !h || !d->residual || !d->energy || d->nseries != h->n)
        return lf_error_set(err, LF_EINTERNAL,
                            "lf_diagnosis_plots: NULL argument or a history that is not the "
                            "diagnosed one");
    if ((rc = make_dirs(dir, err)) != LF_OK)
        return rc;
    for (k = 0; k < 4; k++) {
        char path[4096];
        size_t l = strlen(dir);
        if ((size_t)snprintf(path, sizeof path, "%s%s%s", dir, l && dir[l - 1] == '/' ? "" : "/",
                             SERIES[k].file) >= sizeof path)
            return lf_error_set(err, LF_ECANTCREAT, "%s: path too long", dir);
        if ((rc = plot_one(path, k, d, h, err)) != LF_OK)
            return rc;
    }
    return LF_OK;
}

/* lugrefit — the figures of `lugrefit building --plots DIR`: time
 * histories of the building, the devices and the energy (building.h). */
#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/building.h"
#include "report/priv.h"

#define MAXPANEL 6
#define MAXPTS 20000
/* this file's own colours (cmap0 has 16 entries, the shared ones end at 10) */
#define C_UNC 11 /* the uncontrolled building: grey */
#define C_CTL 12 /* the controlled one: blue */
#define C_REQ 13 /* the LQR required force: orange */

static void own_colours(void)
{
    plscol0(C_UNC, 160, 160, 160);
    plscol0(C_CTL, 31, 119, 180);
    plscol0(C_REQ, 255, 127, 14);
}

/* the top of the panels' area for a page of h pixels, leaving ~120 px for
 * the page title and subtitle */
static double page_top(int h) { return 1.0 - 130.0 / (double)h; }

/* A panel: viewport (normalised page coordinates), world window, axes,
 * grid, tick numbers and labels (any label may be NULL). */
static void panel(rp_figure *fig, double vx0, double vx1, double vy0, double vy1, double x0,
                  double x1, double y0, double y1, int xnumbers, const char *xlab,
                  const char *ylab, const char *title)
{
    plvpor(vx0, vx1, vy0, vy1);
    plwind(x0, x1, y0, y1);
    rp_figure_axes(fig, 0, x0, x1, 0, y0, y1, 1, xnumbers);
    rp_figure_labels(fig, xlab, ylab, title);
}

/* a column of a row-major (rows × ncol) array, at most MAXPTS points */
static PLINT column(const double *a, size_t rows, size_t ncol, size_t col, double scale, PLFLT *out)
{
    size_t step = rows / MAXPTS + 1, i;
    PLINT m = 0;
    for (i = 0; i < rows && m < MAXPTS; i += step)
        out[m++] = a[i * ncol + col] * scale;
    return m;
}

static void range_of(const PLFLT *v, PLINT n, double *lo, double *hi)
{
    PLINT i;
    for (i = 0; i < n; i++)
        if (isfinite(v[i])) {
            if (v[i] < *lo)
                *lo = v[i];
            if (v[i] > *hi)
                *hi = v[i];
        }
}

static void pad_range(double *lo, double *hi)
{
    double p;
    if (!(*hi > *lo)) {
        double c = isfinite(*lo) ? *lo : 0.0;
        *lo = c - 1.0;
        *hi = c + 1.0;
        return;
    }
    p = 0.06 * (*hi - *lo);
    *lo -= p;
    *hi += p;
}

/* the storeys drawn: the first, the top, the devices' (upper floors),
 * then evenly spaced ones; sorted; at most MAXPANEL */
static size_t pick_storeys(const lf_building *b, size_t n, size_t *out)
{
    unsigned char *use = calloc(n, 1);
    size_t k = 0, i, d, want = n < MAXPANEL ? n : MAXPANEL;
    if (!use)
        return 0;
    use[0] = 1;
    use[n - 1] = 1;
    for (d = 0; d < lf_building_ndevices(b); d++) {
        size_t up;
        lf_building_device(b, d, NULL, &up);
        if (up >= 1 && up <= n)
            use[up - 1] = 1;
    }
    for (i = 0, k = 0; i < n; i++)
        k += use[i];
    for (i = 1; k < want && i < n; i++) {
        size_t s = i * (n - 1) / (want - 1 > 0 ? want - 1 : 1);
        if (s < n && !use[s])
            use[s] = 1, k++;
    }
    for (i = 0, k = 0; i < n && k < MAXPANEL; i++)
        if (use[i])
            out[k++] = i;
    free(use);
    return k;
}

/* stacked panels of one per-floor quantity: controlled (model colour)
 * over uncontrolled (measured colour) */
static int floors_figure(const char *path, const lf_building *b, const lf_building_result *r,
                         const lf_building_result *unc, const double *a, const double *ua,
                         double scale, const char *what, const char *unit, int per_floor,
                         const char *title, lf_error *err)
{
    rp_figure *fig = NULL;
    size_t pick[MAXPANEL], np, p, rows = r->nsteps + 1;
    PLFLT *t = malloc(MAXPTS * sizeof *t), *y = malloc(MAXPTS * sizeof *y),
          *yu = malloc(MAXPTS * sizeof *yu);
    int rc;
    char lab[96], ptitle[128];
    if (!t || !y || !yu) {
        free(t), free(y), free(yu);
        return lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
    }
    int H;
    np = pick_storeys(b, r->n, pick);
    H = 240 + 230 * (int)np;
    if ((rc = rp_figure_begin(&fig, path, 1400, H, err)) != LF_OK) {
        free(t), free(y), free(yu);
        return rc;
    }
    own_colours();
    plvpor(0.08, 0.97, 0.05, page_top(H));
    rp_figure_titles(title,
                     unc ? "controlled (blue) beside the uncontrolled building (grey)" : NULL);
    for (p = 0; p < np; p++) {
        size_t s = pick[p];
        double lo = INFINITY, hi = -INFINITY;
        PLINT m = column(r->t, rows, 1, 0, 1.0, t), mu = 0;
        double top = page_top(H) - 0.04, h = (top - 0.07) / (double)np;
        double y1 = top - h * (double)p, y0 = y1 - h * 0.78;
        column(a, rows, r->n, s, scale, y);
        range_of(y, m, &lo, &hi);
        if (unc && unc->nsteps == r->nsteps) {
            mu = column(ua, rows, r->n, s, scale, yu);
            range_of(yu, mu, &lo, &hi);
        }
        pad_range(&lo, &hi);
        plvpor(0.08, 0.97, y0, y1);
        plwind(t[0], t[m - 1], lo, hi);
        rp_figure_axes(fig, 0, t[0], t[m - 1], 0, lo, hi, 1, p + 1 == np);
        snprintf(lab, sizeof lab, "[%s]", unit);
        snprintf(ptitle, sizeof ptitle, "%s %zu: %s", per_floor ? "floor" : "storey", s + 1, what);
        rp_figure_labels(fig, p + 1 == np ? "time [s]" : NULL, lab, ptitle);
        if (mu) {
            plcol0(C_UNC);
            plwidth(1.6);
            plline(mu, t, yu);
        }
        plcol0(C_CTL);
        plwidth(1.3);
        plline(m, t, y);
        plwidth(1.0);
    }
    free(t), free(y), free(yu);
    return rp_figure_end(fig, path, LF_OK, err);
}

static int devices_figure(const char *path, const lf_building *b, const lf_building_result *r,
                          lf_error *err)
{
    rp_figure *fig = NULL;
    size_t nd = r->nd < 4 ? r->nd : 4, d, rows = r->nsteps + 1;
    PLFLT *t = malloc(MAXPTS * sizeof *t), *f = malloc(MAXPTS * sizeof *f),
          *x = malloc(MAXPTS * sizeof *x), *q = malloc(MAXPTS * sizeof *q),
          *v = malloc(MAXPTS * sizeof *v);
    int rc;
    if (!t || !f || !x || !q || !v) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
        goto out;
    }
    int H = 220 + 430 * (int)nd;
    if ((rc = rp_figure_begin(&fig, path, 1500, H, err)) != LF_OK)
        goto out;
    own_colours();
    plvpor(0.06, 0.98, 0.05, page_top(H));
    rp_figure_titles("Devices", "force-stroke loop; force (blue) and LQR required force "
                                "(orange) against time; command voltage");
    for (d = 0; d < nd; d++) {
        size_t lo_f, up_f;
        const lf_bdevice *dv = lf_building_device(b, d, &lo_f, &up_f);
        double top = page_top(H) - 0.02, h = (top - 0.03) / (double)nd;
        double y1 = top - h * (double)d - 0.14 * h, y0 = y1 - h * 0.60;
        double x0 = INFINITY, x1 = -INFINITY, f0 = INFINITY, f1 = -INFINITY, v0 = 0, v1 = 1;
        PLINT m = column(r->t, rows, 1, 0, 1.0, t), i;
        char ttl[160];
        column(r->force, rows, r->nd, d, 1e-3, f);
        column(r->stroke, rows, r->nd, d, 1e3, x);
        column(r->freq, rows, r->nd, d, 1e-3, q);
        column(r->volt, rows, r->nd, d, 1.0, v);
        range_of(x, m, &x0, &x1);
        range_of(f, m, &f0, &f1);
        range_of(q, m, &f0, &f1);
        range_of(v, m, &v0, &v1);
        pad_range(&x0, &x1);
        pad_range(&f0, &f1);
        pad_range(&v0, &v1);
        snprintf(ttl, sizeof ttl, "device %zu, floors %zu-%zu: %s", d + 1, lo_f, up_f,
                 r->control == LF_CONTROL_ACTIVE ? "ideal actuator"
                 : dv                            ? dv->label
                                                 : "");
        /* the row's title, across the page */
        plvpor(0.07, 0.98, y0, y1);
        plcol0(RP_C_FG);
        plschr(0.0, 1.0);
        plmtex("t", 2.2, 0.5, 0.5, ttl);
        /* loop */
        panel(fig, 0.07, 0.30, y0, y1, x0, x1, f0, f1, 1, "stroke [mm]", "force [kN]", NULL);
        plcol0(C_CTL);
        plline(m, x, f);
        /* force against time */
        panel(fig, 0.38, 0.74, y0, y1, t[0], t[m - 1], f0, f1, 1, "time [s]", "force [kN]", NULL);
        for (i = 0; i < m && !isfinite(q[i]); i++)
            ;
        if (i < m) {
            plcol0(C_REQ);
            plline(m, t, q);
        }
        plcol0(C_CTL);
        plline(m, t, f);
        /* voltage */
        panel(fig, 0.82, 0.98, y0, y1, t[0], t[m - 1], v0, v1, 1, "time [s]", "command [V]",
              NULL);
        plcol0(RP_C_RESID);
        plline(m, t, v);
    }
    rc = rp_figure_end(fig, path, LF_OK, err);
out:
    free(t), free(f), free(x), free(q), free(v);
    return rc;
}

static int energy_figure(const char *path, const lf_building_result *r, lf_error *err)
{
    static const char *names[4] = {"input (ground)", "stored (kinetic + strain)",
                                   "structural damping", "devices (work absorbed)"};
    static const PLINT cols[4] = {RP_C_FG, C_UNC, C_REQ, C_CTL};
    rp_figure *fig = NULL;
    size_t rows = r->nsteps + 1, k;
    PLFLT *t = malloc(MAXPTS * sizeof *t), *e = malloc(4 * MAXPTS * sizeof *e), lw, lh;
    double lo = 0, hi = -INFINITY;
    PLINT m = 0, opts[4], tcol[4], lsty[4];
    PLFLT lwid[4];
    const char *labs[4];
    int rc;
    if (!t || !e) {
        free(t), free(e);
        return lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
    }
    m = column(r->t, rows, 1, 0, 1.0, t);
    for (k = 0; k < 4; k++) {
        column(r->energy, rows, 4, k, 1e-3, e + k * MAXPTS);
        range_of(e + k * MAXPTS, m, &lo, &hi);
    }
    pad_range(&lo, &hi);
    if ((rc = rp_figure_begin(&fig, path, 1200, 700, err)) != LF_OK) {
        free(t), free(e);
        return rc;
    }
    own_colours();
    plvpor(0.09, 0.97, 0.11, page_top(700));
    rp_figure_titles("Energy", "input = stored + structural damping + devices");
    panel(fig, 0.09, 0.97, 0.11, page_top(700), t[0], t[m - 1], lo, hi, 1, "time [s]",
          "energy [kJ]", NULL);
    for (k = 0; k < 4; k++) {
        plcol0(cols[k]);
        plwidth(k == 0 ? 2.0 : 1.4);
        plline(m, t, e + k * MAXPTS);
        opts[k] = PL_LEGEND_LINE;
        tcol[k] = RP_C_FG;
        lsty[k] = 1;
        lwid[k] = k == 0 ? 2.0 : 1.4;
        labs[k] = names[k];
    }
    plwidth(1.0);
    pllegend(&lw, &lh, 0, PL_POSITION_TOP | PL_POSITION_LEFT | PL_POSITION_INSIDE, 0.02, 0.02, 0.1,
             RP_C_BG, RP_C_GRID, 1, 0, 0, 4, opts, 0.6, 0.75, 1.5, 0.0, tcol, labs, NULL, NULL,
             NULL, NULL, cols, lsty, lwid, NULL, NULL, NULL, NULL);
    free(t), free(e);
    return rp_figure_end(fig, path, LF_OK, err);
}

int lf_building_plots(const char *dir, const lf_building *b, const lf_building_result *r,
                      const lf_building_result *unc, const char *title, lf_error *err)
{
    char path[4096], ttl[256];
    int rc;
    if (!dir || !b || !r)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_plots: NULL argument");
    if (!r->t || (unc && !unc->t))
        return lf_error_set(err, LF_EUSAGE, "the run kept no time histories (record)");
    if (unc && unc->nsteps != r->nsteps)
        unc = NULL;
    snprintf(ttl, sizeof ttl, "%s%sinter-storey drift", title ? title : "", title ? ": " : "");
    snprintf(path, sizeof path, "%s/drift.png", dir);
    if ((rc = floors_figure(path, b, r, unc, r->drift, unc ? unc->drift : NULL, 1e3, "drift", "mm",
                            0, ttl, err)) != LF_OK)
        return rc;
    snprintf(ttl, sizeof ttl, "%s%sabsolute floor acceleration", title ? title : "",
             title ? ": " : "");
    snprintf(path, sizeof path, "%s/accel.png", dir);
    if ((rc = floors_figure(path, b, r, unc, r->accel, unc ? unc->accel : NULL, 1.0,
                            "absolute acceleration", "m/s²", 1, ttl, err)) != LF_OK)
        return rc;
    snprintf(ttl, sizeof ttl, "%s%sfloor displacement (relative to the ground)", title ? title : "",
             title ? ": " : "");
    snprintf(path, sizeof path, "%s/displacement.png", dir);
    if ((rc = floors_figure(path, b, r, unc, r->disp, unc ? unc->disp : NULL, 1e3, "displacement",
                            "mm", 1, ttl, err)) != LF_OK)
        return rc;
    if (r->nd) {
        snprintf(path, sizeof path, "%s/devices.png", dir);
        if ((rc = devices_figure(path, b, r, err)) != LF_OK)
            return rc;
    }
    snprintf(path, sizeof path, "%s/energy.png", dir);
    return energy_figure(path, r, err);
}

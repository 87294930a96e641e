/* lugrefit — the figures of `lugrefit building --plots DIR`: time
 * histories of the building, the devices and the energy (building.h). */
#include <math.h>
#include "report/pl.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/building.h"
#include "report/priv.h"

#define MAXPANEL 6
#define MAXPTS 20000
/* this file's own colours (cmap0 has 16 entries, the shared ones end at 10) */
#define C_UNC 11  /* the uncontrolled building: orange, wide, drawn first */
#define C_CTL 12  /* the controlled one (and a device's force): dark blue, on top */
#define C_REQ 13  /* the LQR required force: orange, on top of the device force */
#define C_VOLT 14 /* the command voltage: green */
#define C_STORE 15 /* stored energy: grey */

static void own_colours(void)
{
    plscol0(C_UNC, 242, 142, 43);
    plscol0(C_CTL, 24, 64, 160);
    plscol0a(C_REQ, 235, 110, 0, 0.85);
    plscol0(C_VOLT, 30, 140, 60);
    plscol0(C_STORE, 150, 150, 150);
}

/* PLplot's default character height grows with the page ((width + height)
 * / 2); these figures grow in height by rows of fixed pixel size, so the
 * text is set to `rel` of the default of a reference page of mean side
 * `ref` pixels: the same size in pixels however many rows */
static void page_chars(int width, int height, double rel, double ref)
{
    PLFLT def, ht;
    plgchr(&def, &ht);
    plschr(def * rel * ref / (0.5 * (double)(width + height)), 1.0);
}

/* plmtex at the relative character size `scale`, shrunk when the text
 * would be wider than the viewport (a long record name, three devices):
 * the width estimated from its code points at 0.7 character heights each
 * (DejaVu Sans), the baseline kept where it would be at `scale` */
static void mtex_fit(PLFLT disp, PLFLT scale, const char *text)
{
    PLFLT def, ht, vx0, vx1, vy0, vy1, sx0, sx1, sy0, sy1, width, need, s = scale;
    size_t n = 0;
    const unsigned char *c;
    if (!text || !*text)
        return;
    for (c = (const unsigned char *)text; *c; c++)
        n += (*c & 0xC0) != 0x80;
    plschr(0.0, scale);
    plgchr(&def, &ht);
    plgvpd(&vx0, &vx1, &vy0, &vy1);
    plgspa(&sx0, &sx1, &sy0, &sy1);
    width = 0.97 * (vx1 - vx0) * (sx1 - sx0);
    need = (double)n * 0.7 * ht;
    if (need > width) {
        s = scale * width / need;
        plschr(0.0, s);
    }
    plmtex("t", disp * scale / s, 0.5, 0.5, text);
    plschr(0.0, 1.0);
}

/* the heading shared by every figure: control, devices, record */
static void heading(const lf_building *b, const lf_building_result *r, const char *record,
                    char *buf, size_t size)
{
    char where[128] = "", ctl[96];
    size_t d, len = 0;
    for (d = 0; d < r->nd && len + 16 < sizeof where; d++) {
        size_t lo, up;
        lf_building_device(b, d, &lo, &up);
        len += (size_t)snprintf(where + len, sizeof where - len, "%s%zu", d ? ", " : "", up);
        if (lo + 1 != up)
            len += (size_t)snprintf(where + len, sizeof where - len, " (to floor %zu)", lo);
    }
    switch (r->control) {
    case LF_CONTROL_NONE:
        snprintf(ctl, sizeof ctl, "uncontrolled");
        break;
    case LF_CONTROL_PASSIVE:
        if (r->nd)
            snprintf(ctl, sizeof ctl, "passive at %.3g V", r->mean_voltage[0]);
        else
            snprintf(ctl, sizeof ctl, "passive");
        break;
    case LF_CONTROL_CLIPPED:
        snprintf(ctl, sizeof ctl, "clipped control (%s rule)",
                 r->clipped_rule == LF_CLIPPED_DYKE ? "Dyke et al.'s" : "the thesis's");
        break;
    case LF_CONTROL_SLIDING:
        snprintf(ctl, sizeof ctl, "sliding-mode control (clipped near rest: %s rule)",
                 r->clipped_rule == LF_CLIPPED_DYKE ? "Dyke et al.'s" : "the thesis's");
        break;
    default:
        snprintf(ctl, sizeof ctl, "active (ideal LQR actuator%s)", r->nd > 1 ? "s" : "");
    }
    if (r->nd)
        snprintf(buf, size, "%s, %zu device%s at storey%s %s%s%s", ctl, r->nd,
                 r->nd > 1 ? "s" : "", r->nd > 1 ? "s" : "", where, record ? "; " : "",
                 record ? record : "");
    else
        snprintf(buf, size, "%s%s%s", ctl, record ? "; " : "", record ? record : "");
}

/* the sample of largest |v| */
static size_t argmax_abs(const PLFLT *v, PLINT n)
{
    PLINT i, k = 0;
    for (i = 1; i < n; i++)
        if (fabs(v[i]) > fabs(v[k]))
            k = i;
    return (size_t)k;
}

/* a marker at the peak of a trace */
static void mark_peak(const PLFLT *t, const PLFLT *y, PLINT m, const char *glyph, PLINT col)
{
    size_t k = argmax_abs(y, m);
    PLFLT x = t[k], v = y[k];
    plcol0(col);
    plschr(0.0, 0.9);
    plstring(1, &x, &v, glyph);
    plschr(0.0, 1.0);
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

/* the largest |a[k·ncol + col]| over all rows */
static size_t argmax_col(const double *a, size_t rows, size_t ncol, size_t col)
{
    size_t k, kp = 0;
    for (k = 1; k < rows; k++)
        if (fabs(a[k * ncol + col]) > fabs(a[kp * ncol + col]))
            kp = k;
    return kp;
}

/* a horizontal dashed line at ±level across the current window */
static void level_lines(double level, double x0, double x1, PLINT col)
{
    PLFLT lx[2] = {x0, x1}, ly[2];
    plcol0(col);
    pllsty(2);
    plwidth(1.2);
    ly[0] = ly[1] = level;
    plline(2, lx, ly);
    ly[0] = ly[1] = -level;
    plline(2, lx, ly);
    pllsty(1);
    plwidth(1.0);
}

/* the zoom around sample kp: [ta, tb] of 2·half seconds inside the run,
 * and the samples k0..k1 it covers */
static void zoom_window(const lf_building_result *r, size_t rows, size_t kp, double half,
                        double *ta, double *tb, size_t *k0, size_t *k1)
{
    *ta = fmax(r->t[0], r->t[kp] - half);
    *tb = fmin(r->t[rows - 1], *ta + 2 * half);
    *k0 = (size_t)floor((*ta - r->t[0]) / r->dt);
    *k1 = (size_t)ceil((*tb - r->t[0]) / r->dt);
    if (*k1 >= rows)
        *k1 = rows - 1;
}

#define FZOOM_HALF 1.0 /* [s]: the zoom either side of the uncontrolled peak */

/* Stacked rows of one per-floor quantity.  Left, the whole run: the
 * uncontrolled building (orange, wide, drawn first) under the controlled
 * one (dark blue); right, the 2 s around the uncontrolled peak at full
 * resolution, where the difference shows, with each peak's level dashed
 * and its sample marked (▲ uncontrolled, ● controlled).  The row titles
 * give the run's peaks (which include a force jump's right limit) and the
 * change. */
static int floors_figure(const char *path, const lf_building *b, const lf_building_result *r,
                         const lf_building_result *unc, const double *a, const double *ua,
                         const double *peak, const double *upeak, double scale, const char *what,
                         const char *unit, int per_floor, const char *title, const char *head,
                         const char *sub, lf_error *err)
{
    rp_figure *fig = NULL;
    size_t pick[MAXPANEL], np, p, rows = r->nsteps + 1;
    PLFLT *t = malloc(MAXPTS * sizeof *t), *y = malloc(MAXPTS * sizeof *y),
          *yu = malloc(MAXPTS * sizeof *yu);
    int rc, H;
    char lab[96], ptitle[192];
    const double ax0 = 0.08, ax1 = 0.64, zx0 = 0.71, zx1 = 0.985;
    if (!t || !y || !yu) {
        free(t), free(y), free(yu);
        return lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
    }
    np = pick_storeys(b, r->n, pick);
    H = 240 + 250 * (int)np;
    if ((rc = rp_figure_begin(&fig, path, 1500, H, err)) != LF_OK) {
        free(t), free(y), free(yu);
        return rc;
    }
    own_colours();
    page_chars(1500, H, 0.75, 1245.0); /* as on three storeys */
    plvpor(0.05, 0.98, 0.0, 1.0 - 185.0 / (double)H);
    plcol0(RP_C_FG);
    mtex_fit(4.4, 1.45, title);
    mtex_fit(4.0, 1.0, head);
    mtex_fit(2.6, 1.0, sub);
    mtex_fit(sub ? 1.2 : 2.6, 1.0,
             unc ? "right: the 2 s around the uncontrolled peak, each peak's level dashed and "
                 "its sample marked"
               : "right: the 2 s around the peak, its level dashed and its sample marked");
    for (p = 0; p < np; p++) {
        size_t s = pick[p], kp, k, k0, k1;
        double lo = INFINITY, hi = -INFINITY, zlo = INFINITY, zhi = -INFINITY, ta, tb;
        PLINT m = column(r->t, rows, 1, 0, 1.0, t), mu = 0, zm = 0;
        double top = 215.0 + 250.0 * (double)p;
        double y1 = 1.0 - (top + 40.0) / (double)H, y0 = 1.0 - (top + 200.0) / (double)H;
        int have_u = unc && unc->nsteps == r->nsteps;
        column(a, rows, r->n, s, scale, y);
        range_of(y, m, &lo, &hi);
        if (have_u) {
            mu = column(ua, rows, r->n, s, scale, yu);
            range_of(yu, mu, &lo, &hi);
        }
        pad_range(&lo, &hi);
        if (have_u)
            snprintf(ptitle, sizeof ptitle,
                     "%s %zu: peak %.3f %s uncontrolled (▲), %.3f %s controlled (●): %+.1f %%",
                     per_floor ? "floor" : "storey", s + 1, upeak[s] * scale, unit,
                     peak[s] * scale, unit, -lf_building_reduction(peak[s], upeak[s]));
        else
            snprintf(ptitle, sizeof ptitle, "%s %zu: peak %.3f %s (●)",
                     per_floor ? "floor" : "storey", s + 1, peak[s] * scale, unit);
        plvpor(ax0, zx1, y0, y1);
        plcol0(RP_C_FG);
        mtex_fit(0.8, 1.1, ptitle);
        /* the whole run */
        plvpor(ax0, ax1, y0, y1);
        plwind(t[0], t[m - 1], lo, hi);
        rp_figure_axes(fig, 0, t[0], t[m - 1], 0, lo, hi, 1, 1);
        snprintf(lab, sizeof lab, "%s [%s]", what, unit);
        rp_figure_labels(fig, p + 1 == np ? "time [s]" : NULL, lab, NULL);
        if (mu) {
            plcol0(C_UNC);
            plwidth(2.4);
            plline(mu, t, yu);
        }
        plcol0(C_CTL);
        plwidth(1.0);
        plline(m, t, y);
        /* the zoom, at full resolution */
        kp = argmax_col(have_u ? ua : a, rows, r->n, s);
        zoom_window(r, rows, kp, FZOOM_HALF, &ta, &tb, &k0, &k1);
        for (k = k0; k <= k1 && zm < MAXPTS; k++, zm++) {
            t[zm] = r->t[k];
            y[zm] = a[k * r->n + s] * scale;
            yu[zm] = have_u ? ua[k * r->n + s] * scale : NAN;
        }
        range_of(y, zm, &zlo, &zhi);
        if (have_u)
            range_of(yu, zm, &zlo, &zhi);
        zlo = fmin(zlo, -peak[s] * scale);
        zhi = fmax(zhi, peak[s] * scale);
        if (have_u) {
            zlo = fmin(zlo, -upeak[s] * scale);
            zhi = fmax(zhi, upeak[s] * scale);
        }
        {
            double pz = 0.12 * (zhi - zlo); /* room for the markers */
            zlo -= pz, zhi += pz;
        }
        plvpor(zx0, zx1, y0, y1);
        plwind(ta, tb, zlo, zhi);
        rp_figure_axes(fig, 0, ta, tb, 0, zlo, zhi, 1, 1);
        rp_figure_labels(fig, p + 1 == np ? "time [s] (zoom)" : NULL, NULL, NULL);
        if (have_u) {
            level_lines(upeak[s] * scale, ta, tb, C_UNC);
            plcol0(C_UNC);
            plwidth(2.8);
            plline(zm, t, yu);
        }
        level_lines(peak[s] * scale, ta, tb, C_CTL);
        plcol0(C_CTL);
        plwidth(1.6);
        plline(zm, t, y);
        plwidth(1.0);
        {
            size_t kc = argmax_col(a, rows, r->n, s);
            if (kc >= k0 && kc <= k1)
                mark_peak(t + (kc - k0), y + (kc - k0), 1, "●", C_CTL);
        }
        if (have_u) { /* on top: the two peaks are often at the same sample */
            size_t ku = argmax_col(ua, rows, r->n, s);
            if (ku >= k0 && ku <= k1)
                mark_peak(t + (ku - k0), yu + (ku - k0), 1, "▲", C_UNC);
        }
    }
    free(t), free(y), free(yu);
    return rp_figure_end(fig, path, LF_OK, err);
}

/* the mean of the command voltage over a trailing window of w samples
 * (the duty cycle times Vmax for a switching rule) */
static double *moving_mean(const double *v, size_t rows, size_t ncol, size_t col, size_t w)
{
    double *out = malloc(rows * sizeof *out), acc = 0.0;
    size_t i;
    if (!out)
        return NULL;
    for (i = 0; i < rows; i++) {
        acc += v[i * ncol + col];
        if (i >= w)
            acc -= v[(i - w) * ncol + col];
        out[i] = acc / (double)(i + 1 < w ? i + 1 : w);
    }
    return out;
}

#define VOLT_WINDOW 0.5 /* [s]: the switching rules' voltage is drawn as its mean over this */
#define ZOOM_HALF 1.0    /* [s]: the zoomed window, either side of the peak required force */

/* normalised page y of a pixel row counted from the top */
static double ypx(int H, double px) { return 1.0 - px / (double)H; }

/* Per device: a row of its force-stroke loop, its force (and the LQR
 * required force) over the whole run and its command voltage (for the
 * switching rules its mean over VOLT_WINDOW: the duty cycle times Vmax);
 * under clipped and sliding control a second row zooms into the 2 s
 * around the largest required force, where the device force, the
 * required force and the 0 / Vmax switching can be told apart. */
static int devices_figure(const char *path, const lf_building *b, const lf_building_result *r,
                          const char *title, const char *line2, lf_error *err)
{
    rp_figure *fig = NULL;
    size_t nd = r->nd < 4 ? r->nd : 4, d, rows = r->nsteps + 1;
    PLFLT *t = malloc(MAXPTS * sizeof *t), *f = malloc(MAXPTS * sizeof *f),
          *x = malloc(MAXPTS * sizeof *x), *q = malloc(MAXPTS * sizeof *q),
          *v = malloc(MAXPTS * sizeof *v);
    int rc, H, switching = r->control == LF_CONTROL_CLIPPED || r->control == LF_CONTROL_SLIDING;
    const int head = 200, rowA = 400, rowB = switching ? 400 : 0;
    char sub[256], sub2[256] = "";
    if (!t || !f || !x || !q || !v) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
        goto out;
    }
    H = head + (rowA + rowB) * (int)nd + 20;
    if ((rc = rp_figure_begin(&fig, path, 1500, H, err)) != LF_OK)
        goto out;
    own_colours();
    page_chars(1500, H, 0.6, 1450.0); /* three panels a row: smaller text than a single plot */
    if (r->control == LF_CONTROL_ACTIVE)
        snprintf(sub, sizeof sub, "force-stroke loop; the actuator's force (the LQR required "
                                  "force) against time");
    else if (switching) {
        snprintf(sub, sizeof sub,
                 "loop; device force (blue), LQR required force (orange); command voltage, "
                 "mean over %g s",
                 VOLT_WINDOW);
        snprintf(sub2, sizeof sub2,
                 r->control == LF_CONTROL_SLIDING
                     ? "zoom: the %g s around the largest required force; the command (0 / Vmax "
                       "near rest, the sliding law beyond), held %g ms"
                     : "zoom: the %g s around the largest required force; the command switches "
                       "0 / Vmax, held %g ms",
                 2 * ZOOM_HALF, r->control_dt * 1e3);
    }
    else
        snprintf(sub, sizeof sub, "force-stroke loop; device force against time; command voltage");
    if (r->nd > nd) {
        size_t len = strlen(sub);
        snprintf(sub + len, sizeof sub - len, " (devices 1-%zu of %zu)", nd, r->nd);
    }
    plvpor(0.05, 0.98, 0.0, ypx(H, head - 10));
    plcol0(RP_C_FG);
    mtex_fit(3.9, 1.5, title);
    mtex_fit(4.1, 1.0, line2);
    mtex_fit(2.7, 1.0, sub);
    mtex_fit(1.3, 1.0, sub2);
    for (d = 0; d < nd; d++) {
        size_t lo_f, up_f;
        const lf_bdevice *dv = lf_building_device(b, d, &lo_f, &up_f);
        double top = head + (double)(rowA + rowB) * (double)d + 60;
        double y1 = ypx(H, top), y0 = ypx(H, top + 260);
        double x0 = INFINITY, x1 = -INFINITY, f0 = INFINITY, f1 = -INFINITY;
        double vmax = dv ? dv->vmax : 0.0;
        PLINT m = column(r->t, rows, 1, 0, 1.0, t), i;
        int has_q;
        char ttl[192], vlab[64];
        column(r->force, rows, r->nd, d, 1e-3, f);
        column(r->stroke, rows, r->nd, d, 1e3, x);
        column(r->freq, rows, r->nd, d, 1e-3, q);
        for (i = 0; i < m && !isfinite(q[i]); i++)
            ;
        has_q = i < m && r->control != LF_CONTROL_ACTIVE;
        range_of(x, m, &x0, &x1);
        range_of(f, m, &f0, &f1);
        if (has_q)
            range_of(q, m, &f0, &f1);
        pad_range(&x0, &x1);
        pad_range(&f0, &f1);
        snprintf(ttl, sizeof ttl, "device %zu (floors %zu-%zu): %s; peak %.1f kN, %.2f mm",
                 d + 1, lo_f, up_f,
                 r->control == LF_CONTROL_ACTIVE ? "ideal actuator"
                 : dv                            ? dv->label
                                                 : "",
                 r->peak_force[d] * 1e-3, r->peak_stroke[d] * 1e3);
        plvpor(0.05, 0.98, y0, y1);
        plcol0(RP_C_FG);
        mtex_fit(1.4, 1.15, ttl);
        /* loop */
        panel(fig, 0.10, 0.29, y0, y1, x0, x1, f0, f1, 1, "stroke [mm]", "force [kN]", NULL);
        plcol0(C_CTL);
        plline(m, x, f);
        /* force against time: the device's, the required force over it */
        panel(fig, 0.39, 0.71, y0, y1, t[0], t[m - 1], f0, f1, 1, "time [s]", "force [kN]", NULL);
        plcol0(C_CTL);
        plwidth(1.4);
        plline(m, t, f);
        if (has_q) {
            plcol0(C_REQ);
            plwidth(0.7);
            plline(m, t, q);
        }
        plwidth(1.0);
        /* voltage */
        if (r->control == LF_CONTROL_ACTIVE || !(vmax > 0)) {
            plvpor(0.80, 0.98, y0, y1);
            plwind(0, 1, 0, 1);
            plcol0(RP_C_FG);
            plptex(0.5, 0.5, 1, 0, 0.5,
                   r->control == LF_CONTROL_ACTIVE ? "no voltage (ideal actuator)"
                                                   : "no voltage (a passive set)");
            continue;
        }
        if (switching) {
            size_t w = (size_t)floor(VOLT_WINDOW / r->dt + 0.5);
            double *mm = moving_mean(r->volt, rows, r->nd, d, w ? w : 1);
            if (!mm) {
                rc = rp_figure_end(fig, path,
                                   lf_error_set(err, LF_EINTERNAL, "out of memory while drawing"),
                                   err);
                goto out;
            }
            column(mm, rows, 1, 0, 1.0, v);
            free(mm);
            snprintf(vlab, sizeof vlab, "mean V [V]");
        } else {
            column(r->volt, rows, r->nd, d, 1.0, v);
            snprintf(vlab, sizeof vlab, "command [V]");
        }
        panel(fig, 0.80, 0.98, y0, y1, t[0], t[m - 1], -0.08 * vmax, 1.15 * vmax, 1, "time [s]",
              vlab, NULL);
        plcol0(C_VOLT);
        plwidth(2.0);
        plline(m, t, v);
        plwidth(1.0);
        if (switching && has_q) {
            /* the zoom: full resolution around the largest required force */
            size_t k, kp = 0, k0, k1;
            PLINT zm = 0;
            double z0 = INFINITY, z1 = -INFINITY, ta, tb;
            for (k = 0; k < rows; k++)
                if (fabs(r->freq[k * r->nd + d]) > fabs(r->freq[kp * r->nd + d]))
                    kp = k;
            zoom_window(r, rows, kp, ZOOM_HALF, &ta, &tb, &k0, &k1);
            for (k = k0; k <= k1 && zm < MAXPTS; k++, zm++) {
                t[zm] = r->t[k];
                f[zm] = r->force[k * r->nd + d] * 1e-3;
                q[zm] = r->freq[k * r->nd + d] * 1e-3;
                v[zm] = r->volt[k * r->nd + d];
            }
            range_of(f, zm, &z0, &z1);
            range_of(q, zm, &z0, &z1);
            pad_range(&z0, &z1);
            top += rowA;
            y1 = ypx(H, top);
            y0 = ypx(H, top + 240);
            snprintf(ttl, sizeof ttl, "device %zu, zoom: %.2f-%.2f s", d + 1, ta, tb);
            plvpor(0.05, 0.98, y0, y1);
            plcol0(RP_C_FG);
            mtex_fit(1.4, 1.15, ttl);
            panel(fig, 0.10, 0.56, y0, y1, ta, tb, z0, z1, 1, "time [s]", "force [kN]", NULL);
            plcol0(C_CTL);
            plwidth(2.0);
            plline(zm, t, f);
            plcol0(C_REQ);
            plwidth(1.4);
            plline(zm, t, q);
            plwidth(1.0);
            panel(fig, 0.66, 0.98, y0, y1, ta, tb, -0.08 * vmax, 1.15 * vmax, 1, "time [s]",
                  "command [V]", NULL);
            plcol0(C_VOLT);
            plwidth(1.6);
            /* the command is held between samples: draw it as steps */
            for (k = 0; k + 1 < (size_t)zm; k++) {
                PLFLT sx[3] = {t[k], t[k + 1], t[k + 1]}, sy[3] = {v[k], v[k], v[k + 1]};
                plline(3, sx, sy);
            }
            plwidth(1.0);
        }
    }
    rc = rp_figure_end(fig, path, LF_OK, err);
out:
    free(t), free(f), free(x), free(q), free(v);
    return rc;
}

static int energy_figure(const char *path, const lf_building_result *r, const char *title,
                         lf_error *err)
{
    static const char *names[4] = {"input (ground)", "stored (kinetic + strain)",
                                   "structural damping", "devices (work absorbed)"};
    static const PLINT cols[4] = {RP_C_FG, C_STORE, C_UNC, C_CTL};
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
    plcol0(RP_C_FG);
    mtex_fit(3.3, 1.2, "Energy: input = stored + structural damping + devices");
    mtex_fit(2.1, 0.8, title);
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
                      const lf_building_result *unc, const char *record, lf_error *err)
{
    char path[4096], head[320];
    const char *sub = unc ? "left: the whole run, controlled (dark blue, ●) over the uncontrolled "
                            "building (orange, ▲)"
                          : NULL;
    int rc;
    if (!dir || !b || !r)
        return lf_error_set(err, LF_EINTERNAL, "lf_building_plots: NULL argument");
    if (!r->t || (unc && !unc->t))
        return lf_error_set(err, LF_EUSAGE, "the run kept no time histories (record)");
    if (unc && unc->nsteps != r->nsteps)
        unc = NULL;
    if (unc == r)
        unc = NULL;
    heading(b, r, record, head, sizeof head);
    snprintf(path, sizeof path, "%s/drift.png", dir);
    if ((rc = floors_figure(path, b, r, unc, r->drift, unc ? unc->drift : NULL, r->peak_drift,
                            unc ? unc->peak_drift : NULL, 1e3, "drift", "mm", 0,
                            "Inter-storey drift", head, sub, err)) != LF_OK)
        return rc;
    snprintf(path, sizeof path, "%s/accel.png", dir);
    if ((rc = floors_figure(path, b, r, unc, r->accel, unc ? unc->accel : NULL, r->peak_accel,
                            unc ? unc->peak_accel : NULL, 1.0, "accel.", "m/s²", 1,
                            "Absolute floor acceleration", head, sub, err)) != LF_OK)
        return rc;
    snprintf(path, sizeof path, "%s/displacement.png", dir);
    if ((rc = floors_figure(path, b, r, unc, r->disp, unc ? unc->disp : NULL, r->peak_disp,
                            unc ? unc->peak_disp : NULL, 1e3, "disp.", "mm", 1,
                            "Floor displacement (relative to the ground)", head, sub, err)) !=
        LF_OK)
        return rc;
    if (r->nd) {
        snprintf(path, sizeof path, "%s/devices.png", dir);
        if ((rc = devices_figure(path, b, r, "Devices", head, err)) != LF_OK)
            return rc;
    }
    snprintf(path, sizeof path, "%s/energy.png", dir);
    return energy_figure(path, r, head, err);
}

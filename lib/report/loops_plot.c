/* lugrefit — the figure of `lugrefit loops`: force–displacement and
 * force–velocity loops side by side (the thesis's Figures 35–36). */
#include <math.h>
#include "report/pl.h"
#include <stdio.h>
#include <string.h>

#include "lugrefit/device.h"
#include "report/priv.h"

#define MAXL 5

/* one panel: force [kN] against displacement [mm] (vel = 0) or velocity
 * [mm/s] (vel = 1) of every loop, in the viewport x from vx0 to vx1 */
static void panel(rp_figure *fig, const lf_loop *loops, size_t n, int vel, double vx0, double vx1,
                  double top, double a0, double a1, double f0, double f1, const PLINT *lcol,
                  const PLINT *lsty)
{
    size_t k, i;
    plvpor(vx0, vx1, 0.12, top);
    plwind(a0, a1, f0, f1);
    rp_figure_axes(fig, 0, a0, a1, 0, f0, f1, 1, 1);
    rp_figure_labels(fig, vel ? "velocity [mm/s]" : "displacement [mm]", "force [kN]",
                     vel ? "force against velocity" : "force against displacement");
    for (k = 0; k < n; k++) {
        PLFLT xs[8192], fs[8192];
        size_t step = loops[k].n / 8000 + 1, j = 0;
        for (i = (size_t)vel; i < loops[k].n && j < 8192; i += step, j++) {
            xs[j] = (vel ? loops[k].v[i] : loops[k].x[i]) * 1e3;
            fs[j] = loops[k].F[i] * 1e-3;
        }
        plcol0(lcol[k]);
        pllsty(lsty[k]);
        plwidth(1.6);
        plline((PLINT)j, xs, fs);
    }
    pllsty(1);
    plwidth(1.0);
}

int lf_plot_loops(const char *path, const lf_loop *loops, size_t n, double vmax,
                  const char *title, lf_error *err)
{
    static const int rgb[MAXL][3] = {
        {120, 120, 120}, {31, 119, 180}, {44, 160, 44}, {255, 127, 14}, {214, 39, 40}};
    rp_figure *fig = NULL;
    double x0 = INFINITY, x1 = -INFINITY, v0 = INFINITY, v1 = -INFINITY, f0 = INFINITY,
           f1 = -INFINITY, pad;
    size_t k, i, m = 0, rows;
    double top;
    int rc;
    const char *lab[64];
    char labs[64][48];
    PLINT opts[64], tcol[64], lcol[64], lsty[64];
    PLFLT lwid[64], lw, lh;
    if (!path || (!loops && n))
        return lf_error_set(err, LF_EINTERNAL, "lf_plot_loops: NULL argument");
    if (n == 0 || n > 64)
        return lf_error_set(err, LF_EUSAGE, "loops: between 1 and 64 loops can be drawn");
    for (k = 0; k < n; k++)
        for (i = 0; i < loops[k].n; i++) {
            x0 = fmin(x0, loops[k].x[i] * 1e3);
            x1 = fmax(x1, loops[k].x[i] * 1e3);
            v0 = fmin(v0, loops[k].v[i] * 1e3);
            v1 = fmax(v1, loops[k].v[i] * 1e3);
            f0 = fmin(f0, loops[k].F[i] * 1e-3);
            f1 = fmax(f1, loops[k].F[i] * 1e-3);
        }
    if (!(x1 > x0) || !(f1 > f0) || !(v1 > v0))
        return lf_error_set(err, LF_EUSAGE, "loops: nothing to draw (empty or flat loops)");
    pad = 0.05 * (x1 - x0);
    x0 -= pad;
    x1 += pad;
    pad = 0.05 * (v1 - v0);
    v0 -= pad;
    v1 += pad;
    pad = 0.07 * (f1 - f0);
    f0 -= pad;
    f1 += pad;
    if ((rc = rp_figure_begin(&fig, path, 1400, 700, err)) != LF_OK)
        return rc;
    for (k = 0; k < MAXL; k++)
        plscol0(11 + (PLINT)k, rgb[k][0], rgb[k][1], rgb[k][2]);
    plvpor(0.08, 0.97, 0.12, 0.86);
    rp_figure_titles(title ? title : "Device loops under a sine", NULL);
    for (k = 0; k < n; k++) {
        PLINT col = 11 + (PLINT)(k % MAXL);
        if (vmax > 0.0) /* three digits: "0.562 V (25%)" keeps the row on the page */
            snprintf(labs[m], sizeof labs[m], "%.3g V (%.0f%%)", loops[k].volt,
                     100.0 * loops[k].volt / vmax);
        else
            snprintf(labs[m], sizeof labs[m], "passive");
        lab[m] = labs[m];
        opts[m] = PL_LEGEND_LINE;
        tcol[m] = RP_C_FG;
        lcol[m] = col;
        lsty[m] = 1 + (PLINT)(k / MAXL) % 8;
        lwid[m] = 1.6;
        m++;
    }
    /* force against displacement, then against velocity (from the second
     * sample: the first has no step velocity) */
    /* the panels make room for the legend's rows (five loops a row) */
    rows = (m + 4) / 5;
    top = 0.78 - 0.06 * (double)(rows - 1);
    panel(fig, loops, n, 0, 0.10, 0.49, top, x0, x1, f0, f1, lcol, lsty);
    panel(fig, loops, n, 1, 0.59, 0.97, top, v0, v1, f0, f1, lcol, lsty);
    plcol0(RP_C_FG);
    /* rows of at most five across the page, centred on it, between the page
     * title and the panels (a viewport symmetric about the page's middle:
     * the row's width is that of its longest labels, which fit in it) */
    plvpor(0.04, 0.96, 0.12, top);
    plwind(0.0, 1.0, 0.0, 1.0);
    pllegend(&lw, &lh, PL_LEGEND_ROW_MAJOR, PL_POSITION_TOP | PL_POSITION_OUTSIDE, 0.0, 0.075,
             0.025, RP_C_BG, RP_C_GRID, 1, (PLINT)rows, (PLINT)(m < 5 ? m : 5), (PLINT)m,
             opts, 0.5, 0.7, 1.5, 0.0, tcol,
             lab, NULL, NULL, NULL, NULL, lcol, lsty, lwid, NULL, NULL, NULL, NULL);
    return rp_figure_end(fig, path, LF_OK, err);
}

/* lugrefit — terminal output of residual surfaces: heat map, curve, table.
 *
 * Layout (2-D):   title
 *                 y-axis name
 *     LABEL -|RAMP-CHARACTERS...|      one line per display row
 *           +----+-----+-----+--+      x-axis border with tick marks
 *            TICK  TICK  TICK          x tick values
 *                 x-axis name
 *     legend
 * A display cell covers one grid cell, repeats one (small grids) or pools
 * several (large grids: it shows their minimum, so no valley disappears).
 */
#include "report/priv.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define RAMP " .:-=+*#%@"
#define RAMP_N 10
#define LABEL_W 12   /* left margin, the border '|' excluded */
#define TICK_W 10    /* y tick value + " -" fill the margin */
#define MAX_MARKED 9 /* minima marked with a digit */
#define MAX_TICKS 12

/* ------------------------------------------------------ display maps */

/* Display cell d of D covers grid cells [lo, hi] of n. */
static void block(size_t d, size_t D, size_t n, size_t *lo, size_t *hi)
{
    size_t a = d * n / D;
    size_t b = ((d + 1) * n + D - 1) / D;
    *lo = a;
    *hi = b > a + 1 ? b - 1 : a;
    if (*hi >= n)
        *hi = n - 1;
}

/* Display size for n grid cells in at most avail characters: a whole
 * multiple of n when that fills most of the space, else all of it. */
static size_t display_size(size_t n, size_t avail)
{
    size_t k;
    if (n >= avail)
        return avail;
    k = avail / n;
    if (k >= 2 || 4 * n * k >= 3 * avail)
        return n * k;
    return avail;
}

/* The middle display cell whose block contains grid index g. */
static size_t display_of(size_t g, size_t D, size_t n)
{
    size_t d, first = (size_t)-1, last = 0;
    for (d = 0; d < D; d++) {
        size_t lo, hi;
        block(d, D, n, &lo, &hi);
        if (lo <= g && g <= hi) {
            if (first == (size_t)-1)
                first = d;
            last = d;
        }
    }
    return first == (size_t)-1 ? 0 : (first + last) / 2;
}

/* Display position of a fractional grid index u (0 .. n-1): block mapping
 * (cell g covers display [g·D/n, (g+1)·D/n)) or, for an interpolated curve,
 * grid point g at column g·(D-1)/(n-1). */
static long display_pos(double u, size_t D, size_t n, int interp)
{
    double c;
    if (interp)
        c = floor(u * (double)(D - 1) / (double)(n - 1) + 0.5);
    else
        c = floor((u + 0.5) * (double)D / (double)n);
    if (c < 0.0)
        c = 0.0;
    if (c > (double)(D - 1))
        c = (double)(D - 1);
    return (long)c;
}

/* Fractional grid index of value v on axis k. */
static double grid_index(const lf_scan_result *r, size_t k, double v)
{
    const lf_scan_axis *a = &r->axis[k];
    double u;
    if (a->log)
        u = (log(v) - log(a->lo)) / (log(a->hi) - log(a->lo));
    else
        u = (v - a->lo) / (a->hi - a->lo);
    return u * (double)(a->n - 1);
}

/* ---------------------------------------------------------- ticks */

/* Round tick values inside [lo, hi]: a 1-2-2.5-5 step on a linear axis,
 * decades (or 1-2-5, or 1..9 per decade) on a log axis; the two ends when
 * nothing round fits.  Returns the count (<= max). */
static size_t nice_ticks(double lo, double hi, int logsp, size_t want, double *t, size_t max)
{
    size_t n = 0;
    const double eps = 1e-9;
    if (!(hi > lo) || !isfinite(lo) || !isfinite(hi))
        goto ends;
    if (want < 2)
        want = 2;
    if (logsp && lo > 0.0) {
        double dec = log10(hi / lo);
        int e0 = (int)floor(log10(lo)) - 1, e1 = (int)ceil(log10(hi)) + 1, e;
        if (dec >= 2.0) {
            int step = (int)ceil(dec / (double)(want - 1));
            if (step < 1)
                step = 1;
            for (e = e0; e <= e1 && n < max; e++) {
                double v = pow(10.0, e);
                if (e % step == 0 && v >= lo * (1 - eps) && v <= hi * (1 + eps))
                    t[n++] = v;
            }
        } else {
            static const int m125[] = {1, 2, 5}, m19[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
            int pass;
            for (pass = 0; pass < 2 && n < 2; pass++) {
                const int *ms = pass == 0 ? m125 : m19;
                int nm = pass == 0 ? 3 : 9, k;
                n = 0;
                for (e = e0; e <= e1; e++)
                    for (k = 0; k < nm && n < max; k++) {
                        double v = ms[k] * pow(10.0, e);
                        if (v >= lo * (1 - eps) && v <= hi * (1 + eps))
                            t[n++] = v;
                    }
                if (n > want + 2 && pass == 1) /* too many: every other one */
                {
                    size_t q, w = 0;
                    for (q = 0; q < n; q += 2)
                        t[w++] = t[q];
                    n = w;
                }
            }
        }
    } else {
        double raw = (hi - lo) / (double)(want - 1), mag = pow(10.0, floor(log10(raw)));
        double f = raw / mag, step, v;
        static const double steps[] = {1.0, 2.0, 2.5, 5.0, 10.0};
        size_t k;
        step = 10.0 * mag;
        for (k = 0; k < 5; k++)
            if (steps[k] >= f * (1 - eps)) {
                step = steps[k] * mag;
                break;
            }
        for (v = ceil(lo / step - eps) * step; v <= hi + step * eps && n < max; v += step)
            t[n++] = fabs(v) < step * 1e-9 ? 0.0 : v;
    }
    if (n >= 2)
        return n;
ends:
    if (max < 2)
        return 0;
    t[0] = lo;
    t[1] = hi;
    return 2;
}

static void put_spaces(FILE *fp, size_t n)
{
    while (n--)
        fputc(' ', fp);
}

/* Prints text at `indent` spaces (centred over `centre` columns after the
 * indent when centre > 0) if it fits in width columns; otherwise word-wraps
 * it from column 0. */
static void emit(FILE *fp, size_t width, size_t indent, size_t centre, const char *text)
{
    size_t len = strlen(text);
    if (indent + len <= width) {
        if (centre > len)
            indent += (centre - len) / 2;
        put_spaces(fp, indent);
        fprintf(fp, "%s\n", text);
        return;
    }
    while (*text) {
        size_t n = strlen(text), cut = n;
        if (n > width) {
            cut = width;
            while (cut > 0 && text[cut] != ' ')
                cut--;
            if (cut == 0)
                cut = width;
        }
        fprintf(fp, "%.*s\n", (int)cut, text);
        text += cut;
        while (*text == ' ')
            text++;
    }
}

/* The x axis under a plot area of C columns: border with '+' tick marks,
 * the tick values centred under them, the axis name and range. */
static void x_axis(FILE *fp, const lf_scan_result *r, size_t C, int interp, size_t width)
{
    double tv[MAX_TICKS];
    long tc[MAX_TICKS];
    size_t nt, k, want = C >= 56 ? 6 : (C >= 36 ? 4 : 3);
    size_t len = width > LABEL_W + C + 2 ? width : LABEL_W + C + 2;
    char *border = malloc(C + 3), *line = malloc(len + 1);
    char name[160], lo[32], hi[32];
    long right = -1;

    if (!border || !line)
        goto done;
    nt = nice_ticks(r->axis[0].lo, r->axis[0].hi, r->axis[0].log, want, tv, MAX_TICKS);
    memset(border, '-', C + 2);
    border[0] = border[C + 1] = '+';
    border[C + 2] = '\0';
    memset(line, ' ', len);
    line[len] = '\0';
    for (k = 0; k < nt; k++) {
        char lab[32];
        long c, start, w;
        tc[k] = display_pos(grid_index(r, 0, tv[k]), C, r->n0, interp);
        c = tc[k] + 1 + LABEL_W; /* position in the line */
        border[tc[k] + 1] = '+';
        rp_num_short(lab, sizeof lab, tv[k]);
        w = (long)strlen(lab);
        start = c - w / 2;
        if (start < 0)
            start = 0;
        if (start + w > (long)len)
            start = (long)len - w;
        if (start <= right) /* would touch the previous label */
            continue;
        memcpy(line + start, lab, (size_t)w);
        right = start + w;
    }
    put_spaces(fp, LABEL_W);
    fprintf(fp, "%s\n", border);
    k = len;
    while (k && line[k - 1] == ' ')
        k--;
    line[k] = '\0';
    fprintf(fp, "%s\n", line);
    rp_axis_label(r, 0, name, sizeof name);
    rp_num_short(lo, sizeof lo, r->axis[0].lo);
    rp_num_short(hi, sizeof hi, r->axis[0].hi);
    {
        char full[256];
        snprintf(full, sizeof full, "%s   (%s to %s, %zu %spoints)", name, lo, hi, r->axis[0].n,
                 r->axis[0].log ? "log-spaced " : "");
        emit(fp, width, LABEL_W + 1, C, full);
    }
done:
    free(border);
    free(line);
}

/* One row of the plot area with its left margin: a tick value and " -|"
 * when label is not NULL, else "|". */
static void plot_row(FILE *fp, const char *label, const char *cells, size_t C)
{
    if (label)
        fprintf(fp, "%*s -|", TICK_W, label);
    else {
        put_spaces(fp, LABEL_W);
        fputc('|', fp);
    }
    fwrite(cells, 1, C, fp);
    fputs("|\n", fp);
}

/* "1 marks the local minimum" / "1-K mark the local minima in rank order" */
static void minima_note(char *buf, size_t size, size_t n_minima)
{
    if (n_minima == 1)
        snprintf(buf, size, "1 marks the local minimum");
    else
        snprintf(buf, size, "1-%zu mark the local minima in rank order",
                 n_minima < MAX_MARKED ? n_minima : (size_t)MAX_MARKED);
}

static void scale_legend(FILE *fp, const rp_scale *s, size_t width)
{
    char lo[32], hi[32], text[200];
    rp_num_short(lo, sizeof lo, s->log ? s->floor : s->lo);
    rp_num_short(hi, sizeof hi, s->hi);
    snprintf(text, sizeof text, "SSR [N^2], %s scale:  low %s%s [%s] %s high",
             s->log ? "log10" : "linear", lo, s->log && s->lo < s->floor ? " or less" : "", RAMP,
             hi);
    emit(fp, width, 0, 0, text);
}

/* ------------------------------------------------------------ 2-D map */

int lf_report_surface_map(FILE *fp, const lf_scan_result *r, int width, lf_report_scale scale,
                          lf_error *err)
{
    size_t C, R, avail, target, c, rr, k;
    size_t *clo = NULL, *chi = NULL, *rlo = NULL, *rhi = NULL;
    char *cells = NULL, **ylab = NULL;
    rp_scale s;
    int rc, any_nan = 0;

    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_map: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_map", err)) != LF_OK)
        return rc;
    if (r->ndim != 2)
        return lf_error_set(err, LF_EUSAGE, "a heat map needs a 2-D scan (two --vary axes)");
    if (width <= 0)
        width = 80;
    if (width < 40)
        width = 40;
    avail = (size_t)width - LABEL_W - 2;
    C = display_size(r->n0, avail);
    target = (size_t)lround((double)C * 0.36); /* characters are ~2x taller than wide */
    if (target < 6)
        target = 6;
    if (target > 24)
        target = 24;
    R = display_size(r->n1, target);
    rp_scale_choose(r->ssr, r->n0 * r->n1, scale, &s);

    clo = malloc(C * sizeof *clo);
    chi = malloc(C * sizeof *chi);
    rlo = malloc(R * sizeof *rlo);
    rhi = malloc(R * sizeof *rhi);
    cells = malloc(R * C);
    ylab = calloc(R, sizeof *ylab);
    if (!clo || !chi || !rlo || !rhi || !cells || !ylab) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (c = 0; c < C; c++)
        block(c, C, r->n0, &clo[c], &chi[c]);
    for (rr = 0; rr < R; rr++) /* row 0 is the top: the largest j */
        block(R - 1 - rr, R, r->n1, &rlo[rr], &rhi[rr]);
    for (rr = 0; rr < R; rr++) {
        for (c = 0; c < C; c++) {
            double m = NAN;
            size_t i, j;
            for (i = clo[c]; i <= chi[c]; i++)
                for (j = rlo[rr]; j <= rhi[rr]; j++) {
                    double v = r->ssr[i * r->n1 + j];
                    if (!isnan(v) && (isnan(m) || v < m))
                        m = v;
                }
            if (isnan(m)) {
                cells[rr * C + c] = 'x';
                any_nan = 1;
            } else {
                int q = (int)(rp_scale_level(&s, m) * RAMP_N);
                cells[rr * C + c] = RAMP[q < 0 ? 0 : (q >= RAMP_N ? RAMP_N - 1 : q)];
            }
        }
    }
    /* Minima, best first, so that a better one keeps a shared cell. */
    for (k = 0; k < r->n_minima && k < MAX_MARKED; k++) {
        size_t dc = display_of(r->minima[k].i, C, r->n0);
        size_t dr = R - 1 - display_of(r->minima[k].j, R, r->n1);
        char *cell = &cells[dr * C + dc];
        if (*cell < '1' || *cell > '9')
            *cell = (char)('1' + k);
    }
    /* y tick values on the rows nearest to them */
    {
        double tv[MAX_TICKS];
        size_t nt = nice_ticks(r->axis[1].lo, r->axis[1].hi, r->axis[1].log,
                               R >= 16 ? 6 : (R >= 8 ? 4 : 3), tv, MAX_TICKS);
        for (k = 0; k < nt; k++) {
            long d = display_pos(grid_index(r, 1, tv[k]), R, r->n1, 0);
            size_t row = R - 1 - (size_t)d;
            if (!ylab[row]) {
                ylab[row] = malloc(32);
                if (!ylab[row]) {
                    rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
                    goto done;
                }
                rp_num_short(ylab[row], 32, tv[k]);
            }
        }
    }

    {
        char xl[96], yl[96], lo[32], hi[32];
        rp_axis_label(r, 0, xl, sizeof xl);
        rp_axis_label(r, 1, yl, sizeof yl);
        char text[400];
        snprintf(text, sizeof text, "SSR over %s (across) and %s (up), %zu x %zu grid", xl, yl,
                 r->n0, r->n1);
        emit(fp, (size_t)width, 0, 0, text);
        rp_num_short(lo, sizeof lo, r->axis[1].lo);
        rp_num_short(hi, sizeof hi, r->axis[1].hi);
        snprintf(text, sizeof text, "%s   (%s to %s, %zu %spoints)", yl, lo, hi, r->axis[1].n,
                 r->axis[1].log ? "log-spaced " : "");
        emit(fp, (size_t)width, LABEL_W + 1, 0, text);
    }
    for (rr = 0; rr < R; rr++)
        plot_row(fp, ylab[rr], cells + rr * C, C);
    x_axis(fp, r, C, 0, (size_t)width);
    scale_legend(fp, &s, (size_t)width);
    {
        char note[160] = "";
        if (r->n_minima)
            minima_note(note, sizeof note, r->n_minima);
        if (any_nan)
            snprintf(note + strlen(note), sizeof note - strlen(note), "%sx marks invalid "
                     "parameter sets", note[0] ? "; " : "");
        if (note[0])
            emit(fp, (size_t)width, 0, 0, note);
    }
    rc = rp_stream_check(fp, err);
done:
    if (ylab)
        for (rr = 0; rr < R; rr++)
            free(ylab[rr]);
    free(ylab);
    free(clo);
    free(chi);
    free(rlo);
    free(rhi);
    free(cells);
    return rc;
}

/* ---------------------------------------------------------- 1-D curve */

static size_t level_row(double level, size_t R)
{
    double q = floor((1.0 - level) * (double)(R - 1) + 0.5);
    if (q < 0.0)
        q = 0.0;
    if (q > (double)(R - 1))
        q = (double)(R - 1);
    return (size_t)q;
}

int lf_report_surface_curve(FILE *fp, const lf_scan_result *r, int width, lf_report_scale scale,
                            lf_error *err)
{
    size_t C, R, avail, c, rr, k, n;
    char *cells = NULL, **ylab = NULL;
    double *lev = NULL;
    rp_scale s;
    int rc, interp, any_nan = 0;

    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_curve: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_curve", err)) != LF_OK)
        return rc;
    if (r->ndim != 1)
        return lf_error_set(err, LF_EUSAGE, "a curve needs a 1-D scan (one --vary axis)");
    if (width <= 0)
        width = 80;
    if (width < 40)
        width = 40;
    n = r->n0;
    avail = (size_t)width - LABEL_W - 2;
    C = avail;
    interp = n < C; /* fewer points than columns: join them by straight lines */
    R = (size_t)lround((double)C * 0.24);
    if (R < 8)
        R = 8;
    if (R > 18)
        R = 18;
    rp_scale_choose(r->ssr, n, scale, &s);

    cells = malloc(R * C);
    lev = malloc(C * sizeof *lev);
    ylab = calloc(R, sizeof *ylab);
    if (!cells || !lev || !ylab) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    memset(cells, ' ', R * C);
    for (k = 0; k < n; k++)
        if (isnan(r->ssr[k]))
            any_nan = 1;
    /* the level of the curve in every column (NaN: no curve there) */
    if (!interp) {
        for (c = 0; c < C; c++) {
            size_t lo, hi, i;
            double m = NAN;
            block(c, C, n, &lo, &hi);
            for (i = lo; i <= hi; i++)
                if (!isnan(r->ssr[i]) && (isnan(m) || r->ssr[i] < m))
                    m = r->ssr[i];
            lev[c] = rp_scale_level(&s, m);
        }
    } else {
        for (c = 0; c < C; c++)
            lev[c] = NAN;
        for (k = 0; k + 1 < n; k++) {
            size_t c0 = (size_t)display_pos((double)k, C, n, 1);
            size_t c1 = (size_t)display_pos((double)(k + 1), C, n, 1);
            double l0 = rp_scale_level(&s, r->ssr[k]), l1 = rp_scale_level(&s, r->ssr[k + 1]);
            lev[c0] = l0;
            lev[c1] = l1;
            if (isnan(l0) || isnan(l1))
                continue;
            for (c = c0 + 1; c < c1; c++) {
                double f = (double)(c - c0) / (double)(c1 - c0);
                lev[c] = l0 * (1.0 - f) + l1 * f;
            }
        }
    }
    /* draw it as a connected line: steep steps are filled half in each of
     * the two columns */
    for (c = 0; c < C; c++) {
        size_t row, prow, a, b, mid, q;
        if (isnan(lev[c]))
            continue;
        row = level_row(lev[c], R);
        cells[row * C + c] = '*';
        if (c == 0 || isnan(lev[c - 1]))
            continue;
        prow = level_row(lev[c - 1], R);
        a = prow < row ? prow : row;
        b = prow < row ? row : prow;
        if (b - a < 2)
            continue;
        mid = (a + b) / 2;
        for (q = a + 1; q < b; q++) {
            /* the part nearer the previous point goes in the previous column */
            int near_prev = prow < row ? q <= mid : q > mid;
            cells[q * C + (near_prev ? c - 1 : c)] = '*';
        }
    }
    /* invalid grid points: 'x' on the bottom line */
    for (k = 0; k < n; k++)
        if (isnan(r->ssr[k])) {
            size_t dc = interp ? (size_t)display_pos((double)k, C, n, 1) : display_of(k, C, n);
            if (!interp || isnan(lev[dc]))
                cells[(R - 1) * C + dc] = 'x';
        }
    for (k = r->n_minima < MAX_MARKED ? r->n_minima : MAX_MARKED; k-- > 0;) {
        size_t i = r->minima[k].i, dc;
        double u = rp_scale_level(&s, r->minima[k].ssr);
        dc = interp ? (size_t)display_pos((double)i, C, n, 1) : display_of(i, C, n);
        if (!isnan(u))
            cells[level_row(u, R) * C + dc] = (char)('1' + k);
    }
    /* SSR tick values */
    if (s.valid) {
        double tv[MAX_TICKS];
        double lo = s.log ? s.floor : s.lo;
        size_t nt = nice_ticks(lo, s.hi, s.log, R >= 12 ? 5 : 4, tv, MAX_TICKS);
        if (!(s.hi > lo)) {
            tv[0] = s.hi;
            nt = 1;
        }
        for (k = 0; k < nt; k++) {
            size_t row = level_row(rp_scale_level(&s, tv[k]), R);
            if (!ylab[row]) {
                ylab[row] = malloc(32);
                if (!ylab[row]) {
                    rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
                    goto done;
                }
                rp_num_short(ylab[row], 32, tv[k]);
            }
        }
    }

    {
        char xl[96];
        rp_axis_label(r, 0, xl, sizeof xl);
        char text[200];
        snprintf(text, sizeof text, "SSR against %s, %zu grid points", xl, n);
        emit(fp, (size_t)width, 0, 0, text);
    }
    emit(fp, (size_t)width, LABEL_W + 1, 0, s.log ? "SSR [N^2], log10 scale" : "SSR [N^2]");
    for (rr = 0; rr < R; rr++)
        plot_row(fp, ylab[rr], cells + rr * C, C);
    x_axis(fp, r, C, interp, (size_t)width);
    {
        char note[300], mn[100] = "";
        if (r->n_minima)
            minima_note(mn, sizeof mn, r->n_minima);
        snprintf(note, sizeof note, "%s%s%s%s",
                 interp ? "* SSR, straight lines between the grid points"
                        : "* the lowest SSR of the grid points in each column",
                 mn[0] ? "; " : "", mn,
                 any_nan ? "; x (on the bottom line) marks invalid parameter sets" : "");
        emit(fp, (size_t)width, 0, 0, note);
    }
    rc = rp_stream_check(fp, err);
done:
    if (ylab)
        for (rr = 0; rr < R; rr++)
            free(ylab[rr]);
    free(ylab);
    free(cells);
    free(lev);
    return rc;
}

int lf_report_surface_text(FILE *fp, const lf_scan_result *r, int width, lf_report_scale scale,
                           lf_error *err)
{
    int rc;
    if ((rc = rp_result_check(r, "lf_report_surface_text", err)) != LF_OK)
        return rc;
    if (r->ndim > 2)
        return lf_report_surface_projections(fp, r, width, scale, err);
    if (r->ndim == 2)
        return lf_report_surface_map(fp, r, width, scale, err);
    return lf_report_surface_curve(fp, r, width, scale, err);
}

/* --------------------------------------------------------------- table */

int lf_report_minima_table(FILE *fp, const lf_scan_result *r, size_t max_rows, lf_error *err)
{
    size_t k, d, shown, w[LF_SCAN_MAX_AXES];
    char head[LF_SCAN_MAX_AXES][96];
    const int narrow = r && r->ndim > 2; /* five axes still fit 80 columns */
    int rc;

    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_minima_table: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_minima_table", err)) != LF_OK)
        return rc;
    if (r->n_minima == 0) {
        fprintf(fp, "no local minimum: no grid point is a valid parameter set\n");
        return rp_stream_check(fp, err);
    }
    shown = max_rows && max_rows < r->n_minima ? max_rows : r->n_minima;
    fprintf(fp, "%zu local minim%s, best first:\n", r->n_minima, r->n_minima == 1 ? "um" : "a");
    for (d = 0; d < r->ndim; d++) {
        if (narrow)
            snprintf(head[d], sizeof head[d], "%s", r->axis[d].name);
        else
            rp_axis_label(r, d, head[d], sizeof head[d]);
        w[d] = strlen(head[d]) > (narrow ? 8 : 13) ? strlen(head[d]) : (narrow ? 8 : 13);
    }
    fprintf(fp, "%4s", "rank");
    for (d = 0; d < r->ndim; d++)
        fprintf(fp, "  %*s", (int)w[d], head[d]);
    fprintf(fp, narrow ? "  %9s  %7s  %s\n" : "  %13s  %11s  %s\n", "SSR [N^2]", "rms [N]",
            "note");
    for (k = 0; k < shown; k++) {
        const lf_scan_minimum *m = &r->minima[k];
        char note[96] = "";
        fprintf(fp, "%4zu", k + 1);
        for (d = 0; d < r->ndim; d++)
            fprintf(fp, narrow ? "  %*.4g" : "  %*.6g", (int)w[d], r->values[d][m->idx[d]]);
        fprintf(fp, narrow ? "  %9.4g" : "  %13.6g", m->ssr);
        if (r->n_samples)
            fprintf(fp, narrow ? "  %7.4g" : "  %11.5g", sqrt(m->ssr / (double)r->n_samples));
        else
            fprintf(fp, narrow ? "  %7s" : "  %11s", "-");
        if (m->on_edge)
            snprintf(note, sizeof note, "edge");
        if (m->cells > 1)
            snprintf(note + strlen(note), sizeof note - strlen(note), "%splateau of %zu cells",
                     note[0] ? ", " : "", m->cells);
        if (note[0])
            fprintf(fp, "  %s", note);
        fputc('\n', fp);
    }
    if (shown < r->n_minima)
        fprintf(fp, "... and %zu more (the JSON output lists them all)\n", r->n_minima - shown);
    if (narrow) {
        fprintf(fp, "units:");
        for (d = 0; d < r->ndim; d++)
            fprintf(fp, " %s [%s]%s", r->axis[d].name, rp_axis_unit(r, d),
                    d + 1 < r->ndim ? "," : "\n");
    }
    if (r->minima[0].on_edge)
        fprintf(fp, "note: the best minimum lies on the edge of the grid, so the true minimum\n"
                    "      may lie outside it: widen that axis\n");
    if (!r->n_samples)
        fprintf(fp, "(rms needs the number of samples: not known for this grid)\n");
    return rp_stream_check(fp, err);
}

/* The hidden axes of a projection of r onto a (and b >= 0), "NAME, NAME". */
static void hidden_list(const lf_scan_result *r, size_t a, int b, char *buf, size_t size)
{
    size_t d, used = 0;
    buf[0] = '\0';
    for (d = 0; d < r->ndim && used + 1 < size; d++) {
        int k;
        if (d == a || (b >= 0 && d == (size_t)b))
            continue;
        k = snprintf(buf + used, size - used, "%s%s", used ? ", " : "", r->axis[d].name);
        if (k < 0)
            break;
        used += (size_t)k;
    }
}

int lf_report_surface_projections(FILE *fp, const lf_scan_result *r, int width,
                                   lf_report_scale scale, lf_error *err)
{
    size_t a, b;
    char hid[256];
    int rc;
    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_projections: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_projections", err)) != LF_OK)
        return rc;
    fprintf(fp, "%zu-D grid of %zu points; each view below is a projection: at every point of "
                "the\nview, the lowest SSR over the axes it hides (a profile of the surface).\n\n",
            r->ndim, r->ncell);
    for (a = 0; a < r->ndim && rc == LF_OK; a++)
        for (b = a + 1; b < r->ndim && rc == LF_OK; b++) {
            lf_scan_result *p = lf_scan_project(r, a, (int)b, err);
            if (!p)
                return err && err->status ? err->status : LF_EINTERNAL;
            hidden_list(r, a, (int)b, hid, sizeof hid);
            fprintf(fp, "-- %s and %s, minimum over %s --\n", r->axis[a].name, r->axis[b].name,
                    r->ndim > 2 ? hid : "nothing");
            rc = lf_report_surface_map(fp, p, width, scale, err);
            fputc('\n', fp);
            lf_scan_result_free(p);
        }
    for (a = 0; a < r->ndim && rc == LF_OK; a++) {
        lf_scan_result *p = lf_scan_project(r, a, -1, err);
        if (!p)
            return err && err->status ? err->status : LF_EINTERNAL;
        hidden_list(r, a, -1, hid, sizeof hid);
        fprintf(fp, "-- %s, minimum over %s --\n", r->axis[a].name, hid);
        rc = lf_report_surface_curve(fp, p, width, scale, err);
        fputc('\n', fp);
        lf_scan_result_free(p);
    }
    return rc == LF_OK ? rp_stream_check(fp, err) : rc;
}

/* lugrefit — PNG figures with PLplot (cairo "pngcairo" device).
 *
 * Each figure gets its own PLplot stream (plmkstrm … plend1), so a caller's
 * own PLplot stream is left alone.  PLplot writes the PNG into memory (a
 * cookie stream; PLplot fcloses the FILE it is given and ignores its own
 * write errors), the whole image is then checked — signature, every
 * chunk's length and CRC, IHDR first, IEND last and nothing after it — and
 * only then written through an lf_atomic handle (opened before drawing, so
 * that an output that cannot be created fails first), whose every byte is
 * checked too.  A truncated or broken PNG is never kept.  PLplot's
 * interactive device prompt is never reached: the device is checked first.
 * Its abort messages are silenced while we draw.
 */
#define _GNU_SOURCE /* fopencookie */
#include "report/priv.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "report/pl.h"

#include "io/crc32.h"
#include "lugrefit/atomic.h"

/* cmap0 colours (the list is in priv.h, shared with fit_report.c) */
enum {
    C_BG = RP_C_BG,
    C_FG = RP_C_FG,
    C_GRID = RP_C_GRID,
    C_MEAS = RP_C_MEAS,
    C_MODEL = RP_C_MODEL,
    C_RESID = RP_C_RESID,
    C_CONT = RP_C_CONT,
    C_WHITE = RP_C_WHITE,
    C_BEST = RP_C_BEST,
    C_MARK = RP_C_MARK,
    C_ZERO = RP_C_ZERO,
    C_N = RP_C_N
};

#define DIGIT_DROP 0.25 /* of the character height */

/* The PNG in memory, as PLplot writes it. */
typedef struct png_mem {
    unsigned char *data;
    size_t len, cap;
    int oom;    /* an allocation failed: the image is incomplete */
    int closed; /* PLplot closed the stream */
} png_mem;

static ssize_t mem_write(void *c, const char *buf, size_t n)
{
    png_mem *m = c;
    if (m->oom)
        return 0;
    if (n > m->cap - m->len) {
        size_t cap = m->cap ? m->cap : 65536;
        unsigned char *d;
        while (cap - m->len < n && cap < ((size_t)1 << 40))
            cap *= 2;
        if (cap - m->len < n || !(d = realloc(m->data, cap))) {
            m->oom = 1;
            return 0;
        }
        m->data = d;
        m->cap = cap;
    }
    memcpy(m->data + m->len, buf, n);
    m->len += n;
    return (ssize_t)n;
}

static int mem_close(void *c)
{
    ((png_mem *)c)->closed = 1;
    return 0;
}

static unsigned long be32(const unsigned char *p)
{
    return ((unsigned long)p[0] << 24) | ((unsigned long)p[1] << 16) | ((unsigned long)p[2] << 8) |
           (unsigned long)p[3];
}

/* NULL when p[0..n) is one complete PNG image, else what is wrong. */
static const char *png_check(const unsigned char *p, size_t n)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    size_t off = 8;
    int first = 1;
    if (n < 8 || memcmp(p, sig, 8) != 0)
        return "no PNG signature";
    while (off + 12 <= n) {
        unsigned long len = be32(p + off);
        const unsigned char *type = p + off + 4;
        if (len > 0x7fffffffUL || len > n - off - 12)
            return "a chunk runs past the end (the image is truncated)";
        if (be32(p + off + 8 + len) != lf_crc32(type, 4 + (size_t)len))
            return "a chunk's CRC does not match";
        if (first && (memcmp(type, "IHDR", 4) != 0 || len != 13))
            return "the first chunk is not IHDR";
        first = 0;
        off += 12 + (size_t)len;
        if (memcmp(type, "IEND", 4) == 0)
            return off == n ? NULL : "bytes after the IEND chunk";
    }
    return "no IEND chunk (the image is truncated)";
}

typedef struct plot_ctx {
    png_mem mem;
    FILE *mfp;         /* the memory stream PLplot writes to */
    lf_atomic *a;
    PLINT prev, strm;
    int started;
    PLINT plerr;       /* set by PLplot when it aborts an operation */
    char plmsg[1024];  /* PLplot's message then */
} plot_ctx;

/* Label function data: mode 0 plain "%g"-style numbers; mode 1 the value
 * is log10 of the number shown (the colour bar of a log map).  maxlen_y
 * records the longest y tick label drawn (in characters) so that the
 * y-axis name can be placed clear of it. */
typedef struct label_data {
    int mode;
    size_t maxlen_y;
} label_data;

static void quiet_abort(PLCHAR_VECTOR msg) { (void)msg; }

static void label_fn(PLINT axis, PLFLT value, PLCHAR_NC_VECTOR label, PLINT length,
                     PLPointer data)
{
    label_data *ld = data;
    char buf[64];
    size_t n = length > 0 ? (size_t)length : 0;
    if (!n)
        return;
    if (ld && ld->mode == 1) {
        double e = floor(value + 0.5);
        if (fabs(value - e) < 1e-6)
            snprintf(buf, sizeof buf, "10#u%.0f#d", e);
        else {
            double ex = floor(value), m = pow(10.0, value - ex);
            snprintf(buf, sizeof buf, "%.2g·10#u%.0f#d", m, ex);
        }
    } else {
        if (fabs(value) < 1e-300)
            snprintf(buf, sizeof buf, "0");
        else
            rp_num_short(buf, sizeof buf, value);
    }
    if (axis == PL_Y_AXIS && ld && ld->mode == 0 && strlen(buf) > ld->maxlen_y)
        ld->maxlen_y = strlen(buf);
    snprintf(label, n, "%s", buf);
}

static int have_pngcairo(void)
{
    PLCHAR_VECTOR menu[128], name[128];
    PLCHAR_VECTOR *pm = menu, *pn = name;
    int n = 128, k;
    plgFileDevs(&pm, &pn, &n);
    for (k = 0; k < n && k < 128; k++)
        if (pn[k] && strcmp(pn[k], "pngcairo") == 0)
            return 1;
    return 0;
}

static void set_colours(void)
{
    plscmap0n(16);
    plscol0(C_BG, 255, 255, 255);
    plscol0(C_FG, 30, 30, 30);
    plscol0(C_GRID, 225, 225, 225);
    plscol0(C_MEAS, 31, 119, 180);
    plscol0(C_MODEL, 214, 39, 40);
    plscol0(C_RESID, 90, 90, 90);
    plscol0a(C_CONT, 255, 255, 255, 0.55);
    plscol0(C_WHITE, 255, 255, 255);
    plscol0(C_BEST, 230, 30, 30);
    plscol0(C_MARK, 255, 255, 255);
    plscol0(C_ZERO, 150, 150, 150);
}

/* A viridis-like colour map 1 (dark violet = low SSR, yellow = high). */
static void set_cmap1(void)
{
    static const PLFLT pos[] = {0.0, 0.13, 0.25, 0.38, 0.5, 0.63, 0.75, 0.88, 1.0};
    static const PLFLT rr[] = {68, 72, 59, 44, 33, 39, 94, 170, 253};
    static const PLFLT gg[] = {1, 36, 82, 113, 145, 173, 201, 220, 231};
    static const PLFLT bb[] = {84, 117, 139, 142, 140, 129, 98, 50, 37};
    PLFLT r[9], g[9], b[9];
    int k;
    for (k = 0; k < 9; k++) {
        r[k] = rr[k] / 255.0;
        g[k] = gg[k] / 255.0;
        b[k] = bb[k] / 255.0;
    }
    plscmap1n(256);
    plscmap1l(1, 9, pos, r, g, b, NULL);
}

static int plot_begin(plot_ctx *pc, const char *path, int w, int h, lf_error *err)
{
    static const cookie_io_functions_t io = {NULL, mem_write, NULL, mem_close};
    char geo[48];

    memset(pc, 0, sizeof *pc);
    if (!path || !*path)
        return lf_error_set(err, LF_ECANTCREAT, "no output path for the figure");
    if (rp_plplot_load(err) != LF_OK) {
        lf_error_prefix(err, path);
        return LF_EINTERNAL;
    }
    if (!have_pngcairo())
        return lf_error_set(err, LF_EINTERNAL,
                            "%s: PLplot has no 'pngcairo' device (install the PLplot cairo "
                            "driver, Debian package plplot-driver-cairo)",
                            path);
    pc->a = lf_atomic_open(path, err);
    if (!pc->a)
        return LF_ECANTCREAT;
    pc->mfp = fopencookie(&pc->mem, "w", io);
    if (!pc->mfp) {
        lf_atomic_abort(pc->a);
        pc->a = NULL;
        return lf_error_set(err, LF_EINTERNAL, "%s: out of memory for the figure", path);
    }
    plgstrm(&pc->prev);
    plmkstrm(&pc->strm);
    if (pc->strm < 0) {
        fclose(pc->mfp);
        free(pc->mem.data);
        lf_atomic_abort(pc->a);
        pc->a = NULL;
        return lf_error_set(err, LF_EINTERNAL, "PLplot could not create a plot stream");
    }
    plsabort(quiet_abort);
    plsError(&pc->plerr, pc->plmsg); /* errors of this stream come back to us */
    plsdev("pngcairo");
    plsfile(pc->mfp); /* PLplot closes it in plend1 */
    snprintf(geo, sizeof geo, "%dx%d", w, h);
    plsetopt("geometry", geo);
    set_colours();
    set_cmap1();
    plinit();
    pc->started = 1;
    pladv(0);
    return LF_OK;
}

/* Ends the stream, checks the PNG in memory, writes it to path. */
static int plot_end(plot_ctx *pc, const char *path, int rc, lf_error *err)
{
    const char *bad;
    if (pc->started) {
        plend1();
        plsstrm(pc->prev);
        plsabort(NULL);
        pc->started = 0;
    }
    if (pc->mfp && !pc->mem.closed)
        fclose(pc->mfp); /* PLplot did not get as far as closing it */
    pc->mfp = NULL;
    if (!pc->a) {
        free(pc->mem.data);
        return rc != LF_OK ? rc : LF_EINTERNAL;
    }
    if (rc == LF_OK && pc->plerr)
        rc = lf_error_set(err, LF_EINTERNAL, "%s: PLplot failed: %s", path,
                          pc->plmsg[0] ? pc->plmsg : "(no message)");
    if (rc == LF_OK && pc->mem.oom)
        rc = lf_error_set(err, LF_EINTERNAL, "%s: out of memory drawing the figure", path);
    if (rc == LF_OK && (bad = png_check(pc->mem.data, pc->mem.len)) != NULL)
        rc = lf_error_set(err, LF_EINTERNAL, "%s: PLplot did not produce a whole PNG image (%s)",
                          path, bad);
    if (rc != LF_OK) {
        lf_atomic_abort(pc->a);
        pc->a = NULL;
        free(pc->mem.data);
        return rc;
    }
    lf_atomic_write(pc->a, pc->mem.data, pc->mem.len);
    free(pc->mem.data);
    pc->mem.data = NULL;
    rc = lf_atomic_commit(pc->a, err);
    pc->a = NULL;
    return rc;
}

/* ------------------------------------------------------- axis drawing */

static void note_ylabel(label_data *ld, const char *lab, size_t visible)
{
    size_t n = visible ? visible : strlen(lab);
    if (ld && n > ld->maxlen_y)
        ld->maxlen_y = n;
}

/* A log axis over [lo, hi] (world coordinates are log10 of the values):
 * PLplot's own decade labels when it spans 3 decades or more; otherwise
 * PLplot's log tick marks with our labels at 1-2-5 (or 1..9) values.
 * numbers == 0: ticks only. */
static void log_axis(int is_x, double lo, double hi, int numbers, label_data *ld)
{
    double dec = log10(hi) - log10(lo);
    static const int m125[] = {1, 2, 5};
    static const int m19[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    const int *ms = dec >= 1.0 ? m125 : m19;
    int nm = dec >= 1.0 ? 3 : 9, count = 0, e, k, pass;

    if (dec >= 3.0 && numbers) {
        if (is_x)
            plbox("bcnstl", 0.0, 0, "", 0.0, 0);
        else {
            plbox("", 0.0, 0, "bcnstvl", 0.0, 0);
            note_ylabel(ld, "", 4); /* "10^-4" */
        }
        return;
    }
    if (is_x)
        plbox("bcstl", 0.0, 0, "", 0.0, 0);
    else
        plbox("", 0.0, 0, "bcstl", 0.0, 0);
    if (!numbers)
        return;
    for (pass = 0; pass < 2; pass++) {
        for (e = (int)floor(log10(lo)) - 1; e <= (int)ceil(log10(hi)) + 1; e++)
            for (k = 0; k < nm; k++) {
                double v = ms[k] * pow(10.0, e);
                char lab[32];
                double pos;
                if (v < lo * (1 - 1e-9) || v > hi * (1 + 1e-9))
                    continue;
                if (pass == 0) {
                    count++;
                    continue;
                }
                pos = (log10(v) - log10(lo)) / dec;
                rp_num_short(lab, sizeof lab, v);
                if (is_x)
                    plmtex("b", 1.6, pos, 0.5, lab);
                else {
                    plmtex("lv", 0.8, pos, 1.0, lab);
                    note_ylabel(ld, lab, 0);
                }
            }
        if (pass == 0 && count < 2) {
            /* too short for round values: label the ends */
            char a[32], b[32];
            rp_num_short(a, sizeof a, lo);
            rp_num_short(b, sizeof b, hi);
            if (is_x) {
                plmtex("b", 1.6, 0.0, 0.5, a);
                plmtex("b", 1.6, 1.0, 0.5, b);
            } else {
                plmtex("lv", 0.8, 0.0, 1.0, a);
                plmtex("lv", 0.8, 1.0, 1.0, b);
                note_ylabel(ld, a, 0);
                note_ylabel(ld, b, 0);
            }
            return;
        }
    }
}

/* Frame, ticks and labels of a panel whose window is already set.
 * xlog/ylog: world coordinates are log10; the ranges are the true values.
 * grid: light grid lines; xnumbers: tick values on the x axis. */
static void panel_axes(label_data *ld, int xlog, double x0, double x1, int ylog, double y0,
                       double y1, int grid, int xnumbers)
{
    ld->maxlen_y = 0;
    plslabelfunc(label_fn, ld);
    if (grid) {
        plcol0(C_GRID);
        plwidth(0.6);
        plbox(xlog ? "gl" : "g", 0.0, 0, ylog ? "gl" : "g", 0.0, 0);
    }
    plcol0(C_FG);
    plwidth(1.0);
    if (xlog)
        log_axis(1, x0, x1, xnumbers, ld);
    else
        plbox(xnumbers ? "bcnsto" : "bcst", 0.0, 0, "", 0.0, 0);
    if (ylog)
        log_axis(0, y0, y1, 1, ld);
    else
        plbox("", 0.0, 0, "bcnstvo", 0.0, 0);
}

/* Axis names (x below, y left of the tick values) and a panel title. */
static void text_labels(const label_data *ld, const char *x, const char *y, const char *title)
{
    plcol0(C_FG);
    if (x)
        plmtex("b", 3.2, 0.5, 0.5, x);
    if (y) {
        size_t n = ld && ld->maxlen_y > 2 ? ld->maxlen_y : 2;
        plmtex("l", 2.1 + 0.84 * (double)n, 0.5, 0.5, y);
    }
    if (title && *title) {
        plschr(0.0, 1.1);
        plmtex("t", 1.0, 0.5, 0.5, title);
        plschr(0.0, 1.0);
    }
}

/* Title with a smaller subtitle line under it. */
static void titles(const char *title, const char *subtitle)
{
    plcol0(C_FG);
    if (title && *title) {
        plschr(0.0, 1.2);
        plmtex("t", subtitle && *subtitle ? 3.3 : 1.6, 0.5, 0.5, title);
    }
    if (subtitle && *subtitle) {
        plschr(0.0, 0.8);
        plmtex("t", 2.1, 0.5, 0.5, subtitle);
    }
    plschr(0.0, 1.0);
}

static void scan_subtitle(const lf_scan_result *r, char *buf, size_t size)
{
    char minima[96];
    if (r->n_minima == 0)
        snprintf(minima, sizeof minima, "no local minimum");
    else if (r->n_minima == 1)
        snprintf(minima, sizeof minima, "1 local minimum");
    else
        snprintf(minima, sizeof minima, "%zu local minima by rank (1 = best)%s",
                 r->n_minima, r->n_minima > 9 ? ", 9 marked" : "");
    if (r->n_samples)
        snprintf(buf, size, "%s, %zu samples, other parameters held · %s", r->model->name,
                 r->n_samples, minima);
    else
        snprintf(buf, size, "%s, other parameters held · %s", r->model->name, minima);
}

/* World y units per millimetre in the current viewport. */
static double world_y_per_mm(void)
{
    PLFLT sx0, sx1, sy0, sy1, vx0, vx1, vy0, vy1, wx0, wx1, wy0, wy1;
    plgspa(&sx0, &sx1, &sy0, &sy1);
    plgvpd(&vx0, &vx1, &vy0, &vy1);
    plgvpw(&wx0, &wx1, &wy0, &wy1);
    if ((vy1 - vy0) * (sy1 - sy0) <= 0.0)
        return 0.0;
    return (wy1 - wy0) / ((vy1 - vy0) * (sy1 - sy0));
}

/* A numbered marker at world (x, y). */
static void minimum_marker(double x, double y, size_t rank)
{
    char digit[4];
    PLFLT px = x, py = y, def, ht, dy;
    snprintf(digit, sizeof digit, "%zu", rank);
    plschr(0.0, 1.8);
    plcol0(C_FG);
    plstring(1, &px, &py, "●");
    plschr(0.0, 1.5);
    plcol0(rank == 1 ? C_BEST : C_MARK);
    plstring(1, &px, &py, "●");
    plschr(0.0, 0.75);
    plgchr(&def, &ht);
    /* the digit's glyph box sits a little high: centre it on the disc */
    dy = py - DIGIT_DROP * ht * world_y_per_mm();
    plcol0(rank == 1 ? C_WHITE : C_FG);
    plstring(1, &px, &dy, digit);
    plschr(0.0, 1.0);
}

/* -------------------------------------------------------------- surface */

static double tx(int log, double v) { return log ? log10(v) : v; }

/* Nodes of a shaded map along one axis: all n grid points, or at most
 * MAP_NODES of them evenly picked (the map then shows, at each node, the
 * lowest SSR of the grid points around it, so no valley disappears). */
#define MAP_NODES 600

static size_t map_nodes(size_t n) { return n <= MAP_NODES ? n : MAP_NODES; }

static size_t node_index(size_t p, size_t m, size_t n)
{
    return m > 1 ? p * (n - 1) / (m - 1) : 0;
}

static int plot_surface_2d(const lf_scan_result *r, const rp_scale *s, const char *title,
                           lf_error *err)
{
    size_t i, j, n0 = r->n0, n1 = r->n1, k;
    size_t m0 = map_nodes(n0), m1 = map_nodes(n1);
    size_t h0 = n0 / m0 / 2, h1 = n1 / m1 / 2; /* half-width of a node's block */
    PLFLT **z = NULL, *xg = NULL, *yg = NULL, *edges = NULL, *clev = NULL;
    PLcGrid cg;
    int xl = r->axis[0].log, yl = r->axis[1].log, rc = LF_OK;
    double zlo = s->a, zhi = s->b, top;
    const PLINT nshade = 40;
    PLINT ncont = 0;
    char xlab[96], ylab[96];
    label_data plain = {0, 0}, pow10 = {1, 0};

    z = calloc(m0, sizeof *z);
    xg = malloc(m0 * sizeof *xg);
    yg = malloc(m1 * sizeof *yg);
    edges = malloc((size_t)(nshade + 1) * sizeof *edges);
    clev = malloc(16 * sizeof *clev);
    if (!z || !xg || !yg || !edges || !clev)
        goto oom;
    if (zhi <= zlo) {
        zlo -= 0.5;
        zhi += 0.5;
    }
    top = zhi;
    for (i = 0; i < m0; i++) {
        size_t gi = node_index(i, m0, n0);
        size_t ia = gi >= h0 ? gi - h0 : 0, ib = gi + h0 < n0 ? gi + h0 : n0 - 1;
        z[i] = malloc(m1 * sizeof **z);
        if (!z[i])
            goto oom;
        for (j = 0; j < m1; j++) {
            size_t gj = node_index(j, m1, n1);
            size_t ja = gj >= h1 ? gj - h1 : 0, jb = gj + h1 < n1 ? gj + h1 : n1 - 1;
            size_t a, b;
            double v = NAN;
            for (a = ia; a <= ib; a++)
                for (b = ja; b <= jb; b++) {
                    double q = r->ssr[a * n1 + b];
                    if (!isnan(q) && (isnan(v) || q < v))
                        v = q;
                }
            z[i][j] = isnan(v) ? top : rp_scale_t(s, v);
        }
        xg[i] = tx(xl, r->values[0][gi]);
    }
    for (j = 0; j < m1; j++)
        yg[j] = tx(yl, r->values[1][node_index(j, m1, n1)]);
    for (k = 0; k <= (size_t)nshade; k++)
        edges[k] = zlo + (zhi - zlo) * (double)k / (double)nshade;
    /* Contour lines: whole decades on a log map (at most 12), else 8 even
     * levels. */
    if (s->log && zhi - zlo >= 2.0) {
        double e;
        int step = (int)ceil((zhi - zlo) / 12.0);
        if (step < 1)
            step = 1;
        for (e = ceil(zlo); e < zhi && ncont < 16; e += step)
            if (e > zlo)
                clev[ncont++] = e;
    } else {
        for (k = 1; k <= 8; k++)
            clev[ncont++] = zlo + (zhi - zlo) * (double)k / 9.0;
    }
    cg.xg = xg;
    cg.yg = yg;
    cg.zg = NULL;
    cg.nx = (PLINT)m0;
    cg.ny = (PLINT)m1;

    rp_axis_label(r, 0, xlab, sizeof xlab);
    rp_axis_label(r, 1, ylab, sizeof ylab);

    plslabelfunc(label_fn, &plain);
    plvpor(0.13, 0.80, 0.11, 0.85);
    plwind(xg[0], xg[m0 - 1], yg[0], yg[m1 - 1]);
    plpsty(0);
    plshades((PLFLT_MATRIX)z, (PLINT)m0, (PLINT)m1, NULL, xg[0], xg[m0 - 1], yg[0], yg[m1 - 1],
             edges, nshade + 1, 0.0, 0, 0.0, plfill, 1, pltr1, &cg);
    if (ncont > 0 && m0 >= 3 && m1 >= 3) {
        plcol0(C_CONT);
        plwidth(0.9);
        plcont((PLFLT_MATRIX)z, (PLINT)m0, (PLINT)m1, 1, (PLINT)m0, 1, (PLINT)m1, clev, ncont,
               pltr1, &cg);
        plwidth(1.0);
    }
    panel_axes(&plain, xl, r->values[0][0], r->values[0][n0 - 1], yl, r->values[1][0],
               r->values[1][n1 - 1], 0, 1);
    text_labels(&plain, xlab, ylab, NULL);
    {
        char sub[512];
        scan_subtitle(r, sub, sizeof sub);
        titles(title, sub);
    }
    /* minima, worst of the marked first so the best is drawn on top */
    for (k = r->n_minima < 9 ? r->n_minima : 9; k-- > 0;) {
        const lf_scan_minimum *m = &r->minima[k];
        minimum_marker(tx(xl, r->values[0][m->i]), tx(yl, r->values[1][m->j]), k + 1);
    }
    /* colour bar */
    {
        PLFLT cbw, cbh;
        PLINT n_values[1] = {nshade + 1};
        const PLFLT *vals[1] = {edges};
        PLINT label_opts[1] = {PL_COLORBAR_LABEL_RIGHT};
        const char *labels[1] = {s->log ? "SSR [N²] (log scale)" : "SSR [N²]"};
        const char *axis_opts[1] = {"bcvtmo"};
        PLFLT ticks[1] = {0.0};
        PLINT sub_ticks[1] = {0};
        plslabelfunc(label_fn, s->log ? &pow10 : &plain);
        plcol0(C_FG);
        plcolorbar(&cbw, &cbh, PL_COLORBAR_SHADE, 0, 0.025, 0.0,
                   0.035, 0.78, 0, C_FG, 0, 0.0, 0.0, 0, 0.0, 1, label_opts, labels, 1,
                   axis_opts, ticks, sub_ticks, n_values, vals);
        plslabelfunc(label_fn, &plain);
    }
    goto done;
oom:
    rc = lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
done:
    if (z)
        for (i = 0; i < m0; i++)
            free(z[i]);
    free(z);
    free(xg);
    free(yg);
    free(edges);
    free(clev);
    return rc;
}

static int plot_surface_1d(const lf_scan_result *r, const rp_scale *s, const char *title,
                           lf_error *err)
{
    size_t n = r->n0, i, k;
    PLFLT *x = NULL, *y = NULL;
    int xl = r->axis[0].log, rc = LF_OK;
    double ylo = s->a, yhi = s->b, pad;
    char xlab[96];
    label_data plain = {0, 0};

    x = malloc(n * sizeof *x);
    y = malloc(n * sizeof *y);
    if (!x || !y) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
        goto done;
    }
    for (i = 0; i < n; i++) {
        x[i] = tx(xl, r->values[0][i]);
        y[i] = rp_scale_t(s, r->ssr[i]);
    }
    if (yhi <= ylo) {
        ylo -= s->log ? 0.5 : (fabs(ylo) > 0 ? 0.1 * fabs(ylo) : 1.0);
        yhi += s->log ? 0.5 : (fabs(yhi) > 0 ? 0.1 * fabs(yhi) : 1.0);
    }
    pad = 0.05 * (yhi - ylo);
    ylo -= pad;
    yhi += pad;
    rp_axis_label(r, 0, xlab, sizeof xlab);
    plslabelfunc(label_fn, &plain);
    plvpor(0.13, 0.93, 0.13, 0.85);
    plwind(x[0], x[n - 1], ylo, yhi);
    panel_axes(&plain, xl, r->values[0][0], r->values[0][n - 1], s->log,
               s->log ? pow(10.0, ylo) : ylo, s->log ? pow(10.0, yhi) : yhi, 1, 1);
    text_labels(&plain, xlab, s->log ? "SSR [N²] (log scale)" : "SSR [N²]", NULL);
    {
        char sub[512];
        scan_subtitle(r, sub, sizeof sub);
        titles(title, sub);
    }
    /* the curve, broken at invalid points */
    plcol0(C_MEAS);
    plwidth(2.0);
    for (i = 0; i < n;) {
        size_t j = i;
        while (j < n && !isnan(y[j]))
            j++;
        if (j - i >= 2)
            plline((PLINT)(j - i), x + i, y + i);
        i = j + 1;
    }
    plwidth(1.0);
    if (n <= 80) {
        plschr(0.0, 0.9);
        for (i = 0; i < n; i++)
            if (!isnan(y[i]))
                plstring(1, &x[i], &y[i], "•");
        plschr(0.0, 1.0);
    }
    for (k = r->n_minima < 9 ? r->n_minima : 9; k-- > 0;) {
        const lf_scan_minimum *m = &r->minima[k];
        minimum_marker(x[m->i], rp_scale_t(s, m->ssr), k + 1);
    }
done:
    free(x);
    free(y);
    return rc;
}

void lf_plot_default_options(lf_plot_options *opt)
{
    if (!opt)
        return;
    opt->width = 0;
    opt->height = 0;
    opt->title = NULL;
    opt->scale = LF_REPORT_SCALE_AUTO;
}

int lf_plot_surface(const char *path, const lf_scan_result *r, const lf_plot_options *opt,
                    lf_error *err)
{
    lf_plot_options o;
    plot_ctx pc;
    rp_scale s;
    char title[200];
    int rc;

    if ((rc = rp_result_check(r, "lf_plot_surface", err)) != LF_OK)
        return rc;
    if (opt)
        o = *opt;
    else
        lf_plot_default_options(&o);
    rp_scale_choose(r->ssr, r->n0 * r->n1, o.scale, &s);
    if (!s.valid)
        return lf_error_set(err, LF_EUSAGE, "%s: nothing to plot: no grid point has a finite SSR",
                            path ? path : "(null)");
    if (o.width <= 0)
        o.width = 1000;
    if (o.height <= 0)
        o.height = r->ndim == 2 ? 760 : 640;
    if (o.title)
        snprintf(title, sizeof title, "%s", o.title);
    else if (r->ndim == 2)
        snprintf(title, sizeof title, "Sum of squared residuals over %s and %s", r->axis[0].name,
                 r->axis[1].name);
    else
        snprintf(title, sizeof title, "Sum of squared residuals against %s", r->axis[0].name);
    if ((rc = plot_begin(&pc, path, o.width, o.height, err)) != LF_OK)
        return rc;
    if (r->ndim == 2)
        rc = plot_surface_2d(r, &s, title, err);
    else
        rc = plot_surface_1d(r, &s, title, err);
    return plot_end(&pc, path, rc, err);
}

/* --------------------------------------------------------------- replay */

static void minmax(const double *v, size_t n, double *lo, double *hi)
{
    size_t i;
    *lo = INFINITY;
    *hi = -INFINITY;
    for (i = 0; i < n; i++)
        if (isfinite(v[i])) {
            if (v[i] < *lo)
                *lo = v[i];
            if (v[i] > *hi)
                *hi = v[i];
        }
    if (!(*lo <= *hi)) {
        *lo = -1.0;
        *hi = 1.0;
    }
    if (*hi - *lo <= 0.0) {
        double d = fabs(*lo) > 0 ? 0.1 * fabs(*lo) : 1.0;
        *lo -= d;
        *hi += d;
    }
}

static void padded(double *lo, double *hi, double frac)
{
    double d = (*hi - *lo) * frac;
    *lo -= d;
    *hi += d;
}

int lf_plot_replay(const char *path, const lf_history *h, const double *force_model,
                   const lf_plot_options *opt, lf_error *err)
{
    lf_plot_options o;
    plot_ctx pc;
    PLFLT *t = NULL, *fm = NULL, *fs = NULL, *res = NULL, *x = NULL;
    size_t n, i;
    double fscale, xscale = 1000.0, t0, t1, f0, f1, r0, r1, x0, x1, m0, m1;
    const char *funit;
    char lab[64], title[200];
    int rc = LF_OK;
    label_data plain = {0, 0};

    if (!h || !force_model)
        return lf_error_set(err, LF_EINTERNAL, "lf_plot_replay: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force to plot");
    if (h->n < 2)
        return lf_error_set(err, LF_EDATA, "the history has fewer than 2 samples");
    if (opt)
        o = *opt;
    else
        lf_plot_default_options(&o);
    if (o.width <= 0)
        o.width = 1400;
    if (o.height <= 0)
        o.height = 820;
    n = h->n;
    t = malloc(n * sizeof *t);
    fm = malloc(n * sizeof *fm);
    fs = malloc(n * sizeof *fs);
    res = malloc(n * sizeof *res);
    x = malloc(n * sizeof *x);
    if (!t || !fm || !fs || !res || !x) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
        goto done;
    }
    minmax(h->f, n, &f0, &f1);
    fscale = fmax(fabs(f0), fabs(f1)) >= 1000.0 ? 1e-3 : 1.0;
    funit = fscale < 1.0 ? "kN" : "N";
    for (i = 0; i < n; i++) {
        t[i] = h->t[i];
        fm[i] = h->f[i] * fscale;
        fs[i] = force_model[i] * fscale;
        res[i] = (h->f[i] - force_model[i]) * fscale;
        x[i] = h->x[i] * xscale;
    }
    t0 = t[0];
    t1 = t[n - 1];
    minmax(fm, n, &f0, &f1);
    minmax(fs, n, &m0, &m1);
    f0 = fmin(f0, m0);
    f1 = fmax(f1, m1);
    padded(&f0, &f1, 0.06);
    minmax(res, n, &r0, &r1);
    {
        double ra = fmax(fabs(r0), fabs(r1));
        r0 = -ra;
        r1 = ra;
        padded(&r0, &r1, 0.08);
    }
    minmax(x, n, &x0, &x1);
    padded(&x0, &x1, 0.05);
    if (o.title)
        snprintf(title, sizeof title, "%s", o.title);
    else
    {
        /* the file's own name: a long path would run off the page */
        const char *base = h->source ? strrchr(h->source, '/') : NULL;
        base = base ? base + 1 : h->source;
        snprintf(title, sizeof title, "Measured and model force%s%s", base ? ": " : "",
                 base ? base : "");
    }

    if ((rc = plot_begin(&pc, path, o.width, o.height, err)) != LF_OK)
        goto done;
    {
        PLFLT def, ht;
        plgchr(&def, &ht);
        plschr(def * 0.8, 1.0); /* three panels: smaller text than a single plot */
    }
    plvpor(0.08, 0.97, 0.10, 0.885); /* the page title spans both columns */
    titles(title, NULL);

    /* force against time (the time axis is labelled on the residual panel) */
    plvpor(0.08, 0.62, 0.44, 0.84);
    plwind(t0, t1, f0, f1);
    panel_axes(&plain, 0, t0, t1, 0, f0, f1, 1, 0);
    snprintf(lab, sizeof lab, "force [%s]", funit);
    text_labels(&plain, NULL, lab, NULL);
    plschr(0.0, 0.9);
    plmtex("t", 0.6, 0.0, 0.0, "force against time");
    plschr(0.0, 1.0);
    plcol0(C_MEAS);
    plwidth(1.8);
    plline((PLINT)n, t, fm);
    plcol0(C_MODEL);
    plwidth(1.3);
    plline((PLINT)n, t, fs);
    plwidth(1.0);
    {
        PLFLT lw, lh;
        PLINT opts[2] = {PL_LEGEND_LINE, PL_LEGEND_LINE};
        PLINT tcol[2] = {C_FG, C_FG}, lcol[2] = {C_MEAS, C_MODEL}, lsty[2] = {1, 1};
        PLFLT lwid[2] = {1.8, 1.3};
        const char *text[2] = {"measured", "model"};
        plcol0(C_FG);
        pllegend(&lw, &lh, 0, PL_POSITION_TOP | PL_POSITION_OUTSIDE, 0.25, 0.0, 0.05, C_BG,
                 C_GRID, 1, 1, 2, 2, opts, 0.8, 0.9, 1.8, 0.0, tcol, text, NULL, NULL, NULL,
                 NULL, lcol, lsty, lwid, NULL, NULL, NULL, NULL);
    }

    /* residual against time */
    plvpor(0.08, 0.62, 0.10, 0.35);
    plwind(t0, t1, r0, r1);
    panel_axes(&plain, 0, t0, t1, 0, r0, r1, 1, 1);
    plcol0(C_ZERO);
    {
        PLFLT zx[2] = {t0, t1}, zy[2] = {0.0, 0.0};
        plline(2, zx, zy);
    }
    plcol0(C_RESID);
    plwidth(1.0);
    plline((PLINT)n, t, res);
    snprintf(lab, sizeof lab, "residual [%s]", funit);
    text_labels(&plain, "time [s]", lab, NULL);
    plschr(0.0, 0.9);
    plmtex("t", 0.6, 0.0, 0.0, "residual = measured − model");
    plschr(0.0, 1.0);

    /* force against stroke */
    plvpor(0.71, 0.97, 0.10, 0.84);
    plwind(x0, x1, f0, f1);
    panel_axes(&plain, 0, x0, x1, 0, f0, f1, 1, 1);
    plcol0(C_MEAS);
    plwidth(1.8);
    plline((PLINT)n, x, fm);
    plcol0(C_MODEL);
    plwidth(1.3);
    plline((PLINT)n, x, fs);
    plwidth(1.0);
    snprintf(lab, sizeof lab, "force [%s]", funit);
    text_labels(&plain, "stroke [mm]", lab, NULL);
    plschr(0.0, 0.9);
    plmtex("t", 0.6, 0.0, 0.0, "force–stroke loops");
    plschr(0.0, 1.0);

    rc = plot_end(&pc, path, LF_OK, err);
done:
    free(t);
    free(fm);
    free(fs);
    free(res);
    free(x);
    return rc;
}

/* ----------------------------------- figures drawn by other report files */

struct rp_figure {
    plot_ctx pc; /* heap-held: PLplot keeps pointers to pc.plerr/pc.plmsg */
    label_data ld;
};

int rp_figure_begin(rp_figure **out, const char *path, int width, int height, lf_error *err)
{
    rp_figure *fig;
    int rc;
    if (!out)
        return lf_error_set(err, LF_EINTERNAL, "rp_figure_begin: NULL argument");
    *out = NULL;
    if (!(fig = calloc(1, sizeof *fig)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
    if ((rc = plot_begin(&fig->pc, path, width, height, err)) != LF_OK) {
        free(fig);
        return rc;
    }
    *out = fig;
    return LF_OK;
}

int rp_figure_end(rp_figure *fig, const char *path, int rc, lf_error *err)
{
    int out;
    if (!fig)
        return rc != LF_OK ? rc : lf_error_set(err, LF_EINTERNAL, "rp_figure_end: NULL figure");
    out = plot_end(&fig->pc, path, rc, err);
    free(fig);
    return out;
}

void rp_figure_axes(rp_figure *fig, int xlog, double x0, double x1, int ylog, double y0,
                    double y1, int grid, int xnumbers)
{
    if (fig)
        panel_axes(&fig->ld, xlog, x0, x1, ylog, y0, y1, grid, xnumbers);
}

void rp_figure_labels(rp_figure *fig, const char *x, const char *y, const char *title)
{
    text_labels(fig ? &fig->ld : NULL, x, y, title);
}

void rp_figure_titles(const char *title, const char *subtitle) { titles(title, subtitle); }

void rp_binned_lines(size_t nbins, const double *xc, const double *mu, const double *rm,
                     const size_t *cnt)
{
    PLFLT bx[256], by[256], br[256], bl[256];
    PLINT m = 0;
    size_t b;
    for (b = 0; b < nbins && b < 256; b++)
        if (cnt[b] >= 5) {
            bx[m] = xc[b];
            by[m] = mu[b];
            br[m] = rm[b];
            bl[m] = -rm[b];
            m++;
        }
    if (m < 2)
        return;
    plcol0(RP_C_MODEL);
    plwidth(2.2);
    plline(m, bx, by);
    plwidth(1.4);
    pllsty(2);
    plline(m, bx, br);
    plline(m, bx, bl);
    pllsty(1);
    plwidth(1.0);
}

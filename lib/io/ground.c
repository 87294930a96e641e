/* lugrefit — ground motions: PEER .AT2 and CSV readers, the synthetic
 * record, resampling to the integration step (ground.h). */
#include "lugrefit/ground.h"

#include <ctype.h>
#include <errno.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "building/priv.h"
#include "lugrefit/units.h"

#define GROUND_MAX_BYTES ((size_t)256 << 20)

void lf_ground_free(lf_ground *g)
{
    if (!g)
        return;
    free(g->t);
    free(g->a);
    free(g);
}

static lf_ground *ground_alloc(size_t n, lf_error *err)
{
    lf_ground *g = calloc(1, sizeof *g);
    if (g) {
        g->t = malloc((n ? n : 1) * sizeof *g->t);
        g->a = malloc((n ? n : 1) * sizeof *g->a);
    }
    if (!g || !g->t || !g->a) {
        lf_ground_free(g);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    g->n = n;
    return g;
}

/* Fills pga and dt (uniform within 1e-9 relative, else 0). */
static void ground_finish(lf_ground *g)
{
    size_t i;
    double h = g->t[1] - g->t[0];
    g->pga = 0.0;
    g->dt = h;
    for (i = 0; i < g->n; i++) {
        if (fabs(g->a[i]) > g->pga)
            g->pga = fabs(g->a[i]);
        if (i && fabs((g->t[i] - g->t[i - 1]) - h) > 1e-9 * h + 1e-12 * g->t[i])
            g->dt = 0.0;
    }
}

/* ---- reading the whole file ------------------------------------------- */

static char *slurp(const char *path, size_t *len, lf_error *err)
{
    FILE *fp = fopen(path, "rb");
    char *buf = NULL;
    size_t cap = 0, n = 0;
    if (!fp) {
        lf_error_set(err, LF_ENOINPUT, "%s: cannot open the ground motion: %s", path,
                     strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (n + 65536 + 1 > cap) {
            size_t ncap = cap ? 2 * cap : 131072;
            char *nb;
            if (ncap > GROUND_MAX_BYTES + 65536 + 1) {
                lf_error_set(err, LF_EDATA, "%s: over 256 MiB: not a ground-motion record", path);
                goto fail;
            }
            if (!(nb = realloc(buf, ncap))) {
                lf_error_set(err, LF_EINTERNAL, "out of memory");
                goto fail;
            }
            buf = nb, cap = ncap;
        }
        got = fread(buf + n, 1, 65536, fp);
        n += got;
        if (got < 65536) {
            if (ferror(fp)) {
                lf_error_set(err, LF_ENOINPUT, "%s: cannot read the ground motion", path);
                goto fail;
            }
            break;
        }
    }
    fclose(fp);
    buf[n] = '\0';
    if (memchr(buf, '\0', n)) {
        lf_error_set(err, LF_EDATA, "%s: looks like a binary file, not a ground motion", path);
        free(buf);
        return NULL;
    }
    *len = n;
    return buf;
fail:
    fclose(fp);
    free(buf);
    return NULL;
}

/* Cuts the text into lines in place (LF, CRLF or CR); returns the count
 * and *lines (malloc'd array of pointers to NUL-terminated lines). */
static size_t split_lines(char *text, size_t len, char ***lines, lf_error *err)
{
    size_t n = 0, cap = 0, i = 0;
    char **v = NULL;
    while (i < len) {
        char *start = text + i;
        while (i < len && text[i] != '\n' && text[i] != '\r')
            i++;
        if (n == cap) {
            size_t ncap = cap ? 2 * cap : 256;
            char **nv = realloc(v, ncap * sizeof *nv);
            if (!nv) {
                free(v);
                lf_error_set(err, LF_EINTERNAL, "out of memory");
                return (size_t)-1;
            }
            v = nv, cap = ncap;
        }
        v[n++] = start;
        if (i < len && text[i] == '\r' && i + 1 < len && text[i + 1] == '\n')
            text[i++] = '\0';
        if (i < len)
            text[i++] = '\0';
    }
    *lines = v;
    return n;
}

/* 1-based character column of byte offset off in line (UTF-8 aware). */
static size_t char_col(const char *line, size_t off)
{
    size_t i, col = 1;
    for (i = 0; i < off && line[i]; i++)
        if (((unsigned char)line[i] & 0xC0) != 0x80)
            col++;
    return col;
}

static int lower_eq(const char *a, size_t n, const char *b)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!b[i] || tolower((unsigned char)a[i]) != tolower((unsigned char)b[i]))
            return 0;
    return b[n] == '\0';
}

/* ---- PEER .AT2 --------------------------------------------------------- */

static int at2_units(const char *line, double *factor, const char **name)
{
    char up[512];
    size_t i;
    for (i = 0; line[i] && i + 1 < sizeof up; i++)
        up[i] = (char)toupper((unsigned char)line[i]);
    up[i] = '\0';
    if (strstr(up, "CM/S") || strstr(up, "CM/SEC") || strstr(up, "GAL")) {
        *factor = 0.01, *name = "cm/s^2";
        return 1;
    }
    if (strstr(up, "M/S")) {
        *factor = 1.0, *name = "m/s^2";
        return 1;
    }
    if (strstr(up, "UNITS OF G") || strstr(up, "(G)") || strstr(up, "IN G") ||
        strstr(up, "UNITS: G") || strstr(up, " G ") || strstr(up, "UNITS ARE G")) {
        *factor = LF_G_MS2, *name = "g";
        return 1;
    }
    *factor = LF_G_MS2, *name = "g";
    return 0;
}

/* Parses line 4: "NPTS=  1559, DT= .02000 SEC" or "4000  0.0100  NPTS, DT". */
static int at2_header(const char *line, long *npts, double *dt)
{
    const char *p = strstr(line, "NPTS");
    const char *q = strstr(line, "DT");
    char *end;
    if (!p)
        p = strstr(line, "npts");
    if (!q)
        q = strstr(line, "dt");
    if (p && q && (p[4] == '=' || (p[4] == ' ' && strchr(p, '=')))) {
        const char *v = strchr(p, '=');
        const char *w = strchr(q, '=');
        if (!v || !w)
            return -1;
        *npts = strtol(v + 1, &end, 10);
        if (end == v + 1)
            return -1;
        *dt = strtod(w + 1, &end);
        if (end == w + 1)
            return -1;
        return 0;
    }
    /* old style: two numbers first */
    *npts = strtol(line, &end, 10);
    if (end == line)
        return -1;
    {
        const char *r = end;
        *dt = strtod(r, &end);
        if (end == r)
            return -1;
    }
    return 0;
}

lf_ground *lf_ground_read_at2(const char *path, lf_error *err)
{
    size_t len, nl, li, count = 0;
    char *text, **lines = NULL;
    lf_ground *g = NULL;
    long npts;
    double dt, factor;
    const char *uname;
    int named;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "lf_ground_read_at2: NULL path");
        return NULL;
    }
    if (!(text = slurp(path, &len, err)))
        return NULL;
    if ((nl = split_lines(text, len, &lines, err)) == (size_t)-1)
        goto fail;
    if (nl < 5) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:1: a PEER .AT2 record has 4 header lines and then the values; "
                     "this file has %zu line%s",
                     path, nl ? nl : 1, nl, nl == 1 ? "" : "s");
        goto fail;
    }
    if (at2_header(lines[3], &npts, &dt) != 0) {
        lf_error_set(err, LF_EDATA,
                     "%s:4:1: cannot read the number of points and the time step from line 4 "
                     "(expected \"NPTS=  1559, DT= .02000 SEC\" or \"4000  0.0100  NPTS, DT\")",
                     path);
        goto fail;
    }
    if (npts < 2 || npts > 100000000L || !(dt > 0.0) || !isfinite(dt)) {
        lf_error_set(err, LF_EDATA, "%s:4:1: NPTS = %ld and DT = %g s: need NPTS >= 2 and DT > 0",
                     path, npts, dt);
        goto fail;
    }
    named = at2_units(lines[2], &factor, &uname);
    if (!(g = ground_alloc((size_t)npts, err)))
        goto fail;
    for (li = 4; li < nl; li++) {
        char *p = lines[li];
        for (;;) {
            char *end;
            double v;
            while (*p == ' ' || *p == '\t' || *p == ',')
                p++;
            if (!*p)
                break;
            if (count == (size_t)npts) {
                lf_error_set(err, LF_EDATA, "%s:%zu:%zu: more values than the NPTS = %ld of line 4",
                             path, li + 1, char_col(lines[li], (size_t)(p - lines[li])), npts);
                goto fail;
            }
            errno = 0;
            v = strtod(p, &end);
            if (end == p || (*end && *end != ' ' && *end != '\t' && *end != ',') || !isfinite(v)) {
                char tok[40];
                size_t k = 0;
                while (p[k] && p[k] != ' ' && p[k] != '\t' && k + 1 < sizeof tok)
                    tok[k] = p[k], k++;
                tok[k] = '\0';
                lf_error_set(err, LF_EDATA, "%s:%zu:%zu: cannot read '%s' as an acceleration", path,
                             li + 1, char_col(lines[li], (size_t)(p - lines[li])), tok);
                goto fail;
            }
            g->a[count] = v * factor;
            g->t[count] = (double)count * dt;
            count++;
            p = end;
        }
    }
    if (count != (size_t)npts) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:1: the file ends after %zu values, but line 4 says "
                     "NPTS = %ld",
                     path, nl, count, npts);
        goto fail;
    }
    ground_finish(g);
    g->dt = dt;
    snprintf(g->source, sizeof g->source, "%s", path);
    snprintf(g->description, sizeof g->description,
             "%s: PEER record, %ld points at %g s (%.2f s), %s%s, PGA %.4g g", path, npts, dt,
             (double)(npts - 1) * dt, uname, named ? "" : " (line 3 names no unit: PEER's g)",
             g->pga / LF_G_MS2);
    free(lines);
    free(text);
    return g;
fail:
    lf_ground_free(g);
    free(lines);
    free(text);
    return NULL;
}

/* ---- CSV --------------------------------------------------------------- */

typedef struct {
    const char *p;
    size_t n;
    size_t off; /* byte offset in the line */
} cell;

static size_t split_cells(const char *line, char sep, cell *c, size_t max)
{
    size_t k = 0;
    const char *p = line;
    for (;;) {
        const char *q = p;
        while (*q && *q != sep)
            q++;
        if (k < max) {
            const char *a = p, *b = q;
            while (a < b && (*a == ' ' || *a == '\t' || *a == '"'))
                a++;
            while (b > a && (b[-1] == ' ' || b[-1] == '\t' || b[-1] == '"'))
                b--;
            c[k].p = a;
            c[k].n = (size_t)(b - a);
            c[k].off = (size_t)(a - line);
        }
        k++;
        if (!*q)
            break;
        p = q + 1;
    }
    return k;
}

static char detect_sep(const char *line)
{
    size_t nc = 0, ns = 0, nt = 0;
    for (; *line; line++)
        nc += *line == ',', ns += *line == ';', nt += *line == '\t';
    if (ns > nc && ns >= nt)
        return ';';
    if (nt > nc && nt > ns)
        return '\t';
    return ',';
}

/* "accel [g]", "accel (g)", "accel_g" → name span and unit (unit "" when
 * none).  unit buffer 32 bytes. */
static void header_split(cell c, cell *name, char *unit, size_t usize)
{
    size_t i;
    unit[0] = '\0';
    *name = c;
    for (i = 0; i < c.n; i++) {
        if (c.p[i] == '[' || c.p[i] == '(') {
            char close = c.p[i] == '[' ? ']' : ')';
            size_t j = i + 1, k = 0;
            while (j < c.n && c.p[j] != close) {
                if (c.p[j] != ' ' && k + 1 < usize)
                    unit[k++] = c.p[j];
                j++;
            }
            unit[k] = '\0';
            name->n = i;
            while (name->n && name->p[name->n - 1] == ' ')
                name->n--;
            return;
        }
    }
    for (i = 0; i < c.n; i++) {
        if (c.p[i] == '_') {
            size_t k = 0, j;
            for (j = i + 1; j < c.n && k + 1 < usize; j++)
                unit[k++] = c.p[j];
            unit[k] = '\0';
            name->n = i;
            return;
        }
    }
}

static int is_time_name(cell n) { return lower_eq(n.p, n.n, "time") || lower_eq(n.p, n.n, "t"); }

static int is_accel_name(cell n)
{
    static const char *names[] = {"accel", "acceleration", "acc",     "ag",
                                  "a",     "ground_accel", "accel_g", NULL};
    size_t i;
    for (i = 0; names[i]; i++)
        if (lower_eq(n.p, n.n, names[i]))
            return 1;
    return 0;
}

lf_ground *lf_ground_read_csv(const char *path, lf_error *err)
{
    size_t len, nl, li, hl = 0, n = 0, cap = 0, ncol, it = (size_t)-1, ia = (size_t)-1, k;
    char *text, **lines = NULL, sep, tunit[32], aunit[32];
    cell cells[64], name;
    lf_ground *g = NULL;
    double *t = NULL, *a = NULL, ft = 1.0, fa = 1.0, t0 = 0.0;
    lf_dimension dim;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "lf_ground_read_csv: NULL path");
        return NULL;
    }
    if (!(text = slurp(path, &len, err)))
        return NULL;
    if (len >= 3 && (unsigned char)text[0] == 0xEF && (unsigned char)text[1] == 0xBB &&
        (unsigned char)text[2] == 0xBF)
        memset(text, ' ', 3);
    if ((nl = split_lines(text, len, &lines, err)) == (size_t)-1)
        goto fail;
    for (hl = 0; hl < nl; hl++) {
        const char *p = lines[hl];
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p && *p != '#')
            break;
    }
    if (hl == nl) {
        lf_error_set(err, LF_EDATA,
                     "%s:1:1: empty file: expected a header such as "
                     "\"time [s],accel [g]\"",
                     path);
        goto fail;
    }
    sep = detect_sep(lines[hl]);
    ncol = split_cells(lines[hl], sep, cells, 64);
    if (ncol > 64)
        ncol = 64;
    for (k = 0; k < ncol; k++) {
        char u[32];
        header_split(cells[k], &name, u, sizeof u);
        if (it == (size_t)-1 && is_time_name(name)) {
            it = k;
            snprintf(tunit, sizeof tunit, "%s", u);
        } else if (ia == (size_t)-1 && is_accel_name(name)) {
            ia = k;
            snprintf(aunit, sizeof aunit, "%s", u);
        }
    }
    if (it == (size_t)-1 || ia == (size_t)-1) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:1: the header needs a time column (time or t) and an acceleration "
                     "column (accel, acceleration, acc, ag or a), e.g. \"time [s],accel [g]\"",
                     path, hl + 1);
        goto fail;
    }
    if (!tunit[0] || lf_unit_lookup(tunit, &dim, &ft) != 0 || dim != LF_DIM_TIME) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:%zu: the time column needs a unit: s or ms, as "
                     "\"time [s]\"%s%s%s",
                     path, hl + 1, char_col(lines[hl], cells[it].off), tunit[0] ? " (not '" : "",
                     tunit, tunit[0] ? "')" : "");
        goto fail;
    }
    if (!aunit[0] || lf_unit_lookup(aunit, &dim, &fa) != 0 || dim != LF_DIM_ACCEL) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:%zu: the acceleration column needs a unit: g, m/s2, "
                     "m/s^2, cm/s2 or gal, as \"accel [g]\"%s%s%s",
                     path, hl + 1, char_col(lines[hl], cells[ia].off), aunit[0] ? " (not '" : "",
                     aunit, aunit[0] ? "')" : "");
        goto fail;
    }
    for (li = hl + 1; li < nl; li++) {
        const char *p = lines[li];
        size_t nc, want = it > ia ? it : ia, j;
        double v[2];
        while (*p == ' ' || *p == '\t')
            p++;
        if (!*p || *p == '#')
            continue;
        nc = split_cells(lines[li], sep, cells, 64);
        if (nc <= want) {
            lf_error_set(err, LF_EDATA, "%s:%zu:%zu: %zu field%s, the header has %zu", path, li + 1,
                         char_col(lines[li], strlen(lines[li])), nc, nc == 1 ? "" : "s", ncol);
            goto fail;
        }
        for (j = 0; j < 2; j++) {
            cell c = cells[j ? ia : it];
            char buf[64], *end;
            if (c.n == 0 || c.n >= sizeof buf) {
                lf_error_set(err, LF_EDATA, "%s:%zu:%zu: %s in column %zu", path, li + 1,
                             char_col(lines[li], c.off), c.n ? "cell too long" : "empty cell",
                             (j ? ia : it) + 1);
                goto fail;
            }
            memcpy(buf, c.p, c.n);
            buf[c.n] = '\0';
            v[j] = strtod(buf, &end);
            if (*end || !isfinite(v[j])) {
                lf_error_set(err, LF_EDATA,
                             "%s:%zu:%zu: cannot read '%s' as a number in "
                             "the %s column",
                             path, li + 1, char_col(lines[li], c.off), buf,
                             j ? "acceleration" : "time");
                goto fail;
            }
        }
        if (n == cap) {
            size_t ncap = cap ? 2 * cap : 4096;
            double *nt = realloc(t, ncap * sizeof *nt), *na;
            if (!nt) {
                lf_error_set(err, LF_EINTERNAL, "out of memory");
                goto fail;
            }
            t = nt;
            if (!(na = realloc(a, ncap * sizeof *na))) {
                lf_error_set(err, LF_EINTERNAL, "out of memory");
                goto fail;
            }
            a = na, cap = ncap;
        }
        t[n] = v[0] * ft;
        a[n] = v[1] * fa;
        if (n && !(t[n] > t[n - 1])) {
            lf_error_set(err, LF_EDATA, "%s:%zu:%zu: time %g s does not increase (previous %g s)",
                         path, li + 1, char_col(lines[li], cells[it].off), t[n], t[n - 1]);
            goto fail;
        }
        n++;
    }
    if (n < 2) {
        lf_error_set(err, LF_EDATA, "%s:%zu:1: a ground motion needs at least two samples", path,
                     nl);
        goto fail;
    }
    if (!(g = ground_alloc(n, err)))
        goto fail;
    t0 = t[0];
    for (k = 0; k < n; k++) {
        g->t[k] = t[k] - t0;
        g->a[k] = a[k];
    }
    ground_finish(g);
    snprintf(g->source, sizeof g->source, "%s", path);
    snprintf(g->description, sizeof g->description,
             "%s: CSV, %zu samples (irregular) over %.2f s, acceleration in %s, PGA %.4g g%s", path,
             n, g->t[n - 1], aunit, g->pga / LF_G_MS2,
             t0 != 0.0 ? " (times shifted to start at 0)" : "");
    if (g->dt > 0)
        snprintf(g->description, sizeof g->description,
                 "%s: CSV, %zu samples every %g s over %.2f s, acceleration in %s, PGA %.4g g%s",
                 path, n, g->dt, g->t[n - 1], aunit, g->pga / LF_G_MS2,
                 t0 != 0.0 ? " (times shifted to start at 0)" : "");
    free(t);
    free(a);
    free(lines);
    free(text);
    return g;
fail:
    free(t);
    free(a);
    lf_ground_free(g);
    free(lines);
    free(text);
    return NULL;
}

lf_ground *lf_ground_read(const char *path, lf_error *err)
{
    size_t n;
    FILE *fp;
    char line[256];
    int i, peer = 0;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "lf_ground_read: NULL path");
        return NULL;
    }
    n = strlen(path);
    if (n >= 4 && lower_eq(path + n - 4, 4, ".at2"))
        return lf_ground_read_at2(path, err);
    if ((fp = fopen(path, "rb")) != NULL) {
        for (i = 0; i < 4 && fgets(line, sizeof line, fp); i++)
            if (i == 3 && strstr(line, "NPTS"))
                peer = 1;
        fclose(fp);
    }
    return peer ? lf_ground_read_at2(path, err) : lf_ground_read_csv(path, err);
}

/* ---- the synthetic record --------------------------------------------- */

void lf_ground_synthetic_default_options(lf_ground_synthetic_options *opt)
{
    if (!opt)
        return;
    opt->seed = 1940;
    opt->duration = 30.0;
    opt->dt = 0.01;
    opt->pga = 0.32 * LF_G_MS2;
    opt->wg = 15.6;
    opt->zg = 0.6;
    opt->wf = 1.5;
    opt->zf = 0.6;
    opt->t1 = 2.0;
    opt->t2 = 12.0;
    opt->c = 0.26;
}

lf_ground *lf_ground_synthetic(const lf_ground_synthetic_options *opt_in, lf_error *err)
{
    lf_ground_synthetic_options opt;
    lf_ground *g = NULL;
    gsl_rng *rng = NULL;
    /* states: x1, x2 (Kanai–Tajimi), x3, x4 (Clough–Penzien high-pass);
     * input w (white noise, held over each sample):
     *   x1' = x2,  x2' = −wg² x1 − 2 zg wg x2 − w
     *   KT output  y = −(wg² x1 + 2 zg wg x2)   (the ground filter's absolute
     *                                           acceleration = x2' + w)
     *   x3' = x4,  x4' = −wf² x3 − 2 zf wf x4 + y
     *   output a = x4' = −wf² x3 − 2 zf wf x4 + y          (high-passed) */
    double A[16] = {0}, B[4] = {0}, Phi[16], Gam[4], x[4] = {0}, xn[4], peak = 0.0, sc;
    size_t n, i, j, k;
    if (opt_in)
        opt = *opt_in;
    else
        lf_ground_synthetic_default_options(&opt);
    if (!(opt.duration > 0) || !(opt.dt > 0) || opt.duration / opt.dt > 1e8 || !(opt.pga > 0) ||
        !(opt.wg > 0) || !(opt.zg > 0) || !(opt.wf >= 0) || !(opt.zf > 0) || !(opt.t1 >= 0) ||
        !(opt.t2 >= opt.t1) || !(opt.c >= 0)) {
        lf_error_set(err, LF_EUSAGE, "synthetic ground motion: options out of range");
        return NULL;
    }
    n = (size_t)floor(opt.duration / opt.dt + 0.5) + 1;
    if (!(g = ground_alloc(n, err)))
        return NULL;
    A[0 * 4 + 1] = 1.0;
    A[1 * 4 + 0] = -opt.wg * opt.wg;
    A[1 * 4 + 1] = -2.0 * opt.zg * opt.wg;
    B[1] = -1.0;
    A[2 * 4 + 3] = 1.0;
    A[3 * 4 + 0] = -opt.wg * opt.wg;
    A[3 * 4 + 1] = -2.0 * opt.zg * opt.wg;
    A[3 * 4 + 2] = -opt.wf * opt.wf;
    A[3 * 4 + 3] = -2.0 * opt.zf * opt.wf;
    if (lfb_c2d(4, 1, A, B, opt.dt, Phi, Gam, err) != LF_OK) {
        lf_ground_free(g);
        return NULL;
    }
    if (!(rng = gsl_rng_alloc(gsl_rng_mt19937))) {
        lf_ground_free(g);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    gsl_rng_set(rng, (unsigned long)opt.seed);
    for (k = 0; k < n; k++) {
        double t = (double)k * opt.dt, env, w;
        double y = -(opt.wg * opt.wg * x[0] + 2.0 * opt.zg * opt.wg * x[1]);
        double acc = -opt.wf * opt.wf * x[2] - 2.0 * opt.zf * opt.wf * x[3] + y;
        if (t < opt.t1)
            env = opt.t1 > 0 ? (t / opt.t1) * (t / opt.t1) : 1.0;
        else if (t <= opt.t2)
            env = 1.0;
        else
            env = exp(-opt.c * (t - opt.t2));
        g->t[k] = t;
        g->a[k] = env * acc;
        if (fabs(g->a[k]) > peak)
            peak = fabs(g->a[k]);
        w = gsl_ran_gaussian_ziggurat(rng, 1.0) / sqrt(opt.dt);
        for (i = 0; i < 4; i++) {
            xn[i] = Gam[i] * w;
            for (j = 0; j < 4; j++)
                xn[i] += Phi[i * 4 + j] * x[j];
        }
        memcpy(x, xn, sizeof x);
    }
    gsl_rng_free(rng);
    sc = peak > 0 ? opt.pga / peak : 0.0;
    for (k = 0; k < n; k++)
        g->a[k] *= sc;
    ground_finish(g);
    g->dt = opt.dt;
    snprintf(g->source, sizeof g->source, "synthetic");
    snprintf(g->description, sizeof g->description,
             "synthetic: Kanai-Tajimi (wg %g rad/s, zg %g) + Clough-Penzien (wf %g rad/s) "
             "filtered noise, seed %llu, %g s at %g s, envelope %g/%g s, PGA %.3g g",
             opt.wg, opt.zg, opt.wf, (unsigned long long)opt.seed, opt.duration, opt.dt, opt.t1,
             opt.t2, g->pga / LF_G_MS2);
    return g;
}

/* ---- using a record ----------------------------------------------------- */

void lf_ground_scale(lf_ground *g, double factor)
{
    size_t i;
    if (!g)
        return;
    for (i = 0; i < g->n; i++)
        g->a[i] *= factor;
    g->pga *= fabs(factor);
}

double lf_ground_duration(const lf_ground *g) { return g && g->n ? g->t[g->n - 1] : 0.0; }

double lf_ground_at(const lf_ground *g, double t)
{
    size_t lo = 0, hi;
    if (!g || g->n < 2 || t < 0.0 || t > g->t[g->n - 1])
        return 0.0;
    hi = g->n - 1;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (g->t[mid] <= t)
            lo = mid;
        else
            hi = mid;
    }
    return g->a[lo] + (g->a[hi] - g->a[lo]) * (t - g->t[lo]) / (g->t[hi] - g->t[lo]);
}

/* ∫ a over [0, t] of the piecewise-linear record, with the running segment
 * index *seg (monotone use: t non-decreasing between calls). */
static double cumulative(const lf_ground *g, double t, size_t *seg, double *acc_before)
{
    size_t i = *seg;
    double tl, al, ar, tr, a_t;
    if (t <= 0.0)
        return 0.0;
    while (i + 1 < g->n && g->t[i + 1] <= t) {
        *acc_before += 0.5 * (g->a[i] + g->a[i + 1]) * (g->t[i + 1] - g->t[i]);
        i++;
    }
    *seg = i;
    if (i + 1 >= g->n)
        return *acc_before; /* past the end: a = 0 */
    tl = g->t[i], tr = g->t[i + 1], al = g->a[i], ar = g->a[i + 1];
    a_t = al + (ar - al) * (t - tl) / (tr - tl);
    return *acc_before + 0.5 * (al + a_t) * (t - tl);
}

int lf_ground_resample(const lf_ground *g, double h, size_t nsteps, double *out, lf_error *err)
{
    size_t k, seg = 0;
    double before = 0.0, prev = 0.0;
    if (!g || g->n < 2 || (!out && nsteps))
        return lf_error_set(err, LF_EINTERNAL, "lf_ground_resample: NULL or empty record");
    if (!(h > 0.0) || !isfinite(h))
        return lf_error_set(err, LF_EUSAGE, "the integration step must be positive (got %g s)", h);
    for (k = 0; k < nsteps; k++) {
        double c = cumulative(g, (double)(k + 1) * h, &seg, &before);
        out[k] = (c - prev) / h;
        prev = c;
    }
    return LF_OK;
}

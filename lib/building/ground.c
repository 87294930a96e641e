/* lugrefit — ground motions: PEER .AT2 and CSV readers, the synthetic
 * record, resampling to the integration step (ground.h). */
#include "lugrefit/ground.h"

#include <ctype.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "building/priv.h"
#include "io/input.h"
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

/* ---- the text of a record ---------------------------------------------- */

/* The file's text (lf_io_read_text: a pipe works, a FIFO never hangs, NUL
 * bytes refused), at most GROUND_MAX_BYTES. */
static char *read_record(const char *path, size_t *len, lf_error *err)
{
    return lf_io_read_text(path, GROUND_MAX_BYTES, "ground-motion record", len, err);
}

/* Lines one at a time, NUL-terminated in place (LF, CRLF or CR): no array
 * of lines, so memory stays the text's size whatever its line count. */
typedef struct {
    char *p, *end;
    size_t no; /* 1-based number of the line last returned */
} line_cursor;

static char *next_line(line_cursor *c)
{
    char *start = c->p, *q = c->p;
    if (q >= c->end)
        return NULL;
    while (q < c->end && *q != '\n' && *q != '\r')
        q++;
    if (q < c->end) {
        if (*q == '\r' && q + 1 < c->end && q[1] == '\n')
            *q++ = '\0';
        *q++ = '\0';
    }
    c->p = q;
    c->no++;
    return start;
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

/* n bytes of s for a message: escaped (control characters, bytes that are
 * not UTF-8) and at most about 40 characters. */
static const char *quoted(char *buf, size_t size, const char *s, size_t n)
{
    return lf_text_escape_n(buf, size < 48 ? size : 48, s, n);
}

/* An acceleration [m/s²] no earthquake record reaches: a value beyond it is
 * a unit mistake (mm/s² read as g), not a record. */
static int accel_ok(double a) { return fabs(a) <= LF_GROUND_MAX_ACCEL; }

/* The error for text (n bytes) read as v [unit], v·factor [m/s²] beyond
 * accel_ok; where says which units to check. */
static int accel_error(lf_error *err, const char *path, size_t line, size_t col, const char *text,
                       size_t n, const char *unit, double si, const char *where)
{
    char tok[64];
    quoted(tok, sizeof tok, text, n);
    if (!isfinite(si))
        return lf_error_set(err, LF_EDATA,
                            "%s:%zu:%zu: '%s' %s overflows a double when converted to m/s^2",
                            path, line, col, tok, unit);
    if (strcmp(unit, "g") == 0)
        return lf_error_set(err, LF_EDATA,
                            "%s:%zu:%zu: %s g is beyond any earthquake record (at most %g g): "
                            "are the units of %s right?",
                            path, line, col, tok, LF_GROUND_MAX_ACCEL / LF_G_MS2, where);
    return lf_error_set(err, LF_EDATA,
                        "%s:%zu:%zu: %s %s (%.3g g) is beyond any earthquake record (at most %g "
                        "g): are the units of %s right?",
                        path, line, col, tok, unit, fabs(si) / LF_G_MS2,
                        LF_GROUND_MAX_ACCEL / LF_G_MS2, where);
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

static lf_ground *parse_at2(char *text, size_t len, const char *path, lf_error *err)
{
    line_cursor lc = {text, text + len, 0};
    char *head[4], *line, tok[64];
    size_t count = 0, cap, k;
    lf_ground *g = NULL;
    long npts;
    double dt, factor;
    const char *uname;
    int named;
    for (k = 0; k < 4; k++)
        if (!(head[k] = next_line(&lc)))
            break;
    if (k < 4 || lc.p >= lc.end) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:1: a PEER .AT2 record has 4 header lines and then the values; "
                     "this file has %zu line%s",
                     path, lc.no ? lc.no : 1, lc.no, lc.no == 1 ? "" : "s");
        return NULL;
    }
    if (at2_header(head[3], &npts, &dt) != 0) {
        lf_error_set(err, LF_EDATA,
                     "%s:4:1: cannot read the number of points and the time step from line 4 "
                     "(expected \"NPTS=  1559, DT= .02000 SEC\" or \"4000  0.0100  NPTS, DT\")",
                     path);
        return NULL;
    }
    if (npts < 2 || npts > 100000000L || !(dt > 0.0) || !isfinite(dt) ||
        !isfinite((double)(npts - 1) * dt)) {
        char np[32];
        if (npts == LONG_MAX || npts == LONG_MIN) /* strtol's saturation */
            snprintf(np, sizeof np, "%s", "(out of range)");
        else
            snprintf(np, sizeof np, "%ld", npts);
        lf_error_set(err, LF_EDATA,
                     "%s:4:1: NPTS = %s and DT = %g s: need 2 <= NPTS <= 1e8 and DT > 0 (and a "
                     "finite length NPTS x DT)",
                     path, np, dt);
        return NULL;
    }
    named = at2_units(head[2], &factor, &uname);
    /* every value takes at least one character and a separator: allocate
     * what the rest of the file can hold, not what line 4 claims */
    cap = (size_t)(lc.end - lc.p) / 2 + 1;
    if (cap > (size_t)npts)
        cap = (size_t)npts;
    if (!(g = ground_alloc(cap, err)))
        return NULL;
    while ((line = next_line(&lc)) != NULL) {
        char *p = line;
        for (;;) {
            char *end;
            double v;
            while (*p == ' ' || *p == '\t' || *p == ',')
                p++;
            if (!*p)
                break;
            if (count == (size_t)npts) {
                lf_error_set(err, LF_EDATA, "%s:%zu:%zu: more values than the NPTS = %ld of line 4",
                             path, lc.no, char_col(line, (size_t)(p - line)), npts);
                goto fail;
            }
            v = strtod(p, &end);
            if (end == p || (*end && *end != ' ' && *end != '\t' && *end != ',') || !isfinite(v)) {
                size_t n = strcspn(p, " \t,");
                lf_error_set(err, LF_EDATA, "%s:%zu:%zu: cannot read '%s' as an acceleration", path,
                             lc.no, char_col(line, (size_t)(p - line)),
                             quoted(tok, sizeof tok, p, n));
                goto fail;
            }
            if (!accel_ok(v * factor)) {
                accel_error(err, path, lc.no, char_col(line, (size_t)(p - line)), p,
                            (size_t)(end - p), uname, v * factor, "line 3");
                goto fail;
            }
            if (count == cap) { /* cannot happen (see cap); never write past it */
                lf_error_set(err, LF_EINTERNAL, "%s: more values than the file can hold", path);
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
                     path, lc.no, count, npts);
        goto fail;
    }
    g->n = count;
    ground_finish(g);
    g->dt = dt;
    {
        char shown[256];
        lf_text_escape(shown, sizeof shown, path);
        snprintf(g->source, sizeof g->source, "%s", shown);
        snprintf(g->description, sizeof g->description,
                 "%s: PEER record, %ld points at %g s (%.2f s), %s%s, PGA %.4g g", shown, npts,
                 dt, (double)(npts - 1) * dt, uname,
                 named ? "" : " (line 3 names no unit: PEER's g)", g->pga / LF_G_MS2);
    }
    return g;
fail:
    lf_ground_free(g);
    return NULL;
}

/* ---- CSV --------------------------------------------------------------- */

typedef struct {
    const char *p;
    size_t n;
    size_t off; /* byte offset in the line */
} cell;

#define MAX_CELLS 64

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

/* A blank line or a '#' comment. */
static int skippable(const char *p)
{
    while (*p == ' ' || *p == '\t')
        p++;
    return !*p || *p == '#';
}

static lf_ground *parse_csv(char *text, size_t len, const char *path, lf_error *err)
{
    line_cursor lc = {text, text + len, 0};
    size_t n = 0, cap = 0, ncol, it = (size_t)-1, ia = (size_t)-1, k, hno;
    char *line, sep, tunit[32], aunit[32], shown[64];
    cell cells[MAX_CELLS], name;
    lf_ground *g = NULL;
    double *t = NULL, *a = NULL, ft = 1.0, fa = 1.0, t0 = 0.0;
    lf_dimension dim;
    if (len >= 3 && (unsigned char)text[0] == 0xEF && (unsigned char)text[1] == 0xBB &&
        (unsigned char)text[2] == 0xBF)
        memset(text, ' ', 3);
    while ((line = next_line(&lc)) != NULL && skippable(line))
        ;
    if (!line) {
        lf_error_set(err, LF_EDATA,
                     "%s:1:1: empty file: expected a header such as "
                     "\"time [s],accel [g]\"",
                     path);
        goto fail;
    }
    hno = lc.no;
    sep = detect_sep(line);
    ncol = split_cells(line, sep, cells, MAX_CELLS);
    for (k = 0; k < ncol && k < MAX_CELLS; k++) {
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
                     path, hno);
        goto fail;
    }
    if (!tunit[0] || lf_unit_lookup(tunit, &dim, &ft) != 0 || dim != LF_DIM_TIME) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:%zu: the time column needs a unit: s or ms, as "
                     "\"time [s]\"%s%s%s",
                     path, hno, char_col(line, cells[it].off), tunit[0] ? " (not '" : "",
                     quoted(shown, sizeof shown, tunit, strlen(tunit)), tunit[0] ? "')" : "");
        goto fail;
    }
    if (!aunit[0] || lf_unit_lookup(aunit, &dim, &fa) != 0 || dim != LF_DIM_ACCEL) {
        lf_error_set(err, LF_EDATA,
                     "%s:%zu:%zu: the acceleration column needs a unit: g, m/s2, "
                     "m/s^2, cm/s2 or gal, as \"accel [g]\"%s%s%s",
                     path, hno, char_col(line, cells[ia].off), aunit[0] ? " (not '" : "",
                     quoted(shown, sizeof shown, aunit, strlen(aunit)), aunit[0] ? "')" : "");
        goto fail;
    }
    while ((line = next_line(&lc)) != NULL) {
        size_t nc, want = it > ia ? it : ia, j;
        double v[2];
        if (skippable(line))
            continue;
        nc = split_cells(line, sep, cells, MAX_CELLS);
        if (nc <= want) {
            lf_error_set(err, LF_EDATA, "%s:%zu:%zu: %zu field%s, the header has %zu", path, lc.no,
                         char_col(line, strlen(line)), nc, nc == 1 ? "" : "s", ncol);
            goto fail;
        }
        for (j = 0; j < 2; j++) {
            cell c = cells[j ? ia : it];
            const char *col = j ? "acceleration" : "time";
            char buf[64], *end;
            if (c.n == 0 || c.n >= sizeof buf) {
                lf_error_set(err, LF_EDATA, "%s:%zu:%zu: %s in the %s column (%zu)", path, lc.no,
                             char_col(line, c.off), c.n ? "cell too long" : "empty cell", col,
                             (j ? ia : it) + 1);
                goto fail;
            }
            memcpy(buf, c.p, c.n);
            buf[c.n] = '\0';
            v[j] = strtod(buf, &end);
            if (*end || !isfinite(v[j])) {
                lf_error_set(err, LF_EDATA,
                             "%s:%zu:%zu: cannot read '%s' as a number in the %s column%s", path,
                             lc.no, char_col(line, c.off), quoted(shown, sizeof shown, c.p, c.n),
                             col,
                             *end == ',' ? " (a decimal comma? numbers take a decimal point)"
                                         : "");
                goto fail;
            }
            if (j && !accel_ok(v[j] * fa)) {
                accel_error(err, path, lc.no, char_col(line, c.off), c.p, c.n, aunit, v[j] * fa,
                            "the header");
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
                         path, lc.no, char_col(line, cells[it].off), t[n], t[n - 1]);
            goto fail;
        }
        if (n && !isfinite(t[n] - t[0])) {
            lf_error_set(err, LF_EDATA, "%s:%zu:%zu: time %g s: the record would last longer than "
                         "a double can hold (it starts at %g s)",
                         path, lc.no, char_col(line, cells[it].off), t[n], t[0]);
            goto fail;
        }
        n++;
    }
    if (n < 2) {
        lf_error_set(err, LF_EDATA, "%s:%zu:1: a ground motion needs at least two samples", path,
                     lc.no ? lc.no : 1);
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
    {
        char path_shown[256];
        lf_text_escape(path_shown, sizeof path_shown, path);
        snprintf(g->source, sizeof g->source, "%s", path_shown);
        if (g->dt > 0)
            snprintf(g->description, sizeof g->description,
                     "%s: CSV, %zu samples every %g s over %.2f s, acceleration in %s, PGA %.4g g%s",
                     path_shown, n, g->dt, g->t[n - 1], aunit, g->pga / LF_G_MS2,
                     t0 != 0.0 ? " (times shifted to start at 0)" : "");
        else
            snprintf(g->description, sizeof g->description,
                     "%s: CSV, %zu samples (irregular) over %.2f s, acceleration in %s, PGA %.4g "
                     "g%s",
                     path_shown, n, g->t[n - 1], aunit, g->pga / LF_G_MS2,
                     t0 != 0.0 ? " (times shifted to start at 0)" : "");
    }
    free(t);
    free(a);
    return g;
fail:
    free(t);
    free(a);
    lf_ground_free(g);
    return NULL;
}

/* Whether the text's line 4 names NPTS (a PEER record whatever its name). */
static int looks_peer(const char *text, size_t len)
{
    size_t i = 0, line = 1;
    while (i < len && line < 4) {
        if (text[i] == '\n' || (text[i] == '\r' && (i + 1 >= len || text[i + 1] != '\n')))
            line++;
        i++;
    }
    if (line < 4)
        return 0;
    for (; i + 4 <= len && text[i] != '\n' && text[i] != '\r'; i++)
        if (strncmp(text + i, "NPTS", 4) == 0)
            return 1;
    return 0;
}

/* lf_ground_read's choice: by the name, else by line 4. */
static lf_ground *parse_any(char *text, size_t len, const char *path, lf_error *err)
{
    size_t n = strlen(path);
    if ((n >= 4 && lower_eq(path + n - 4, 4, ".at2")) || looks_peer(text, len))
        return parse_at2(text, len, path, err);
    return parse_csv(text, len, path, err);
}

/* Reads path once (a pipe cannot be read a second time) and parses it. */
static lf_ground *read_with(const char *path, const char *fn,
                            lf_ground *(*parse)(char *, size_t, const char *, lf_error *),
                            lf_error *err)
{
    size_t len;
    char *text;
    lf_ground *g;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "%s: NULL path", fn);
        return NULL;
    }
    if (!(text = read_record(path, &len, err)))
        return NULL;
    g = parse(text, len, path, err);
    free(text);
    return g;
}

lf_ground *lf_ground_read_at2(const char *path, lf_error *err)
{
    return read_with(path, "lf_ground_read_at2", parse_at2, err);
}

lf_ground *lf_ground_read_csv(const char *path, lf_error *err)
{
    return read_with(path, "lf_ground_read_csv", parse_csv, err);
}

lf_ground *lf_ground_read(const char *path, lf_error *err)
{
    return read_with(path, "lf_ground_read", parse_any, err);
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

/* a at x in segment j = [t[j], t[j+1]] (a weighted mean: no difference of
 * two values that could overflow). */
static double seg_at(const lf_ground *g, size_t j, double x)
{
    double w = (x - g->t[j]) / (g->t[j + 1] - g->t[j]);
    return (1.0 - w) * g->a[j] + w * g->a[j + 1];
}

int lf_ground_resample(const lf_ground *g, double h, size_t nsteps, double *out, lf_error *err)
{
    size_t k, i = 0;
    if (!g || g->n < 2 || (!out && nsteps))
        return lf_error_set(err, LF_EINTERNAL, "lf_ground_resample: NULL or empty record");
    if (!(h > 0.0) || !isfinite(h))
        return lf_error_set(err, LF_EUSAGE, "the integration step must be positive (got %g s)", h);
    /* each step's mean straight from the segments it overlaps, weighted by
     * the share of the step they cover: never a running integral (which
     * overflows for a long record and loses digits in the differences of
     * two large sums); O(n + nsteps) with the running segment i */
    for (k = 0; k < nsteps; k++) {
        double t0 = (double)k * h, t1 = (double)(k + 1) * h, sum = 0.0;
        size_t j;
        while (i + 1 < g->n && g->t[i + 1] <= t0)
            i++;
        for (j = i; j + 1 < g->n && g->t[j] < t1; j++) {
            double lo = fmax(t0, g->t[j]), hi = fmin(t1, g->t[j + 1]);
            if (hi > lo)
                sum += (0.5 * seg_at(g, j, lo) + 0.5 * seg_at(g, j, hi)) * ((hi - lo) / h);
        }
        out[k] = sum;
    }
    return LF_OK;
}

/* lugrefit — reading a test history from a CSV export (csv.h, README "Test data (CSV)").
 *
 * How it reads.  The file is read in chunks (hashed with SHA-256 on the
 * way) and cut into physical lines here, so every error knows its line and
 * no line can grow past opt->max_line bytes before it is reported.  Each
 * line that is not blank and not a '#' comment is fed to libcsv, which does
 * the quoting; its field callback converts the cells of the used columns
 * at once (strtod on the trimmed cell, times the unit's SI factor) into
 * growing arrays, and its record callback checks the row (field count,
 * empty cells, time strictly increasing).  A record that continues over
 * several physical lines (a quoted field with a line break in it) is
 * tracked so that a never-closed quote is reported where it opened.
 *
 * Columns of errors are 1-based character (not byte) columns of the line
 * where the offending field starts, found by rescanning the line only on
 * the error path, so the normal path costs nothing for them.
 */
#include "lugrefit/csv.h"

#include <csv.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include <sys/stat.h>

#include "io/input.h"
#include "io/sha256.h"

#if defined(__GNUC__)
#define LF_PRINTF_(a, b) __attribute__((format(printf, a, b)))
#else
#define LF_PRINTF_(a, b)
#endif

#define CSV_DEFAULT_MAX_LINE ((size_t)1 << 20) /* 1 MiB */
#define CSV_READ_CHUNK ((size_t)1 << 16)
#define CSV_MAX_COLUMNS ((size_t)65536)
#define NONE ((size_t)-1)

/* ---- column roles ------------------------------------------------------ */

enum { R_TIME, R_STROKE, R_FORCE, R_VOLT, R_VEL, NROLES };

typedef struct {
    const char *name;        /* canonical role name, also the --units key */
    const char *aliases[5];  /* header names, NULL-terminated */
    const char *alias_text;  /* the aliases for messages */
    lf_dimension dim;
    const char *si;          /* SI unit the history stores */
    const char *example;     /* a typical lab unit, for messages */
} role_info;

static const role_info roles[NROLES] = {
    {"time", {"time", "t", NULL}, "time or t", LF_DIM_TIME, "s", "s"},
    {"stroke", {"stroke", "displacement", "disp", "x", NULL},
     "stroke, displacement, disp or x", LF_DIM_LENGTH, "m", "in"},
    {"force", {"force", "load", "f", NULL}, "force, load or f", LF_DIM_FORCE, "N", "kip"},
    {"voltage", {"voltage", "v_cmd", NULL}, "voltage or v_cmd", LF_DIM_VOLTAGE, "V", "V"},
    {"velocity", {"velocity", "vel", NULL}, "velocity or vel", LF_DIM_VELOCITY, "m/s", "in/s"},
};

static const char *role_override(const lf_csv_options *opt, int role)
{
    switch (role) {
    case R_TIME:
        return opt->time_unit;
    case R_STROKE:
        return opt->stroke_unit;
    case R_FORCE:
        return opt->force_unit;
    case R_VOLT:
        return opt->voltage_unit;
    default:
        return opt->velocity_unit;
    }
}

/* ---- small text helpers ------------------------------------------------ */

typedef struct {
    const char *p;
    size_t n;
} span;

static int is_blank_char(char c) { return c == ' ' || c == '\t'; }

static span trim_span(const char *p, size_t n)
{
    span s;
    while (n && is_blank_char(*p))
        p++, n--;
    while (n && is_blank_char(p[n - 1]))
        n--;
    s.p = p;
    s.n = n;
    return s;
}

static int lower_ascii(int c) { return c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c; }

static int span_equal_nocase(span s, const char *word)
{
    size_t i;
    for (i = 0; i < s.n; i++)
        if (!word[i] || lower_ascii((unsigned char)s.p[i]) != lower_ascii((unsigned char)word[i]))
            return 0;
    return word[s.n] == '\0';
}

static int role_of(span name)
{
    int r, a;
    for (r = 0; r < NROLES; r++)
        for (a = 0; roles[r].aliases[a]; a++)
            if (span_equal_nocase(name, roles[r].aliases[a]))
                return r;
    return -1;
}

/* Copies about 48 characters of s into buf for a message, escaped
 * (lf_text_escape: control characters, bytes that are not UTF-8) and
 * marked "..." where cut. */
static const char *snippet(char *buf, size_t size, const char *s, size_t n)
{
    return lf_text_escape_n(buf, size < 56 ? size : 56, s, n);
}

/* 0 if s[0..n) is UTF-8 text without control characters other than tab;
 * otherwise the 1-based character column of the first offending byte. */
static size_t bad_text_column(const unsigned char *s, size_t n)
{
    size_t i = 0, col = 1;
    while (i < n) {
        unsigned char c = s[i];
        size_t need = 0, k;
        unsigned char lo = 0x80, hi = 0xbf;
        if (c < 0x80) {
            if ((c < 0x20 && c != '\t') || c == 0x7f)
                return col;
            i++, col++;
            continue;
        }
        if (c >= 0xc2 && c <= 0xdf)
            need = 1;
        else if (c >= 0xe0 && c <= 0xef) {
            need = 2;
            if (c == 0xe0)
                lo = 0xa0;
            if (c == 0xed)
                hi = 0x9f;
        } else if (c >= 0xf0 && c <= 0xf4) {
            need = 3;
            if (c == 0xf0)
                lo = 0x90;
            if (c == 0xf4)
                hi = 0x8f;
        } else
            return col;
        if (i + need >= n)
            return col; /* sequence cut short by the end of the line */
        for (k = 1; k <= need; k++) {
            unsigned char d = s[i + k];
            if (k == 1 ? (d < lo || d > hi) : (d < 0x80 || d > 0xbf))
                return col;
        }
        i += need + 1;
        col++;
    }
    return 0;
}

static size_t char_count(const char *s, size_t n)
{
    size_t i, c = 0;
    for (i = 0; i < n; i++)
        c += ((unsigned char)s[i] & 0xc0) != 0x80;
    return c;
}

/* ---- the reader -------------------------------------------------------- */

typedef struct {
    char *text;       /* header cell, trimmed (owned) */
    int role;         /* R_* or -1 = ignored */
    double factor;    /* SI per unit */
    char unit[32];    /* unit as written (or from --units), "" if none */
    int unit_from_flag;
} column;

typedef struct {
    const char *path;
    const lf_csv_options *opt;
    size_t max_line;
    lf_error *err;
    int status;                 /* first error, LF_OK while all is well */

    struct csv_parser parser;
    int parser_ready;
    char delim;

    char *line;                 /* the current physical line (no terminator, no BOM) */
    size_t len, cap;
    size_t lineno;              /* 1-based number of the current line */

    int rec_open;               /* a record has been started and not ended */
    size_t rec_line;            /* line where the current record started */
    size_t rec_bytes;
    size_t field;               /* index of the next field of the record */

    int saw_comment;            /* a '#' line was seen */
    int header_started, header_done;
    size_t header_line;
    column *cols;
    size_t ncols, cols_cap;
    size_t role_col[NROLES];    /* column of each role, NONE if absent */

    /* the row being read */
    double row[NROLES];
    double row_time_raw;
    char row_time_text[64];
    int row_nonempty;
    size_t row_extra;           /* first non-empty field past the header's count */
    size_t row_empty_role;      /* first empty cell of a used column */

    /* the data so far */
    double *data[NROLES];
    size_t n, data_cap;
    size_t cap_hint; /* rows the file can hold at most (count_lines), 0 = unknown */
    size_t first_row_line, prev_line;
    double prev_time_raw;
    char prev_time_text[64];
} reader;

static void reader_vfail(reader *r, size_t line, size_t col, int status,
                         const char *fmt, va_list ap)
{
    char msg[900];
    if (r->status)
        return; /* keep the first error */
    vsnprintf(msg, sizeof msg, fmt, ap);
    if (line && col)
        lf_error_set(r->err, status, "%s:%zu:%zu: %s", r->path, line, col, msg);
    else if (line)
        lf_error_set(r->err, status, "%s:%zu: %s", r->path, line, msg);
    else
        lf_error_set(r->err, status, "%s: %s", r->path, msg);
    r->status = status;
}

/* An error at an explicit position (line 0: whole file; col 0: no column). */
static void fail_at(reader *r, size_t line, size_t col, int status, const char *fmt, ...)
    LF_PRINTF_(5, 6);
static void fail_at(reader *r, size_t line, size_t col, int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    reader_vfail(r, line, col, status, fmt, ap);
    va_end(ap);
}

/* Character column where field k of the current line starts (skipping its
 * leading blanks); past the last field, the column just after the line. */
static size_t field_column(const reader *r, size_t k)
{
    const unsigned char *s = (const unsigned char *)r->line;
    size_t i = 0, f = 0, col = 1;
    int inq = 0;
    while (i < r->len && f < k) {
        unsigned char c = s[i++];
        if (c == '"')
            inq = !inq;
        else if (c == (unsigned char)r->delim && !inq)
            f++;
        col += (c & 0xc0) != 0x80;
    }
    if (f == k)
        while (i < r->len && is_blank_char((char)s[i]) && s[i] != (unsigned char)r->delim)
            i++, col++;
    return col;
}

/* An error at field k of the current record (column given when the record
 * is on one line). */
static void fail_field(reader *r, size_t k, int status, const char *fmt, ...)
    LF_PRINTF_(4, 5);
static void fail_field(reader *r, size_t k, int status, const char *fmt, ...)
{
    va_list ap;
    size_t col = (k != NONE && r->rec_line == r->lineno) ? field_column(r, k) : 0;
    va_start(ap, fmt);
    reader_vfail(r, r->rec_line, col, status, fmt, ap);
    va_end(ap);
}

static const char *col_name(const reader *r, size_t k, char *buf, size_t size)
{
    const char *t = r->cols[k].text;
    if (!*t) {
        snprintf(buf, size, "(unnamed column %zu)", k + 1);
        return buf;
    }
    return snippet(buf, size, t, strlen(t));
}

/* ---- header ------------------------------------------------------------ */

static char detect_delim(const char *s, size_t n)
{
    size_t i, comma = 0, semi = 0, tab = 0, best_n;
    char best = ',';
    int inq = 0;
    for (i = 0; i < n; i++) {
        if (s[i] == '"')
            inq = !inq;
        else if (!inq) {
            comma += s[i] == ',';
            semi += s[i] == ';';
            tab += s[i] == '\t';
        }
    }
    best_n = comma;
    if (semi > best_n)
        best = ';', best_n = semi;
    if (tab > best_n)
        best = '\t';
    return best;
}

static void header_add(reader *r, const char *s, size_t len)
{
    span t = trim_span(s, len);
    column *c;
    if (r->ncols == r->cols_cap) {
        size_t cap = r->cols_cap ? 2 * r->cols_cap : 16;
        column *tmp;
        if (r->ncols >= CSV_MAX_COLUMNS) {
            fail_field(r, r->ncols, LF_EDATA,
                       "the header has more than %zu columns; this does not look like a test export",
                       CSV_MAX_COLUMNS);
            return;
        }
        tmp = realloc(r->cols, cap * sizeof *tmp);
        if (!tmp) {
            fail_at(r, 0, 0, LF_EINTERNAL, "out of memory reading the header");
            return;
        }
        r->cols = tmp;
        r->cols_cap = cap;
    }
    c = &r->cols[r->ncols];
    memset(c, 0, sizeof *c);
    c->role = -1;
    c->text = malloc(t.n + 1);
    if (!c->text) {
        fail_at(r, 0, 0, LF_EINTERNAL, "out of memory reading the header");
        return;
    }
    memcpy(c->text, t.p, t.n);
    c->text[t.n] = '\0';
    r->ncols++;
}

/* Splits a header cell into a role name and a unit: "stroke [in]",
 * "stroke(in)", "stroke_in" (the last only when the part before an
 * underscore is a role name, so "v_cmd" and "actuator_1" stay whole). */
static void split_header(const char *text, span *name, span *unit)
{
    size_t n = strlen(text), i;
    unit->p = text + n;
    unit->n = 0;
    *name = trim_span(text, n);
    if (n && (text[n - 1] == ']' || text[n - 1] == ')')) {
        char open = text[n - 1] == ']' ? '[' : '(';
        for (i = n - 1; i-- > 0;)
            if (text[i] == open) {
                *name = trim_span(text, i);
                *unit = trim_span(text + i + 1, n - i - 2);
                return;
            }
        return;
    }
    if (role_of(*name) >= 0)
        return;
    for (i = 0; i < name->n; i++)
        if (name->p[i] == '_') {
            span prefix = trim_span(name->p, i);
            if (role_of(prefix) >= 0) {
                *unit = trim_span(name->p + i + 1, name->n - i - 1);
                *name = prefix;
                return;
            }
        }
}

/* Ends buf with "..." at pos or just before, never inside a UTF-8
 * character; returns the new length. */
static size_t cut_with_dots(char *buf, size_t pos)
{
    while (pos > 0 && ((unsigned char)buf[pos] & 0xc0) == 0x80)
        pos--;
    memcpy(buf + pos, "...", 4);
    return pos + 3;
}

static void list_header(const reader *r, char *buf, size_t size)
{
    size_t k, len = 0;
    char one[64];
    buf[0] = '\0';
    for (k = 0; k < r->ncols && len + 1 < size; k++) {
        int w = snprintf(buf + len, size - len, "%s'%s'", k ? ", " : "",
                         col_name(r, k, one, sizeof one));
        if (w < 0 || (size_t)w >= size - len) {
            if (size > 4)
                cut_with_dots(buf, size - 4);
            return;
        }
        len += (size_t)w;
    }
}

/* Looks up a unit for column k of role `role`; 0 on success. */
static int column_unit(reader *r, size_t k, int role, span unit)
{
    column *c = &r->cols[k];
    const role_info *ri = &roles[role];
    char name[64], u[64], known[128];
    lf_dimension dim;
    double factor;

    col_name(r, k, name, sizeof name);
    lf_unit_names(ri->dim, known, sizeof known);
    if (unit.n == 0) {
        const char *ov = role_override(r->opt, role);
        if (!ov) {
            fail_field(r, k, LF_EDATA,
                       "column %zu '%s' (%s) has no unit; write it in the header, e.g. "
                       "'%s [%s]', or give --units %s=UNIT (%s units: %s)",
                       k + 1, name, ri->name, name, ri->example, ri->name,
                       lf_dimension_name(ri->dim), known);
            return -1;
        }
        if (lf_unit_lookup(ov, &dim, &factor) != 0 || dim != ri->dim) {
            fail_at(r, 0, 0, LF_EUSAGE, "--units %s=%s: not a %s unit (known: %s)", ri->name,
                    snippet(u, sizeof u, ov, strlen(ov)), lf_dimension_name(ri->dim), known);
            return -1;
        }
        snprintf(c->unit, sizeof c->unit, "%s", ov);
        c->unit_from_flag = 1;
    } else {
        snippet(u, sizeof u, unit.p, unit.n);
        if (unit.n >= sizeof c->unit) {
            fail_field(r, k, LF_EDATA, "unknown unit '%s' in column %zu '%s'; known %s units: %s",
                       u, k + 1, name, lf_dimension_name(ri->dim), known);
            return -1;
        }
        memcpy(c->unit, unit.p, unit.n);
        c->unit[unit.n] = '\0';
        if (lf_unit_lookup(c->unit, &dim, &factor) != 0) {
            fail_field(r, k, LF_EDATA, "unknown unit '%s' in column %zu '%s'; known %s units: %s",
                       u, k + 1, name, lf_dimension_name(ri->dim), known);
            return -1;
        }
        if (dim != ri->dim) {
            fail_field(r, k, LF_EDATA,
                       "column %zu '%s': '%s' is a %s unit, but a %s column needs a %s unit (%s)",
                       k + 1, name, u, lf_dimension_name(dim), ri->name,
                       lf_dimension_name(ri->dim), known);
            return -1;
        }
    }
    c->factor = factor;
    return 0;
}

static void analyse_header(reader *r)
{
    size_t k;
    int role;
    char a[64], b[64], cols[400];

    for (k = 0; k < r->ncols; k++) {
        span name, unit;
        split_header(r->cols[k].text, &name, &unit);
        role = role_of(name);
        if (role < 0)
            continue;
        /* An optional channel (voltage, measured velocity) without a unit
         * is left out rather than making the whole file unreadable; it is
         * listed among the ignored columns. */
        if ((role == R_VOLT || role == R_VEL) && unit.n == 0 && !role_override(r->opt, role))
            continue;
        if (r->role_col[role] != NONE) {
            size_t j = r->role_col[role];
            fail_field(r, k, LF_EDATA,
                       "columns %zu '%s' and %zu '%s' are both %s columns; remove or rename one",
                       j + 1, col_name(r, j, a, sizeof a), k + 1, col_name(r, k, b, sizeof b),
                       roles[role].name);
            return;
        }
        r->role_col[role] = k;
        r->cols[k].role = role;
        if (column_unit(r, k, role, unit) != 0)
            return;
    }
    for (role = R_TIME; role <= R_FORCE; role++) {
        if (r->role_col[role] != NONE || (role == R_FORCE && !r->opt->require_force))
            continue;
        list_header(r, cols, sizeof cols);
        fail_at(r, r->header_line, 0, LF_EDATA,
                "no %s column (a column named %s, with its unit, e.g. '%s [%s]'); "
                "the header has %zu column%s: %s",
                roles[role].name, roles[role].alias_text, roles[role].name, roles[role].example,
                r->ncols, r->ncols == 1 ? "" : "s", cols);
        return;
    }
}

/* ---- data cells and rows ----------------------------------------------- */

static void parse_cell(reader *r, size_t k, span v)
{
    const column *c = &r->cols[k];
    char tmp[80], cell[64], name[64];
    const char *num = v.p;
    char *end;
    double x;

    /* ';'-separated exports often use a decimal comma: "0,25" */
    if (r->delim == ';' && v.n < sizeof tmp && !memchr(v.p, '.', v.n)) {
        const char *comma = memchr(v.p, ',', v.n);
        if (comma && !memchr(comma + 1, ',', v.n - (size_t)(comma - v.p) - 1)) {
            memcpy(tmp, v.p, v.n);
            tmp[v.n] = '\0';
            tmp[comma - v.p] = '.';
            num = tmp;
        }
    }
    errno = 0;
    x = strtod(num, &end);
    if (end == num || end != num + v.n) {
        /* a row written with another separator than the header's */
        const char *other = r->delim != ';' && memchr(v.p, ';', v.n)     ? "';'"
                            : r->delim != '\t' && memchr(v.p, '\t', v.n) ? "a tab"
                            : r->delim != ',' && r->delim != ';' && memchr(v.p, ',', v.n)
                                ? "','"
                                : NULL;
        fail_field(r, k, LF_EDATA, "cannot read '%s' as a number in column '%s'%s%s%s%s",
                   snippet(cell, sizeof cell, v.p, v.n), col_name(r, k, name, sizeof name),
                   other ? " (this row seems to be separated by " : "", other ? other : "",
                   other ? ", the header by " : "",
                   other ? (r->delim == ',' ? "',')" : r->delim == ';' ? "';')" : "a tab)") : "");
        return;
    }
    if (isnan(x)) {
        fail_field(r, k, LF_EDATA, "'%s' in column '%s' is not a number (NaN); every cell of a "
                   "used column must be a finite number",
                   snippet(cell, sizeof cell, v.p, v.n), col_name(r, k, name, sizeof name));
        return;
    }
    if (isinf(x)) {
        fail_field(r, k, LF_EDATA, "'%s' in column '%s' is %s; every cell of a used column must "
                   "be a finite number",
                   snippet(cell, sizeof cell, v.p, v.n), col_name(r, k, name, sizeof name),
                   errno == ERANGE ? "too large (overflows a double)" : "infinite (Inf)");
        return;
    }
    r->row[c->role] = x * c->factor;
    if (!isfinite(r->row[c->role])) {
        fail_field(r, k, LF_EDATA, "'%s' in column '%s' overflows a double when converted to %s",
                   snippet(cell, sizeof cell, v.p, v.n), col_name(r, k, name, sizeof name),
                   roles[c->role].si);
        return;
    }
    if (c->role == R_TIME) {
        r->row_time_raw = x;
        snippet(r->row_time_text, sizeof r->row_time_text, v.p, v.n);
    }
}

static void on_field(void *s, size_t len, void *data)
{
    reader *r = data;
    size_t k = r->field++;
    span v;
    if (r->status)
        return;
    if (!s) {
        static char empty[1];
        s = empty;
        len = 0;
    }
    if (!r->header_done) {
        header_add(r, s, len);
        return;
    }
    v = trim_span(s, len);
    if (v.n)
        r->row_nonempty = 1;
    if (k >= r->ncols) {
        if (v.n && r->row_extra == NONE)
            r->row_extra = k;
        return;
    }
    if (r->cols[k].role < 0)
        return;
    if (!v.n) {
        if (r->row_empty_role == NONE)
            r->row_empty_role = k;
        return;
    }
    parse_cell(r, k, v);
}

static int grow_data(reader *r)
{
    /* the first allocation takes the file's line count (count_lines): one
     * allocation, no copies; an untouched tail is never resident and is
     * trimmed at the end */
    size_t cap = r->data_cap ? 2 * r->data_cap : (r->cap_hint > 1024 ? r->cap_hint : 1024);
    int role;
    if (cap > SIZE_MAX / 2 / sizeof(double))
        cap = r->data_cap + 1;
    for (role = 0; role < NROLES; role++) {
        double *tmp;
        if (r->role_col[role] == NONE)
            continue;
        tmp = cap * sizeof *tmp / sizeof *tmp == cap ? realloc(r->data[role], cap * sizeof *tmp)
                                                    : NULL;
        if (!tmp && !r->data_cap && cap > 1024) {
            /* a bound far above the rows (a file of blank lines): grow instead */
            r->cap_hint = 0;
            return grow_data(r);
        }
        if (!tmp) {
            fail_at(r, 0, 0, LF_EINTERNAL, "out of memory after %zu rows", r->n);
            return -1;
        }
        r->data[role] = tmp;
    }
    r->data_cap = cap;
    return 0;
}

static void end_row(reader *r, size_t nf)
{
    char name[64];
    int role;
    if (!r->row_nonempty)
        return; /* a row of empty cells (",,,"), as spreadsheets leave at the end */
    if (nf < r->ncols || r->row_extra != NONE) {
        fail_field(r, nf < r->ncols ? nf : r->row_extra, LF_EDATA,
                   "expected %zu fields, as in the header on line %zu, but found %zu", r->ncols,
                   r->header_line, nf);
        return;
    }
    if (r->row_empty_role != NONE) {
        fail_field(r, r->row_empty_role, LF_EDATA, "empty cell in column '%s'",
                   col_name(r, r->row_empty_role, name, sizeof name));
        return;
    }
    if (r->n > 0 && !(r->row_time_raw > r->prev_time_raw)) {
        if (r->row_time_raw == r->prev_time_raw)
            fail_field(r, r->role_col[R_TIME], LF_EDATA,
                       "duplicate timestamp: time '%s' on line %zu repeats '%s' on line %zu; "
                       "time must increase strictly",
                       r->row_time_text, r->rec_line, r->prev_time_text, r->prev_line);
        else
            fail_field(r, r->role_col[R_TIME], LF_EDATA,
                       "time goes backwards: '%s' on line %zu comes after '%s' on line %zu; "
                       "time must increase strictly",
                       r->row_time_text, r->rec_line, r->prev_time_text, r->prev_line);
        return;
    }
    if (r->n == r->data_cap && grow_data(r) != 0)
        return;
    for (role = 0; role < NROLES; role++)
        if (r->role_col[role] != NONE)
            r->data[role][r->n] = r->row[role];
    if (r->n == 0)
        r->first_row_line = r->rec_line;
    r->n++;
    r->prev_line = r->rec_line;
    r->prev_time_raw = r->row_time_raw;
    memcpy(r->prev_time_text, r->row_time_text, sizeof r->prev_time_text);
}

static void on_row(int c, void *data)
{
    reader *r = data;
    size_t nf = r->field;
    (void)c;
    r->field = 0;
    r->rec_open = 0;
    if (r->status)
        return;
    if (!r->header_done) {
        r->header_done = 1;
        analyse_header(r);
        return;
    }
    end_row(r, nf);
    r->row_nonempty = 0;
    r->row_extra = NONE;
    r->row_empty_role = NONE;
}

/* ---- lines ------------------------------------------------------------- */

/* 0: a line with content; 1: blank; 2: a '#' comment. */
static int line_kind(const char *s, size_t n)
{
    size_t i = 0;
    while (i < n && is_blank_char(s[i]))
        i++;
    return i == n ? 1 : s[i] == '#' ? 2 : 0;
}

static void feed_line(reader *r)
{
    if (!r->rec_open) {
        int kind = line_kind(r->line, r->len);
        if (kind) { /* blank line or '#' comment */
            r->saw_comment |= kind == 2;
            return;
        }
        if (!r->header_started) {
            size_t bad = bad_text_column((const unsigned char *)r->line, r->len);
            if (bad) {
                fail_at(r, r->lineno, bad, LF_EDATA,
                        "looks like a binary file, not a CSV text export "
                        "(the header line is not UTF-8 text)");
                return;
            }
            r->delim = detect_delim(r->line, r->len);
            csv_set_delim(&r->parser, (unsigned char)r->delim);
            r->header_started = 1;
            r->header_line = r->lineno;
        }
        r->rec_open = 1;
        r->rec_line = r->lineno;
        r->rec_bytes = r->len; /* at most max_line (line_append) */
    } else {
        /* a quoted field goes on over this line: the line end counts */
        r->rec_bytes += r->len + 1;
    }
    if (r->rec_bytes > r->max_line) {
        fail_at(r, r->rec_line, 0, LF_EDATA,
                "a quoted field that starts on this line is not closed within %zu bytes",
                r->max_line);
        return;
    }
    if (csv_parse(&r->parser, r->line, r->len, on_field, on_row, r) != r->len ||
        csv_parse(&r->parser, "\n", 1, on_field, on_row, r) != 1) {
        fail_at(r, r->lineno, 0, LF_EINTERNAL, "CSV parser: %s",
                csv_strerror(csv_error(&r->parser)));
        return;
    }
}

static int line_append(reader *r, const unsigned char *p, size_t n)
{
    size_t need;
    if (n > r->max_line - r->len) {
        fail_at(r, r->lineno, 0, LF_EDATA,
                "line is longer than %zu bytes; this does not look like a CSV export",
                r->max_line);
        return -1;
    }
    need = r->len + n + 1;
    if (need > r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 4096;
        char *tmp;
        if (cap < need)
            cap = need;
        if (cap > r->max_line + 1)
            cap = r->max_line + 1;
        tmp = realloc(r->line, cap);
        if (!tmp) {
            fail_at(r, r->lineno, 0, LF_EINTERNAL, "out of memory reading a line");
            return -1;
        }
        r->line = tmp;
        r->cap = cap;
    }
    memcpy(r->line + r->len, p, n);
    r->len += n;
    r->line[r->len] = '\0';
    return 0;
}

/* ---- the result -------------------------------------------------------- */

static void note_add(char *buf, size_t size, size_t *len, const char *fmt, ...)
    LF_PRINTF_(4, 5);
static void note_add(char *buf, size_t size, size_t *len, const char *fmt, ...)
{
    va_list ap;
    int w;
    if (*len + 1 >= size)
        return;
    va_start(ap, fmt);
    w = vsnprintf(buf + *len, size - *len, fmt, ap);
    va_end(ap);
    if (w < 0)
        return;
    if ((size_t)w >= size - *len) {
        *len = cut_with_dots(buf, size - 4);
        return;
    }
    *len += (size_t)w;
}

static void describe_columns(const reader *r, char *buf, size_t size)
{
    static const int used[] = {R_TIME, R_STROKE, R_FORCE, R_VOLT};
    size_t len = 0, k, i, nign = 0;
    char name[64];
    buf[0] = '\0';
    for (i = 0; i < sizeof used / sizeof used[0]; i++) {
        int role = used[i];
        const column *c;
        if (r->role_col[role] == NONE)
            continue;
        k = r->role_col[role];
        c = &r->cols[k];
        note_add(buf, size, &len, "%s%s [%s] <- col %zu '%s'%s%s%s", len ? ", " : "",
                 roles[role].name, roles[role].si, k + 1, col_name(r, k, name, sizeof name),
                 c->unit_from_flag ? " (--units " : "", c->unit_from_flag ? c->unit : "",
                 c->unit_from_flag ? ")" : "");
    }
    if (r->role_col[R_VEL] != NONE) {
        k = r->role_col[R_VEL];
        note_add(buf, size, &len, "; %s (col %zu) available for --velocity measured",
                 col_name(r, k, name, sizeof name), k + 1);
    }
    for (k = 0; k < r->ncols; k++) {
        if (r->cols[k].role >= 0)
            continue;
        note_add(buf, size, &len, "%s%s", nign++ ? ", " : "; ignored: ",
                 col_name(r, k, name, sizeof name));
    }
}

/* An upper bound on the rows of a regular file, for sizing the columns
 * once: growing three arrays by doubling copies them in the heap and the
 * peak was twice the data (issue 13).  Lines end at '\n' or a lone '\r';
 * a bound from either count + 1 holds.  Reads the file and rewinds it;
 * 0 (unknown: grow as we go) for a pipe or when anything fails, and the
 * bound is only a hint (a file that grows in between still reads). */
static size_t count_lines(FILE *fp, unsigned char *buf)
{
    struct stat st;
    size_t got, nl = 0, cr = 0;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode) || st.st_size <= 0)
        return 0;
    while ((got = fread(buf, 1, CSV_READ_CHUNK, fp)) > 0) {
        const unsigned char *p = buf, *end = buf + got, *q;
        while ((q = memchr(p, '\n', (size_t)(end - p))) != NULL)
            nl++, p = q + 1;
        for (p = buf; (q = memchr(p, '\r', (size_t)(end - p))) != NULL; p = q + 1)
            cr++;
    }
    if (ferror(fp) || fseek(fp, 0L, SEEK_SET) != 0) {
        clearerr(fp);
        if (fseek(fp, 0L, SEEK_SET) != 0)
            return (size_t)-1; /* cannot rewind: caller fails the read */
        return 0;
    }
    return (nl > cr ? nl : cr) + 1;
}

/* realloc to exactly n doubles; the block as it is when that fails */
static double *shrink(double *a, size_t n)
{
    double *b = n ? realloc(a, n * sizeof *a) : NULL;
    return b ? b : a;
}

static lf_history *build_history(reader *r, const char *sha)
{
    lf_history *h;
    size_t n = r->n;
    int has_force = r->role_col[R_FORCE] != NONE;
    lf_error e;

    /* hand the reader's arrays over, trimmed to n, instead of copying
     * them: the copy doubled the peak (issue 13) */
    {
        double *t = shrink(r->data[R_TIME], n), *x = shrink(r->data[R_STROKE], n);
        double *f = has_force ? shrink(r->data[R_FORCE], n) : NULL;
        r->data[R_TIME] = r->data[R_STROKE] = NULL;
        if (has_force)
            r->data[R_FORCE] = NULL;
        h = lf_history_adopt(n, t, x, f, r->err);
        if (h && r->opt->lean) {
            free(h->v); /* never written: never resident */
            h->v = NULL;
        }
    }
    if (!h) {
        r->status = LF_EINTERNAL;
        return NULL;
    }
    if (r->role_col[R_VOLT] != NONE) {
        h->volt = r->data[R_VOLT]; /* hand over the array */
        r->data[R_VOLT] = NULL;
    }
    if (r->role_col[R_VEL] != NONE) {
        h->v_meas = r->data[R_VEL];
        r->data[R_VEL] = NULL;
    }
    h->source = malloc(strlen(r->path) + 1);
    if (!h->source) {
        fail_at(r, 0, 0, LF_EINTERNAL, "out of memory");
        goto fail;
    }
    strcpy(h->source, r->path);
    memcpy(h->sha256, sha, 65);
    describe_columns(r, h->columns, sizeof h->columns);
    if (lf_history_difference(h, &e) != LF_OK) {
        /* only when two times that differ in the file are equal in SI */
        fail_at(r, 0, 0, e.status, "%s", e.msg);
        goto fail;
    }
    return h;
fail:
    lf_history_free(h);
    return NULL;
}

/* ---- public ------------------------------------------------------------ */

void lf_csv_default_options(lf_csv_options *opt)
{
    if (!opt)
        return;
    memset(opt, 0, sizeof *opt);
    opt->require_force = 1;
    opt->max_line = CSV_DEFAULT_MAX_LINE;
}

lf_history *lf_csv_read(const char *path, const lf_csv_options *opt, lf_error *err)
{
    lf_csv_options defaults;
    reader r;
    FILE *fp = NULL;
    unsigned char *chunk = NULL;
    lf_history *h = NULL;
    lf_sha256_ctx sha;
    char hex[65];
    const char *why;
    size_t got, total = 0;
    int pending_cr = 0, at_start = 1, bom = 0, role;

    if (!path) {
        lf_error_set(err, LF_EUSAGE, "lf_csv_read: no file name given");
        return NULL;
    }
    if (!opt) {
        lf_csv_default_options(&defaults);
        opt = &defaults;
    }
    memset(&r, 0, sizeof r);
    r.path = path;
    r.opt = opt;
    r.err = err;
    r.max_line = opt->max_line ? opt->max_line : CSV_DEFAULT_MAX_LINE;
    r.lineno = 1;
    r.delim = ',';
    r.row_extra = r.row_empty_role = NONE;
    for (role = 0; role < NROLES; role++)
        r.role_col[role] = NONE;
    lf_sha256_init(&sha);

    fp = lf_io_open_input(path, &why);
    if (!fp) {
        fail_at(&r, 0, 0, LF_ENOINPUT, "cannot open: %s", why);
        goto fail;
    }
    if (csv_init(&r.parser, CSV_APPEND_NULL) != 0) {
        fail_at(&r, 0, 0, LF_EINTERNAL, "cannot initialise the CSV parser");
        goto fail;
    }
    r.parser_ready = 1;
    csv_set_blk_size(&r.parser, 4096);
    chunk = malloc(CSV_READ_CHUNK);
    if (!chunk) {
        fail_at(&r, 0, 0, LF_EINTERNAL, "out of memory");
        goto fail;
    }

    r.cap_hint = count_lines(fp, chunk);
    if (r.cap_hint == (size_t)-1) {
        fail_at(&r, 0, 0, LF_ENOINPUT, "read error: cannot rewind the file");
        goto fail;
    }
    while ((got = fread(chunk, 1, CSV_READ_CHUNK, fp)) > 0) {
        const unsigned char *p = chunk, *end = chunk + got;
        lf_sha256_update(&sha, chunk, got);
        total += got;
        if (at_start) {
            at_start = 0;
            if (got >= 3 && p[0] == 0xef && p[1] == 0xbb && p[2] == 0xbf)
                p += 3, bom = 1; /* UTF-8 byte-order mark */
            else if (got >= 2 && ((p[0] == 0xff && p[1] == 0xfe) || (p[0] == 0xfe && p[1] == 0xff))) {
                fail_at(&r, 1, 1, LF_EDATA,
                        "looks like a binary file: UTF-16 text (byte-order mark); "
                        "save the export as UTF-8");
                goto fail;
            }
        }
        while (p < end) {
            const unsigned char *q;
            if (pending_cr) {
                pending_cr = 0;
                if (*p == '\n') {
                    p++;
                    continue;
                }
            }
            q = p;
            while (q < end && *q != '\n' && *q != '\r' && *q != '\0')
                q++;
            if (q < end && *q == '\0') {
                size_t col = char_count(r.line, r.len) +
                             char_count((const char *)p, (size_t)(q - p)) + 1;
                fail_at(&r, r.lineno, col, LF_EDATA,
                        "looks like a binary file (a NUL byte), not a CSV text export");
                goto fail;
            }
            if (line_append(&r, p, (size_t)(q - p)) != 0)
                goto fail;
            if (q == end)
                break; /* the line goes on in the next chunk */
            pending_cr = *q == '\r';
            feed_line(&r);
            if (r.status)
                goto fail;
            r.lineno++;
            r.len = 0;
            p = q + 1;
        }
    }
    if (ferror(fp)) {
        fail_at(&r, 0, 0, LF_ENOINPUT, "read error: %s", strerror(errno));
        goto fail;
    }
    if (r.len > 0) { /* a last line without a line end */
        feed_line(&r);
        if (r.status)
            goto fail;
    }
    if (r.rec_open) {
        fail_at(&r, r.rec_line, 0, LF_EDATA,
                "a quoted field that starts on this line is not closed before the end of the file");
        goto fail;
    }
    if (!r.header_done) {
        if (!r.header_started && !r.saw_comment)
            fail_at(&r, 0, 0, LF_EDATA, "empty file%s",
                    total > (bom ? 3u : 0u) ? " (only blank lines)" : "");
        else
            fail_at(&r, 0, 0, LF_EDATA,
                    "no header row: the file has only comment lines and blank lines");
        goto fail;
    }
    if (r.n == 0) {
        fail_at(&r, r.header_line, 0, LF_EDATA,
                "header only: no data rows follow the header on line %zu", r.header_line);
        goto fail;
    }
    if (r.n < 2) {
        fail_at(&r, r.first_row_line, 0, LF_EDATA,
                "only one data row; a test history needs at least 2 samples");
        goto fail;
    }
    lf_sha256_final_hex(&sha, hex);
    h = build_history(&r, hex);
    if (!h)
        goto fail;
fail:
    if (fp)
        fclose(fp);
    free(chunk);
    if (r.parser_ready)
        csv_free(&r.parser);
    free(r.line);
    if (r.cols) {
        size_t k;
        for (k = 0; k < r.ncols; k++)
            free(r.cols[k].text);
        free(r.cols);
    }
    for (role = 0; role < NROLES; role++)
        free(r.data[role]);
    return h;
}

int lf_csv_parse_units_flag(const char *spec, lf_csv_options *opt, char **storage,
                            lf_error *err)
{
    static const char *usage = "e.g. --units time=s,stroke=in,force=kip";
    lf_csv_options tmp;
    char *copy = NULL, *item, *next;
    int seen[NROLES] = {0}, count = 0, status = LF_OK;

    if (!spec || !opt || !storage)
        return lf_error_set(err, LF_EUSAGE, "--units: no specification given (%s)", usage);
    copy = malloc(strlen(spec) + 1);
    if (!copy)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    strcpy(copy, spec);
    tmp = *opt;
    for (item = copy; item; item = next) {
        char *eq, *key, *val, known[128], ek[160], ev[160];
        span ks, vs;
        int role;
        lf_dimension dim;
        next = strchr(item, ',');
        if (next)
            *next++ = '\0';
        ks = trim_span(item, strlen(item));
        if (ks.n == 0)
            continue; /* tolerate "a=b,,c=d" and a trailing comma */
        eq = strchr(item, '=');
        if (!eq) {
            status = lf_error_set(err, LF_EUSAGE, "--units: '%s' is not COLUMN=UNIT (%s)",
                                  lf_text_escape(ek, sizeof ek, item), usage);
            goto fail;
        }
        *eq = '\0';
        ks = trim_span(item, strlen(item));
        vs = trim_span(eq + 1, strlen(eq + 1));
        key = (char *)ks.p;
        key[ks.n] = '\0';
        val = (char *)vs.p;
        val[vs.n] = '\0';
        /* as they may be echoed: escaped */
        key = lf_text_escape(ek, sizeof ek, key);
        lf_text_escape(ev, sizeof ev, val);
        role = role_of(ks);
        if (role < 0) {
            status = lf_error_set(err, LF_EUSAGE,
                                  "--units: unknown column '%s'; use time, stroke, force, "
                                  "voltage or velocity (%s)",
                                  key, usage);
            goto fail;
        }
        lf_unit_names(roles[role].dim, known, sizeof known);
        if (seen[role]) {
            status = lf_error_set(err, LF_EUSAGE, "--units: the %s unit is given twice",
                                  roles[role].name);
            goto fail;
        }
        if (!*val) {
            status = lf_error_set(err, LF_EUSAGE, "--units %s=: no unit given (%s units: %s)",
                                  key, lf_dimension_name(roles[role].dim), known);
            goto fail;
        }
        if (lf_unit_lookup(val, &dim, NULL) != 0) {
            status = lf_error_set(err, LF_EUSAGE,
                                  "--units %s=%s: unknown unit '%s' (%s units: %s)", key, ev,
                                  ev, lf_dimension_name(roles[role].dim), known);
            goto fail;
        }
        if (dim != roles[role].dim) {
            status = lf_error_set(err, LF_EUSAGE,
                                  "--units %s=%s: '%s' is a %s unit, not a %s unit (%s)", key,
                                  ev, ev, lf_dimension_name(dim),
                                  lf_dimension_name(roles[role].dim), known);
            goto fail;
        }
        seen[role] = 1;
        count++;
        switch (role) {
        case R_TIME:
            tmp.time_unit = val;
            break;
        case R_STROKE:
            tmp.stroke_unit = val;
            break;
        case R_FORCE:
            tmp.force_unit = val;
            break;
        case R_VOLT:
            tmp.voltage_unit = val;
            break;
        default:
            tmp.velocity_unit = val;
            break;
        }
    }
    if (count == 0) {
        status = lf_error_set(err, LF_EUSAGE, "--units: empty specification (%s)", usage);
        goto fail;
    }
    *opt = tmp;
    *storage = copy;
    return LF_OK;
fail:
    free(copy);
    return status;
}

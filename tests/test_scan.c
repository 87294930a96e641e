/* Residual surfaces: local-minimum detection on hand-made grids (two
 * minima ranked, a plateau counted once, edge minima flagged, NaN cells
 * ignored), a synthetic history whose SSR vanishes at the known truth
 * (Fs x vs and sigma2 scans find it), the --vary parser's errors, and the
 * report outputs (terminal map and curve, table, CSV, JSON, PNG figures). */
#include "testutil.h"

#include <dirent.h>
#include <fcntl.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"
#include "lugrefit/report.h"
#include "lugrefit/scan.h"

/* Under LeakSanitizer (LUGREFIT_SANITIZE=ON): fontconfig, loaded by the
 * cairo PNG driver, keeps its font cache until exit by design; those are
 * not leaks of ours.  The hook is ignored in ordinary builds. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libfontconfig\nleak:libcairo\nleak:libpango\n";
}

/* The truth of the synthetic history (SI). */
static const double TRUTH[LF_P_NBASE] = {1.6e9, 2e5, 1.75e5, 5.3e4, 6.2e4, 3e-3};

/* ------------------------------------------------------------ helpers */

static lf_model *lugre(void)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    assert_non_null(m);
    return m;
}

/* 200 Hz, a sine stroke growing from 3 to 6 mm at 0.5 Hz, f = the model
 * force at TRUTH. */
static lf_history *synthetic_history(double seconds)
{
    size_t n = (size_t)(200.0 * seconds) + 1, i;
    lf_history *h = lf_history_alloc(n, 1, NULL);
    lf_model *m = lugre();
    assert_non_null(h);
    for (i = 0; i < n; i++) {
        double t = (double)i / 200.0;
        h->t[i] = t;
        h->x[i] = h->x_raw[i] = (0.003 + 0.003 * t / seconds) * sin(2 * M_PI * 0.5 * t);
    }
    assert_int_equal(lf_history_difference(h, NULL), LF_OK);
    assert_int_equal(lf_replay(m, TRUTH, h, h->f, NULL, NULL), LF_OK);
    lf_model_free(m);
    return h;
}

/* A stream into memory; *buf is valid after fclose. */
static FILE *mem_stream(char **buf, size_t *len)
{
    FILE *fp = open_memstream(buf, len);
    assert_non_null(fp);
    return fp;
}

static size_t count_char(const char *s, char c)
{
    size_t n = 0;
    for (; *s; s++)
        n += *s == c;
    return n;
}

static size_t max_line_length(const char *s)
{
    size_t best = 0, cur = 0;
    for (; *s; s++) {
        if (*s == '\n') {
            if (cur > best)
                best = cur;
            cur = 0;
        } else {
            cur++;
        }
    }
    return cur > best ? cur : best;
}

static int file_is_png(const char *path, long *size)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char buf[8];
    FILE *fp = fopen(path, "rb");
    int ok;
    if (!fp)
        return 0;
    ok = fread(buf, 1, 8, fp) == 8 && memcmp(buf, sig, 8) == 0;
    fseek(fp, 0, SEEK_END);
    *size = ftell(fp);
    fclose(fp);
    return ok;
}

/* Number of directory entries whose name contains ".tmp". */
static int leftover_temporaries(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        if (strstr(e->d_name, ".tmp"))
            n++;
    closedir(d);
    return n;
}

static char *join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = malloc(n);
    assert_non_null(p);
    snprintf(p, n, "%s/%s", dir, name);
    return p;
}

/* A 2-D result over Fs x vs with a hand-made SSR grid. */
static lf_scan_result *hand_result(size_t n0, size_t n1, const double *ssr)
{
    lf_model *m = lugre();
    lf_scan_axis ax[2];
    lf_scan_result *r;
    memset(ax, 0, sizeof ax);
    strcpy(ax[0].name, "Fs");
    ax[0].lo = 5e4;
    ax[0].hi = 7e4;
    ax[0].n = n0;
    strcpy(ax[1].name, "vs");
    ax[1].lo = 1e-3;
    ax[1].hi = 1e-2;
    ax[1].n = n1;
    ax[1].log = 1;
    r = lf_scan_result_alloc(m, TRUTH, ax, n1 > 1 ? 2 : 1, NULL);
    assert_non_null(r);
    memcpy(r->ssr, ssr, n0 * r->n1 * sizeof *ssr);
    r->n_samples = 100;
    assert_int_equal(lf_scan_result_minima(r, NULL), LF_OK);
    lf_model_free(m);
    return r;
}

/* ----------------------------------------------------- minima (grids) */

static void test_two_minima_ranked(void **state)
{
    double g[8 * 8];
    lf_scan_minimum *mn = NULL;
    size_t n = 0, i, j;
    (void)state;
    for (i = 0; i < 8; i++)
        for (j = 0; j < 8; j++) {
            double a = (double)((i - 2) * (i - 2) + (j - 2) * (j - 2)) + 5.0;
            double b = (double)((i - 5) * (i - 5) + (j - 5) * (j - 5)) + 1.0;
            g[i * 8 + j] = a < b ? a : b;
        }
    assert_int_equal(lf_scan_minima_find(g, 8, 8, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 2);
    /* the deeper well (at 5,5) first */
    assert_int_equal(mn[0].i, 5);
    assert_int_equal(mn[0].j, 5);
    assert_true(mn[0].ssr == 1.0);
    assert_int_equal(mn[1].i, 2);
    assert_int_equal(mn[1].j, 2);
    assert_true(mn[1].ssr == 5.0);
    assert_false(mn[0].on_edge);
    assert_false(mn[1].on_edge);
    assert_int_equal(mn[0].cells, 1);
    assert_true(isnan(mn[0].value[0]));
    free(mn);
}

static void test_plateau_counted_once(void **state)
{
    double g[6 * 6], line[7] = {5, 3, 1, 1, 1, 4, 6};
    lf_scan_minimum *mn = NULL;
    size_t n = 0, k;
    (void)state;
    for (k = 0; k < 36; k++)
        g[k] = 10.0;
    g[2 * 6 + 2] = g[2 * 6 + 3] = g[3 * 6 + 2] = g[3 * 6 + 3] = 1.0;
    assert_int_equal(lf_scan_minima_find(g, 6, 6, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 1);
    assert_int_equal(mn[0].cells, 4);
    assert_false(mn[0].on_edge);
    assert_true(mn[0].i >= 2 && mn[0].i <= 3 && mn[0].j >= 2 && mn[0].j <= 3);
    free(mn);

    /* a 1-D plateau: reported once, at its middle cell */
    assert_int_equal(lf_scan_minima_find(line, 7, 1, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 1);
    assert_int_equal(mn[0].i, 3);
    assert_int_equal(mn[0].cells, 3);
    assert_false(mn[0].on_edge);
    free(mn);

    /* a flat grid is one plateau touching the edge */
    for (k = 0; k < 36; k++)
        g[k] = 7.0;
    assert_int_equal(lf_scan_minima_find(g, 6, 6, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 1);
    assert_int_equal(mn[0].cells, 36);
    assert_true(mn[0].on_edge);
    free(mn);
}

static void test_edge_minimum_flagged(void **state)
{
    double line[5] = {1.0, 2.0, 3.0, 2.5, 4.0}, g[5 * 4];
    lf_scan_minimum *mn = NULL;
    size_t n = 0, i, j;
    (void)state;
    assert_int_equal(lf_scan_minima_find(line, 5, 1, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 2);
    assert_int_equal(mn[0].i, 0);
    assert_true(mn[0].on_edge);
    assert_int_equal(mn[1].i, 3);
    assert_false(mn[1].on_edge);
    free(mn);

    /* 2-D: a bowl whose bottom lies beyond the last column */
    for (i = 0; i < 5; i++)
        for (j = 0; j < 4; j++)
            g[i * 4 + j] = (double)((i - 2) * (i - 2)) + (double)((j - 5) * (j - 5));
    assert_int_equal(lf_scan_minima_find(g, 5, 4, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 1);
    assert_int_equal(mn[0].i, 2);
    assert_int_equal(mn[0].j, 3);
    assert_true(mn[0].on_edge);
    free(mn);
}

static void test_nan_cells_ignored(void **state)
{
    double g[5 * 5], all[4] = {NAN, NAN, NAN, NAN};
    lf_scan_minimum *mn = NULL;
    size_t n = 0, i, j, k;
    (void)state;
    for (i = 0; i < 5; i++)
        for (j = 0; j < 5; j++)
            g[i * 5 + j] = (double)((i - 2) * (i - 2) + (j - 2) * (j - 2));
    g[2 * 5 + 3] = NAN; /* right next to the minimum */
    g[0 * 5 + 0] = NAN;
    g[4 * 5 + 1] = NAN;
    assert_int_equal(lf_scan_minima_find(g, 5, 5, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 1);
    assert_int_equal(mn[0].i, 2);
    assert_int_equal(mn[0].j, 2);
    for (k = 0; k < n; k++)
        assert_false(isnan(mn[k].ssr));
    free(mn);

    /* nothing valid: no minimum, no error */
    mn = (lf_scan_minimum *)1;
    assert_int_equal(lf_scan_minima_find(all, 2, 2, &mn, &n, NULL), LF_OK);
    assert_int_equal(n, 0);
    assert_null(mn);
}

/* ------------------------------------------------------ axes, parser */

static void test_axis_values(void **state)
{
    lf_scan_axis a;
    lf_model *m = lugre();
    (void)state;
    assert_int_equal(lf_scan_axis_parse("vs=1e-4:1e-1:31:log", m, &a, NULL), LF_OK);
    assert_string_equal(a.name, "vs");
    assert_int_equal(a.n, 31);
    assert_true(a.log);
    assert_true(lf_scan_axis_value(&a, 0) == 1e-4);
    assert_true(lf_scan_axis_value(&a, 30) == 1e-1);
    assert_true(tu_close_rel(lf_scan_axis_value(&a, 10), 1e-3, 1e-12));
    assert_true(isnan(lf_scan_axis_value(&a, 31)));
    assert_int_equal(lf_scan_axis_parse("Fs=4e4:8e4:41", m, &a, NULL), LF_OK);
    assert_false(a.log);
    assert_true(lf_scan_axis_value(&a, 20) == 6e4);
    assert_int_equal(lf_scan_axis_parse("sigma2=0:2e5:5:lin", m, &a, NULL), LF_OK);
    assert_true(lf_scan_axis_value(&a, 1) == 5e4);
    lf_model_free(m);
}

static void test_vary_parser_errors(void **state)
{
    static const struct {
        const char *text, *needle;
    } bad[] = {
        {"Fs", "NAME=LO:HI:N"},
        {"=1:2:3", "name is missing"},
        {"foo=1:2:3", "no parameter 'foo'"},
        {"Fs=8e4:4e4:41", "less than"},
        {"Fs=4e4:4e4:41", "less than"},
        {"Fs=4e4:8e4:1", "between 2 and 10000"},
        {"Fs=4e4:8e4:10001", "between 2 and 10000"},
        {"Fs=4e4:8e4:2.5", "whole number"},
        {"Fs=abc:8e4:41", "not a number"},
        {"Fs=4e4:8e4", "NAME=LO:HI:N"},
        {"Fs=4e4:8e4:41:cubic", "unknown spacing"},
        {"Fs=4e4:8e4:41:log:x", "too many"},
        {"sigma2=0:2e5:11:log", "LO > 0"},
        {"Fs=0:8e4:41", "positive"},
        {"sigma2=-1:2e5:11", "within"},
        {"Fs=4e4:inf:41", "finite"},
    };
    lf_model *m = lugre();
    size_t k;
    (void)state;
    for (k = 0; k < sizeof bad / sizeof *bad; k++) {
        lf_scan_axis a;
        lf_error err;
        lf_error_clear(&err);
        memset(&a, 0x5a, sizeof a);
        assert_int_equal(lf_scan_axis_parse(bad[k].text, m, &a, &err), LF_EUSAGE);
        assert_int_equal(err.status, LF_EUSAGE);
        if (!strstr(err.msg, bad[k].needle) || !strstr(err.msg, bad[k].text))
            fail_msg("'%s': message '%s' lacks '%s'", bad[k].text, err.msg, bad[k].needle);
        assert_int_equal((unsigned char)a.name[0], 0x5a); /* untouched on error */
    }
    assert_int_equal(lf_scan_axis_parse(NULL, m, NULL, NULL), LF_EUSAGE);
    lf_model_free(m);
}

static void test_alloc_errors_and_free(void **state)
{
    lf_model *m = lugre();
    lf_scan_axis ax[2];
    lf_error err;
    (void)state;
    assert_int_equal(lf_scan_axis_parse("Fs=4e4:8e4:5", m, &ax[0], NULL), LF_OK);
    ax[1] = ax[0];
    assert_null(lf_scan_result_alloc(m, TRUTH, ax, 2, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    assert_non_null(strstr(err.msg, "twice"));
    assert_null(lf_scan_result_alloc(m, TRUTH, ax, 3, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    lf_scan_result_free(NULL); /* no-op */
    lf_model_free(m);
}

/* -------------------------------------------------- synthetic scans */

typedef struct {
    size_t calls, last, total;
    size_t cancel_after; /* 0 = never */
} progress_log;

static int progress(void *ctx, size_t done, size_t total)
{
    progress_log *p = ctx;
    assert_true(done >= p->last);
    p->calls++;
    p->last = done;
    p->total = total;
    return p->cancel_after && p->calls > p->cancel_after;
}

static void test_synthetic_fs_vs(void **state)
{
    lf_history *h = synthetic_history(12.0);
    lf_model *m = lugre();
    lf_scan_axis ax[2];
    lf_scan_options opt;
    lf_scan_result *r = NULL;
    progress_log pl = {0, 0, 0, 0};
    lf_error err;
    char *buf = NULL, *line, *js;
    size_t len = 0, k;
    FILE *fp;
    double fs, vs, ssrmax = 0.0;
    (void)state;

    /* truth: Fs = 62000 at index 4 of 9, vs = 3e-3 at index 4 of 9 (log) */
    assert_int_equal(lf_scan_axis_parse("Fs=5.8e4:6.6e4:9", m, &ax[0], NULL), LF_OK);
    assert_int_equal(lf_scan_axis_parse("vs=1e-3:9e-3:9:log", m, &ax[1], NULL), LF_OK);
    lf_scan_default_options(&opt);
    opt.chunk = 10; /* several chunks */
    opt.progress = progress;
    opt.progress_ctx = &pl;
    assert_int_equal(lf_scan_run(m, TRUTH, h, ax, 2, &opt, &r, &err), LF_OK);
    assert_non_null(r);
    assert_int_equal(r->n0, 9);
    assert_int_equal(r->n1, 9);
    assert_int_equal(r->n_samples, h->n);
    assert_int_equal(pl.total, 81);
    assert_int_equal(pl.last, 81);
    assert_int_equal(pl.calls, 1 + 9); /* done = 0, then 9 chunks */
    assert_true(r->n_minima >= 1);
    assert_int_equal(r->minima[0].i, 4);
    assert_int_equal(r->minima[0].j, 4);
    assert_false(r->minima[0].on_edge);
    for (k = 0; k < 81; k++)
        if (r->ssr[k] > ssrmax)
            ssrmax = r->ssr[k];
    assert_true(r->minima[0].ssr < 1e-12 * ssrmax);
    assert_true(sqrt(r->minima[0].ssr / (double)r->n_samples) < 1e-3); /* [N] */
    assert_true(r->minima[0].value[0] == 6.2e4);
    assert_true(tu_close_rel(r->minima[0].value[1], 3e-3, 1e-12));
    for (k = 1; k < r->n_minima; k++)
        assert_true(r->minima[k - 1].ssr <= r->minima[k].ssr);

    /* the terminal map marks it '1' and fits 80 columns; the table lists it */
    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_map(fp, r, 0, LF_REPORT_SCALE_AUTO, NULL), LF_OK);
    assert_int_equal(lf_report_minima_table(fp, r, 0, NULL), LF_OK);
    fclose(fp);
    assert_true(max_line_length(buf) <= 80);
    assert_non_null(strstr(buf, "Fs [N]"));
    assert_non_null(strstr(buf, "vs [m/s]"));
    assert_non_null(strstr(buf, "SSR [N^2]"));
    line = strstr(buf, "\n   1  ");
    assert_non_null(line);
    assert_true(sscanf(line, " 1 %lf %lf", &fs, &vs) == 2);
    assert_true(fs == 6.2e4);
    assert_true(tu_close_rel(vs, 3e-3, 1e-5));
    {
        /* the '1' of the map sits in the middle row and column */
        const char *row = NULL, *p = buf;
        size_t rowno = 0, hit_row = 0, hit_col = 0, nrows = 0;
        while (*p) {
            const char *eol = strchr(p, '\n');
            const char *bar = strchr(p, '|');
            if (!eol)
                break;
            if (bar && bar < eol && strchr(bar + 1, '|') && strchr(bar + 1, '|') < eol) {
                const char *one = memchr(bar + 1, '1', (size_t)(eol - bar - 1));
                if (one) {
                    row = p;
                    hit_row = rowno;
                    hit_col = (size_t)(one - bar - 1);
                }
                rowno++;
                nrows++;
            }
            p = eol + 1;
        }
        assert_non_null(row);
        /* 9 grid rows shown in nrows display rows, 9 columns in 66 or so */
        assert_true(hit_row * 9 / nrows == 4);
        assert_true(hit_col > 0);
    }
    free(buf);

    /* JSON: minima[0] is the truth */
    buf = NULL;
    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_json(fp, r, NULL), LF_OK);
    fclose(fp);
    assert_non_null(strstr(buf, "{\"grid\": {"));
    assert_non_null(strstr(buf, "\"ssr\": [["));
    js = strstr(buf, "\"minima\": [{\"Fs\": ");
    assert_non_null(js);
    fs = strtod(js + strlen("\"minima\": [{\"Fs\": "), NULL);
    assert_true(fs == 6.2e4);
    js = strstr(js, "\"vs\": ");
    assert_non_null(js);
    vs = strtod(js + 6, NULL);
    assert_true(tu_close_rel(vs, 3e-3, 1e-12));
    assert_int_equal(count_char(buf, '{'), count_char(buf, '}'));
    assert_int_equal(count_char(buf, '['), count_char(buf, ']'));
    assert_null(strstr(buf, "nan"));
    free(buf);

    /* cancelling through the progress callback */
    lf_scan_result_free(r);
    r = NULL;
    pl.calls = pl.last = 0;
    pl.cancel_after = 3;
    assert_int_equal(lf_scan_run(m, TRUTH, h, ax, 2, &opt, &r, &err), LF_EINTERNAL);
    assert_null(r);
    assert_non_null(strstr(err.msg, "cancelled"));

    lf_history_free(h);
    lf_model_free(m);
}

static void test_synthetic_sigma2(void **state)
{
    lf_history *h = synthetic_history(10.0);
    lf_model *m = lugre();
    lf_scan_axis ax;
    lf_scan_result *r = NULL;
    char *buf = NULL;
    size_t len = 0;
    FILE *fp;
    (void)state;
    /* truth 1.75e5 is index 5 of 11 */
    assert_int_equal(lf_scan_axis_parse("sigma2=1.5e5:2e5:11", m, &ax, NULL), LF_OK);
    assert_int_equal(lf_scan_run(m, TRUTH, h, &ax, 1, NULL, &r, NULL), LF_OK);
    assert_int_equal(r->ndim, 1);
    assert_int_equal(r->n1, 1);
    assert_int_equal(r->n_minima, 1);
    assert_int_equal(r->minima[0].i, 5);
    assert_true(r->minima[0].value[0] == 1.75e5);
    assert_true(isnan(r->minima[0].value[1]));
    assert_true(r->minima[0].ssr < 1e-6);
    assert_false(r->minima[0].on_edge);
    /* SSR grows away from the truth on both sides */
    assert_true(r->ssr[0] > r->ssr[4] && r->ssr[10] > r->ssr[6]);

    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_text(fp, r, 80, LF_REPORT_SCALE_AUTO, NULL), LF_OK);
    assert_int_equal(lf_report_minima_table(fp, r, 0, NULL), LF_OK);
    fclose(fp);
    assert_true(max_line_length(buf) <= 80);
    assert_non_null(strstr(buf, "sigma2 [N.s/m]"));
    assert_int_equal(count_char(buf, '1') > 0, 1);
    assert_non_null(strstr(buf, "175000"));
    free(buf);

    buf = NULL;
    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_json(fp, r, NULL), LF_OK);
    fclose(fp);
    {
        json_error_t je;
        json_t *doc = json_loads(buf, 0, &je), *mins, *m0, *ssr;
        if (!doc)
            fail_msg("surface --json does not parse: %s (line %d)", je.text, je.line);
        mins = json_object_get(doc, "minima");
        assert_true(json_is_array(mins) && json_array_size(mins) == 1);
        m0 = json_array_get(mins, 0);
        assert_true(json_number_value(json_object_get(m0, "sigma2")) == 1.75e5);
        assert_true(json_is_number(json_object_get(m0, "ssr")));
        assert_true(json_number_value(json_object_get(m0, "ssr")) < 1e-6);
        ssr = json_object_get(doc, "ssr");
        assert_true(json_is_array(ssr) && json_array_size(ssr) == 11);
        assert_true(json_is_array(json_array_get(ssr, 0)) &&
                    json_array_size(json_array_get(ssr, 0)) == 1);
        assert_null(json_object_get(json_object_get(doc, "grid"), "y"));
        assert_non_null(json_object_get(json_object_get(doc, "grid"), "x"));
        json_decref(doc);
    }
    free(buf);

    /* a map needs 2-D */
    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_map(fp, r, 80, LF_REPORT_SCALE_AUTO, NULL), LF_EUSAGE);
    fclose(fp);
    free(buf);

    lf_scan_result_free(r);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_no_force_and_invalid_grid(void **state)
{
    lf_history *h = synthetic_history(2.0);
    lf_model *m = lugre();
    lf_scan_axis ax;
    lf_scan_result *r = NULL;
    lf_error err;
    double base[LF_P_NBASE];
    double *f;
    (void)state;
    assert_int_equal(lf_scan_axis_parse("sigma2=1e5:2e5:3", m, &ax, NULL), LF_OK);
    /* every grid point invalid: the base has a negative Fc */
    memcpy(base, TRUTH, sizeof base);
    base[LF_P_FC] = -1.0;
    assert_int_equal(lf_scan_run(m, base, h, &ax, 1, NULL, &r, &err), LF_EDATA);
    assert_null(r);
    assert_non_null(strstr(err.msg, "Fc"));
    /* no force channel */
    f = h->f;
    h->f = NULL;
    assert_int_equal(lf_scan_run(m, TRUTH, h, &ax, 1, NULL, &r, &err), LF_EDATA);
    h->f = f;
    lf_history_free(h);
    lf_model_free(m);
}

/* ------------------------------------------------------ report files */

static void test_map_of_hand_grid(void **state)
{
    double g[30 * 20];
    lf_scan_result *r;
    char *buf = NULL;
    size_t len = 0, i, j;
    FILE *fp;
    (void)state;
    for (i = 0; i < 30; i++)
        for (j = 0; j < 20; j++) {
            double a = pow((double)i - 7.0, 2) + pow((double)j - 5.0, 2) + 2.0;
            double b = pow((double)i - 22.0, 2) + pow((double)j - 14.0, 2) + 1.0;
            g[i * 20 + j] = 1e3 * (a < b ? a : b);
        }
    g[29 * 20 + 0] = NAN;
    r = hand_result(30, 20, g);
    assert_int_equal(r->n_minima, 2);
    assert_int_equal(r->minima[0].i, 22);
    assert_int_equal(r->minima[0].j, 14);
    assert_true(r->minima[0].value[0] == lf_scan_axis_value(&r->axis[0], 22));
    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_map(fp, r, 80, LF_REPORT_SCALE_AUTO, NULL), LF_OK);
    assert_int_equal(lf_report_minima_table(fp, r, 0, NULL), LF_OK);
    fclose(fp);
    assert_true(max_line_length(buf) <= 80);
    assert_int_equal(count_char(buf, '2') >= 1, 1);
    assert_non_null(strstr(buf, "x marks invalid"));
    assert_non_null(strstr(buf, "2 local minima"));
    free(buf);

    /* a narrower map stays within its width */
    buf = NULL;
    fp = mem_stream(&buf, &len);
    assert_int_equal(lf_report_surface_map(fp, r, 50, LF_REPORT_SCALE_LINEAR, NULL), LF_OK);
    fclose(fp);
    assert_true(max_line_length(buf) <= 50);
    assert_non_null(strstr(buf, "linear scale"));
    free(buf);
    lf_scan_result_free(r);
}

static void test_csv_and_png(void **state)
{
    const char *dir = tu_tmpdir();
    lf_history *h = synthetic_history(8.0);
    lf_model *m = lugre();
    lf_scan_axis ax[2];
    lf_scan_result *r2 = NULL, *r1 = NULL;
    lf_error err;
    char *csv = join(dir, "fs-vs.csv"), *png2 = join(dir, "fs-vs.png");
    char *png1 = join(dir, "vs.png"), *pngr = join(dir, "replay.png");
    char *capture = join(dir, "captured.txt");
    char line[256];
    double *force;
    long size = 0;
    size_t rows = 0;
    FILE *fp;
    int saved_out, saved_err, fd;
    struct stat st;
    (void)state;

    assert_int_equal(lf_scan_axis_parse("Fs=5.5e4:7e4:31", m, &ax[0], NULL), LF_OK);
    assert_int_equal(lf_scan_axis_parse("vs=5e-4:3e-2:25:log", m, &ax[1], NULL), LF_OK);
    assert_int_equal(lf_scan_run(m, TRUTH, h, ax, 2, NULL, &r2, NULL), LF_OK);
    assert_int_equal(lf_scan_run(m, TRUTH, h, &ax[1], 1, NULL, &r1, NULL), LF_OK);

    /* CSV */
    assert_int_equal(lf_report_surface_csv_write(csv, r2, NULL), LF_OK);
    fp = fopen(csv, "r");
    assert_non_null(fp);
    assert_non_null(fgets(line, sizeof line, fp));
    assert_string_equal(line, "Fs [N],vs [m/s],ssr [N^2]\n");
    while (fgets(line, sizeof line, fp))
        rows++;
    fclose(fp);
    assert_int_equal(rows, 31 * 25);
    assert_int_equal(lf_report_surface_csv_write("/nonexistent-dir/x.csv", r2, &err),
                     LF_ECANTCREAT);

    /* PNGs, with stdout and stderr captured to prove PLplot is silent */
    force = malloc(h->n * sizeof *force);
    assert_non_null(force);
    {
        double p[LF_P_NBASE];
        memcpy(p, TRUTH, sizeof p);
        p[LF_P_FS] = 6.0e4; /* a visible misfit */
        p[LF_P_SIGMA2] = 1.6e5;
        assert_int_equal(lf_replay(m, p, h, force, NULL, NULL), LF_OK);
    }
    fflush(stdout);
    fflush(stderr);
    fd = open(capture, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    assert_true(fd >= 0);
    saved_out = dup(STDOUT_FILENO);
    saved_err = dup(STDERR_FILENO);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    close(fd);
    {
        int a = lf_plot_surface(png2, r2, NULL, NULL);
        int b = lf_plot_surface(png1, r1, NULL, NULL);
        int c = lf_plot_replay(pngr, h, force, NULL, NULL);
        int d = lf_plot_surface("/nonexistent-dir/x.png", r2, NULL, &err);
        fflush(stdout);
        fflush(stderr);
        dup2(saved_out, STDOUT_FILENO);
        dup2(saved_err, STDERR_FILENO);
        close(saved_out);
        close(saved_err);
        assert_int_equal(a, LF_OK);
        assert_int_equal(b, LF_OK);
        assert_int_equal(c, LF_OK);
        assert_int_equal(d, LF_ECANTCREAT);
    }
    assert_int_equal(stat(capture, &st), 0);
    if (st.st_size != 0)
        fail_msg("PLplot printed %ld bytes (see %s)", (long)st.st_size, capture);
    assert_true(file_is_png(png2, &size));
    assert_true(size > 20000 && size < 5000000);
    assert_true(file_is_png(png1, &size));
    assert_true(size > 10000 && size < 5000000);
    assert_true(file_is_png(pngr, &size));
    assert_true(size > 20000 && size < 5000000);
    assert_int_equal(leftover_temporaries(dir), 0);
    printf("# figures in %s\n", dir);

    free(force);
    free(csv);
    free(png1);
    free(png2);
    free(pngr);
    free(capture);
    lf_scan_result_free(r1);
    lf_scan_result_free(r2);
    lf_history_free(h);
    lf_model_free(m);
}

/* ---------------------------------------------------------- N-D grids */

/* A 3- to 5-D result over (a selection of) sigma0, sigma1, sigma2, Fs, vs. */
static lf_scan_result *nd_result(size_t nd, const size_t *shape)
{
    static const char *const names[5] = {"sigma0", "sigma1", "sigma2", "Fs", "vs"};
    static const double lo[5] = {1e9, 0.0, 1.5e5, 5.5e4, 1e-3}, hi[5] = {2e9, 4e5, 2e5, 7e4, 1e-2};
    lf_model *m = lugre();
    lf_scan_axis ax[5];
    lf_scan_result *r;
    size_t k;
    memset(ax, 0, sizeof ax);
    for (k = 0; k < nd; k++) {
        strcpy(ax[k].name, names[k]);
        ax[k].lo = lo[k];
        ax[k].hi = hi[k];
        ax[k].n = shape[k];
    }
    r = lf_scan_result_alloc(m, TRUTH, ax, nd, NULL);
    assert_non_null(r);
    lf_model_free(m);
    return r;
}

/* the brute-force local minima of a grid of distinct values: cells none
 * of whose 3^nd − 1 neighbours is smaller */
static size_t brute_minima(const lf_scan_result *r, size_t *cells)
{
    size_t c, nm = 0, nb = 1, d;
    for (d = 0; d < r->ndim; d++)
        nb *= 3;
    for (c = 0; c < r->ncell; c++) {
        size_t idx[5], o;
        int min = !isnan(r->ssr[c]);
        lf_scan_cell_index(r, c, idx);
        for (o = 0; o < nb && min; o++) {
            size_t oo = o, cell = 0;
            int ok = 1;
            for (d = 0; d < r->ndim; d++) {
                long q = (long)idx[d] + (long)(oo % 3) - 1;
                oo /= 3;
                if (q < 0 || q >= (long)r->shape[d])
                    ok = 0;
                cell = cell * r->shape[d] + (size_t)(q < 0 ? 0 : q);
            }
            if (ok && cell != c && !isnan(r->ssr[cell]) && r->ssr[cell] < r->ssr[c])
                min = 0;
        }
        if (min)
            cells[nm++] = c;
    }
    return nm;
}

static void test_nd_minima_and_projections(void **state)
{
    static const size_t shapes[3][5] = {{5, 4, 6}, {3, 4, 3, 5}, {3, 3, 4, 3, 4}};
    size_t t;
    unsigned long long seed = 12345;
    (void)state;
    for (t = 0; t < 3; t++) {
        lf_scan_result *r = nd_result(t + 3, shapes[t]);
        size_t c, k, nbr, *cells = malloc(r->ncell * sizeof *cells), a, b;
        for (c = 0; c < r->ncell; c++) { /* distinct values, a few NaN */
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            r->ssr[c] = (double)(seed >> 11) / 9007199254740992.0 + (double)c * 1e-12;
            if (c % 37 == 5)
                r->ssr[c] = NAN;
        }
        assert_int_equal(lf_scan_result_minima(r, NULL), LF_OK);
        nbr = brute_minima(r, cells);
        assert_int_equal(r->n_minima, nbr);
        for (k = 0; k < r->n_minima; k++) {
            int found = 0;
            for (c = 0; c < nbr; c++)
                found |= cells[c] == r->minima[k].cell;
            assert_true(found);
            assert_true(r->ssr[r->minima[k].cell] == r->minima[k].ssr);
            if (k)
                assert_true(r->minima[k - 1].ssr <= r->minima[k].ssr);
        }
        /* projections: the minimum over the hidden axes, and where it is */
        for (a = 0; a < r->ndim; a++)
            for (b = a; b < r->ndim; b++) {
                lf_scan_result *p = lf_scan_project(r, a, b == a ? -1 : (int)b, NULL);
                size_t q;
                assert_non_null(p);
                for (q = 0; q < p->ncell; q++) {
                    double best = NAN;
                    for (c = 0; c < r->ncell; c++) {
                        size_t idx[5], o;
                        lf_scan_cell_index(r, c, idx);
                        o = b == a ? idx[a] : idx[a] * r->shape[b] + idx[b];
                        if (o == q && !isnan(r->ssr[c]) && (isnan(best) || r->ssr[c] < best))
                            best = r->ssr[c];
                    }
                    assert_true(p->ssr[q] == best);
                    assert_true(r->ssr[p->argmin[q]] == best);
                }
                assert_true(p->n_minima >= 1);
                lf_scan_result_free(p);
            }
        free(cells);
        lf_scan_result_free(r);
    }
}

static void test_nd_plateau_counted_once(void **state)
{
    const size_t shape[3] = {5, 5, 5};
    lf_scan_result *r = nd_result(3, shape);
    size_t c;
    (void)state;
    for (c = 0; c < r->ncell; c++) {
        size_t idx[3];
        lf_scan_cell_index(r, c, idx);
        r->ssr[c] = (double)(idx[0] * idx[0] + idx[1] + idx[2]) + 1.0;
        if (idx[0] >= 1 && idx[0] <= 3 && idx[1] == 2 && idx[2] == 2)
            r->ssr[c] = 0.5; /* a plateau of three cells inside the grid */
    }
    assert_int_equal(lf_scan_result_minima(r, NULL), LF_OK);
    assert_int_equal(r->n_minima, 2);
    assert_true(r->minima[0].ssr == 0.5);
    assert_int_equal(r->minima[0].cells, 3);
    assert_false(r->minima[0].on_edge);
    assert_int_equal(r->minima[0].idx[0], 2); /* the plateau's middle cell */
    assert_true(r->minima[1].on_edge);        /* the corner (0, 0, 0) */
    assert_int_equal(r->minima[1].cell, 0);
    lf_scan_result_free(r);
}

/* The evaluation order puts sigma1 and sigma2 innermost; any split of it
 * into ranges, stored, gives lf_scan_evaluate's grid bit for bit. */
static void test_ranges_and_order(void **state)
{
    const size_t shape[4] = {3, 4, 3, 4};
    lf_history *h = synthetic_history(4.0);
    lf_scan_result *r = nd_result(4, shape), *r2 = nd_result(4, shape);
    unsigned char *seen = calloc(r->ncell, 1);
    size_t e, first, cnt;
    double *buf = malloc(r->ncell * sizeof *buf);
    (void)state;
    for (e = 0; e < r->ncell; e++) {
        size_t c = lf_scan_cell_of(r, e);
        assert_true(c < r->ncell);
        assert_false(seen[c]);
        seen[c] = 1;
    }
    /* the fastest axes of the order are sigma1 and sigma2 (axes 1 and 2) */
    assert_int_equal(r->order[2], 1);
    assert_int_equal(r->order[3], 2);
    assert_int_equal(lf_scan_chunk(r, NULL) % (4 * 3), 0);
    assert_int_equal(lf_scan_evaluate(r, h, NULL, NULL), LF_OK);
    for (first = 0; first < r2->ncell; first += cnt) {
        cnt = 1 + first % 17;
        if (cnt > r2->ncell - first)
            cnt = r2->ncell - first;
        assert_int_equal(lf_scan_evaluate_range(r2, h, first, cnt, NULL, buf, NULL), LF_OK);
        lf_scan_result_store(r2, first, cnt, buf);
    }
    assert_int_equal(lf_scan_finish(r2, h, NULL), LF_OK);
    assert_memory_equal(r->ssr, r2->ssr, r->ncell * sizeof *r->ssr);
    assert_int_equal(r->n_minima, r2->n_minima);
    free(seen);
    free(buf);
    lf_scan_result_free(r);
    lf_scan_result_free(r2);
    lf_history_free(h);
}

static void test_checkpoint_resume(void **state)
{
    const size_t shape[3] = {4, 3, 5};
    lf_history *h = synthetic_history(3.0);
    lf_scan_result *r = nd_result(3, shape), *r2 = nd_result(3, shape), *r3;
    const char *dir = tu_tmpdir();
    char *path = join(dir, "ck.partial");
    lf_scan_checkpoint *ck;
    size_t done = 99, half;
    double *buf = malloc(r->ncell * sizeof *buf);
    lf_error err;
    FILE *fp;
    (void)state;
    assert_int_equal(lf_scan_evaluate(r, h, NULL, NULL), LF_OK);
    /* a first run stops half-way, with half a value at the end */
    ck = lf_scan_checkpoint_open(path, r2, h, 0, &done, NULL);
    assert_non_null(ck);
    assert_int_equal(done, 0);
    half = r->ncell / 2;
    assert_int_equal(lf_scan_evaluate_range(r2, h, 0, half, NULL, buf, NULL), LF_OK);
    assert_int_equal(lf_scan_checkpoint_append(ck, buf, half, NULL), LF_OK);
    lf_scan_checkpoint_close(ck, 0);
    fp = fopen(path, "ab");
    fwrite("abc", 1, 3, fp);
    fclose(fp);
    /* the second resumes from it */
    lf_scan_result_free(r2);
    r2 = nd_result(3, shape);
    ck = lf_scan_checkpoint_open(path, r2, h, 0, &done, NULL);
    assert_non_null(ck);
    assert_int_equal(done, half);
    assert_int_equal(lf_scan_evaluate_range(r2, h, half, r->ncell - half, NULL, buf, NULL),
                     LF_OK);
    lf_scan_result_store(r2, half, r->ncell - half, buf);
    assert_int_equal(lf_scan_checkpoint_append(ck, buf, r->ncell - half, NULL), LF_OK);
    lf_scan_checkpoint_close(ck, 0);
    assert_int_equal(lf_scan_finish(r2, h, NULL), LF_OK);
    assert_memory_equal(r->ssr, r2->ssr, r->ncell * sizeof *r->ssr);
    /* another scan (another held value) is refused; --restart replaces it */
    r3 = nd_result(3, shape);
    r3->base[LF_P_FC] *= 1.01;
    lf_error_clear(&err);
    assert_null(lf_scan_checkpoint_open(path, r3, h, 0, &done, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    assert_non_null(strstr(err.msg, "another scan"));
    ck = lf_scan_checkpoint_open(path, r3, h, 1, &done, NULL);
    assert_non_null(ck);
    assert_int_equal(done, 0);
    lf_scan_checkpoint_close(ck, 1);
    assert_int_equal(access(path, F_OK), -1);
    free(buf);
    free(path);
    lf_scan_result_free(r);
    lf_scan_result_free(r2);
    lf_scan_result_free(r3);
    lf_history_free(h);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_minima_ranked),
        cmocka_unit_test(test_plateau_counted_once),
        cmocka_unit_test(test_edge_minimum_flagged),
        cmocka_unit_test(test_nan_cells_ignored),
        cmocka_unit_test(test_axis_values),
        cmocka_unit_test(test_vary_parser_errors),
        cmocka_unit_test(test_alloc_errors_and_free),
        cmocka_unit_test(test_synthetic_fs_vs),
        cmocka_unit_test(test_synthetic_sigma2),
        cmocka_unit_test(test_no_force_and_invalid_grid),
        cmocka_unit_test(test_map_of_hand_grid),
        cmocka_unit_test(test_csv_and_png),
        cmocka_unit_test(test_nd_minima_and_projections),
        cmocka_unit_test(test_nd_plateau_counted_once),
        cmocka_unit_test(test_ranges_and_order),
        cmocka_unit_test(test_checkpoint_resume),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

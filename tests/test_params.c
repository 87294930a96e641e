/* Parameter sets: JSON round trips, unknown keys kept, units checked,
 * errors with positions, atomic writes. */
#include "testutil.h"

#include <dirent.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "lugrefit/params.h"

static const char *GOOD =
    "{\n"
    "  \"format\": \"lugrefit-params/1\",\n"
    "  \"model\": \"lugre\",\n"
    "  \"comment\": {\"lab\": \"Taylor\", \"run\": 7},\n"
    "  \"parameters\": {\n"
    "    \"sigma0\": {\"value\": 1.5762e9, \"unit\": \"N/m\", \"note\": \"keep me\"},\n"
    "    \"sigma1\": {\"value\": 2.0e5, \"unit\": \"N*s/m\"},\n"
    "    \"sigma2\": {\"value\": 175130.1234567891, \"unit\": \"N.s/m\"},\n"
    "    \"Fc\": {\"value\": 53240},\n"
    "    \"Fs\": {\"value\": 62275, \"unit\": \"N\", \"stderr\": 12.5, \"ci95\": [62250, 62300],\n"
    "           \"identifiable\": true, \"fixed\": false},\n"
    "    \"vs\": {\"value\": 0.003048, \"unit\": \"m/s\", \"identifiable\": false}\n"
    "  }\n"
    "}\n";

static void test_read_values_and_flags(void **state)
{
    lf_error err;
    lf_paramset *ps = lf_paramset_parse(GOOD, "good.json", &err);
    double v;
    (void)state;
    assert_non_null(ps);
    assert_string_equal(ps->model->name, "lugre");
    assert_int_equal(ps->model->np, LF_P_NBASE);
    assert_true(ps->value[LF_P_SIGMA0] == 1.5762e9);
    assert_true(ps->value[LF_P_SIGMA2] == 175130.1234567891);
    assert_true(ps->stderr_[LF_P_FS] == 12.5);
    assert_true(ps->ci_lo[LF_P_FS] == 62250 && ps->ci_hi[LF_P_FS] == 62300);
    assert_int_equal(ps->identifiable[LF_P_FS], 1);
    assert_int_equal(ps->identifiable[LF_P_VS], 0);
    assert_int_equal(ps->identifiable[LF_P_FC], -1);
    assert_true(isnan(ps->stderr_[LF_P_FC]));
    assert_int_equal(lf_paramset_get(ps, "vs", &v, NULL), LF_OK);
    assert_true(v == 0.003048);
    assert_int_equal(lf_paramset_get(ps, "nope", &v, &err), LF_EUSAGE);
    lf_paramset_free(ps);
}

static void test_round_trip_exact_and_unknown_keys_kept(void **state)
{
    const char *dir = tu_tmpdir();
    char path[4096];
    lf_error err;
    lf_paramset *ps = lf_paramset_parse(GOOD, "good.json", &err), *back;
    char *text;
    size_t i;
    (void)state;
    assert_non_null(ps);
    ps->value[LF_P_VS] = 0.1 + 0.2; /* not representable in few digits */
    ps->stderr_[LF_P_SIGMA0] = 2.1e7;
    ps->fixed[LF_P_SIGMA1] = 1;
    ps->fit.present = 1;
    ps->fit.n = 12000;
    ps->fit.rms = 302.1;
    snprintf(ps->fit.method, sizeof ps->fit.method, "grid+ceres");
    assert_int_equal(lf_paramset_add_data(ps, "datasets/x.csv", "abc123", 12000, NULL), LF_OK);
    snprintf(path, sizeof path, "%s/p.json", dir);
    assert_int_equal(lf_paramset_write(ps, path, &err), LF_OK);
    back = lf_paramset_read(path, &err);
    assert_non_null(back);
    for (i = 0; i < LF_P_NBASE; i++)
        assert_true(back->value[i] == ps->value[i]); /* bit-exact */
    assert_true(back->stderr_[LF_P_SIGMA0] == 2.1e7);
    assert_int_equal(back->fixed[LF_P_SIGMA1], 1);
    assert_int_equal(back->fit.present, 1);
    assert_int_equal(back->fit.n, 12000);
    assert_string_equal(back->fit.method, "grid+ceres");
    assert_int_equal(back->ndata, 1);
    assert_string_equal(back->data[0].path, "datasets/x.csv");
    text = lf_paramset_dump(back, NULL);
    assert_non_null(text);
    assert_non_null(strstr(text, "\"keep me\""));
    assert_non_null(strstr(text, "\"lab\": \"Taylor\""));
    assert_non_null(strstr(text, "\"unit\": \"N.s/m\""));
    assert_non_null(strstr(text, "\"tool\""));
    free(text);
    lf_paramset_free(ps);
    lf_paramset_free(back);
}

static void expect_error(const char *text, int status, const char *needle)
{
    lf_error err;
    lf_paramset *ps = lf_paramset_parse(text, "bad.json", &err);
    assert_null(ps);
    assert_int_equal(err.status, status);
    if (!strstr(err.msg, needle))
        fail_msg("message '%s' lacks '%s'", err.msg, needle);
    assert_non_null(strstr(err.msg, "bad.json"));
}

static char *replace(const char *s, const char *from, const char *to)
{
    const char *p = strstr(s, from);
    size_t n = strlen(s) - strlen(from) + strlen(to) + 1;
    char *out = malloc(n);
    assert_non_null(p);
    snprintf(out, n, "%.*s%s%s", (int)(p - s), s, to, p + strlen(from));
    return out;
}

/* GOOD with `from` replaced by `to` is refused with status and needle. */
static void expect_replaced(const char *from, const char *to, int status, const char *needle)
{
    char *t = replace(GOOD, from, to);
    expect_error(t, status, needle);
    free(t);
}

static void test_errors(void **state)
{
    (void)state;
    expect_error("{\"format\": \"lugrefit-params/1\",\n \"model\": \"lugre\",\n \"parameters\": {,}}",
                 LF_EDATA, "bad.json:3:");
    expect_replaced("\"N/m\", \"note\"", "\"kN/m\", \"note\"", LF_EDATA, "sigma0");
    expect_replaced("\"vs\": {\"value\": 0.003048", "\"vx\": {\"value\": 0.003048", LF_EDATA,
                    "parameters.vs is missing");
    expect_replaced("lugrefit-params/1", "lugrefit-params/9", LF_EDATA, "format");
    expect_replaced("\"value\": 53240", "\"value\": -5", LF_EDATA, "Fc");
    expect_replaced("\"value\": 53240", "\"value\": \"big\"", LF_EDATA, "Fc.value");
    expect_replaced("\"model\": \"lugre\"", "\"model\": \"coulomb\"", LF_EDATA, "coulomb");
}

/* GOOD with `extra` (a JSON fragment with a leading comma) before the
 * closing brace. */
static char *good_with(const char *extra)
{
    size_t n = strlen(GOOD), m = strlen(extra);
    char *t = malloc(n + m + 1);
    const char *close = strrchr(GOOD, '}');
    assert_non_null(t);
    memcpy(t, GOOD, (size_t)(close - GOOD));
    memcpy(t + (close - GOOD), extra, m);
    strcpy(t + (close - GOOD) + m, close);
    return t;
}

/* Issue 13: counts are whole numbers 0..2^53 (a (size_t) cast of 1e20 was
 * undefined behaviour, and read -> write -> read was not a fixed point);
 * known keys of the wrong type are refused with their name. */
static void test_counts_and_types(void **state)
{
    static const struct {
        const char *extra, *needle;
    } bad[] = {
        {", \"fit\": {\"n\": 1e20}", "fit.n = 1e+20 is not a count"},
        {", \"fit\": {\"n\": 18446744073709551616.0}", "fit.n"},
        {", \"fit\": {\"n\": -3}", "fit.n = -3 is not a count"},
        {", \"fit\": {\"n\": 2.5}", "fit.n = 2.5 is not a count"},
        {", \"fit\": {\"evaluations\": 1e300}", "fit.evaluations"},
        {", \"fit\": {\"rms\": \"low\"}", "fit.rms must be a number"},
        {", \"fit\": {\"method\": 7}", "fit.method must be a string"},
        {", \"fit\": [1, 2]", "\"fit\" must be an object"},
        {", \"data\": [{\"path\": \"x.csv\", \"samples\": 1e19}]", "data[0].samples"},
        {", \"data\": [{\"path\": \"x.csv\"}, {\"samples\": 3}]", "data[1] must be an object"},
        {", \"data\": [{\"path\": \"x.csv\", \"sha256\": \"zz\"}]", "data[0].sha256"},
        {", \"data\": {\"path\": \"x.csv\"}", "\"data\" must be an array"},
    };
    size_t k;
    (void)state;
    for (k = 0; k < sizeof bad / sizeof *bad; k++) {
        char *t = good_with(bad[k].extra);
        expect_error(t, LF_EDATA, bad[k].needle);
        free(t);
    }
    expect_replaced("\"stderr\": 12.5", "\"stderr\": \"small\"", LF_EDATA,
                    "parameters.Fs.stderr must be a number");
    expect_replaced("\"ci95\": [62250, 62300]", "\"ci95\": [62250]", LF_EDATA,
                    "parameters.Fs.ci95");
    expect_replaced("\"identifiable\": true", "\"identifiable\": 1", LF_EDATA,
                    "parameters.Fs.identifiable must be true or false");
}

/* read -> write -> read is a fixed point at the largest accepted counts,
 * with null statistics (written for non-finite ones) and a method string
 * longer than the field, cut at a character boundary. */
static void test_fixed_point(void **state)
{
    lf_error err;
    char *t = good_with(", \"fit\": {\"n\": 9007199254740992, \"evaluations\": 9007199254740992.0,"
                        " \"rel_rms\": null, \"aic\": null, \"method\": \"\xc3\xa9\xc3\xa9"
                        "\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9"
                        "\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9"
                        "\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9"
                        "\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9\"},"
                        " \"data\": [{\"path\": \"a.csv\", \"samples\": 9007199254740992}]");
    lf_paramset *a = lf_paramset_parse(t, "fp.json", &err), *b, *c;
    char *ta, *tb, *tc;
    (void)state;
    if (!a)
        fail_msg("%s", err.msg);
    assert_true(a->fit.n == (size_t)9007199254740992ULL);
    assert_true(isnan(a->fit.rel_rms) && isnan(a->fit.aic));
    assert_true(strlen(a->fit.method) == 62); /* 31 two-byte characters fit in 63 bytes */
    ta = lf_paramset_dump(a, &err);
    assert_non_null(ta);
    assert_null(strstr(ta, "nan"));
    b = lf_paramset_parse(ta, "fp2.json", &err);
    assert_non_null(b);
    tb = lf_paramset_dump(b, &err);
    c = lf_paramset_parse(tb, "fp3.json", &err);
    assert_non_null(c);
    tc = lf_paramset_dump(c, &err);
    assert_string_equal(ta, tb);
    assert_string_equal(tb, tc);
    assert_true(b->fit.n == a->fit.n && b->fit.evaluations == a->fit.evaluations);
    assert_true(b->data[0].samples == a->data[0].samples);
    free(t);
    free(ta);
    free(tb);
    free(tc);
    lf_paramset_free(a);
    lf_paramset_free(b);
    lf_paramset_free(c);
}

/* GOOD with `from` replaced by `to` must be refused with a message that
 * holds no control character and contains `needle`. */
static void expect_escaped(const char *from, const char *to, const char *needle)
{
    lf_error err;
    char *t = replace(GOOD, from, to);
    const char *c;
    assert_null(lf_paramset_parse(t, "bad.json", &err));
    for (c = err.msg; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7f)
            fail_msg("control character 0x%02x in '%s'", (unsigned char)*c, err.msg);
    if (!strstr(err.msg, needle))
        fail_msg("message '%s' lacks '%s'", err.msg, needle);
    free(t);
}

/* Strings from the file are echoed escaped: no newline or terminal escape
 * sequence reaches the one-line message. */
static void test_messages_escaped(void **state)
{
    (void)state;
    expect_escaped("lugrefit-params/1", "x\\n\\u001b[2Jlugrefit: fake\\u009b",
                   "x\\n\\x1b[2Jlugrefit: fake\\u009b");
    expect_escaped("\"model\": \"lugre\"", "\"model\": \"lugre+\\u001b]0;owned\\u0007\"",
                   "\\x1b]0;owned\\x07");
    expect_escaped("\"unit\": \"N/m\"", "\"unit\": \"N/m\\r\\nlugrefit: ok\"",
                   "N/m\\r\\nlugrefit: ok");
}

/* 200,000 data records (issue 13: the array grew by one element per
 * record, quadratic in copies); all are read and written back. */
static void test_many_data_records(void **state)
{
    const size_t n = 200000;
    size_t k, len = 0, cap = strlen(GOOD) + n * 80 + 64;
    char *t = malloc(cap), *out;
    lf_error err;
    lf_paramset *ps;
    (void)state;
    assert_non_null(t);
    len = (size_t)(strrchr(GOOD, '}') - GOOD);
    memcpy(t, GOOD, len);
    len += (size_t)snprintf(t + len, cap - len, ", \"data\": [");
    for (k = 0; k < n; k++)
        len += (size_t)snprintf(t + len, cap - len, "%s{\"path\": \"run-%zu.csv\", \"samples\": %zu}",
                                k ? ", " : "", k, k);
    snprintf(t + len, cap - len, "]}\n");
    ps = lf_paramset_parse(t, "many.json", &err);
    if (!ps)
        fail_msg("%s", err.msg);
    assert_int_equal(ps->ndata, n);
    assert_string_equal(ps->data[n - 1].path, "run-199999.csv");
    assert_int_equal(ps->data[n - 1].samples, n - 1);
    out = lf_paramset_dump(ps, &err);
    assert_non_null(out);
    assert_non_null(strstr(out, "run-199999.csv"));
    free(out);
    free(t);
    lf_paramset_free(ps);
}

static void test_missing_file_and_unwritable(void **state)
{
    lf_error err;
    lf_paramset *ps;
    const char *dir = tu_tmpdir();
    char path[4096];
    DIR *d;
    struct dirent *e;
    int files = 0;
    (void)state;
    assert_null(lf_paramset_read("/nonexistent/p.json", &err));
    assert_int_equal(err.status, LF_ENOINPUT);
    assert_non_null(strstr(err.msg, "/nonexistent/p.json"));
    ps = lf_paramset_parse(GOOD, "good.json", NULL);
    assert_non_null(ps);
    snprintf(path, sizeof path, "%s/no-such-dir/p.json", dir);
    assert_int_equal(lf_paramset_write(ps, path, &err), LF_ECANTCREAT);
    /* an existing file is replaced whole, and no temporary file is left */
    snprintf(path, sizeof path, "%s/p.json", dir);
    free(tu_write_file(dir, "p.json", "old contents", 0));
    assert_int_equal(lf_paramset_write(ps, path, &err), LF_OK);
    d = opendir(dir);
    while ((e = readdir(d)))
        if (e->d_name[0] != '.')
            files++;
    closedir(d);
    assert_int_equal(files, 1);
    lf_paramset_free(ps);
    ps = lf_paramset_read(path, &err);
    assert_non_null(ps);
    lf_paramset_free(ps);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_read_values_and_flags),
        cmocka_unit_test(test_round_trip_exact_and_unknown_keys_kept),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_missing_file_and_unwritable),
        cmocka_unit_test(test_counts_and_types),
        cmocka_unit_test(test_fixed_point),
        cmocka_unit_test(test_messages_escaped),
        cmocka_unit_test(test_many_data_records),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

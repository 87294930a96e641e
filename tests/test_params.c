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

static void test_errors(void **state)
{
    char *t;
    (void)state;
    expect_error("{\"format\": \"lugrefit-params/1\",\n \"model\": \"lugre\",\n \"parameters\": {,}}",
                 LF_EDATA, "bad.json:3:");
    t = replace(GOOD, "\"N/m\", \"note\"", "\"kN/m\", \"note\"");
    expect_error(t, LF_EDATA, "sigma0");
    free(t);
    t = replace(GOOD, "\"vs\": {\"value\": 0.003048", "\"vx\": {\"value\": 0.003048");
    expect_error(t, LF_EDATA, "parameters.vs is missing");
    free(t);
    t = replace(GOOD, "lugrefit-params/1", "lugrefit-params/9");
    expect_error(t, LF_EDATA, "format");
    free(t);
    t = replace(GOOD, "\"value\": 53240", "\"value\": -5");
    expect_error(t, LF_EDATA, "Fc");
    free(t);
    t = replace(GOOD, "\"value\": 53240", "\"value\": \"big\"");
    expect_error(t, LF_EDATA, "Fc.value");
    free(t);
    t = replace(GOOD, "\"model\": \"lugre\"", "\"model\": \"coulomb\"");
    expect_error(t, LF_EDATA, "coulomb");
    free(t);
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
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

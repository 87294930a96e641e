#include "testutil.h"

#include "lugrefit/params.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

const char *tu_srcdir(void) { return LF_TEST_SRCDIR; }
const char *tu_bindir(void) { return LF_TEST_BINDIR; }

const char *tu_tmpdir(void)
{
    static char buf[4096];
    char base[4096];
    snprintf(base, sizeof base, "%s/tests/tmp", LF_TEST_BINDIR);
    mkdir(base, 0777);
    snprintf(buf, sizeof buf, "%s/XXXXXX", base);
    if (!mkdtemp(buf)) {
        fprintf(stderr, "mkdtemp failed\n");
        exit(1);
    }
    return buf;
}

char *tu_write_file(const char *dir, const char *name, const char *text,
                    size_t len)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *path = malloc(n);
    FILE *fp;
    if (!path)
        exit(1);
    snprintf(path, n, "%s/%s", dir, name);
    fp = fopen(path, "wb");
    if (!fp) {
        fprintf(stderr, "cannot write %s\n", path);
        exit(1);
    }
    if (len == 0)
        len = strlen(text);
    fwrite(text, 1, len, fp);
    fclose(fp);
    return path;
}

const char *tu_shared_dataset(const char *relpath)
{
    static char buf[4096];
    const char *env = getenv("LUGREFIT_SHARED");
    if (env && *env)
        snprintf(buf, sizeof buf, "%s/datasets/%s", env, relpath);
    else
        snprintf(buf, sizeof buf, "%s/../shared/datasets/%s", LF_TEST_SRCDIR,
                 relpath);
    return access(buf, R_OK) == 0 ? buf : NULL;
}

int tu_close_rel(double a, double b, double tol)
{
    double s = fmax(fmax(fabs(a), fabs(b)), 1e-300);
    return fabs(a - b) <= tol * s;
}

struct lf_paramset *tu_paramset(const char *model, const double *base,
                                const char *const *names, const double *values,
                                size_t n)
{
    lf_error err;
    lf_model *m = lf_model_alloc(model, &err);
    lf_paramset *ps;
    size_t i;
    assert_non_null(m);
    ps = lf_paramset_alloc(m, &err);
    assert_non_null(ps);
    for (i = 0; i < LF_P_NBASE; i++)
        ps->value[i] = base[i];
    for (i = 0; i < n; i++)
        assert_int_equal(lf_paramset_set(ps, names[i], values[i], &err), LF_OK);
    lf_model_free(m);
    return ps;
}

double tu_max_abs(const double *a, size_t n)
{
    double m = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        m = fmax(m, fabs(a[i]));
    return m;
}

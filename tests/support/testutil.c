#include "testutil.h"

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

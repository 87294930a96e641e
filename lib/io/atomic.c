/* lugrefit — atomic output files (temporary file + rename). */
#include "lugrefit/atomic.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

struct lf_atomic {
    FILE *fp;
    char *path;
    char *tmp;
};

lf_atomic *lf_atomic_open(const char *path, lf_error *err)
{
    lf_atomic *a = calloc(1, sizeof *a);
    size_t n;
    int fd;
    if (!a || !path || !*path)
        goto fail;
    n = strlen(path);
    a->path = malloc(n + 1);
    a->tmp = malloc(n + 16);
    if (!a->path || !a->tmp)
        goto fail;
    memcpy(a->path, path, n + 1);
    memcpy(a->tmp, path, n);
    memcpy(a->tmp + n, ".tmpXXXXXX", 11);
    fd = mkstemp(a->tmp);
    if (fd < 0) {
        lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the output file: %s", path,
                     strerror(errno));
        free(a->tmp);
        a->tmp = NULL;
        goto fail_quiet;
    }
    (void)fchmod(fd, 0644);
    a->fp = fdopen(fd, "w");
    if (!a->fp) {
        close(fd);
        unlink(a->tmp);
        goto fail;
    }
    return a;
fail:
    lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the output file", path ? path : "(null)");
fail_quiet:
    if (a) {
        free(a->path);
        free(a->tmp);
        free(a);
    }
    return NULL;
}

FILE *lf_atomic_stream(lf_atomic *a) { return a ? a->fp : NULL; }

static void atomic_free(lf_atomic *a)
{
    free(a->path);
    free(a->tmp);
    free(a);
}

int lf_atomic_commit(lf_atomic *a, lf_error *err)
{
    int bad;
    if (!a)
        return lf_error_set(err, LF_ECANTCREAT, "no output file");
    bad = fflush(a->fp) != 0 || ferror(a->fp);
    if (!bad)
        bad = fsync(fileno(a->fp)) != 0 && errno != EINVAL;
    if (fclose(a->fp) != 0)
        bad = 1;
    if (!bad && rename(a->tmp, a->path) != 0)
        bad = 1;
    if (bad) {
        int e = errno;
        unlink(a->tmp);
        lf_error_set(err, LF_ECANTCREAT, "%s: writing the output failed: %s", a->path,
                     strerror(e));
        atomic_free(a);
        return LF_ECANTCREAT;
    }
    atomic_free(a);
    return LF_OK;
}

void lf_atomic_abort(lf_atomic *a)
{
    if (!a)
        return;
    fclose(a->fp);
    unlink(a->tmp);
    atomic_free(a);
}

int lf_atomic_write_string(const char *path, const char *text, lf_error *err)
{
    lf_atomic *a = lf_atomic_open(path, err);
    if (!a)
        return LF_ECANTCREAT;
    fputs(text, a->fp);
    return lf_atomic_commit(a, err);
}

int lf_atomic_write_line(const char *path, const char *text, lf_error *err)
{
    lf_atomic *a = lf_atomic_open(path, err);
    if (!a)
        return LF_ECANTCREAT;
    fputs(text, a->fp);
    fputc('\n', a->fp);
    return lf_atomic_commit(a, err);
}

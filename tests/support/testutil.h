/* Small helpers shared by the test programs (not part of the library). */
#ifndef LF_TESTUTIL_H
#define LF_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

/* A fresh scratch directory under the build tree (created once per call,
 * unique); returns a static buffer path. */
const char *tu_tmpdir(void);

/* Writes `text` (len bytes; len == 0 means strlen) to DIR/name; returns a
 * malloc'd full path (caller frees). */
char *tu_write_file(const char *dir, const char *name, const char *text,
                    size_t len);

/* Path of a file in ../shared/datasets relative to the source tree, or
 * NULL when that folder is absent (tests then skip).  Static buffer. */
const char *tu_shared_dataset(const char *relpath);

/* |a-b| <= tol*max(|a|,|b|,tiny) */
int tu_close_rel(double a, double b, double tol);

/* Project source dir / build dir (compiled in). */
const char *tu_srcdir(void);

/* max |a[i]| over n values (0 for n == 0). */
double tu_max_abs(const double *a, size_t n);

/* A new parameter set of `model` with the six base values base[] and the
 * named extra values (asserts on failure; free with lf_paramset_free). */
struct lf_paramset;
struct lf_paramset *tu_paramset(const char *model, const double *base,
                                const char *const *names, const double *values,
                                size_t n);
const char *tu_bindir(void);

#endif

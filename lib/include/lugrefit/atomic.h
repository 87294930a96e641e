/* lugrefit — outputs that never leave a half-written file behind.
 *
 * lf_atomic_open creates "PATH.tmpXXXXXX" in the same directory; write to
 * the returned stream, then lf_atomic_commit flushes, fsyncs and renames it
 * over PATH, or lf_atomic_abort removes it.  Either call frees the handle.
 */
#ifndef LUGREFIT_ATOMIC_H
#define LUGREFIT_ATOMIC_H

#include <stdio.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lf_atomic lf_atomic;

/* Returns NULL with LF_ECANTCREAT in err when the file cannot be created
 * (missing directory, no permission).  path must not be NULL. */
lf_atomic *lf_atomic_open(const char *path, lf_error *err);

/* The stream to write to; owned by the handle. */
FILE *lf_atomic_stream(lf_atomic *a);

/* Flushes, checks for write errors, renames.  LF_ECANTCREAT on failure (the
 * temporary file is removed).  a == NULL returns LF_ECANTCREAT. */
int lf_atomic_commit(lf_atomic *a, lf_error *err);

/* Removes the temporary file.  NULL is a no-op. */
void lf_atomic_abort(lf_atomic *a);

/* Convenience: writes a whole NUL-terminated string atomically. */
int lf_atomic_write_string(const char *path, const char *text, lf_error *err);

/* The same, followed by a newline (JSON documents end with one). */
int lf_atomic_write_line(const char *path, const char *text, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif

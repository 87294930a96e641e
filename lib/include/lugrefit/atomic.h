/* lugrefit — output files that are never half-written, never written over
 * a device, a FIFO, a symbolic link or an input, and cleaned up after an
 * interrupted run.
 *
 * lf_atomic_open(PATH) decides by what PATH is now:
 *   - nothing (a new file), or a regular file: the output is written to a
 *     temporary file "PATH.lugrefit-PID-XXXXXX.tmp" in the same directory
 *     and lf_atomic_commit renames it over PATH only when every byte has
 *     been written, flushed and synced.  A new file gets mode 0666 less the
 *     umask; a replaced file keeps its mode (and, where the process may,
 *     its owner and group).
 *   - a symbolic link: followed.  A link to a regular file replaces that
 *     file (at its real path; the link stays a link); a link to a device or
 *     a FIFO is written into as below; a dangling link, or one the kernel
 *     will not follow (protected_symlinks), is refused.
 *   - a character device (/dev/null, a terminal) or a FIFO: written into
 *     directly, never replaced.  A FIFO without a reader is refused (no
 *     waiting forever).  The bytes are checked as for a file; there is no
 *     temporary file, so an interrupted run can leave part of the output in
 *     the device or pipe.
 *   - a directory, a block device (a disk) or a socket: refused.
 *   - "-" is refused: standard output carries the command's own report.
 * Refusals are LF_ECANTCREAT with the path and the reason.
 *
 * Every write goes through a checked stream: the first failing write(2)
 * keeps its errno, and lf_atomic_commit reports it with the path (e.g.
 * "out.csv: cannot write the output: No space left on device"); the
 * temporary file is removed and an existing PATH is left as it was.
 *
 * Process-wide state (the one place in the library that keeps any, and
 * why): a signal handler cannot be given arguments, so to remove the
 * temporary files of a run killed by SIGINT/SIGTERM/SIGHUP the library
 * keeps the names of the temporary files currently open (at most
 * LF_ATOMIC_MAX_OPEN at once; more are still created, just not listed),
 * and a program's handler calls lf_atomic_cleanup_signal.  A run killed
 * without a handler (SIGKILL, a power cut) leaves "PATH.lugrefit-PID-
 * XXXXXX.tmp"; the next lf_atomic_open of PATH removes such files of
 * processes that no longer exist (same user, regular files only).  And a
 * program may list its inputs with lf_atomic_protect: no output is then
 * written over them.  The library never adds to that list by itself.
 */
#ifndef LUGREFIT_ATOMIC_H
#define LUGREFIT_ATOMIC_H

#include <stdio.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LF_ATOMIC_MAX_OPEN 64

typedef struct lf_atomic lf_atomic;

/* Opens the output PATH as described above.  Returns NULL with
 * LF_ECANTCREAT in err when it cannot be created or is refused.  path must
 * not be NULL. */
lf_atomic *lf_atomic_open(const char *path, lf_error *err);

/* Whether an output at path would be accepted now, without writing it:
 * LF_OK, or LF_ECANTCREAT with the reason.  For a file it creates and
 * removes the temporary file; an existing device or FIFO is not opened
 * (closing a FIFO would end its reader's input). */
int lf_atomic_check(const char *path, lf_error *err);

/* The stream to write to; owned by the handle.  Do not fclose it. */
FILE *lf_atomic_stream(lf_atomic *a);

/* Writes n bytes (a convenience over fwrite on the stream). */
void lf_atomic_write(lf_atomic *a, const void *data, size_t n);

/* Flushes and checks every write, syncs, renames over PATH (or finishes
 * the direct write).  LF_ECANTCREAT on failure, with the path and errno in
 * err; the temporary file is removed.  Frees the handle.  a == NULL
 * returns LF_ECANTCREAT. */
int lf_atomic_commit(lf_atomic *a, lf_error *err);

/* Removes the temporary file and frees the handle.  NULL is a no-op. */
void lf_atomic_abort(lf_atomic *a);

/* Convenience: writes a whole NUL-terminated string atomically. */
int lf_atomic_write_string(const char *path, const char *text, lf_error *err);

/* The same, followed by a newline (JSON documents end with one). */
int lf_atomic_write_line(const char *path, const char *text, lf_error *err);

/* Adds the file at path (its device and inode; symbolic links followed)
 * to the process's list of inputs that no output may replace or write
 * into (at most 256).  A path that does not exist is ignored.  LF_OK, or
 * LF_EINTERNAL when the list is full. */
int lf_atomic_protect(const char *path, lf_error *err);

/* Async-signal-safe: removes the temporary files of every output open in
 * this process.  For a signal handler that ends the process afterwards;
 * the handles must not be used after it. */
void lf_atomic_cleanup_signal(void);

#ifdef __cplusplus
}
#endif
#endif

/* lugrefit — private: opening and reading input files without hanging on
 * them, and the JSON documents among them.
 *
 * Inputs are opened with O_NONBLOCK, so that a FIFO nobody writes to does
 * not block the open forever, and then checked with fstat:
 *   - a regular file is read as usual;
 *   - a FIFO or pipe (`<(command)` in bash, a named pipe) is read as a
 *     stream to its end; a FIFO without a writer at the moment it is opened
 *     reads as an empty file (reported as such by the readers);
 *   - a directory, a device node or a socket is refused.
 * O_NONBLOCK is cleared before reading, so a writer that is slow is waited
 * for like any pipe.
 */
#ifndef LF_IO_INPUT_H
#define LF_IO_INPUT_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/status.h"

struct json_t;

/* Opens path for reading ("rb").  Returns the stream, or NULL with *why
 * set to a static one-phrase reason ("No such file or directory", "is a
 * directory", "is a device, not a file", ...) and errno kept where it
 * applies. */
FILE *lf_io_open_input(const char *path, const char **why);

/* The whole of the input file at path (opened by lf_io_open_input, so a
 * pipe works and a FIFO never hangs), NUL-terminated, in a new buffer the
 * caller frees; *len (may be NULL) gets its length in bytes.  what names
 * the file in messages ("parameter file", "device file").  Refused:
 *   LF_ENOINPUT  "PATH: cannot open the WHAT: REASON" (missing, a device,
 *                a directory ...), or a read error;
 *   LF_EDATA     a file over max bytes ("PATH: over N MiB: too large for a
 *                WHAT"), and a NUL byte ("PATH:LINE:COL: looks like a
 *                binary file (a NUL byte), not a WHAT");
 *   LF_EINTERNAL out of memory.
 * The buffer grows geometrically: memory is about the file's size. */
char *lf_io_read_text(const char *path, size_t max, const char *what, size_t *len,
                      lf_error *err);

/* Parses a JSON document (jansson; duplicate keys refused) from text, a
 * leading UTF-8 byte-order mark skipped.  On failure NULL and LF_EDATA
 * "NAME:LINE:COL: malformed JSON: WHY" (columns from 1; the parser's text
 * escaped; a \u0000 in a string said in words).  name may be NULL
 * ("(string)").  The caller owns the result (json_decref). */
struct json_t *lf_io_json_parse(const char *text, const char *name, lf_error *err);

#endif

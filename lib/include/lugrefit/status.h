/* lugrefit — status codes and error messages.
 *
 * Every library function that can fail returns an int status (LF_OK == 0)
 * and, when given a non-NULL lf_error *, fills it with a one-line message
 * ("FILE:LINE:COL: what went wrong" where a position applies).  The library
 * never prints, aborts or exits.  The status values are the program's exit
 * codes (README "Commands"), so tools can `return err.status`.
 *
 * The list is an X-macro so codes and messages cannot drift apart.
 */
#ifndef LUGREFIT_STATUS_H
#define LUGREFIT_STATUS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* X(name, value, default message) */
#define LF_STATUS_LIST(X)                                              \
    X(LF_OK, 0, "success")                                             \
    X(LF_EUSAGE, 64, "usage error")                                    \
    X(LF_EDATA, 65, "bad input data")                                  \
    X(LF_ENOINPUT, 66, "input file missing or unreadable")             \
    X(LF_EINTERNAL, 70, "internal failure")                            \
    X(LF_ECANTCREAT, 73, "output cannot be created")

typedef enum {
#define LF_STATUS_ENUM_(name, value, text) name = value,
    LF_STATUS_LIST(LF_STATUS_ENUM_)
#undef LF_STATUS_ENUM_
} lf_status;

/* An error report.  Owned by the caller (usually on the stack).
 * status: one of lf_status; msg: NUL-terminated one-line text. */
typedef struct lf_error {
    int status;
    char msg[1024];
} lf_error;

/* Static text for a status value; never NULL ("unknown status" if unknown). */
const char *lf_status_string(int status);

/* Sets err->status and formats err->msg (printf-style).  err may be NULL
 * (then nothing is written).  Returns status, so callers can write
 * `return lf_error_set(err, LF_EDATA, "...")`. */
int lf_error_set(lf_error *err, int status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Clears err (status LF_OK, empty message).  err may be NULL. */
void lf_error_clear(lf_error *err);

/* Prepends "prefix: " to an existing message (e.g. a file name).  NULL-safe. */
void lf_error_prefix(lf_error *err, const char *prefix);

/* Text from files and command lines made safe to echo in a one-line
 * message.  Strings a user's files or flags carry (a model string, a unit,
 * a "format" value, a file name) could otherwise break the line (a newline)
 * or drive the terminal (an escape sequence: colours, a cleared screen, a
 * retitled window).  lf_text_escape copies s with every control character
 * written as an escape: \n \r \t, other C0 controls and DEL as \xNN, C1
 * controls (U+0080..U+009F) and invisible format characters (U+FEFF, zero
 * widths, bidirectional overrides, U+2028/9) as \uXXXX, and bytes that are
 * not UTF-8 as \xNN; printable UTF-8 is kept.  buf[size] is always NUL-terminated (size
 * >= 1); what does not fit is cut at a character boundary and ends with
 * "...".  s == NULL is written as "(null)".  Returns buf. */
char *lf_text_escape(char *buf, size_t size, const char *s);

/* As lf_text_escape for the first n bytes of s (NULs in them are \x00). */
char *lf_text_escape_n(char *buf, size_t size, const char *s, size_t n);

/* 1 when s[0..n) needs no escaping (valid UTF-8 without control
 * characters), else 0. */
int lf_text_is_clean(const char *s, size_t n);
/* Seconds on a monotonic clock (CLOCK_MONOTONIC), for durations only: the
 * library's one clock.  Thread-safe. */
double lf_clock_seconds(void);

/* The library version string, e.g. "0.1.0"; static, never NULL. */
const char *lf_version(void);

#ifdef __cplusplus
}
#endif
#endif

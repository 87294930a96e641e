#include "lugrefit/status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#ifndef LUGREFIT_VERSION
#define LUGREFIT_VERSION "0.0.0"
#endif

const char *lf_version(void) { return LUGREFIT_VERSION; }

const char *lf_status_string(int status)
{
    switch (status) {
#define LF_STATUS_CASE_(name, value, text) \
    case value:                            \
        return text;
        LF_STATUS_LIST(LF_STATUS_CASE_)
#undef LF_STATUS_CASE_
    default:
        return "unknown status";
    }
}

/* A message cut to its buffer must not end inside a UTF-8 character: drop
 * an incomplete last sequence. */
static void utf8_trim_tail(char *s, size_t len)
{
    size_t i = len, back = 0;
    unsigned char c;
    size_t need;
    while (i > 0 && back < 4 && ((unsigned char)s[i - 1] & 0xc0) == 0x80)
        i--, back++;
    if (i == 0)
        return;
    c = (unsigned char)s[i - 1];
    if (c < 0x80)
        return; /* ends with ASCII (continuation bytes before it are not ours) */
    need = c >= 0xf0 ? 3 : c >= 0xe0 ? 2 : c >= 0xc0 ? 1 : 0;
    if (back < need)
        s[i - 1] = '\0';
}

int lf_error_set(lf_error *err, int status, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        int w;
        err->status = status;
        va_start(ap, fmt);
        w = vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
        if (w >= (int)sizeof err->msg)
            utf8_trim_tail(err->msg, sizeof err->msg - 1);
    }
    return status;
}

void lf_error_clear(lf_error *err)
{
    if (err) {
        err->status = LF_OK;
        err->msg[0] = '\0';
    }
}

void lf_error_prefix(lf_error *err, const char *prefix)
{
    char tmp[sizeof err->msg];
    size_t np, nm;
    if (!err || !prefix)
        return;
    np = strlen(prefix);
    nm = strlen(err->msg);
    if (np + 2 >= sizeof tmp)
        np = sizeof tmp - 3;
    if (np + 2 + nm >= sizeof tmp)
        nm = sizeof tmp - np - 3;
    memcpy(tmp, prefix, np);
    tmp[np] = ':';
    tmp[np + 1] = ' ';
    memcpy(tmp + np + 2, err->msg, nm);
    tmp[np + 2 + nm] = '\0';
    utf8_trim_tail(tmp, np + 2 + nm);
    memcpy(err->msg, tmp, sizeof tmp);
}

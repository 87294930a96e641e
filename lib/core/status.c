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

int lf_error_set(lf_error *err, int status, const char *fmt, ...)
{
    if (err) {
        va_list ap;
        err->status = status;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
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
    memcpy(err->msg, tmp, sizeof tmp);
}

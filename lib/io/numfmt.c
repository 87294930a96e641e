/* lugrefit — the shortest decimal of a double that reads back exactly
 * (units.h: lf_format_double; io/numfmt.h: the same for jansson's JSON). */
#include "io/numfmt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/units.h"

char *lf_format_double(char *buf, size_t cap, double x)
{
    char tmp[40];
    int prec;
    if (!buf || cap == 0)
        return buf;
    if (!isfinite(x)) {
        snprintf(buf, cap, "%g", x);
        return buf;
    }
    /* 17 significant digits always read back; 15 or 16 often do */
    for (prec = 15; prec <= 17; prec++) {
        double back;
        snprintf(tmp, sizeof tmp, "%.*g", prec, x);
        back = strtod(tmp, NULL);
        if (memcmp(&back, &x, sizeof x) == 0)
            break;
    }
    snprintf(buf, cap, "%s", tmp);
    return buf;
}

/* jansson's spelling of a real: a '.' or an exponent, no '+' and no leading
 * zeros in the exponent */
static size_t json_real(double x, char *out, size_t cap)
{
    char t[48], *e;
    size_t n;
    lf_format_double(t, sizeof t - 2, x);
    if (!strchr(t, '.') && !strchr(t, 'e'))
        strcat(t, ".0");
    if ((e = strchr(t, 'e')) != NULL) {
        char *d = e + 1, *s;
        if (*d == '+')
            memmove(d, d + 1, strlen(d + 1) + 1);
        else if (*d == '-')
            d++;
        for (s = d; *s == '0' && s[1]; s++)
            ;
        memmove(d, s, strlen(s) + 1);
    }
    n = strlen(t);
    if (n < cap)
        memcpy(out, t, n + 1);
    return n;
}

void lf_json_shorten_reals(char *text)
{
    char *r = text, *w = text;
    if (!text)
        return;
    while (*r) {
        if (*r == '"') {
            /* a string, copied as it is */
            *w++ = *r++;
            while (*r && *r != '"') {
                if (*r == '\\' && r[1])
                    *w++ = *r++;
                *w++ = *r++;
            }
            if (*r)
                *w++ = *r++;
        } else if (*r == '-' || (*r >= '0' && *r <= '9')) {
            char *end = r, tok[48];
            int real = 0;
            size_t len, n;
            while (*end && strchr("0123456789+-.eE", *end)) {
                real |= *end == '.' || *end == 'e' || *end == 'E';
                end++;
            }
            len = (size_t)(end - r);
            if (real && len < sizeof tok) {
                double x;
                memcpy(tok, r, len);
                tok[len] = '\0';
                x = strtod(tok, NULL);
                n = json_real(x, tok, sizeof tok);
                if (n <= len && isfinite(x)) {
                    memcpy(w, tok, n);
                    w += n;
                    r = end;
                    continue;
                }
            }
            memmove(w, r, len);
            w += len;
            r = end;
        } else {
            *w++ = *r++;
        }
    }
    *w = '\0';
}

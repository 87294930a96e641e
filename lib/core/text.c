/* lugrefit — text from files and command lines made safe to echo (status.h). */
#include "lugrefit/status.h"

#include <stdio.h>
#include <string.h>

/* Length of the valid UTF-8 sequence starting at s[0] (n bytes left), or 0
 * when s[0] does not start one.  *cp receives the code point. */
static size_t utf8_seq(const unsigned char *s, size_t n, unsigned long *cp)
{
    unsigned char c = s[0];
    size_t need, k;
    unsigned char lo = 0x80, hi = 0xbf;
    unsigned long v;
    if (c < 0x80) {
        *cp = c;
        return 1;
    }
    if (c >= 0xc2 && c <= 0xdf)
        need = 1, v = c & 0x1fu;
    else if (c >= 0xe0 && c <= 0xef) {
        need = 2, v = c & 0x0fu;
        if (c == 0xe0)
            lo = 0xa0;
        if (c == 0xed)
            hi = 0x9f;
    } else if (c >= 0xf0 && c <= 0xf4) {
        need = 3, v = c & 0x07u;
        if (c == 0xf0)
            lo = 0x90;
        if (c == 0xf4)
            hi = 0x8f;
    } else
        return 0;
    if (need >= n)
        return 0;
    for (k = 1; k <= need; k++) {
        unsigned char d = s[k];
        if (k == 1 ? (d < lo || d > hi) : (d < 0x80 || d > 0xbf))
            return 0;
        v = (v << 6) | (d & 0x3fu);
    }
    *cp = v;
    return need + 1;
}

/* The escaped form of one character (or one bad byte): written into out[],
 * returns its length; *used receives the bytes of s consumed. */
static size_t escape_one(const unsigned char *s, size_t n, char out[12], size_t *used)
{
    unsigned long cp;
    size_t len = utf8_seq(s, n, &cp);
    if (len == 0) {
        *used = 1;
        return (size_t)snprintf(out, 12, "\\x%02x", s[0]);
    }
    *used = len;
    if (cp == '\n')
        return (size_t)snprintf(out, 12, "\\n");
    if (cp == '\r')
        return (size_t)snprintf(out, 12, "\\r");
    if (cp == '\t')
        return (size_t)snprintf(out, 12, "\\t");
    if (cp < 0x20 || cp == 0x7f)
        return (size_t)snprintf(out, 12, "\\x%02lx", cp);
    /* C1 controls, and the invisible characters that make a message lie
     * about what the file holds: a byte-order mark inside the text, zero
     * widths, bidirectional overrides, line and paragraph separators */
    if ((cp >= 0x80 && cp <= 0x9f) || cp == 0xfeff || (cp >= 0x200b && cp <= 0x200f) ||
        (cp >= 0x2028 && cp <= 0x202e) || (cp >= 0x2060 && cp <= 0x2069))
        return (size_t)snprintf(out, 12, "\\u%04lx", cp);
    memcpy(out, s, len);
    return len;
}

char *lf_text_escape_n(char *buf, size_t size, const char *s, size_t n)
{
    const unsigned char *p = (const unsigned char *)s;
    size_t i = 0, o = 0;
    if (!buf || size == 0)
        return buf;
    if (!s) {
        snprintf(buf, size, "(null)");
        return buf;
    }
    while (i < n) {
        char one[12];
        size_t used, len = escape_one(p + i, n - i, one, &used);
        /* room for this piece, and for "..." if more follows */
        size_t reserve = i + used < n ? 3 : 0;
        if (o + len + reserve + 1 > size) {
            /* every piece before this one left room for "..." */
            if (o + 4 <= size) {
                memcpy(buf + o, "...", 3);
                o += 3;
            }
            break;
        }
        memcpy(buf + o, one, len);
        o += len;
        i += used;
    }
    buf[o] = '\0';
    return buf;
}

char *lf_text_escape(char *buf, size_t size, const char *s)
{
    return lf_text_escape_n(buf, size, s, s ? strlen(s) : 0);
}

int lf_text_is_clean(const char *s, size_t n)
{
    const unsigned char *p = (const unsigned char *)s;
    size_t i = 0;
    while (i < n) {
        char one[12];
        size_t used, len = escape_one(p + i, n - i, one, &used);
        if (len != used || memcmp(one, p + i, len) != 0)
            return 0;
        i += used;
    }
    return 1;
}

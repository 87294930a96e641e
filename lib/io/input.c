/* lugrefit — opening and reading input files without hanging on them;
 * their JSON documents (input.h). */
#include "io/input.h"

#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

FILE *lf_io_open_input(const char *path, const char **why)
{
    struct stat st;
    FILE *fp;
    int fd, fl, e;
    *why = NULL;
    fd = open(path, O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) {
        *why = strerror(errno);
        return NULL;
    }
    if (fstat(fd, &st) != 0) {
        e = errno;
        close(fd);
        errno = e;
        *why = strerror(e);
        return NULL;
    }
    if (S_ISDIR(st.st_mode))
        *why = "is a directory, not a file";
    else if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode))
        *why = "is a device, not a file (give a regular file or a pipe)";
    else if (S_ISSOCK(st.st_mode))
        *why = "is a socket, not a file";
    else if (!S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode))
        *why = "is not a regular file or a pipe";
    if (*why) {
        close(fd);
        return NULL;
    }
    fl = fcntl(fd, F_GETFL);
    if (fl == -1 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) == -1 || !(fp = fdopen(fd, "rb"))) {
        e = errno;
        close(fd);
        errno = e;
        *why = strerror(e);
        return NULL;
    }
    return fp;
}

char *lf_io_read_text(const char *path, size_t max, const char *what, size_t *len,
                      lf_error *err)
{
    FILE *fp;
    char *buf = NULL, *nul;
    size_t cap = 0, n = 0;
    const char *why;
    int e;
    if (len)
        *len = 0;
    if (!(fp = lf_io_open_input(path, &why))) {
        lf_error_set(err, LF_ENOINPUT, "%s: cannot open the %s: %s", path, what, why);
        return NULL;
    }
    for (;;) {
        size_t got;
        if (n + 1 >= cap) {
            /* grow by doubling, to at most max + 2 bytes: room for the NUL
             * and for one byte beyond max, which tells "too large" */
            size_t ncap = cap ? 2 * cap : 65536;
            char *nb;
            if (ncap > max + 2)
                ncap = max + 2;
            if (!(nb = realloc(buf, ncap))) {
                lf_error_set(err, LF_EINTERNAL, "out of memory reading %s", path);
                goto fail;
            }
            buf = nb;
            cap = ncap;
        }
        got = fread(buf + n, 1, cap - n - 1, fp);
        n += got;
        if (n > max) {
            lf_error_set(err, LF_EDATA, "%s: over %zu MiB: too large for a %s", path, max >> 20,
                         what);
            goto fail;
        }
        if (got == 0)
            break;
    }
    if (ferror(fp)) {
        e = errno;
        lf_error_set(err, LF_ENOINPUT, "%s: cannot read the %s: %s", path, what,
                     e ? strerror(e) : "read error");
        goto fail;
    }
    fclose(fp);
    if (!buf && !(buf = malloc(1))) {
        lf_error_set(err, LF_EINTERNAL, "out of memory reading %s", path);
        return NULL;
    }
    buf[n] = '\0';
    if (n >= 2 && (((unsigned char)buf[0] == 0xff && (unsigned char)buf[1] == 0xfe) ||
                   ((unsigned char)buf[0] == 0xfe && (unsigned char)buf[1] == 0xff))) {
        lf_error_set(err, LF_EDATA,
                     "%s:1:1: looks like a binary file: UTF-16 text (byte-order mark), not a "
                     "%s; save it as UTF-8",
                     path, what);
        free(buf);
        return NULL;
    }
    if ((nul = memchr(buf, '\0', n)) != NULL) {
        size_t line = 1, col = 1;
        const char *p;
        for (p = buf; p < nul; p++) {
            if (*p == '\n') {
                line++;
                col = 1;
            } else if (((unsigned char)*p & 0xC0) != 0x80) {
                col++;
            }
        }
        lf_error_set(err, LF_EDATA, "%s:%zu:%zu: looks like a binary file (a NUL byte), not a %s",
                     path, line, col, what);
        free(buf);
        return NULL;
    }
    if (len)
        *len = n;
    return buf;
fail:
    fclose(fp);
    free(buf);
    return NULL;
}

json_t *lf_io_json_parse(const char *text, const char *name, lf_error *err)
{
    json_error_t je;
    json_t *root;
    if (!name)
        name = "(string)";
    if ((unsigned char)text[0] == 0xef && (unsigned char)text[1] == 0xbb &&
        (unsigned char)text[2] == 0xbf)
        text += 3; /* a UTF-8 byte-order mark, as some editors write */
    root = json_loads(text, JSON_REJECT_DUPLICATES, &je);
    if (!root) {
        char why[256];
        if (strstr(je.text, "JSON_ALLOW_NUL"))
            snprintf(why, sizeof why, "a string contains \\u0000 (NUL), which is not allowed");
        else
            lf_text_escape(why, sizeof why, je.text);
        lf_error_set(err, LF_EDATA, "%s:%d:%d: malformed JSON: %s", name, je.line < 1 ? 1 : je.line,
                     je.column < 1 ? 1 : je.column, why);
    }
    return root;
}

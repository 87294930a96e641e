/* lugrefit — a store-only ZIP writer (PKWARE APPNOTE: local headers, data
 * stored uncompressed, central directory, end record), enough for an FMU. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/atomic.h"
#include "lugrefit/export.h"

typedef struct entry {
    char *name;
    uint32_t crc, size, offset;
    unsigned mode;
} entry;

struct lf_zip {
    lf_atomic *a;
    FILE *fp;
    entry *e;
    size_t n, cap;
    uint32_t pos;
};

static uint32_t crc32_of(const unsigned char *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static void put16(FILE *fp, unsigned v)
{
    fputc((int)(v & 0xff), fp);
    fputc((int)((v >> 8) & 0xff), fp);
}

static void put32(FILE *fp, uint32_t v)
{
    put16(fp, v & 0xffff);
    put16(fp, v >> 16);
}

lf_zip *lf_zip_open(const char *path, lf_error *err)
{
    lf_zip *z = calloc(1, sizeof *z);
    if (!z) {
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    if (!(z->a = lf_atomic_open(path, err))) {
        free(z);
        return NULL;
    }
    z->fp = lf_atomic_stream(z->a);
    return z;
}

/* fixed time stamp 1980-01-01 00:00 (reproducible archives) */
#define DOS_TIME 0u
#define DOS_DATE ((0u << 9) | (1u << 5) | 1u)

/* version needed, flags, method, time, date, crc, sizes, name length:
 * the fields a local header and a central directory header share */
static void put_common(FILE *fp, const entry *e, size_t len)
{
    put16(fp, 20);     /* version needed: 2.0 */
    put16(fp, 0x0800); /* flags: UTF-8 names */
    put16(fp, 0);      /* method: stored */
    put16(fp, DOS_TIME);
    put16(fp, DOS_DATE);
    put32(fp, e->crc);
    put32(fp, e->size);
    put32(fp, e->size);
    put16(fp, (unsigned)len);
}

int lf_zip_add(lf_zip *z, const char *name, const void *data, size_t size, unsigned mode,
               lf_error *err)
{
    entry *e;
    size_t len;
    if (!z || !name || (!data && size))
        return lf_error_set(err, LF_EINTERNAL, "lf_zip_add: NULL argument");
    len = strlen(name);
    if (size > 0xfffffff0u || len > 0xffffu || z->pos > 0xf0000000u)
        return lf_error_set(err, LF_ECANTCREAT, "zip: '%s' is too large for this writer", name);
    if (z->n == z->cap) {
        size_t nc = z->cap ? 2 * z->cap : 16;
        entry *ne = realloc(z->e, nc * sizeof *ne);
        if (!ne)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        z->e = ne;
        z->cap = nc;
    }
    e = &z->e[z->n];
    if (!(e->name = malloc(len + 1)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    memcpy(e->name, name, len + 1);
    e->crc = crc32_of(data, size);
    e->size = (uint32_t)size;
    e->offset = z->pos;
    e->mode = mode;
    z->n++;
    put32(z->fp, 0x04034b50u); /* local file header */
    put_common(z->fp, e, len);
    put16(z->fp, 0); /* extra */
    fwrite(name, 1, len, z->fp);
    if (size)
        fwrite(data, 1, size, z->fp);
    z->pos += (uint32_t)(30 + len + size);
    return LF_OK;
}

static void zip_free(lf_zip *z)
{
    size_t i;
    for (i = 0; i < z->n; i++)
        free(z->e[i].name);
    free(z->e);
    free(z);
}

int lf_zip_close(lf_zip *z, lf_error *err)
{
    uint32_t cd = 0, start;
    size_t i;
    int rc;
    if (!z)
        return lf_error_set(err, LF_ECANTCREAT, "zip: no archive");
    start = z->pos;
    for (i = 0; i < z->n; i++) {
        const entry *e = &z->e[i];
        size_t len = strlen(e->name);
        put32(z->fp, 0x02014b50u); /* central directory header */
        put16(z->fp, (3u << 8) | 20u); /* made by: Unix, 2.0 */
        put_common(z->fp, e, len);
        put16(z->fp, 0); /* extra */
        put16(z->fp, 0); /* comment */
        put16(z->fp, 0); /* disk */
        put16(z->fp, 0); /* internal attributes */
        put32(z->fp, (uint32_t)((0100000u | e->mode) << 16)); /* regular file, mode */
        put32(z->fp, e->offset);
        fwrite(e->name, 1, len, z->fp);
        cd += (uint32_t)(46 + len);
    }
    put32(z->fp, 0x06054b50u); /* end of central directory */
    put16(z->fp, 0);
    put16(z->fp, 0);
    put16(z->fp, (unsigned)z->n);
    put16(z->fp, (unsigned)z->n);
    put32(z->fp, cd);
    put32(z->fp, start);
    put16(z->fp, 0);
    rc = lf_atomic_commit(z->a, err);
    zip_free(z);
    return rc;
}

void lf_zip_abort(lf_zip *z)
{
    if (!z)
        return;
    lf_atomic_abort(z->a);
    zip_free(z);
}

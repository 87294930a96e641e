/* lugrefit — a scan's checkpoint: the grid points evaluated so far, in
 * evaluation order, appended as they are done, so that an interrupted scan
 * resumes where it stopped (see scan.h).
 *
 * The file: a text header
 *     lugrefit-surface-checkpoint/1
 *     scan SHA256-HEX
 *     points N
 *     <blank line>
 * then the SSR values as native 8-byte doubles, position 0 first.  The
 * digest covers everything the values depend on: the samples the replay
 * uses (t, v, u, f, the mask and the between-sample model), the model, the
 * held values and the axes.  A value cut short by the interruption (the
 * file's length past the header not a multiple of 8) is dropped. */
#include "lugrefit/scan.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/sha256.h"
#include "lugrefit/atomic.h"
#include "lugrefit/replay.h"

#define CK_MAGIC "lugrefit-surface-checkpoint/1"

struct lf_scan_checkpoint {
    FILE *fp;
    char *path;
    size_t done, total;
};

static void hash_doubles(lf_sha256_ctx *c, const double *x, size_t n)
{
    if (x)
        lf_sha256_update(c, x, n * sizeof *x);
}

static void scan_digest(const lf_scan_result *r, const lf_history *h, char hex[65])
{
    lf_sha256_ctx c;
    size_t k;
    unsigned long long n = h->n, nd = r->ndim;
    int between = (int)h->between;
    lf_sha256_init(&c);
    lf_sha256_update(&c, CK_MAGIC, sizeof CK_MAGIC);
    lf_sha256_update(&c, &n, sizeof n);
    hash_doubles(&c, h->t, h->n);
    hash_doubles(&c, h->v, h->n);
    hash_doubles(&c, h->u, h->n);
    hash_doubles(&c, h->f, h->n);
    if (h->mask)
        lf_sha256_update(&c, h->mask, h->n);
    lf_sha256_update(&c, &between, sizeof between);
    lf_sha256_update(&c, r->model->name, strlen(r->model->name) + 1);
    hash_doubles(&c, r->base, r->model->np);
    lf_sha256_update(&c, &nd, sizeof nd);
    for (k = 0; k < r->ndim; k++) {
        unsigned long long pts = r->axis[k].n;
        int lg = r->axis[k].log;
        lf_sha256_update(&c, r->axis[k].name, strlen(r->axis[k].name) + 1);
        lf_sha256_update(&c, &pts, sizeof pts);
        lf_sha256_update(&c, &lg, sizeof lg);
        hash_doubles(&c, r->values[k], r->axis[k].n);
    }
    {
        double tol = LF_BETWEEN_TOL;
        lf_sha256_update(&c, &tol, sizeof tol);
    }
    lf_sha256_final_hex(&c, hex);
}

/* Reads the header; 1 when it is ours for this scan, 0 when it belongs to
 * another, -1 when it is not a checkpoint at all.  *hdr: its length. */
static int read_header(FILE *fp, const char *hex, size_t total, long *hdr)
{
    char line[256], want[128];
    unsigned long long pts = 0;
    if (!fgets(line, sizeof line, fp) || strcmp(line, CK_MAGIC "\n") != 0)
        return -1;
    if (!fgets(line, sizeof line, fp))
        return -1;
    snprintf(want, sizeof want, "scan %s\n", hex);
    if (strcmp(line, want) != 0)
        return 0;
    if (!fgets(line, sizeof line, fp) || sscanf(line, "points %llu", &pts) != 1)
        return -1;
    if (!fgets(line, sizeof line, fp) || strcmp(line, "\n") != 0)
        return -1;
    if (pts != total)
        return 0;
    *hdr = ftell(fp);
    return *hdr > 0 ? 1 : -1;
}

lf_scan_checkpoint *lf_scan_checkpoint_open(const char *path, lf_scan_result *r,
                                            const lf_history *h, int restart, size_t *done,
                                            lf_error *err)
{
    lf_scan_checkpoint *c = NULL;
    char hex[65];
    FILE *fp;
    size_t have = 0;
    if (!path || !r || !h || !done) {
        lf_error_set(err, LF_EINTERNAL, "lf_scan_checkpoint_open: NULL argument");
        return NULL;
    }
    *done = 0;
    scan_digest(r, h, hex);
    fp = restart ? NULL : fopen(path, "rb");
    if (fp) {
        long hdr = 0, end;
        int ok = read_header(fp, hex, r->ncell, &hdr);
        if (ok <= 0) {
            fclose(fp);
            lf_error_set(err, LF_EUSAGE,
                         "%s: %s; delete it, name another file, or give --restart to start "
                         "this scan afresh over it",
                         path,
                         ok < 0 ? "exists and is not a surface checkpoint"
                                : "is the checkpoint of another scan (other data, model, held "
                                  "values or axes)");
            return NULL;
        }
        if (fseek(fp, 0, SEEK_END) != 0 || (end = ftell(fp)) < hdr) {
            fclose(fp);
            lf_error_set(err, LF_EDATA, "%s: cannot read the checkpoint", path);
            return NULL;
        }
        have = (size_t)(end - hdr) / sizeof(double);
        if (have > r->ncell)
            have = r->ncell;
        if (have) {
            double *vals = malloc(have * sizeof *vals);
            if (!vals || fseek(fp, hdr, SEEK_SET) != 0 ||
                fread(vals, sizeof *vals, have, fp) != have) {
                free(vals);
                fclose(fp);
                lf_error_set(err, LF_EDATA, "%s: cannot read the checkpoint", path);
                return NULL;
            }
            lf_scan_result_store(r, 0, have, vals);
            free(vals);
        }
        fclose(fp);
        /* cut a value the interruption left half-written, then append */
        if (truncate(path, hdr + (long)(have * sizeof(double))) != 0) {
            lf_error_set(err, LF_ECANTCREAT, "%s: %s", path, strerror(errno));
            return NULL;
        }
    } else {
        char head[256];
        snprintf(head, sizeof head, CK_MAGIC "\nscan %s\npoints %zu\n\n", hex, r->ncell);
        if (lf_atomic_write_string(path, head, err) != LF_OK)
            return NULL;
    }
    c = calloc(1, sizeof *c);
    if (c)
        c->path = malloc(strlen(path) + 1);
    if (!c || !c->path) {
        free(c);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    strcpy(c->path, path);
    c->fp = fopen(path, "ab");
    if (!c->fp) {
        lf_error_set(err, LF_ECANTCREAT, "%s: %s", path, strerror(errno));
        free(c->path);
        free(c);
        return NULL;
    }
    c->done = have;
    c->total = r->ncell;
    *done = have;
    return c;
}

int lf_scan_checkpoint_append(lf_scan_checkpoint *c, const double *vals, size_t count,
                              lf_error *err)
{
    if (!c || (!vals && count))
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_checkpoint_append: NULL argument");
    if (fwrite(vals, sizeof *vals, count, c->fp) != count || fflush(c->fp) != 0)
        return lf_error_set(err, LF_ECANTCREAT, "%s: %s", c->path, strerror(errno));
    c->done += count;
    return LF_OK;
}

void lf_scan_checkpoint_close(lf_scan_checkpoint *c, int remove_file)
{
    if (!c)
        return;
    if (c->fp)
        fclose(c->fp);
    if (remove_file)
        remove(c->path);
    free(c->path);
    free(c);
}

/* Shared by the export drivers (C, C++): reads a shipped test (time [s],
 * stroke [in] or [m]) and the force column of a `lugrefit replay -o` CSV,
 * and compares.  Test code only. */
#ifndef LF_DRVUTIL_H
#define LF_DRVUTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct drv_data {
    size_t n;
    double *t, *x, *ref; /* [s], [m], the replay's force_model [N] */
} drv_data;

/* the data file: comment lines, a header "time [s],stroke [in|m],...", rows */
static int drv_read(const char *data, const char *replay, drv_data *d)
{
    FILE *fp = fopen(data, "r");
    char line[4096];
    double scale = 1.0;
    size_t cap = 1024, k = 0;
    memset(d, 0, sizeof *d);
    if (!fp)
        return -1;
    d->t = (double *)malloc(cap * sizeof(double));
    d->x = (double *)malloc(cap * sizeof(double));
    while (fgets(line, sizeof line, fp)) {
        double t, x;
        if (line[0] == '#')
            continue;
        if (strstr(line, "time")) {
            scale = strstr(line, "stroke [in]") ? 0.0254 : 1.0;
            continue;
        }
        if (sscanf(line, "%lf,%lf", &t, &x) != 2)
            continue;
        if (k == cap) {
            double *nt = (double *)realloc(d->t, 2 * cap * sizeof(double)), *nx;
            if (nt)
                d->t = nt;
            nx = nt ? (double *)realloc(d->x, 2 * cap * sizeof(double)) : NULL;
            if (!nx) {
                fclose(fp);
                return -1;
            }
            d->x = nx;
            cap *= 2;
        }
        d->t[k] = t;
        d->x[k] = x * scale; /* the same product as lugrefit's unit conversion */
        k++;
    }
    fclose(fp);
    d->n = k;
    d->ref = (double *)malloc(k * sizeof(double));
    if (!(fp = fopen(replay, "r")))
        return -1;
    k = 0;
    while (fgets(line, sizeof line, fp) && k < d->n) {
        double c[5];
        if (sscanf(line, "%lf,%lf,%lf,%lf,%lf", &c[0], &c[1], &c[2], &c[3], &c[4]) == 5)
            d->ref[k++] = c[4];
    }
    fclose(fp);
    return k == d->n ? 0 : -1;
}

static void drv_free(drv_data *d)
{
    free(d->t);
    free(d->x);
    free(d->ref);
}

/* max |F - ref| / max |ref| */
static double drv_error(const drv_data *d, const double *F)
{
    double e = 0.0, pk = 0.0;
    size_t i;
    for (i = 0; i < d->n; i++) {
        e = fmax(e, fabs(F[i] - d->ref[i]));
        pk = fmax(pk, fabs(d->ref[i]));
    }
    return e / pk;
}

#endif

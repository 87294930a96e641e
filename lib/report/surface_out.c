/* lugrefit — residual surfaces as CSV and as the `surface --json` document. */
#include "report/priv.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/atomic.h"

int lf_report_surface_csv(FILE *fp, const lf_scan_result *r, lf_error *err)
{
    size_t d, c, idx[LF_SCAN_MAX_AXES];
    char *axs[LF_SCAN_MAX_AXES] = {NULL}, s[32], lab[96];
    int rc = LF_OK;
    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_csv: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_csv", err)) != LF_OK)
        return rc;
    /* every axis value as text once (a grid repeats them) */
    for (d = 0; d < r->ndim; d++) {
        size_t q;
        if (!(axs[d] = malloc(r->shape[d] * 32))) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        for (q = 0; q < r->shape[d]; q++)
            rp_num_exact(axs[d] + 32 * q, 32, r->values[d][q]);
        rp_axis_label(r, d, lab, sizeof lab);
        fprintf(fp, "%s,", lab);
        idx[d] = 0;
    }
    fputs("ssr [N^2]\n", fp);
    for (c = 0; c < r->ncell; c++) {
        for (d = 0; d < r->ndim; d++) {
            fputs(axs[d] + 32 * idx[d], fp);
            fputc(',', fp);
        }
        rp_num_exact(s, sizeof s, r->ssr[c]);
        fputs(s, fp);
        fputc('\n', fp);
        for (d = r->ndim; d-- > 0;) {
            if (++idx[d] < r->shape[d])
                break;
            idx[d] = 0;
        }
    }
    rc = rp_stream_check(fp, err);
done:
    for (d = 0; d < LF_SCAN_MAX_AXES; d++)
        free(axs[d]);
    return rc;
}

int lf_report_surface_csv_write(const char *path, const lf_scan_result *r, lf_error *err)
{
    lf_atomic *a;
    int rc;
    if (!path)
        return lf_error_set(err, LF_ECANTCREAT, "lf_report_surface_csv_write: no path");
    if ((rc = rp_result_check(r, "lf_report_surface_csv_write", err)) != LF_OK)
        return rc;
    a = lf_atomic_open(path, err);
    if (!a)
        return LF_ECANTCREAT;
    rc = lf_report_surface_csv(lf_atomic_stream(a), r, err);
    if (rc != LF_OK) {
        lf_atomic_abort(a);
        lf_error_prefix(err, path);
        return rc;
    }
    return lf_atomic_commit(a, err);
}

/* A JSON string literal (names and units are plain ASCII, but escape
 * anyway). */
static void json_str(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; *s; s++) {
        unsigned char ch = (unsigned char)*s;
        if (ch == '"' || ch == '\\')
            fprintf(fp, "\\%c", ch);
        else if (ch < 0x20)
            fprintf(fp, "\\u%04x", ch);
        else
            fputc(ch, fp);
    }
    fputc('"', fp);
}

/* A JSON number; null for NaN/inf (JSON has neither). */
static void json_num(FILE *fp, double v)
{
    char buf[32];
    if (!isfinite(v)) {
        fputs("null", fp);
        return;
    }
    rp_num_exact(buf, sizeof buf, v);
    fputs(buf, fp);
}

static void json_axis(FILE *fp, const lf_scan_result *r, size_t k)
{
    size_t q;
    fputs("{\"name\": ", fp);
    json_str(fp, r->axis[k].name);
    fputs(", \"unit\": ", fp);
    json_str(fp, rp_axis_unit(r, k));
    fputs(", \"lo\": ", fp);
    json_num(fp, r->axis[k].lo);
    fputs(", \"hi\": ", fp);
    json_num(fp, r->axis[k].hi);
    fprintf(fp, ", \"n\": %zu, \"log\": %s, \"values\": [", r->axis[k].n,
            r->axis[k].log ? "true" : "false");
    for (q = 0; q < r->axis[k].n; q++) {
        if (q)
            fputs(", ", fp);
        json_num(fp, r->values[k][q]);
    }
    fputs("]}", fp);
}

/* ssr of the cells from `cell` on, nested one list per axis from axis d */
static void json_nested(FILE *fp, const lf_scan_result *r, size_t d, size_t *cell)
{
    size_t q;
    if (d >= LF_SCAN_MAX_AXES)
        return;
    fputc('[', fp);
    for (q = 0; q < r->shape[d]; q++) {
        if (q)
            fputs(", ", fp);
        if (d + 1 < r->ndim)
            json_nested(fp, r, d + 1, cell);
        else
            json_num(fp, r->ssr[(*cell)++]);
    }
    fputc(']', fp);
}

static void json_minimum(FILE *fp, const lf_scan_result *r, const lf_scan_minimum *m)
{
    size_t d;
    fputc('{', fp);
    for (d = 0; d < r->ndim; d++) {
        json_str(fp, r->axis[d].name);
        fputs(": ", fp);
        json_num(fp, r->values[d][m->idx[d]]);
        fputs(", ", fp);
    }
    fputs("\"ssr\": ", fp);
    json_num(fp, m->ssr);
    fputs(", \"rms\": ", fp);
    json_num(fp, r->n_samples ? sqrt(m->ssr / (double)r->n_samples) : NAN);
    fprintf(fp, ", \"on_edge\": %s, \"cells\": %zu, \"index\": [", m->on_edge ? "true" : "false",
            m->cells);
    for (d = 0; d < r->ndim; d++)
        fprintf(fp, "%s%zu", d ? ", " : "", m->idx[d]);
    fputs("]}", fp);
}

int lf_report_surface_json(FILE *fp, const lf_scan_result *r, lf_error *err)
{
    size_t i, j, k, np, d;
    int rc, first;
    static const char *const key[LF_SCAN_MAX_AXES] = {"x", "y", "z", "u", "w"};
    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_json: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_json", err)) != LF_OK)
        return rc;
    np = r->model->np;

    fprintf(fp, "{\"grid\": {\"dims\": %zu, \"model\": ", r->ndim);
    json_str(fp, r->model->name);
    for (d = 0; d < r->ndim && d < 2; d++) {
        fprintf(fp, ", \"%s\": ", key[d]);
        json_axis(fp, r, d);
    }
    if (r->ndim > 2) {
        fputs(", \"axes\": [", fp);
        for (d = 0; d < r->ndim; d++) {
            if (d)
                fputs(", ", fp);
            json_axis(fp, r, d);
        }
        fputc(']', fp);
    }
    fputs(", \"held\": {", fp);
    first = 1;
    for (k = 0; k < np; k++) {
        int varied = 0;
        for (d = 0; d < r->ndim; d++)
            if ((int)k == r->index[d])
                varied = 1;
        if (varied)
            continue;
        if (!first)
            fputs(", ", fp);
        first = 0;
        json_str(fp, r->model->param[k].name);
        fputs(": ", fp);
        json_num(fp, r->base[k]);
    }
    fprintf(fp, "}}, \"n\": %zu, \"seconds\": ", r->n_samples);
    json_num(fp, r->seconds);
    fputs(", \"ssr_unit\": \"N^2\", \"ssr\": ", fp);
    if (r->ndim > 2) {
        size_t cell = 0;
        json_nested(fp, r, 0, &cell);
    } else {
        fputc('[', fp);
        for (i = 0; i < r->n0; i++) {
            fputs(i ? ", [" : "[", fp);
            for (j = 0; j < r->n1; j++) {
                if (j)
                    fputs(", ", fp);
                json_num(fp, r->ssr[i * r->n1 + j]);
            }
            fputc(']', fp);
        }
        fputc(']', fp);
    }
    fputs(", \"minima\": [", fp);
    for (k = 0; k < r->n_minima; k++) {
        if (k)
            fputs(", ", fp);
        json_minimum(fp, r, &r->minima[k]);
    }
    fputc(']', fp);
    if (r->ndim > 2) {
        size_t a, b;
        fputs(", \"projections\": [", fp);
        first = 1;
        for (a = 0; a < r->ndim; a++)
            for (b = a; b < r->ndim; b++) {
                lf_scan_result *p = lf_scan_project(r, a, b == a ? -1 : (int)b, err);
                size_t cell = 0;
                if (!p)
                    return err && err->status ? err->status : LF_EINTERNAL;
                fputs(first ? "{\"axes\": [" : ", {\"axes\": [", fp);
                first = 0;
                json_str(fp, r->axis[a].name);
                if (b != a) {
                    fputs(", ", fp);
                    json_str(fp, r->axis[b].name);
                }
                fputs("], \"ssr\": ", fp);
                json_nested(fp, p, 0, &cell);
                fputc('}', fp);
                lf_scan_result_free(p);
            }
        fputc(']', fp);
    }
    fputs("}\n", fp);
    return rp_stream_check(fp, err);
}

/* lugrefit — residual surfaces as CSV and as the `surface --json` document. */
#include "report/priv.h"

#include <math.h>
#include <string.h>

#include "lugrefit/atomic.h"

int lf_report_surface_csv(FILE *fp, const lf_scan_result *r, lf_error *err)
{
    size_t i, j;
    char a[32], b[32], s[32], l0[96], l1[96];
    int rc;
    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_csv: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_csv", err)) != LF_OK)
        return rc;
    rp_axis_label(r, 0, l0, sizeof l0);
    if (r->ndim == 2) {
        rp_axis_label(r, 1, l1, sizeof l1);
        fprintf(fp, "%s,%s,ssr [N^2]\n", l0, l1);
    } else {
        fprintf(fp, "%s,ssr [N^2]\n", l0);
    }
    for (i = 0; i < r->n0; i++) {
        rp_num_exact(a, sizeof a, r->values[0][i]);
        for (j = 0; j < r->n1; j++) {
            rp_num_exact(s, sizeof s, r->ssr[i * r->n1 + j]);
            if (r->ndim == 2) {
                rp_num_exact(b, sizeof b, r->values[1][j]);
                fprintf(fp, "%s,%s,%s\n", a, b, s);
            } else {
                fprintf(fp, "%s,%s\n", a, s);
            }
        }
    }
    return rp_stream_check(fp, err);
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

int lf_report_surface_json(FILE *fp, const lf_scan_result *r, lf_error *err)
{
    size_t i, j, k, np;
    int rc, first;
    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_json: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_json", err)) != LF_OK)
        return rc;
    np = r->model->np;

    fprintf(fp, "{\"grid\": {\"dims\": %zu, \"model\": ", r->ndim);
    json_str(fp, r->model->name);
    fputs(", \"x\": ", fp);
    json_axis(fp, r, 0);
    if (r->ndim == 2) {
        fputs(", \"y\": ", fp);
        json_axis(fp, r, 1);
    }
    fputs(", \"held\": {", fp);
    first = 1;
    for (k = 0; k < np; k++) {
        if ((int)k == r->index[0] || (r->ndim == 2 && (int)k == r->index[1]))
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
    fputs(", \"ssr_unit\": \"N^2\", \"ssr\": [", fp);
    for (i = 0; i < r->n0; i++) {
        fputs(i ? ", [" : "[", fp);
        for (j = 0; j < r->n1; j++) {
            if (j)
                fputs(", ", fp);
            json_num(fp, r->ssr[i * r->n1 + j]);
        }
        fputc(']', fp);
    }
    fputs("], \"minima\": [", fp);
    for (k = 0; k < r->n_minima; k++) {
        const lf_scan_minimum *m = &r->minima[k];
        if (k)
            fputs(", ", fp);
        fputc('{', fp);
        json_str(fp, r->axis[0].name);
        fputs(": ", fp);
        json_num(fp, r->values[0][m->i]);
        if (r->ndim == 2) {
            fputs(", ", fp);
            json_str(fp, r->axis[1].name);
            fputs(": ", fp);
            json_num(fp, r->values[1][m->j]);
        }
        fputs(", \"ssr\": ", fp);
        json_num(fp, m->ssr);
        fputs(", \"rms\": ", fp);
        json_num(fp, r->n_samples ? sqrt(m->ssr / (double)r->n_samples) : NAN);
        fprintf(fp, ", \"on_edge\": %s, \"cells\": %zu, \"index\": [%zu", m->on_edge ? "true" : "false",
                m->cells, m->i);
        if (r->ndim == 2)
            fprintf(fp, ", %zu", m->j);
        fputs("]}", fp);
    }
    fputs("]}\n", fp);
    return rp_stream_check(fp, err);
}

/* lugrefit — residual surfaces as CSV and as the `surface --json` document. */
#include "io/numfmt.h"
#include "report/priv.h"

#include <jansson.h>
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

static json_t *json_axis(const lf_scan_result *r, size_t k)
{
    json_t *o = json_object(), *vals = json_array();
    size_t q;
    int bad = !o || !vals;
    for (q = 0; !bad && q < r->axis[k].n; q++)
        bad |= json_array_append_new(vals, lf_json_number(r->values[k][q])) != 0;
    if (bad) {
        json_decref(o);
        json_decref(vals);
        return NULL;
    }
    bad |= lf_json_set(o, "name", json_string(r->axis[k].name));
    bad |= lf_json_set(o, "unit", json_string(rp_axis_unit(r, k)));
    bad |= lf_json_set(o, "lo", lf_json_number(r->axis[k].lo));
    bad |= lf_json_set(o, "hi", lf_json_number(r->axis[k].hi));
    bad |= lf_json_set(o, "n", json_integer((json_int_t)r->axis[k].n));
    bad |= lf_json_set(o, "log", json_boolean(r->axis[k].log));
    bad |= lf_json_set(o, "values", vals);
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

int lf_report_surface_json(FILE *fp, const lf_scan_result *r, lf_error *err)
{
    size_t i, j, k, np;
    json_t *root, *grid, *held, *ssr, *minima;
    int rc, bad;
    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_json: NULL stream");
    if ((rc = rp_result_check(r, "lf_report_surface_json", err)) != LF_OK)
        return rc;
    np = r->model->np;
    root = json_object();
    grid = json_object();
    held = json_object();
    ssr = json_array();
    minima = json_array();
    bad = !root || !grid || !held || !ssr || !minima;
    if (bad) {
        json_decref(root);
        json_decref(grid);
        json_decref(held);
        json_decref(ssr);
        json_decref(minima);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    bad |= lf_json_set(grid, "dims", json_integer((json_int_t)r->ndim));
    bad |= lf_json_set(grid, "model", json_string(r->model->name));
    bad |= lf_json_set(grid, "x", json_axis(r, 0));
    if (r->ndim == 2)
        bad |= lf_json_set(grid, "y", json_axis(r, 1));
    for (k = 0; k < np; k++)
        if (!((int)k == r->index[0] || (r->ndim == 2 && (int)k == r->index[1])))
            bad |= lf_json_set(held, r->model->param[k].name, lf_json_number(r->base[k]));
    bad |= lf_json_set(grid, "held", held);
    bad |= lf_json_set(root, "grid", grid);
    bad |= lf_json_set(root, "n", json_integer((json_int_t)r->n_samples));
    bad |= lf_json_set(root, "seconds", lf_json_number(r->seconds));
    bad |= lf_json_set(root, "ssr_unit", json_string("N^2"));
    for (i = 0; i < r->n0 && !bad; i++) {
        json_t *row = json_array();
        bad |= !row;
        for (j = 0; j < r->n1 && !bad; j++)
            bad |= json_array_append_new(row, lf_json_number(r->ssr[i * r->n1 + j])) != 0;
        bad |= !row || json_array_append_new(ssr, row) != 0;
    }
    bad |= lf_json_set(root, "ssr", ssr);
    for (k = 0; k < r->n_minima && !bad; k++) {
        const lf_scan_minimum *m = &r->minima[k];
        json_t *o = json_object(), *idx = json_array();
        bad |= !o || !idx;
        if (bad) {
            json_decref(o);
            json_decref(idx);
            break;
        }
        bad |= lf_json_set(o, r->axis[0].name, lf_json_number(r->values[0][m->i]));
        if (r->ndim == 2)
            bad |= lf_json_set(o, r->axis[1].name, lf_json_number(r->values[1][m->j]));
        bad |= lf_json_set(o, "ssr", lf_json_number(m->ssr));
        bad |= lf_json_set(o, "rms", lf_json_number(r->n_samples ? sqrt(m->ssr / (double)r->n_samples)
                                                              : NAN));
        bad |= lf_json_set(o, "on_edge", json_boolean(m->on_edge));
        bad |= lf_json_set(o, "cells", json_integer((json_int_t)m->cells));
        bad |= json_array_append_new(idx, json_integer((json_int_t)m->i)) != 0;
        if (r->ndim == 2)
            bad |= json_array_append_new(idx, json_integer((json_int_t)m->j)) != 0;
        bad |= lf_json_set(o, "index", idx);
        bad |= json_array_append_new(minima, o) != 0;
    }
    bad |= lf_json_set(root, "minima", minima);
    if (bad) {
        json_decref(root);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    return lf_json_write(fp, root, 0, err);
}

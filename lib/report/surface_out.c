/* lugrefit — residual surfaces as CSV and as the `surface --json` document. */
#include "io/numfmt.h"
#include "report/priv.h"

#include <jansson.h>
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

/* ssr of the cells from `cell` on, nested one list per axis from axis d;
 * NULL when memory runs out */
static json_t *json_nested(const lf_scan_result *r, size_t d, size_t *cell)
{
    json_t *a = json_array();
    size_t q;
    int bad = !a || d >= LF_SCAN_MAX_AXES;
    for (q = 0; !bad && q < r->shape[d]; q++) {
        json_t *v = d + 1 < r->ndim ? json_nested(r, d + 1, cell) : lf_json_number(r->ssr[(*cell)++]);
        bad |= !v || json_array_append_new(a, v) != 0;
    }
    if (bad) {
        json_decref(a);
        return NULL;
    }
    return a;
}

static json_t *json_minimum(const lf_scan_result *r, const lf_scan_minimum *m)
{
    json_t *o = json_object(), *idx = json_array();
    size_t d;
    int bad = !o || !idx;
    for (d = 0; !bad && d < r->ndim; d++) {
        bad |= lf_json_set(o, r->axis[d].name, lf_json_number(r->values[d][m->idx[d]]));
        bad |= json_array_append_new(idx, json_integer((json_int_t)m->idx[d])) != 0;
    }
    if (bad) {
        json_decref(o);
        json_decref(idx);
        return NULL;
    }
    bad |= lf_json_set(o, "ssr", lf_json_number(m->ssr));
    bad |= lf_json_set(o, "rms", lf_json_number(r->n_samples ? sqrt(m->ssr / (double)r->n_samples)
                                                             : NAN));
    bad |= lf_json_set(o, "on_edge", json_boolean(m->on_edge));
    bad |= lf_json_set(o, "cells", json_integer((json_int_t)m->cells));
    bad |= lf_json_set(o, "index", idx);
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

/* The projections of an N-D grid (N > 2): every axis alone and every pair,
 * each the lowest SSR over the hidden axes (lf_scan_project). */
static json_t *json_projections(const lf_scan_result *r, lf_error *err)
{
    json_t *list = json_array();
    size_t a, b;
    int bad = !list;
    for (a = 0; !bad && a < r->ndim; a++)
        for (b = a; !bad && b < r->ndim; b++) {
            lf_scan_result *p = lf_scan_project(r, a, b == a ? -1 : (int)b, err);
            json_t *o = json_object(), *axes = json_array(), *ssr;
            size_t cell = 0;
            if (!p) {
                json_decref(o);
                json_decref(axes);
                json_decref(list);
                return NULL;
            }
            ssr = json_nested(p, 0, &cell);
            lf_scan_result_free(p);
            bad |= !o || !axes || !ssr;
            bad |= !axes || json_array_append_new(axes, json_string(r->axis[a].name)) != 0;
            if (b != a)
                bad |= !axes || json_array_append_new(axes, json_string(r->axis[b].name)) != 0;
            if (bad) {
                json_decref(o);
                json_decref(axes);
                json_decref(ssr);
                break;
            }
            bad |= lf_json_set(o, "axes", axes);
            bad |= lf_json_set(o, "ssr", ssr);
            bad |= json_array_append_new(list, o) != 0;
        }
    if (bad) {
        json_decref(list);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    return list;
}

int lf_report_surface_json(FILE *fp, const lf_scan_result *r, lf_error *err)
{
    static const char *const key[LF_SCAN_MAX_AXES] = {"x", "y", "z", "u", "w"};
    size_t k, d, np, cell = 0;
    json_t *root, *grid, *held, *ssr, *minima;
    int bad;
    if (!fp || !r)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_surface_json: NULL argument");
    np = r->model->np;
    root = json_object();
    grid = json_object();
    held = json_object();
    minima = json_array();
    if (r->ndim > 2) {
        ssr = json_nested(r, 0, &cell);
    } else {
        /* one and two axes: rows of n1 values (one value a row for one axis) */
        size_t i, j;
        int oom = !(ssr = json_array());
        for (i = 0; !oom && i < r->n0; i++) {
            json_t *row = json_array();
            oom |= !row;
            for (j = 0; !oom && j < r->n1; j++)
                oom |= json_array_append_new(row, lf_json_number(r->ssr[i * r->n1 + j])) != 0;
            oom |= !row || json_array_append_new(ssr, row) != 0;
        }
        if (oom) {
            json_decref(ssr);
            ssr = NULL;
        }
    }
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
    for (d = 0; d < r->ndim && d < 2; d++)
        bad |= lf_json_set(grid, key[d], json_axis(r, d));
    if (r->ndim > 2) {
        json_t *axes = json_array();
        bad |= !axes;
        for (d = 0; !bad && d < r->ndim; d++) {
            json_t *ax = json_axis(r, d);
            bad |= !ax || json_array_append_new(axes, ax) != 0;
        }
        bad |= lf_json_set(grid, "axes", axes);
    }
    for (k = 0; k < np; k++) {
        int varied = 0;
        for (d = 0; d < r->ndim; d++)
            if ((int)k == r->index[d])
                varied = 1;
        if (!varied)
            bad |= lf_json_set(held, r->model->param[k].name, lf_json_number(r->base[k]));
    }
    bad |= lf_json_set(grid, "held", held);
    bad |= lf_json_set(root, "grid", grid);
    bad |= lf_json_set(root, "n", json_integer((json_int_t)r->n_samples));
    bad |= lf_json_set(root, "seconds", lf_json_number(r->seconds));
    bad |= lf_json_set(root, "ssr_unit", json_string("N^2"));
    bad |= lf_json_set(root, "ssr", ssr);
    for (k = 0; k < r->n_minima && !bad; k++) {
        json_t *o = json_minimum(r, &r->minima[k]);
        bad |= !o || json_array_append_new(minima, o) != 0;
    }
    bad |= lf_json_set(root, "minima", minima);
    if (!bad && r->ndim > 2) {
        json_t *pr = json_projections(r, err);
        if (!pr) {
            json_decref(root);
            return err && err->status ? err->status : LF_EINTERNAL;
        }
        bad |= lf_json_set(root, "projections", pr);
    }
    if (bad) {
        json_decref(root);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    return lf_json_write(fp, root, 0, err);
}

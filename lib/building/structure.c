/* lugrefit — the structure: the thesis's building, shear buildings, the
 * structure file, checks and modes (building.h). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "building/lapack.h"
#include "building/priv.h"
#include "io/input.h"
#include "lugrefit/building.h"

lf_structure *lf_structure_alloc(size_t n, lf_error *err)
{
    lf_structure *s;
    if (n == 0 || n > 10000) {
        lf_error_set(err, LF_EUSAGE, "a building needs 1 to 10000 floors (got %zu)", n);
        return NULL;
    }
    s = calloc(1, sizeof *s);
    if (s) {
        s->M = calloc(n * n, sizeof *s->M);
        s->K = calloc(n * n, sizeof *s->K);
        s->C = calloc(n * n, sizeof *s->C);
    }
    if (!s || !s->M || !s->K || !s->C) {
        lf_structure_free(s);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    s->n = n;
    return s;
}

void lf_structure_free(lf_structure *s)
{
    if (!s)
        return;
    free(s->M);
    free(s->K);
    free(s->C);
    free(s);
}

lf_structure *lf_structure_thesis(lf_error *err)
{
    static const double m[3] = {162240.0, 305830.0, 222760.0};
    static const double k[9] = {3.1005,  -1.1420, 0.0,     -1.1420, 2.2584,
                                -1.1164, 0.0,     -1.1164, 3.8247};
    static const double c[9] = {6.2009,  -2.2841, 0.0,     -2.2841, 4.5168,
                                -2.2327, 0.0,     -2.2327, 7.6494};
    lf_structure *s = lf_structure_alloc(3, err);
    size_t i;
    if (!s)
        return NULL;
    for (i = 0; i < 3; i++)
        s->M[i * 3 + i] = m[i];
    for (i = 0; i < 9; i++) {
        s->K[i] = k[i] * 1e8;
        s->C[i] = c[i] * 1e6;
    }
    snprintf(s->name, sizeof s->name, "thesis 3-storey building (section 5.2)");
    return s;
}

lf_structure *lf_structure_shear(size_t n, const double *m, const double *k, const double *c,
                                 lf_error *err)
{
    lf_structure *s;
    size_t i;
    if (!m || !k) {
        lf_error_set(err, LF_EINTERNAL, "lf_structure_shear: NULL masses or stiffnesses");
        return NULL;
    }
    if (!(s = lf_structure_alloc(n, err)))
        return NULL;
    for (i = 0; i < n; i++) {
        s->M[i * n + i] = m[i];
        /* storey i+1 joins floor i-1 (ground when i = 0) and floor i */
        s->K[i * n + i] += k[i];
        if (c)
            s->C[i * n + i] += c[i];
        if (i > 0) {
            s->K[(i - 1) * n + (i - 1)] += k[i];
            s->K[i * n + (i - 1)] -= k[i];
            s->K[(i - 1) * n + i] -= k[i];
            if (c) {
                s->C[(i - 1) * n + (i - 1)] += c[i];
                s->C[i * n + (i - 1)] -= c[i];
                s->C[(i - 1) * n + i] -= c[i];
            }
        }
    }
    snprintf(s->name, sizeof s->name, "%zu-storey shear building", n);
    return s;
}

/* 0 when the symmetric n×n matrix is positive definite (semi = 1: positive
 * semi-definite, to 1e-12 of its largest entry), 1 when not, -1 out of
 * memory (a Cholesky factorisation, shifted by that much when semi). */
static int spd_check(size_t n, const double *A, int semi)
{
    double top = 0.0;
    size_t i;
    int ok;
    for (i = 0; i < n * n; i++)
        if (fabs(A[i]) > top)
            top = fabs(A[i]);
    if (top == 0.0)
        return semi ? 0 : 1;
    ok = lfb_cholesky_ok(n, A, semi ? 1e-12 * top : 0.0);
    return ok < 0 ? -1 : !ok;
}

int lf_structure_check(const lf_structure *s, lf_error *err)
{
    static const char *names[3] = {"M (mass)", "K (stiffness)", "C (damping)"};
    size_t n, i, j, q;
    if (!s || !s->M || !s->K || !s->C || s->n == 0)
        return lf_error_set(err, LF_EINTERNAL, "lf_structure_check: empty structure");
    n = s->n;
    for (q = 0; q < 3; q++) {
        const double *A = q == 0 ? s->M : q == 1 ? s->K : s->C;
        double top = 0.0;
        int r;
        for (i = 0; i < n * n; i++) {
            if (!isfinite(A[i]))
                return lf_error_set(err, LF_EDATA, "%s has a non-finite entry", names[q]);
            if (fabs(A[i]) > top)
                top = fabs(A[i]);
        }
        for (i = 0; i < n; i++)
            for (j = 0; j < i; j++)
                if (fabs(A[i * n + j] - A[j * n + i]) > 1e-12 * top)
                    return lf_error_set(err, LF_EDATA,
                                        "%s is not symmetric: [%zu][%zu] = %g, "
                                        "[%zu][%zu] = %g",
                                        names[q], i + 1, j + 1, A[i * n + j], j + 1, i + 1,
                                        A[j * n + i]);
        r = spd_check(n, A, q == 2);
        if (r < 0)
            return lf_error_set(err, LF_EINTERNAL, "out of memory checking %s", names[q]);
        if (r > 0)
            return lf_error_set(err, LF_EDATA, "%s is not positive %sdefinite", names[q],
                                q == 2 ? "semi-" : "");
    }
    return LF_OK;
}

void lf_modes_free(lf_modes *m)
{
    if (!m)
        return;
    free(m->omega);
    free(m->zeta);
    free(m->gamma);
    free(m->phi);
    free(m);
}

int lf_structure_modes(const lf_structure *s, lf_modes **out, lf_error *err)
{
    lf_modes *m = NULL;
    size_t n, i, j, k;
    double *A = NULL, *B = NULL, *T = NULL, *Cm = NULL, top = 0.0, off = 0.0;
    int rc = LF_OK;
    if (!out)
        return lf_error_set(err, LF_EINTERNAL, "lf_structure_modes: NULL out");
    *out = NULL;
    if ((rc = lf_structure_check(s, err)) != LF_OK)
        return rc;
    if ((rc = lfb_lapack_load(err)) != LF_OK)
        return rc;
    n = s->n;
    m = calloc(1, sizeof *m);
    A = malloc(n * n * sizeof *A);
    B = malloc(n * n * sizeof *B);
    T = malloc(n * n * sizeof *T);
    Cm = malloc(n * n * sizeof *Cm);
    if (m) {
        m->omega = malloc(n * sizeof *m->omega);
        m->zeta = malloc(n * sizeof *m->zeta);
        m->gamma = malloc(n * sizeof *m->gamma);
        m->phi = malloc(n * n * sizeof *m->phi);
    }
    if (!m || !A || !B || !T || !Cm || !m->omega || !m->zeta || !m->gamma || !m->phi) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    m->n = n;
    memcpy(A, s->K, n * n * sizeof *A);
    memcpy(B, s->M, n * n * sizeof *B);
    /* K φ = λ M φ; A ← eigenvectors with φᵀ M φ = I (itype 1) */
    if (LAPACKE_dsygv(LAPACK_ROW_MAJOR, 1, 'V', 'U', (lapack_int)n, A, (lapack_int)n, B,
                      (lapack_int)n, m->omega) != 0) {
        rc = lf_error_set(err, LF_EINTERNAL,
                          "the generalised eigenproblem K phi = w^2 M phi "
                          "failed (dsygv)");
        goto done;
    }
    memcpy(m->phi, A, n * n * sizeof *A);
    for (j = 0; j < n; j++) {
        double g = 0.0, sgn = 0.0;
        m->omega[j] = sqrt(m->omega[j]);
        /* sign convention: the largest floor component positive */
        for (i = 0; i < n; i++)
            if (fabs(m->phi[i * n + j]) > fabs(sgn))
                sgn = m->phi[i * n + j];
        if (sgn < 0)
            for (i = 0; i < n; i++)
                m->phi[i * n + j] = -m->phi[i * n + j];
        for (i = 0; i < n; i++)
            for (k = 0; k < n; k++)
                g += m->phi[k * n + j] * s->M[k * n + i];
        m->gamma[j] = g;
    }
    /* φᵀ C φ */
    lfb_matmul(n, n, n, s->C, m->phi, T);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double v = 0.0;
            for (k = 0; k < n; k++)
                v += m->phi[k * n + i] * T[k * n + j];
            Cm[i * n + j] = v;
            if (fabs(v) > top)
                top = fabs(v);
            if (i != j && fabs(v) > off)
                off = fabs(v);
        }
    m->classical = off <= 1e-9 * top;
    for (j = 0; j < n; j++)
        m->zeta[j] = m->classical ? Cm[j * n + j] / (2.0 * m->omega[j]) : NAN;
    *out = m;
    m = NULL;
done:
    lf_modes_free(m);
    free(A);
    free(B);
    free(T);
    free(Cm);
    return rc;
}

/* ---- the structure file ------------------------------------------------ */

/* A number, or {"value": v, "unit": U} with U the SI unit. */
static int json_si(json_t *j, const char *unit, double *v, const char *path, const char *where,
                   lf_error *err)
{
    if (json_is_object(j)) {
        json_t *u = json_object_get(j, "unit");
        if (u && (!json_is_string(u) || strcmp(json_string_value(u), unit) != 0)) {
            char shown[96] = "";
            if (json_is_string(u))
                lf_text_escape(shown, sizeof shown, json_string_value(u));
            return lf_error_set(err, LF_EDATA, "%s: %s: the unit must be \"%s\" (SI; got %s%s%s)",
                                path, where, unit, json_is_string(u) ? "\"" : "a non-string",
                                shown, json_is_string(u) ? "\"" : "");
        }
        j = json_object_get(j, "value");
    }
    if (!json_is_number(j))
        return lf_error_set(err, LF_EDATA, "%s: %s must be a number [%s]", path, where, unit);
    *v = json_number_value(j);
    if (!isfinite(*v))
        return lf_error_set(err, LF_EDATA, "%s: %s is not finite", path, where);
    return LF_OK;
}

/* A matrix [[…]] (n×n) — or, for "M", a list of n diagonal values. */
static int json_matrix(json_t *j, size_t n, int diag_ok, const char *unit, double *A,
                       const char *path, const char *key, lf_error *err)
{
    size_t i, k;
    char where[96];
    if (!json_is_array(j) || json_array_size(j) != n)
        return lf_error_set(err, LF_EDATA, "%s: \"%s\" must be a list of %zu rows%s", path, key, n,
                            diag_ok ? " (or of the diagonal values)" : "");
    for (i = 0; i < n; i++) {
        json_t *row = json_array_get(j, i);
        if (diag_ok && !json_is_array(row)) {
            double v;
            int rc;
            snprintf(where, sizeof where, "%s[%zu]", key, i);
            if ((rc = json_si(row, unit, &v, path, where, err)) != LF_OK)
                return rc;
            for (k = 0; k < n; k++)
                A[i * n + k] = k == i ? v : 0.0;
            continue;
        }
        if (!json_is_array(row) || json_array_size(row) != n)
            return lf_error_set(err, LF_EDATA, "%s: %s[%zu] must be a row of %zu numbers", path,
                                key, i, n);
        for (k = 0; k < n; k++) {
            int rc;
            snprintf(where, sizeof where, "%s[%zu][%zu]", key, i, k);
            if ((rc = json_si(json_array_get(row, k), unit, &A[i * n + k], path, where, err)) !=
                LF_OK)
                return rc;
        }
    }
    return LF_OK;
}

/* Rayleigh damping C = a0 M + a1 K with ratio ζ on modes i and j. */
static int rayleigh(lf_structure *s, double zeta, size_t mi, size_t mj, const char *path,
                    lf_error *err)
{
    lf_modes *md = NULL;
    size_t q, n = s->n;
    double wi, wj, a0, a1;
    int rc;
    memset(s->C, 0, n * n * sizeof *s->C);
    if ((rc = lf_structure_modes(s, &md, err)) != LF_OK)
        return rc;
    if (mi < 1 || mj < 1 || mi > n || mj > n) {
        lf_modes_free(md);
        return lf_error_set(err, LF_EDATA, "%s: damping.modes must be between 1 and %zu", path, n);
    }
    wi = md->omega[mi - 1], wj = md->omega[mj - 1];
    if (mi == mj) {
        a0 = 0.0, a1 = 2.0 * zeta / wi;
    } else {
        a0 = 2.0 * zeta * wi * wj / (wi + wj);
        a1 = 2.0 * zeta / (wi + wj);
    }
    for (q = 0; q < n * n; q++)
        s->C[q] = a0 * s->M[q] + a1 * s->K[q];
    lf_modes_free(md);
    return LF_OK;
}

lf_structure *lf_structure_read(const char *path, lf_error *err)
{
    json_t *root = NULL, *j;
    lf_structure *s = NULL;
    double *m = NULL, *k = NULL, *c = NULL;
    int have_c = 0;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "lf_structure_read: NULL path");
        return NULL;
    }
    {
        /* a structure file is a few kB (LF_STRUCTURE_FILE_MAX_FLOORS floors) */
        char *text = lf_io_read_text(path, (size_t)16 << 20, "structure file", NULL, err);
        if (!text)
            return NULL;
        root = lf_io_json_parse(text, path, err);
        free(text);
        if (!root)
            return NULL;
    }
    if (!json_is_object(root)) {
        lf_error_set(err, LF_EDATA, "%s: a structure file is a JSON object", path);
        goto fail;
    }
    j = json_object_get(root, "format");
    if (!json_is_string(j) || strcmp(json_string_value(j), "lugrefit-structure/1") != 0) {
        char found[96] = "";
        if (json_is_string(j))
            lf_text_escape(found, sizeof found, json_string_value(j));
        lf_error_set(err, LF_EDATA, "%s: \"format\" must be \"lugrefit-structure/1\" (%s%s%s)",
                     path, !j ? "missing" : json_is_string(j) ? "found \"" : "found a JSON value that is not a string",
                     found, json_is_string(j) ? "\"" : "");
        goto fail;
    }
    if ((j = json_object_get(root, "storeys")) != NULL) {
        size_t n, i;
        if (!json_is_array(j) || (n = json_array_size(j)) == 0) {
            lf_error_set(err, LF_EDATA, "%s: \"storeys\" must be a non-empty list, bottom first",
                         path);
            goto fail;
        }
        if (n > LF_STRUCTURE_FILE_MAX_FLOORS) {
            lf_error_set(err, LF_EDATA,
                         "%s: \"storeys\" lists %zu storeys; a structure file has at most %d",
                         path, n, LF_STRUCTURE_FILE_MAX_FLOORS);
            goto fail;
        }
        m = calloc(n, sizeof *m), k = calloc(n, sizeof *k), c = calloc(n, sizeof *c);
        if (!m || !k || !c) {
            lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto fail;
        }
        for (i = 0; i < n; i++) {
            json_t *st = json_array_get(j, i), *d;
            char where[64];
            if (!json_is_object(st)) {
                lf_error_set(err, LF_EDATA,
                             "%s: storeys[%zu] must be an object {\"mass\", "
                             "\"stiffness\", \"damping\"}",
                             path, i);
                goto fail;
            }
            snprintf(where, sizeof where, "storeys[%zu].mass", i);
            if (json_si(json_object_get(st, "mass"), "kg", &m[i], path, where, err) != LF_OK)
                goto fail;
            snprintf(where, sizeof where, "storeys[%zu].stiffness", i);
            if (json_si(json_object_get(st, "stiffness"), "N/m", &k[i], path, where, err) != LF_OK)
                goto fail;
            if ((d = json_object_get(st, "damping")) != NULL) {
                snprintf(where, sizeof where, "storeys[%zu].damping", i);
                if (json_si(d, "N.s/m", &c[i], path, where, err) != LF_OK)
                    goto fail;
                have_c = 1;
            }
            if (!(m[i] > 0) || !(k[i] > 0) || c[i] < 0) {
                lf_error_set(err, LF_EDATA,
                             "%s: storeys[%zu]: mass and stiffness must be "
                             "positive and damping not negative",
                             path, i);
                goto fail;
            }
        }
        if (!(s = lf_structure_shear(n, m, k, have_c ? c : NULL, err)))
            goto fail;
    } else if ((j = json_object_get(root, "K")) != NULL) {
        size_t n = json_is_array(j) ? json_array_size(j) : 0;
        json_t *jm = json_object_get(root, "M"), *jc = json_object_get(root, "C");
        if (n == 0) {
            lf_error_set(err, LF_EDATA, "%s: \"K\" must be a list of rows", path);
            goto fail;
        }
        if (n > LF_STRUCTURE_FILE_MAX_FLOORS) {
            lf_error_set(err, LF_EDATA, "%s: \"K\" has %zu rows; a structure file has at most %d "
                         "floors", path, n, LF_STRUCTURE_FILE_MAX_FLOORS);
            goto fail;
        }
        if (!jm) {
            lf_error_set(err, LF_EDATA,
                         "%s: \"M\" (the mass matrix or its diagonal) is required "
                         "with \"K\"",
                         path);
            goto fail;
        }
        if (!(s = lf_structure_alloc(n, err)))
            goto fail;
        if (json_matrix(j, n, 0, "N/m", s->K, path, "K", err) != LF_OK ||
            json_matrix(jm, n, 1, "kg", s->M, path, "M", err) != LF_OK)
            goto fail;
        if (jc) {
            if (json_matrix(jc, n, 0, "N.s/m", s->C, path, "C", err) != LF_OK)
                goto fail;
            have_c = 1;
        }
        snprintf(s->name, sizeof s->name, "%zu-floor building", n);
    } else {
        lf_error_set(err, LF_EDATA,
                     "%s: give \"storeys\" (a shear building) or the matrices "
                     "\"M\", \"K\" (and \"C\")",
                     path);
        goto fail;
    }
    if ((j = json_object_get(root, "damping")) != NULL) {
        json_t *r = json_object_get(j, "ratio"), *sp = json_object_get(j, "stiffness_proportional");
        if (have_c) {
            lf_error_set(err, LF_EDATA,
                         "%s: \"damping\" and explicit damping values both given; "
                         "keep one",
                         path);
            goto fail;
        }
        if (json_is_number(r)) {
            json_t *md = json_object_get(j, "modes");
            size_t mi = 1, mj = s->n > 1 ? 2 : 1;
            if (md) {
                if (!json_is_array(md) || json_array_size(md) != 2 ||
                    !json_is_integer(json_array_get(md, 0)) ||
                    !json_is_integer(json_array_get(md, 1))) {
                    lf_error_set(err, LF_EDATA,
                                 "%s: damping.modes must be two mode numbers, "
                                 "e.g. [1, 2]",
                                 path);
                    goto fail;
                }
                mi = (size_t)json_integer_value(json_array_get(md, 0));
                mj = (size_t)json_integer_value(json_array_get(md, 1));
            }
            if (!(json_number_value(r) >= 0) || json_number_value(r) >= 1) {
                lf_error_set(err, LF_EDATA, "%s: damping.ratio must be in [0, 1)", path);
                goto fail;
            }
            if (rayleigh(s, json_number_value(r), mi, mj, path, err) != LF_OK)
                goto fail;
        } else if (json_is_number(sp)) {
            size_t q;
            if (json_number_value(sp) < 0) {
                lf_error_set(err, LF_EDATA,
                             "%s: damping.stiffness_proportional must not be "
                             "negative",
                             path);
                goto fail;
            }
            for (q = 0; q < s->n * s->n; q++)
                s->C[q] = json_number_value(sp) * s->K[q];
        } else {
            lf_error_set(err, LF_EDATA,
                         "%s: \"damping\" needs \"ratio\" (Rayleigh) or "
                         "\"stiffness_proportional\"",
                         path);
            goto fail;
        }
    }
    if (lf_structure_check(s, err) != LF_OK) {
        lf_error_prefix(err, path);
        goto fail;
    }
    if ((j = json_object_get(root, "name")) != NULL && json_is_string(j))
        lf_text_escape(s->name, sizeof s->name, json_string_value(j)); /* it is printed */
    free(m);
    free(k);
    free(c);
    json_decref(root);
    return s;
fail:
    if (err && err->status == LF_OK)
        lf_error_set(err, LF_EDATA, "%s: bad structure file", path);
    free(m);
    free(k);
    free(c);
    lf_structure_free(s);
    json_decref(root);
    return NULL;
}

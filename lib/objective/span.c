/* lugrefit — the span of a few columns (objective/span.h), on GSL's
 * Householder QR with column pivoting. */
#include "objective/span.h"

#include "lugrefit/model.h"

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_permutation.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static void remove_span(const lf_span *o, double *a, size_t n)
{
    size_t b, i;
    for (b = 0; b < o->rank; b++) {
        const double *q = o->Q + b * n;
        double c = 0.0;
        for (i = 0; i < n; i++)
            c += q[i] * a[i];
        for (i = 0; i < n; i++)
            a[i] -= c * q[i];
    }
}

int lf_span_make(lf_span *s, const double *cols, size_t n, size_t p, const lf_span *outside,
                 double tol)
{
    gsl_matrix *A = NULL;
    gsl_vector *tau = NULL, *norm = NULL, *e = NULL;
    gsl_permutation *perm = NULL;
    double *a = NULL;
    size_t i, j, k, r;
    int signum, rc = -1;
    memset(s, 0, sizeof *s);
    s->n = n;
    s->p = p;
    if (p == 0 || n == 0)
        return 0;
    s->perm = malloc(p * sizeof *s->perm);
    s->cnorm = calloc(p, sizeof *s->cnorm);
    a = malloc(n * sizeof *a);
    A = gsl_matrix_alloc(n, p);
    tau = gsl_vector_alloc(p < n ? p : n);
    norm = gsl_vector_alloc(p);
    e = gsl_vector_alloc(n);
    perm = gsl_permutation_alloc(p);
    if (!s->perm || !s->cnorm || !a || !A || !tau || !norm || !e || !perm)
        goto done;
    for (j = 0; j < p; j++) {
        double nn = 0.0;
        memcpy(a, cols + j * n, n * sizeof *a);
        for (i = 0; i < n; i++)
            nn += a[i] * a[i];
        nn = sqrt(nn);
        s->cnorm[j] = nn > 0.0 && isfinite(nn) ? nn : 0.0;
        for (i = 0; i < n; i++)
            a[i] = s->cnorm[j] > 0.0 ? a[i] / s->cnorm[j] : 0.0;
        if (outside && outside->rank) {
            remove_span(outside, a, n);
            remove_span(outside, a, n);
        }
        for (i = 0; i < n; i++)
            gsl_matrix_set(A, i, j, a[i]);
    }
    if (gsl_linalg_QRPT_decomp(A, tau, perm, &signum, norm) != GSL_SUCCESS)
        goto done;
    for (r = 0; r < tau->size && fabs(gsl_matrix_get(A, r, r)) > tol; r++)
        ;
    s->rank = r;
    for (k = 0; k < p; k++)
        s->perm[k] = gsl_permutation_get(perm, k);
    if (r) {
        if (!(s->Q = malloc(n * r * sizeof *s->Q)) || !(s->R = calloc(r * r, sizeof *s->R)))
            goto done;
        for (k = 0; k < r; k++) {
            gsl_vector_set_basis(e, k);
            gsl_linalg_QR_Qvec(A, tau, e);
            memcpy(s->Q + k * n, e->data, n * sizeof(double));
            for (j = k; j < r; j++)
                s->R[k * r + j] = gsl_matrix_get(A, k, j);
        }
    }
    rc = 0;
done:
    free(a);
    gsl_matrix_free(A);
    gsl_vector_free(tau);
    gsl_vector_free(norm);
    gsl_vector_free(e);
    gsl_permutation_free(perm);
    if (rc != 0)
        lf_span_free(s);
    return rc;
}

void lf_span_free(lf_span *s)
{
    if (!s)
        return;
    free(s->Q);
    free(s->R);
    free(s->perm);
    free(s->cnorm);
    memset(s, 0, sizeof *s);
}

double lf_span_project(const lf_span *s, const double *y, double *g)
{
    double red = 0.0;
    size_t k, i;
    for (k = 0; k < s->rank; k++) {
        const double *q = s->Q + k * s->n;
        double c = 0.0;
        for (i = 0; i < s->n; i++)
            c += q[i] * y[i];
        if (g)
            g[k] = c;
        red += c * c;
    }
    return red;
}

void lf_span_coef(const lf_span *s, const double *y, double *beta)
{
    const size_t r = s->rank;
    double g[LF_MODEL_MAX_PARAMS], b[LF_MODEL_MAX_PARAMS];
    size_t k, j;
    for (k = 0; k < s->p; k++)
        beta[k] = 0.0;
    if (!r || r > LF_MODEL_MAX_PARAMS)
        return;
    lf_span_project(s, y, g);
    /* R·b = g (back substitution), then unpivot and unscale */
    for (k = r; k-- > 0;) {
        double t = g[k];
        for (j = k + 1; j < r; j++)
            t -= s->R[k * r + j] * b[j];
        b[k] = t / s->R[k * r + k];
    }
    for (k = 0; k < r; k++) {
        const size_t c = s->perm[k];
        beta[c] = s->cnorm[c] > 0.0 ? b[k] / s->cnorm[c] : 0.0;
    }
}

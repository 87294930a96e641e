/* lugrefit — private: the span of a few Jacobian columns, for the linear
 * algebra of the diagnosis's screening (score tests, Gauss–Newton steps,
 * what a refit absorbs).
 *
 * The columns are scaled to unit norm, projected out of another span
 * when given (twice, for orthogonality), and factored by Householder QR
 * with column pivoting (GSL's QRPT).  A column whose part outside the
 * others (and outside `outside`) is less than tol of its norm is dropped:
 * rank counts the kept ones.  Q (n × rank) is an orthonormal basis of the
 * kept part. */
#ifndef LF_OBJECTIVE_SPAN_H
#define LF_OBJECTIVE_SPAN_H

#include <stddef.h>

typedef struct lf_span {
    size_t n, p, rank;
    double *Q;       /* n × rank, column-major */
    double *R;       /* rank × rank upper triangle of the pivoted, scaled factor */
    size_t *perm;    /* [p]: column perm[k] is pivot k */
    double *cnorm;   /* [p]: the columns' norms (0: a zero column) */
} lf_span;

/* cols: n × p column-major (cols[k*n + i]); outside: a span the result is
 * orthogonal to, or NULL.  0 ok, -1 out of memory.  An empty span (rank
 * 0) for p == 0 or all-zero columns. */
int lf_span_make(lf_span *s, const double *cols, size_t n, size_t p, const lf_span *outside,
                 double tol);
void lf_span_free(lf_span *s);

/* g = Qᵀy (rank values); returns ‖g‖², the part of ‖y‖² inside the span. */
double lf_span_project(const lf_span *s, const double *y, double *g);

/* The least-squares coefficients (p values, 0 for dropped columns) of y
 * on the columns' parts outside `outside`. */
void lf_span_coef(const lf_span *s, const double *y, double *beta);

#endif

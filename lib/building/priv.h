/* lugrefit — private helpers of the building simulation (not installed).
 * Matrices are dense, row-major, double. */
#ifndef LF_BUILDING_PRIV_H
#define LF_BUILDING_PRIV_H

#include <stddef.h>

#include "lugrefit/status.h"

/* C (m×n) = A (m×k) · B (k×n).  C must not alias A or B. */
void lfb_matmul(size_t m, size_t k, size_t n, const double *A, const double *B, double *C);

/* Solves A·X = B in place (A n×n overwritten by its LU factors, B n×nrhs
 * overwritten by X), Gaussian elimination with partial pivoting.
 * LF_EINTERNAL when A is singular (a pivot below 1e-15 of its largest
 * entry). */
int lfb_solve(size_t n, size_t nrhs, double *A, double *B, lf_error *err);

/* 1 when the symmetric n×n A + shift·I has a Cholesky factor (positive
 * definite), 0 when not, -1 out of memory. */
int lfb_cholesky_ok(size_t n, const double *A, double shift);

/* E = exp(A) for an n×n matrix: Padé (13,13) with scaling and squaring
 * (Higham 2005, the [13/13] branch for every norm: one choice, checked
 * against an independent solution in the tests).  E must not alias A.
 * LF_EINTERNAL when the result is not finite. */
int lfb_expm(size_t n, const double *A, double *E, lf_error *err);

/* Exact zero-order-hold discretisation of dx/dt = A x + B u over a step h
 * (u held): Phi = exp(A h) (n×n), Gam = ∫0^h exp(A s) ds · B (n×m), from
 * the exponential of the (n+m)×(n+m) block matrix [[A, B], [0, 0]]·h. */
int lfb_c2d(size_t n, size_t m, const double *A, const double *B, double h, double *Phi,
            double *Gam, lf_error *err);

/* Monotonic clock [s]. */
double lfb_now(void);

/* 1-norm (largest column sum) of an m×n matrix. */
double lfb_norm1(size_t m, size_t n, const double *A);

/* Frobenius norm. */
double lfb_normf(size_t m, size_t n, const double *A);

#endif

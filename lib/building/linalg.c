/* lugrefit — dense linear algebra for the building simulation: products,
 * solves (LAPACK), the matrix exponential and the exact ZOH discretisation. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "building/priv.h"

double lfb_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void lfb_matmul(size_t m, size_t k, size_t n, const double *A, const double *B, double *C)
{
    size_t i, j, l;
    for (i = 0; i < m; i++) {
        double *c = C + i * n;
        for (j = 0; j < n; j++)
            c[j] = 0.0;
        for (l = 0; l < k; l++) {
            double a = A[i * k + l];
            const double *b = B + l * n;
            if (a == 0.0)
                continue;
            for (j = 0; j < n; j++)
                c[j] += a * b[j];
        }
    }
}

/* Gaussian elimination with partial pivoting, in place (the matrices here
 * are small — 2n + devices + 1 for the exponential — and LAPACK's first
 * calls cost a millisecond of binding and page faults in a 20 ms run). */
int lfb_solve(size_t n, size_t nrhs, double *A, double *B, lf_error *err)
{
    size_t i, j, k, p;
    double top = 0.0;
    for (i = 0; i < n * n; i++)
        if (fabs(A[i]) > top)
            top = fabs(A[i]);
    for (k = 0; k < n; k++) {
        double piv = fabs(A[k * n + k]);
        p = k;
        for (i = k + 1; i < n; i++)
            if (fabs(A[i * n + k]) > piv)
                piv = fabs(A[i * n + k]), p = i;
        if (!(piv > 1e-15 * top) || !isfinite(piv))
            return lf_error_set(err, LF_EINTERNAL, "singular matrix in a linear solve (pivot %zu)",
                                k + 1);
        if (p != k) {
            for (j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j], A[p * n + j] = t;
            }
            for (j = 0; j < nrhs; j++) {
                double t = B[k * nrhs + j];
                B[k * nrhs + j] = B[p * nrhs + j], B[p * nrhs + j] = t;
            }
        }
        for (i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            if (f == 0.0)
                continue;
            for (j = k + 1; j < n; j++)
                A[i * n + j] -= f * A[k * n + j];
            for (j = 0; j < nrhs; j++)
                B[i * nrhs + j] -= f * B[k * nrhs + j];
        }
    }
    for (k = n; k-- > 0;)
        for (j = 0; j < nrhs; j++) {
            double v = B[k * nrhs + j];
            for (i = k + 1; i < n; i++)
                v -= A[k * n + i] * B[i * nrhs + j];
            B[k * nrhs + j] = v / A[k * n + k];
        }
    return LF_OK;
}

int lfb_cholesky_ok(size_t n, const double *A, double shift)
{
    double *L = malloc((n ? n * n : 1) * sizeof *L);
    size_t i, j, k;
    int ok = 1;
    if (!L)
        return -1;
    memcpy(L, A, n * n * sizeof *L);
    for (i = 0; i < n; i++)
        L[i * n + i] += shift;
    for (j = 0; j < n && ok; j++) {
        double d = L[j * n + j];
        for (k = 0; k < j; k++)
            d -= L[j * n + k] * L[j * n + k];
        if (!(d > 0.0)) {
            ok = 0;
            break;
        }
        d = sqrt(d);
        L[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double v = L[i * n + j];
            for (k = 0; k < j; k++)
                v -= L[i * n + k] * L[j * n + k];
            L[i * n + j] = v / d;
        }
    }
    free(L);
    return ok;
}

double lfb_norm1(size_t m, size_t n, const double *A)
{
    size_t i, j;
    double best = 0.0;
    for (j = 0; j < n; j++) {
        double s = 0.0;
        for (i = 0; i < m; i++)
            s += fabs(A[i * n + j]);
        if (s > best)
            best = s;
    }
    return best;
}

double lfb_normf(size_t m, size_t n, const double *A)
{
    size_t i;
    double s = 0.0;
    for (i = 0; i < m * n; i++)
        s += A[i] * A[i];
    return sqrt(s);
}

/* Padé (13,13) with scaling and squaring (N. J. Higham, "The scaling and
 * squaring method for the matrix exponential revisited", SIAM J. Matrix
 * Anal. Appl. 26(4), 2005, Algorithm 2.3, the m = 13 branch). */
int lfb_expm(size_t n, const double *A, double *E, lf_error *err)
{
    static const double b[14] = {64764752532480000.0,
                                 32382376266240000.0,
                                 7771770303897600.0,
                                 1187353796428800.0,
                                 129060195264000.0,
                                 10559470521600.0,
                                 670442572800.0,
                                 33522128640.0,
                                 1323241920.0,
                                 40840800.0,
                                 960960.0,
                                 16380.0,
                                 182.0,
                                 1.0};
    const double theta13 = 5.371920351148152;
    size_t nn = n * n, i;
    double *w = NULL, *As, *A2, *A4, *A6, *U, *V, *T, *P;
    double norm, scale = 1.0;
    int s = 0, k, rc = LF_OK;
    if (n == 0)
        return LF_OK;
    w = malloc(8 * nn * sizeof *w);
    if (!w)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    As = w, A2 = w + nn, A4 = w + 2 * nn, A6 = w + 3 * nn, U = w + 4 * nn, V = w + 5 * nn,
    T = w + 6 * nn, P = w + 7 * nn;
    norm = lfb_norm1(n, n, A);
    if (!isfinite(norm)) {
        rc = lf_error_set(err, LF_EINTERNAL, "matrix exponential of a non-finite matrix");
        goto done;
    }
    if (norm > theta13) {
        s = (int)ceil(log2(norm / theta13));
        scale = ldexp(1.0, -s);
    }
    for (i = 0; i < nn; i++)
        As[i] = A[i] * scale;
    lfb_matmul(n, n, n, As, As, A2);
    lfb_matmul(n, n, n, A2, A2, A4);
    lfb_matmul(n, n, n, A4, A2, A6);
    /* U = A·[A6(b13 A6 + b11 A4 + b9 A2) + b7 A6 + b5 A4 + b3 A2 + b1 I] */
    for (i = 0; i < nn; i++)
        T[i] = b[13] * A6[i] + b[11] * A4[i] + b[9] * A2[i];
    lfb_matmul(n, n, n, A6, T, P);
    for (i = 0; i < nn; i++)
        P[i] += b[7] * A6[i] + b[5] * A4[i] + b[3] * A2[i];
    for (i = 0; i < n; i++)
        P[i * n + i] += b[1];
    lfb_matmul(n, n, n, As, P, U);
    /* V = A6(b12 A6 + b10 A4 + b8 A2) + b6 A6 + b4 A4 + b2 A2 + b0 I */
    for (i = 0; i < nn; i++)
        T[i] = b[12] * A6[i] + b[10] * A4[i] + b[8] * A2[i];
    lfb_matmul(n, n, n, A6, T, V);
    for (i = 0; i < nn; i++)
        V[i] += b[6] * A6[i] + b[4] * A4[i] + b[2] * A2[i];
    for (i = 0; i < n; i++)
        V[i * n + i] += b[0];
    /* (V − U)·E = V + U */
    for (i = 0; i < nn; i++) {
        T[i] = V[i] - U[i];
        E[i] = V[i] + U[i];
    }
    if ((rc = lfb_solve(n, n, T, E, err)) != LF_OK)
        goto done;
    for (k = 0; k < s; k++) {
        lfb_matmul(n, n, n, E, E, P);
        memcpy(E, P, nn * sizeof *E);
    }
    for (i = 0; i < nn; i++)
        if (!isfinite(E[i])) {
            rc = lf_error_set(err, LF_EINTERNAL, "matrix exponential overflowed");
            goto done;
        }
done:
    free(w);
    return rc;
}

int lfb_c2d(size_t n, size_t m, const double *A, const double *B, double h, double *Phi,
            double *Gam, lf_error *err)
{
    size_t N = n + m, i, j;
    double *Z = calloc(2 * N * N, sizeof *Z), *E;
    int rc;
    if (!Z)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    E = Z + N * N;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++)
            Z[i * N + j] = A[i * n + j] * h;
        for (j = 0; j < m; j++)
            Z[i * N + n + j] = B[i * m + j] * h;
    }
    if ((rc = lfb_expm(N, Z, E, err)) == LF_OK) {
        for (i = 0; i < n; i++) {
            for (j = 0; j < n; j++)
                Phi[i * n + j] = E[i * N + j];
            for (j = 0; j < m; j++)
                Gam[i * m + j] = E[i * N + n + j];
        }
    }
    free(Z);
    return rc;
}

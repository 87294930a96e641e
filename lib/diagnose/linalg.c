/* lugrefit — the diagnosis' small dense linear algebra (see priv.h). */
#include <math.h>
#include <string.h>

#include "diagnose/priv.h"

/* ---- orthonormalisation (modified Gram–Schmidt, two passes) ------------ */

/* Orthonormalises the p columns of A (n × p, column-major, overwritten by
 * Q) against the orthonormal columns of B (n × nb) and among themselves.
 * Column j is dropped (Q_j = 0, keep[j] = 0) when less than tol of its
 * norm is left.  R (p × p, R[i*p + j]) is the upper-triangular factor of
 * the part of A outside B: A⊥_j = Σ_{i<=j} R[i][j]·Q_i.  Returns the rank. */
size_t dg_gs_orth(const double *B, size_t nb, double *A, size_t n, size_t p, double tol,
                      double *R, unsigned char *keep)
{
    size_t i, j, b, pass, rank = 0;
    memset(R, 0, p * p * sizeof *R);
    for (j = 0; j < p; j++) {
        double *a = A + j * n, norm0 = 0.0, nrm = 0.0;
        for (i = 0; i < n; i++)
            norm0 += a[i] * a[i];
        norm0 = sqrt(norm0);
        for (pass = 0; pass < 2; pass++) {
            for (b = 0; b < nb; b++) {
                const double *q = B + b * n;
                double c = 0.0;
                for (i = 0; i < n; i++)
                    c += q[i] * a[i];
                for (i = 0; i < n; i++)
                    a[i] -= c * q[i];
            }
            for (b = 0; b < j; b++) {
                const double *q = A + b * n;
                double c = 0.0;
                if (!keep[b])
                    continue;
                for (i = 0; i < n; i++)
                    c += q[i] * a[i];
                for (i = 0; i < n; i++)
                    a[i] -= c * q[i];
                R[b * p + j] += c;
            }
        }
        for (i = 0; i < n; i++)
            nrm += a[i] * a[i];
        nrm = sqrt(nrm);
        if (!(norm0 > 0.0) || !(nrm > tol * norm0) || !isfinite(nrm)) {
            keep[j] = 0;
            memset(a, 0, n * sizeof *a);
            continue;
        }
        keep[j] = 1;
        R[j * p + j] = nrm;
        for (i = 0; i < n; i++)
            a[i] /= nrm;
        rank++;
    }
    return rank;
}

/* g = Qᵀy (p values; 0 for dropped columns). */
void dg_gs_project(const double *Q, size_t n, size_t p, const unsigned char *keep,
                       const double *y, double *g)
{
    size_t i, j;
    for (j = 0; j < p; j++) {
        double c = 0.0;
        if (keep[j])
            for (i = 0; i < n; i++)
                c += Q[j * n + i] * y[i];
        g[j] = c;
    }
}

/* Solves R·β = g over the kept columns (β = 0 for dropped ones). */
void dg_gs_solve(const double *R, size_t p, const unsigned char *keep, const double *g,
                     double *beta)
{
    size_t jj;
    for (jj = p; jj-- > 0;) {
        size_t k;
        double s = g[jj];
        if (!keep[jj]) {
            beta[jj] = 0.0;
            continue;
        }
        for (k = jj + 1; k < p; k++)
            if (keep[k])
                s -= R[jj * p + k] * beta[k];
        beta[jj] = s / R[jj * p + jj];
    }
}


/* One-sided Jacobi SVD of the p × p matrix W (row-major, overwritten by
 * U·Σ column-wise): on return sigma[j] = ‖column j‖, V (p × p, row-major)
 * with W_in = U·diag(sigma)·Vᵀ, and the columns of W are U_j·sigma_j. */
void dg_svd_small(double *W, size_t p, double *sigma, double *V)
{
    size_t i, j, k, sweep;
    for (i = 0; i < p; i++)
        for (j = 0; j < p; j++)
            V[i * p + j] = i == j;
    for (sweep = 0; sweep < 60; sweep++) {
        double off = 0.0;
        for (j = 0; j + 1 < p; j++)
            for (k = j + 1; k < p; k++) {
                double a = 0, b = 0, c = 0, zeta, t, cs, sn;
                for (i = 0; i < p; i++) {
                    a += W[i * p + j] * W[i * p + j];
                    b += W[i * p + k] * W[i * p + k];
                    c += W[i * p + j] * W[i * p + k];
                }
                if (c == 0.0 || fabs(c) <= 1e-15 * sqrt(a * b))
                    continue;
                off = fmax(off, fabs(c) / sqrt(a * b));
                zeta = (b - a) / (2.0 * c);
                t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                cs = 1.0 / sqrt(1.0 + t * t);
                sn = cs * t;
                for (i = 0; i < p; i++) {
                    double wj = W[i * p + j], wk = W[i * p + k];
                    W[i * p + j] = cs * wj - sn * wk;
                    W[i * p + k] = sn * wj + cs * wk;
                    wj = V[i * p + j];
                    wk = V[i * p + k];
                    V[i * p + j] = cs * wj - sn * wk;
                    V[i * p + k] = sn * wj + cs * wk;
                }
            }
        if (off < 1e-15)
            break;
    }
    for (j = 0; j < p; j++) {
        double s2 = 0.0;
        for (i = 0; i < p; i++)
            s2 += W[i * p + j] * W[i * p + j];
        sigma[j] = sqrt(s2);
    }
}

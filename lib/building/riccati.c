/* lugrefit — the continuous algebraic Riccati equation by the ordered
 * Schur form of the Hamiltonian (Laub 1979), and the LQR weights. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "building/lapack.h"
#include "building/priv.h"
#include "lugrefit/building.h"

void lf_lqr_default_options(lf_lqr_options *opt)
{
    if (!opt)
        return;
    opt->drift_ref = 0.002;
    opt->vel_ref = 0.0;
    opt->force_ref = 200e3;
}

static lapack_logical select_stable(const double *wr, const double *wi)
{
    (void)wi;
    return *wr < 0.0;
}

/* relative residual of Aᵀ P + P A − P G P + Q (work: 4 n² doubles) */
static double care_residual(size_t n, const double *A, const double *G, const double *Q,
                            const double *P, double *work)
{
    double *PA = work, *PG = work + n * n, *PGP = work + 2 * n * n, *L = work + 3 * n * n;
    double nq, nl, ng, nr = 0.0;
    size_t i, j;
    lfb_matmul(n, n, n, P, A, PA);
    lfb_matmul(n, n, n, P, G, PG);
    lfb_matmul(n, n, n, PG, P, PGP);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            L[i * n + j] = PA[i * n + j] + PA[j * n + i]; /* (PA)ᵀ = Aᵀ P for symmetric P */
    for (i = 0; i < n * n; i++) {
        double r = L[i] - PGP[i] + Q[i];
        nr += r * r;
    }
    nr = sqrt(nr);
    nq = lfb_normf(n, n, Q);
    nl = lfb_normf(n, n, L);
    ng = lfb_normf(n, n, PGP);
    return nr / (nq + nl + ng > 0 ? nq + nl + ng : 1.0);
}

int lf_care_solve(size_t n, size_t m, const double *A, const double *B, const double *Q,
                  const double *R, double *P, double *rel_residual, lf_error *err)
{
    size_t N = 2 * n, i, j;
    double *H = NULL, *U = NULL, *wr = NULL, *wi = NULL, *G = NULL, *RiBt = NULL, *Rc = NULL;
    double *U11t = NULL, *X = NULL, *work = NULL, *scl = NULL, res;
    lapack_int sdim = 0, info;
    int rc = LF_OK;
    if (!A || !B || !Q || !R || !P || n == 0 || m == 0)
        return lf_error_set(err, LF_EINTERNAL, "lf_care_solve: bad arguments");
    if ((rc = lfb_lapack_load(err)) != LF_OK)
        return rc;
    H = malloc(N * N * sizeof *H);
    U = malloc(N * N * sizeof *U);
    wr = malloc(N * sizeof *wr);
    wi = malloc(N * sizeof *wi);
    G = malloc(n * n * sizeof *G);
    RiBt = malloc(m * n * sizeof *RiBt);
    Rc = malloc(m * m * sizeof *Rc);
    U11t = malloc(n * n * sizeof *U11t);
    X = malloc(n * n * sizeof *X);
    work = malloc(4 * n * n * sizeof *work);
    scl = malloc(N * sizeof *scl);
    if (!scl || !H || !U || !wr || !wi || !G || !RiBt || !Rc || !U11t || !X || !work) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    /* G = B R⁻¹ Bᵀ: R X = Bᵀ */
    memcpy(Rc, R, m * m * sizeof *Rc);
    for (i = 0; i < m; i++)
        for (j = 0; j < n; j++)
            RiBt[i * n + j] = B[j * m + i];
    if (lfb_solve(m, n, Rc, RiBt, err) != LF_OK) {
        rc = lf_error_set(err, LF_EINTERNAL, "the LQR weight R is singular");
        goto done;
    }
    lfb_matmul(n, m, n, B, RiBt, G);
    for (i = 0; i < n; i++)
        for (j = 0; j < i; j++) {
            double v = 0.5 * (G[i * n + j] + G[j * n + i]);
            G[i * n + j] = G[j * n + i] = v;
        }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            H[i * N + j] = A[i * n + j];
            H[i * N + n + j] = -G[i * n + j];
            H[(n + i) * N + j] = -Q[i * n + j];
            H[(n + i) * N + n + j] = -A[j * n + i];
        }
    /* Balance H by a diagonal similarity D⁻¹ H D (LAPACK dgebal, scaling
     * only): its stable invariant subspace is D⁻¹ times H's, and the
     * Schur vectors of the balanced matrix are computed far more
     * accurately when the weights make H's blocks differ by many orders
     * of magnitude (drift weights of 1e4..1e7 against G ~ 1). */
    {
        lapack_int ilo, ihi;
        if (LAPACKE_dgebal(LAPACK_ROW_MAJOR, 'S', (lapack_int)N, H, (lapack_int)N, &ilo, &ihi,
                           scl) != 0) {
            rc = lf_error_set(err, LF_EINTERNAL, "balancing the Hamiltonian failed (dgebal)");
            goto done;
        }
    }
    info = LAPACKE_dgees(LAPACK_ROW_MAJOR, 'V', 'S', select_stable, (lapack_int)N, H, (lapack_int)N,
                         &sdim, wr, wi, U, (lapack_int)N);
    if (info != 0 && info != (lapack_int)N + 2) {
        rc = lf_error_set(err, LF_EINTERNAL,
                          "the Schur form of the Hamiltonian failed (dgees "
                          "info %d)",
                          (int)info);
        goto done;
    }
    if ((size_t)sdim != n) {
        rc = lf_error_set(err, LF_EINTERNAL,
                          "the Hamiltonian has %d stable eigenvalues, not %zu: "
                          "no stabilising Riccati solution (is (A, B) stabilisable?)",
                          (int)sdim, n);
        goto done;
    }
    /* undo the balancing: the subspace of H is D·U; then
     * P U11 = U21  ⇔  U11ᵀ Pᵀ = U21ᵀ */
    for (i = 0; i < N; i++)
        for (j = 0; j < n; j++)
            U[i * N + j] *= scl[i];
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            U11t[i * n + j] = U[j * N + i];
            X[i * n + j] = U[(n + j) * N + i];
        }
    if (lfb_solve(n, n, U11t, X, err) != LF_OK) {
        rc = lf_error_set(err, LF_EINTERNAL,
                          "U11 of the Schur vectors is singular: no "
                          "stabilising Riccati solution");
        goto done;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            P[i * n + j] = 0.5 * (X[j * n + i] + X[i * n + j]);
    res = care_residual(n, A, G, Q, P, work);
    if (rel_residual)
        *rel_residual = res;
    if (!isfinite(res))
        rc = lf_error_set(err, LF_EINTERNAL, "the Riccati solution is not finite");
done:
    free(H);
    free(U);
    free(wr);
    free(wi);
    free(G);
    free(RiBt);
    free(Rc);
    free(U11t);
    free(X);
    free(work);
    free(scl);
    return rc;
}

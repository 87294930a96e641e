/* lugrefit — the replay inner loops (see kernel.h). */
#include "replay/kernel.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "lugrefit/model.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__)
#define LF_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LF_CLONES
#endif

#define LF_BLOCK 256

double lf_exp_nonpos(double x) { return lf_exp_nonpos_inline(x); }

/* Prepares samples [i0, i0+m) : e, c, a, zss.  tb = t + i0 - 1 and
 * vb = v + i0, so that the loop indexes from 0. */
LF_CLONES static void prepare(const double *restrict p, const double *restrict tb,
                              const double *restrict vb, size_t m, double *restrict E,
                              double *restrict C, double *restrict A, double *restrict Z)
{
    const double inv_vs = 1.0 / p[LF_P_VS], fc = p[LF_P_FC], df = p[LF_P_FS] - p[LF_P_FC];
    const double s0 = p[LF_P_SIGMA0], inv_s0 = 1.0 / p[LF_P_SIGMA0];
    size_t j;
    for (j = 0; j < m; j++) {
        double vi = vb[j], h = tb[j + 1] - tb[j];
        double r = vi * inv_vs, r2 = r * r;
        double g = fc + df * lf_exp_nonpos_inline(-r2);
        double a = s0 * fabs(vi) / g;
        double sgn = (double)((vi > 0.0) - (vi < 0.0));
        double zss = sgn * g * inv_s0;
        double e = lf_exp_nonpos_inline(-(a * h));
        E[j] = e;
        C[j] = (1.0 - e) * zss;
        A[j] = a;
        Z[j] = zss;
    }
}

/* As prepare, plus g(v) and the Stribeck factor exp(−(v/vs)²) (for the
 * sensitivities). */
LF_CLONES static void prepare_full(const double *restrict p, const double *restrict tb,
                                   const double *restrict vb, size_t m, double *restrict E,
                                   double *restrict C, double *restrict A, double *restrict Z,
                                   double *restrict G, double *restrict ES)
{
    const double inv_vs = 1.0 / p[LF_P_VS], fc = p[LF_P_FC], df = p[LF_P_FS] - p[LF_P_FC];
    const double s0 = p[LF_P_SIGMA0], inv_s0 = 1.0 / p[LF_P_SIGMA0];
    size_t j;
    for (j = 0; j < m; j++) {
        double vi = vb[j], h = tb[j + 1] - tb[j];
        double r = vi * inv_vs, r2 = r * r;
        double es = lf_exp_nonpos_inline(-r2);
        double g = fc + df * es;
        double a = s0 * fabs(vi) / g;
        double sgn = (double)((vi > 0.0) - (vi < 0.0));
        double zss = sgn * g * inv_s0;
        double e = lf_exp_nonpos_inline(-(a * h));
        E[j] = e;
        C[j] = (1.0 - e) * zss;
        A[j] = a;
        Z[j] = zss;
        G[j] = g;
        ES[j] = es;
    }
}

void lf_kernel_replay_part(const double *p, const double *t, const double *v, size_t a,
                           size_t b, double *zstate, double *force, double *zout)
{
    double E[LF_BLOCK], C[LF_BLOCK], A[LF_BLOCK], Z[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    double z = *zstate;
    const size_t a0 = a; /* force and zout are indexed from a0 */
    size_t i0, j;
    if (a >= b)
        return;
    if (a == 0) {
        force[0] = s2 * v[0];
        if (zout)
            zout[0] = 0.0;
        z = 0.0;
        a = 1;
    }
    for (i0 = a; i0 < b; i0 += LF_BLOCK) {
        size_t m = b - i0 < LF_BLOCK ? b - i0 : LF_BLOCK;
        double zz = z;
        prepare(p, t + i0 - 1, v + (i0 - a0), m, E, C, A, Z);
        for (j = 0; j < m; j++) {
            double zdot;
            z = E[j] * z + C[j];
            zdot = A[j] * (Z[j] - z);
            force[i0 + j - a0] = s0 * z + s1 * zdot + s2 * v[i0 + j - a0];
        }
        if (zout) {
            /* recompute z for the block (cheap) rather than slow the loop */
            for (j = 0; j < m; j++) {
                zz = E[j] * zz + C[j];
                zout[i0 + j - a0] = zz;
            }
        }
    }
    *zstate = z;
}

void lf_kernel_replay(const double *p, const double *t, const double *v, size_t n,
                      double *force, double *zout)
{
    double z = 0.0;
    lf_kernel_replay_part(p, t, v, 0, n, &z, force, zout);
}

double lf_kernel_ssr(const double *p, const double *t, const double *v, const double *f,
                     const unsigned char *mask, size_t n)
{
    double E[LF_BLOCK], C[LF_BLOCK], A[LF_BLOCK], Z[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    double z = 0.0, ssr, r;
    size_t i0, j;
    if (!n)
        return 0.0;
    r = f[0] - s2 * v[0];
    ssr = (!mask || mask[0]) ? r * r : 0.0;
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        prepare(p, t + i0 - 1, v + i0, m, E, C, A, Z);
        if (!mask) {
            for (j = 0; j < m; j++) {
                z = E[j] * z + C[j];
                r = f[i0 + j] - (s0 * z + s1 * A[j] * (Z[j] - z) + s2 * v[i0 + j]);
                ssr += r * r;
            }
        } else {
            for (j = 0; j < m; j++) {
                z = E[j] * z + C[j];
                r = f[i0 + j] - (s0 * z + s1 * A[j] * (Z[j] - z) + s2 * v[i0 + j]);
                ssr += mask[i0 + j] ? r * r : 0.0;
            }
        }
    }
    return ssr;
}

void lf_kernel_vp_sums(const double *p, const double *t, const double *v, const double *f,
                       const unsigned char *mask, size_t n, double *sums)
{
    double E[LF_BLOCK], C[LF_BLOCK], A[LF_BLOCK], Z[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0];
    double z = 0.0, S0 = 0, S1 = 0, S2 = 0, S3 = 0, S4 = 0, S5 = 0;
    size_t i0, j;
    if (n && (!mask || mask[0])) {
        double y = f[0];
        S2 += v[0] * v[0];
        S4 += v[0] * y;
        S5 += y * y;
    }
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        prepare(p, t + i0 - 1, v + i0, m, E, C, A, Z);
        for (j = 0; j < m; j++) {
            double w, y, vv = v[i0 + j];
            z = E[j] * z + C[j];
            if (mask && !mask[i0 + j])
                continue;
            w = A[j] * (Z[j] - z);
            y = f[i0 + j] - s0 * z;
            S0 += w * w;
            S1 += w * vv;
            S2 += vv * vv;
            S3 += w * y;
            S4 += vv * y;
            S5 += y * y;
        }
    }
    sums[0] = S0;
    sums[1] = S1;
    sums[2] = S2;
    sums[3] = S3;
    sums[4] = S4;
    sums[5] = S5;
}

void lf_kernel_jacobian(const double *p, const double *t, const double *v, size_t n,
                        size_t np, double *force, double *dF)
{
    double E[LF_BLOCK], C[LF_BLOCK], A[LF_BLOCK], Z[LF_BLOCK], G[LF_BLOCK], ES[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    const double dfs = p[LF_P_FS] - p[LF_P_FC], vs = p[LF_P_VS], inv_s0 = 1.0 / s0;
    /* sensitivities of z to σ0, Fc, Fs, vs */
    double z = 0.0, d0 = 0.0, d1 = 0.0, d2 = 0.0, d3 = 0.0;
    size_t i0, j;
    if (!n)
        return;
    force[0] = s2 * v[0];
    memset(dF, 0, np * sizeof *dF);
    dF[LF_P_SIGMA2] = v[0];
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        prepare_full(p, t + i0 - 1, v + i0, m, E, C, A, Z, G, ES);
        for (j = 0; j < m; j++) {
            const size_t i = i0 + j;
            const double vi = v[i], hh = t[i] - t[i - 1];
            const double e = E[j], a = A[j], zss = Z[j], g = G[j], es = ES[j];
            const double zprev = z, rg = 1.0 / g, r = vi / vs;
            /* ∂g/g for Fc, Fs, vs */
            const double g1 = (1.0 - es) * rg, g2 = es * rg, g3 = dfs * es * 2.0 * r * r / vs * rg;
            double *row = dF + i * np, w, da, dzss, de, dw;
            z = e * zprev + C[j];
            w = a * (zss - z);
            /* σ0: ∂a = a/σ0, ∂zss = −zss/σ0 */
            da = a * inv_s0;
            dzss = -zss * inv_s0;
            de = -hh * e * da;
            d0 = e * d0 + zprev * de - de * zss + (1.0 - e) * dzss;
            dw = da * (zss - z) + a * (dzss - d0);
            row[LF_P_SIGMA0] = z + s0 * d0 + s1 * dw;
            /* Fc, Fs, vs: ∂a = −a·∂g/g, ∂zss = zss·∂g/g */
#define LF_GPARAM(dk, gk, col)                                             \
    da = -a * (gk);                                                        \
    dzss = zss * (gk);                                                     \
    de = -hh * e * da;                                                     \
    dk = e * dk + zprev * de - de * zss + (1.0 - e) * dzss;                \
    dw = da * (zss - z) + a * (dzss - dk);                                 \
    row[col] = s0 * dk + s1 * dw;
            LF_GPARAM(d1, g1, LF_P_FC)
            LF_GPARAM(d2, g2, LF_P_FS)
            LF_GPARAM(d3, g3, LF_P_VS)
#undef LF_GPARAM
            row[LF_P_SIGMA1] = w;
            row[LF_P_SIGMA2] = vi;
            force[i] = s0 * z + s1 * w + s2 * vi;
        }
    }
}

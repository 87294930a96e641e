/* lugrefit — the replay inner loops (see kernel.h). */
#include "replay/kernel.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "lugrefit/model.h"
#include "replay/between.h"
#include "replay/simd.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__)
#define LF_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define LF_CLONES
#endif

#define LF_BLOCK 256

double lf_exp_nonpos(double x) { return lf_exp_nonpos_inline(x); }

/* One interval's exact-ZOH coefficients in two halves, on LF_VW values at
 * once (simd.h: consecutive samples of one set in prepare, one sample of
 * LF_VW sets in the batched kernel — the same bits either way).  Two
 * passes rather than one keep each iteration's chain of dependent
 * operations short enough for the processor to overlap many iterations.
 *   zoh_a: a = σ0·|v|/g(v), z_ss = sign(v)·g/σ0 and x = −a·h for the
 *          velocity vi held over h;
 *   zoh_e: e = exp(x), c = (1 − e)·z_ss. */
LF_VI void zoh_a(lf_vd vi, lf_vd h, lf_vd inv_vs, lf_vd fc, lf_vd df, lf_vd s0, lf_vd inv_s0,
                 lf_vd *a_out, lf_vd *z_out, lf_vd *x_out)
{
    lf_vd r = vi * inv_vs, r2 = r * r;
    lf_vd g = fc + df * lf_v_exp_nonpos(-r2);
    lf_vd a = s0 * lf_v_abs(vi) / g;
    *a_out = a;
    *z_out = lf_v_sign(vi) * g * inv_s0;
    *x_out = -(a * h);
}

LF_VI void zoh_e(lf_vd x, lf_vd zss, lf_vd *e_out, lf_vd *c_out)
{
    lf_vd e = lf_v_exp_nonpos(x);
    *e_out = e;
    *c_out = (1.0 - e) * zss;
}

/* The velocities and steps of intervals j..j+LF_VW−1 of a block (vb[j],
 * tb[j+1] − tb[j]); past m, copies of the last interval. */
LF_VI void load_intervals(const double *tb, const double *vb, size_t j, size_t m, lf_vd *vi,
                          lf_vd *h)
{
    if (j + LF_VW <= m) {
        *vi = lf_v_load(vb + j);
        *h = lf_v_load(tb + j + 1) - lf_v_load(tb + j);
    } else {
        double vp[LF_VW], hp[LF_VW];
        size_t k;
        for (k = 0; k < LF_VW; k++) {
            size_t q = j + k < m ? j + k : m - 1;
            vp[k] = vb[q];
            hp[k] = tb[q + 1] - tb[q];
        }
        *vi = lf_v_load(vp);
        *h = lf_v_load(hp);
    }
}

/* Prepares samples [i0, i0+m) : e, c, a, zss (arrays of LF_BLOCK values,
 * a multiple of LF_VW; m <= LF_BLOCK; past m the values are junk).
 * tb = t + i0 - 1 and vb = v + i0, so that the loop indexes from 0. */
LF_CLONES static void prepare(const double *restrict p, const double *restrict tb,
                              const double *restrict vb, size_t m, double *restrict E,
                              double *restrict C, double *restrict A, double *restrict Z)
{
    const lf_vd inv_vs = lf_v_set1(1.0 / p[LF_P_VS]), fc = lf_v_set1(p[LF_P_FC]);
    const lf_vd df = lf_v_set1(p[LF_P_FS] - p[LF_P_FC]), s0 = lf_v_set1(p[LF_P_SIGMA0]);
    const lf_vd inv_s0 = lf_v_set1(1.0 / p[LF_P_SIGMA0]);
    size_t j;
    for (j = 0; j < m; j += LF_VW) {
        lf_vd vi, h, a, zss, x;
        load_intervals(tb, vb, j, m, &vi, &h);
        zoh_a(vi, h, inv_vs, fc, df, s0, inv_s0, &a, &zss, &x);
        lf_v_store(A + j, a);
        lf_v_store(Z + j, zss);
        lf_v_store(E + j, x); /* x = −a·h until the second pass */
    }
    for (j = 0; j < m; j += LF_VW) {
        lf_vd e, c;
        zoh_e(lf_v_load(E + j), lf_v_load(Z + j), &e, &c);
        lf_v_store(E + j, e);
        lf_v_store(C + j, c);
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
                r = f[i0 + j] - (s0 * z + s1 * (A[j] * (Z[j] - z)) + s2 * v[i0 + j]);
                ssr += r * r;
            }
        } else {
            for (j = 0; j < m; j++) {
                z = E[j] * z + C[j];
                r = f[i0 + j] - (s0 * z + s1 * (A[j] * (Z[j] - z)) + s2 * v[i0 + j]);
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
    double z = 0.0, S[6] = {0, 0, 0, 0, 0, 0};
    size_t i0, j;
    if (n && (!mask || mask[0])) {
        double y = f[0];
        LF_VP_ADD(S, 0.0, v[0], y); /* z = 0: adds +0 to the w sums */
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
            LF_VP_ADD(S, w, vv, y);
        }
    }
    memcpy(sums, S, sizeof S);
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

/* ---- the batched kernel: LF_LANES parameter sets in lock-step ----------
 *
 * The lanes' states and sums are arrays of LF_LANES; every sample runs the
 * same expressions as the one-set pass above (zoh_coef), lane by lane, in
 * an inner loop the compiler maps onto SIMD registers (AVX-512: one
 * register per array).  The sequential chain z ← e·z + c is then
 * LF_LANES independent chains, so its latency is hidden as well. */

void lf_lanes_make(lf_lanes *L, const double *P, size_t ld, size_t nsets)
{
    size_t l;
    L->n = nsets < LF_LANES ? nsets : LF_LANES;
    for (l = 0; l < LF_LANES; l++) {
        const double *p = P + (l < L->n ? l : 0) * ld; /* spare lanes copy the first */
        L->s0[l] = p[LF_P_SIGMA0];
        L->s1[l] = p[LF_P_SIGMA1];
        L->s2[l] = p[LF_P_SIGMA2];
        L->fc[l] = p[LF_P_FC];
        L->df[l] = p[LF_P_FS] - p[LF_P_FC];
        L->inv_vs[l] = 1.0 / p[LF_P_VS];
        L->inv_s0[l] = 1.0 / p[LF_P_SIGMA0];
        L->kn[l] = LF_BETWEEN_KAPPA * fabs(L->df[l]) * L->inv_vs[l];
        L->p[l] = p;
    }
}

/* The lanes' coefficients for intervals [i0, i0+m) (tb = t + i0 − 1,
 * vb = v + i0): row j holds interval j of every lane, as prepare computes
 * it for one set. */
#define LF_LBLOCK 64
typedef struct lane_block {
    lf_vd E[LF_LBLOCK], C[LF_LBLOCK], A[LF_LBLOCK], Z[LF_LBLOCK];
} lane_block;

LF_VI void prepare_lanes(const lf_lane_par *q, const double *restrict tb, const double *restrict vb,
                         size_t m, lane_block *restrict B)
{
    size_t j;
    for (j = 0; j < m; j++)
        zoh_a(lf_v_set1(vb[j]), lf_v_set1(tb[j + 1] - tb[j]), q->inv_vs, q->fc, q->df, q->s0,
              q->inv_s0, &B->A[j], &B->Z[j], &B->E[j]);
    for (j = 0; j < m; j++)
        zoh_e(B->E[j], B->Z[j], &B->E[j], &B->C[j]);
}

LF_CLONES void lf_kernel_ssr_lanes(const lf_lanes *restrict L, const double *restrict t,
                                   const double *restrict v, const double *restrict f,
                                   const unsigned char *restrict mask, size_t n,
                                   double *restrict ssr)
{
    lane_block B;
    lf_lane_par q;
    lf_vd z = lf_v_set1(0.0), s = lf_v_set1(0.0);
    size_t i0, j;
    lf_lane_par_load(L, &q);
    if (n && (!mask || mask[0])) {
        lf_vd r = f[0] - q.s2 * v[0];
        s = r * r;
    }
    for (i0 = 1; i0 < n; i0 += LF_LBLOCK) {
        size_t m = n - i0 < LF_LBLOCK ? n - i0 : LF_LBLOCK;
        prepare_lanes(&q, t + i0 - 1, v + i0, m, &B);
        for (j = 0; j < m; j++) {
            const double vi = v[i0 + j], fi = f[i0 + j];
            lf_vd r;
            z = B.E[j] * z + B.C[j];
            r = fi - (q.s0 * z + q.s1 * (B.A[j] * (B.Z[j] - z)) + q.s2 * vi);
            if (!mask || mask[i0 + j])
                s += r * r;
        }
    }
    lf_v_store(ssr, s);
}

LF_CLONES void lf_kernel_vp_sums_lanes(const lf_lanes *restrict L, const double *restrict t,
                                       const double *restrict v, const double *restrict f,
                                       const unsigned char *restrict mask, size_t n,
                                       double *restrict sums)
{
    lane_block B;
    lf_lane_par q;
    lf_vd z = lf_v_set1(0.0), S[6];
    size_t i0, j;
    lf_lane_sums_start(L, &q, S);
    if (n && (!mask || mask[0])) {
        double y = f[0];
        LF_VP_ADD(S, 0.0, v[0], y); /* z = 0: adds +0 to the w sums */
    }
    for (i0 = 1; i0 < n; i0 += LF_LBLOCK) {
        size_t m = n - i0 < LF_LBLOCK ? n - i0 : LF_LBLOCK;
        prepare_lanes(&q, t + i0 - 1, v + i0, m, &B);
        for (j = 0; j < m; j++) {
            const double vv = v[i0 + j], fi = f[i0 + j];
            lf_vd w, y;
            z = B.E[j] * z + B.C[j];
            if (mask && !mask[i0 + j])
                continue;
            w = B.A[j] * (B.Z[j] - z);
            y = fi - q.s0 * z;
            LF_VP_ADD(S, w, vv, y);
        }
    }
    lf_v_put_sums6(S, sums);
}

/* ---- a trajectory shared by many (σ1, σ2) ------------------------------ */

void lf_kernel_zw(const double *p, const double *t, const double *v, size_t n, double *zo,
                  double *wo)
{
    double E[LF_BLOCK], C[LF_BLOCK], A[LF_BLOCK], Z[LF_BLOCK];
    double z = 0.0;
    size_t i0, j;
    if (!n)
        return;
    zo[0] = 0.0;
    wo[0] = 0.0;
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        prepare(p, t + i0 - 1, v + i0, m, E, C, A, Z);
        for (j = 0; j < m; j++) {
            z = E[j] * z + C[j];
            zo[i0 + j] = z;
            wo[i0 + j] = A[j] * (Z[j] - z);
        }
    }
}

/* Cells per pass of lf_kernel_cells_ssr: four vectors, so that each
 * sample's broadcast values serve 32 sums. */
#define LF_CELLS_PASS (4 * LF_VW)

LF_CLONES void lf_kernel_cells_ssr(const double *restrict z, const double *restrict w,
                                   const double *restrict vv, const double *restrict f,
                                   const unsigned char *restrict mask, size_t n, double s0,
                                   const double *restrict s1, const double *restrict s2,
                                   size_t ncells, double *restrict ssr)
{
    size_t c0, i, l;
    for (c0 = 0; c0 < ncells; c0 += LF_CELLS_PASS) {
        double a1[LF_CELLS_PASS], a2[LF_CELLS_PASS], out[LF_CELLS_PASS];
        lf_vd q1[4], q2[4], s[4];
        size_t cnt = ncells - c0 < LF_CELLS_PASS ? ncells - c0 : LF_CELLS_PASS, g;
        for (l = 0; l < LF_CELLS_PASS; l++) {
            a1[l] = s1[c0 + (l < cnt ? l : 0)];
            a2[l] = s2[c0 + (l < cnt ? l : 0)];
        }
        for (g = 0; g < 4; g++) {
            q1[g] = lf_v_load(a1 + g * LF_VW);
            q2[g] = lf_v_load(a2 + g * LF_VW);
            s[g] = lf_v_set1(0.0);
        }
        for (i = 0; i < n; i++) {
            const double s0z = s0 * z[i], wi = w[i], vi = vv[i], fi = f[i];
            if (mask && !mask[i])
                continue;
            for (g = 0; g < 4; g++) {
                lf_vd r = fi - (s0z + q1[g] * wi + q2[g] * vi);
                s[g] += r * r;
            }
        }
        for (g = 0; g < 4; g++)
            lf_v_store(out + g * LF_VW, s[g]);
        for (l = 0; l < cnt; l++)
            ssr[c0 + l] = out[l];
    }
}

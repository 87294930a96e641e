/* lugrefit — the smooth between-sample replay of the base model (see
 * between.h for the method and the criterion).
 *
 * As in kernel.c, a block of intervals is prepared in a branch-free pass
 * the compiler vectorises: the level g(u) and its inverse at every sample,
 * the one-piece update (E, C) of every interval, the output gain
 * K = σ0·|u|/g(u), and a flag for the intervals that need pieces (a
 * reversal inside, an |v| extremum that matters, or the criterion's ε
 * above its tolerance).  The flagged intervals — a few per reversal on a
 * thesis-like stroke — are then redone by the scalar piece code, which
 * overwrites their (E, C); the sequential chain is the same one
 * multiply-add per sample whatever the pieces.  Two divisions per sample
 * (1/g(u) and 1/r), against the linear kernel's one.
 *
 * Sensitivities (the Jacobian): for θ ∈ {σ0, Fc, Fs, vs} a piece's
 * e = exp(−r), r = σ0·S·ρ, ρ = (1/g_a + 1/g_b)/2,
 * c = ζ_b − ζ_a·e − (ζ_b − ζ_a)·φ(r), ζ = sg·g/σ0, give
 *   ∂ρ = −(∂g_a/g_a² + ∂g_b/g_b²)/2,  ∂r = r·(∂σ0/σ0 + ∂ρ/ρ),  ∂e = −e·∂r,
 *   ∂ζ = sg·∂g/σ0 − ζ·∂σ0/σ0,
 *   ∂c = ∂ζ_b − ∂ζ_a·e − ζ_a·∂e − (∂ζ_b − ∂ζ_a)·φ − (ζ_b − ζ_a)·φ'(r)·∂r,
 * pieces compose as affine maps (∂E, ∂C by the product rule), and over a
 * sample ∂z_i = E·∂z_{i−1} + z_{i−1}·∂E + ∂C.  The output
 * F = σ0·z + σ1·(u − K·z) + σ2·u with ∂K = K·(∂σ0/σ0 − ∂g(u)/g(u)).
 * Where the criterion blends two sub-step counts (between.h), the blend
 * weight's own derivative times the difference of the two solutions is
 * part of the Jacobian too. */
#include "replay/between.h"

#include <math.h>
#include <string.h>

#include "lugrefit/model.h"
#include "replay/kernel.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__)
#define LF_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LF_CLONES
#endif

/* Predictive commoning and partial redundancy elimination would carry
 * g(u) from one interval to the next in a scalar (interval j's end is
 * j+1's start) and stop the vectoriser. */
#if defined(__GNUC__) && !defined(__clang__)
#define LF_NOPC __attribute__((optimize("no-predictive-commoning", "no-tree-pre")))
#else
#define LF_NOPC
#endif

#define LF_BLOCK 256
#define NG 4 /* the parameters the bristle state depends on: σ0, Fc, Fs, vs */

void lf_bt_opts_make(lf_bt_opts *o, double tol, unsigned substeps)
{
    o->tol = tol > 0.0 && isfinite(tol) ? tol : INFINITY;
    if (substeps < 1)
        substeps = 1;
    o->substeps = substeps > LF_BETWEEN_MAX_SUB ? LF_BETWEEN_MAX_SUB : substeps;
}

int lf_bt_roots(const lf_bt_quad *q, double *r)
{
    const double A = q->A, B = q->B, C = q->C, scale = fabs(A) + fabs(B) + fabs(C);
    double r1, r2, disc, sq, qq;
    int n = 0;
    if (!(scale > 0.0))
        return 0;
    if (fabs(C) <= 1e-14 * scale) {
        if (fabs(B) > 1e-14 * scale) {
            r1 = -A / B;
            if (r1 > 0.0 && r1 < 1.0)
                r[n++] = r1;
        }
        return n;
    }
    disc = B * B - 4.0 * A * C;
    if (disc < 0.0)
        return 0;
    sq = sqrt(disc);
    qq = -0.5 * (B + (B >= 0.0 ? sq : -sq));
    r1 = qq / C;
    r2 = qq != 0.0 ? A / qq : r1;
    if (r1 > r2) {
        double tmp = r1;
        r1 = r2;
        r2 = tmp;
    }
    if (r1 > 0.0 && r1 < 1.0)
        r[n++] = r1;
    if (r2 > 0.0 && r2 < 1.0 && r2 != r1)
        r[n++] = r2;
    return n;
}

int lf_bt_pieces(const lf_bt_quad *q, double lo, double hi, double vertex_err, double sv,
                 double tol, double *b, unsigned char *root)
{
    double r[LF_BETWEEN_MAX_ROOTS + 1];
    unsigned char isr[LF_BETWEEN_MAX_ROOTS + 1];
    int nr = lf_bt_roots(q, r), i, k = 0;
    for (i = 0; i < nr; i++)
        isr[i] = 1;
    if (vertex_err > tol && sv > lo && sv < hi) {
        /* insert the vertex in order (a double root coincides with it) */
        int j = nr;
        while (j > 0 && r[j - 1] > sv) {
            r[j] = r[j - 1];
            isr[j] = isr[j - 1];
            j--;
        }
        r[j] = sv;
        isr[j] = 0;
        nr++;
    }
    b[0] = lo;
    root[0] = 0;
    for (i = 0; i < nr; i++)
        if (r[i] > b[k] && r[i] < hi) {
            b[++k] = r[i];
            root[k] = isr[i];
        }
    b[++k] = hi;
    root[k] = 0;
    return k;
}

/* ---- the scalar piece code ------------------------------------------- */

typedef struct bt_step {
    double e, c;          /* z -> e·z + c */
    double de[NG], dc[NG];
} bt_step;

static void step_identity(bt_step *s)
{
    memset(s, 0, sizeof *s);
    s->e = 1.0;
}

/* acc := st ∘ acc */
static void step_compose(bt_step *acc, const bt_step *st, int deriv)
{
    int k;
    if (deriv)
        for (k = 0; k < NG; k++) {
            acc->dc[k] = st->de[k] * acc->c + st->e * acc->dc[k] + st->dc[k];
            acc->de[k] = st->de[k] * acc->e + st->e * acc->de[k];
        }
    acc->c = st->e * acc->c + st->c;
    acc->e *= st->e;
}

/* g(v) and ∂g/∂θ for θ = σ0 (0), Fc, Fs, vs */
static double level_at(const double *p, double v, double *dg)
{
    const double vs = p[LF_P_VS], dfs = p[LF_P_FS] - p[LF_P_FC], r = v / vs;
    const double es = lf_exp_nonpos_inline(-(r * r));
    if (dg) {
        dg[0] = 0.0;
        dg[1] = 1.0 - es;
        dg[2] = es;
        dg[3] = dfs * es * 2.0 * r * r / vs;
    }
    return p[LF_P_FC] + dfs * es;
}

/* A point of a piece: its velocity and level (with ∂g). */
typedef struct bt_pt {
    double v, g, dg[NG];
} bt_pt;

/* one sub-step between points a and b of a monotone piece, displacement
 * dX [m] */
static void sub_update(const double *p, const bt_pt *a, const bt_pt *b, double dX, int deriv,
                       bt_step *st)
{
    const double s0 = p[LF_P_SIGMA0], ga = a->g, gb = b->g;
    double S = fabs(dX), sg = dX > 0.0 ? 1.0 : (dX < 0.0 ? -1.0 : 0.0), r;
    int k;
    if (!(S > 0.0)) {
        step_identity(st);
        return;
    }
    lf_bt_piece(s0, ga, gb, S, sg, &st->e, &st->c, &r);
    if (deriv) {
        const double e = st->e, phi = lf_bt_phi(r, e), dphi = lf_bt_dphi(r, e);
        const double za = sg * ga / s0, zb = sg * gb / s0;
        const double ia = 1.0 / ga, ib = 1.0 / gb, rho = 0.5 * (ia + ib);
        for (k = 0; k < NG; k++) {
            double dr, dza, dzb, de;
            if (k == 0) {
                dr = r / s0;
                dza = -za / s0;
                dzb = -zb / s0;
            } else {
                dr = r * (-0.5 * (a->dg[k] * ia * ia + b->dg[k] * ib * ib) / rho);
                dza = sg * a->dg[k] / s0;
                dzb = sg * b->dg[k] / s0;
            }
            de = -e * dr;
            st->de[k] = de;
            st->dc[k] = dzb - dza * e - za * de - (dzb - dza) * phi - (zb - za) * dphi * dr;
        }
    }
}

/* m equal sub-steps of the piece [b0, b1] whose end points are pa, pb
 * (exact zeros at reversals) */
static void piece_run(const double *p, const lf_bt_quad *q, double b0, double b1,
                      const bt_pt *pa, const bt_pt *pb, unsigned m, int deriv, bt_step *out)
{
    double xa = lf_bt_disp(q, b0);
    bt_pt prev = *pa;
    unsigned k;
    step_identity(out);
    for (k = 1; k <= m; k++) {
        double sb = k == m ? b1 : b0 + (b1 - b0) * (double)k / (double)m, xb = lf_bt_disp(q, sb);
        bt_pt next;
        bt_step st;
        if (k == m) {
            next = *pb;
        } else {
            next.v = lf_bt_vel(q, sb);
            next.g = level_at(p, next.v, deriv ? next.dg : NULL);
        }
        sub_update(p, &prev, &next, xb - xa, deriv, &st);
        step_compose(out, &st, deriv);
        xa = xb;
        prev = next;
    }
}

/* The composite update of the interval with end slopes ua, ub, chord v,
 * length h. */
static void interval_update(const double *p, double ua, double ub, double v, double h,
                            const lf_bt_opts *o, int deriv, bt_step *out)
{
    const double s0 = p[LF_P_SIGMA0];
    lf_bt_quad q;
    bt_pt pt[LF_BETWEEN_MAX_BOUNDS];
    double b[LF_BETWEEN_MAX_BOUNDS];
    unsigned char root[LF_BETWEEN_MAX_BOUNDS];
    int np, j;
    pt[0].v = ua;
    pt[0].g = level_at(p, ua, deriv ? pt[0].dg : NULL);
    {
        double g1 = level_at(p, ub, NULL), rho = 0.5 * (1.0 / pt[0].g + 1.0 / g1);
        lf_bt_quad_make(&q, ua, ub, v, h);
        if (lf_bt_negligible(s0, ua, ub, v, h, rho)) {
            /* one piece with the chord's direction, as the fast path */
            b[0] = 0.0;
            b[1] = 1.0;
            root[0] = root[1] = 0;
            np = 1;
        } else {
            double sv, ev = lf_bt_interval_vertex(p, &q, v, pt[0].g, g1, &sv);
            np = lf_bt_pieces(&q, 0.0, 1.0, ev, sv, o->tol, b, root);
        }
    }
    for (j = 1; j <= np; j++) {
        pt[j].v = root[j] ? 0.0 : (j == np ? ub : lf_bt_vel(&q, b[j]));
        pt[j].g = level_at(p, pt[j].v, deriv ? pt[j].dg : NULL);
    }
    step_identity(out);
    for (j = 0; j < np; j++) {
        const bt_pt *pa = &pt[j], *pb = &pt[j + 1];
        double dX = lf_bt_disp(&q, b[j + 1]) - lf_bt_disp(&q, b[j]), S = fabs(dX), w, r, err;
        unsigned m;
        bt_step st;
        if (!(S > 0.0))
            continue;
        err = lf_bt_err(s0, pa->g, pb->g, pa->v, pb->v, S, (b[j + 1] - b[j]) * h, &r);
        m = lf_bt_substeps(o, err, &w);
        piece_run(p, &q, b[j], b[j + 1], pa, pb, m, deriv, &st);
        if (w > 0.0) {
            bt_step s2;
            int k;
            piece_run(p, &q, b[j], b[j + 1], pa, pb, m + 1, deriv, &s2);
            if (deriv) {
                /* w = √(ε/tol) − m: its own derivative times the difference
                 * of the two solutions, so that the Jacobian is the blend's:
                 * ∂w = m_real/2·(∂A/A + ∂Q/Q), A = |Δg|·ρ, Q ∝ σ0·ρ (r < 1) */
                const double dlt = pb->g - pa->g, mreal = sqrt(err / o->tol);
                const double ia = 1.0 / pa->g, ib = 1.0 / pb->g, rho = 0.5 * (ia + ib);
                for (k = 0; k < NG; k++) {
                    double drho = -0.5 * (pa->dg[k] * ia * ia + pb->dg[k] * ib * ib) / rho;
                    double dA = (dlt > 0 ? 1.0 : -1.0) * (pb->dg[k] - pa->dg[k]) / fabs(dlt) + drho;
                    double dQ = r < 1.0 ? (k == 0 ? 1.0 / s0 : 0.0) + drho : 0.0;
                    double dw = 0.5 * mreal * (dA + dQ);
                    st.de[k] += w * (s2.de[k] - st.de[k]) + dw * (s2.e - st.e);
                    st.dc[k] += w * (s2.dc[k] - st.dc[k]) + dw * (s2.c - st.c);
                }
            }
            st.e += w * (s2.e - st.e);
            st.c += w * (s2.c - st.c);
        }
        step_compose(out, &st, deriv);
    }
}

/* ---- the vectorised preparation -------------------------------------- */

/* The vectorised pass's flag of an interval (> 0: redo it with pieces):
 * a reversal inside that is not negligible, an |v| extremum inside whose
 * ε_v exceeds tol, or the one-piece ε above tol — the tests of
 * lf_bt_pieces / lf_bt_err without branches or divisions.  rho = the mean
 * of 1/g at the ends, r = σ0·|v|·h·rho, inv_r = 1/r (0 at rest),
 * kn = 0.8578·|Fs − Fc|/vs. */
static inline double interval_flag(double s0, double ua, double uu, double vi, double hh,
                                   double ga, double gb, double rho, double r, double inv_r,
                                   double kn, double tol)
{
    const double Bq = -4.0 * ua - 2.0 * uu + 6.0 * vi, Cq = 3.0 * ua + 3.0 * uu - 6.0 * vi;
    const double num = -Bq, den = 2.0 * Cq;
    const double aa = fabs(ua), ab = fabs(uu), av = fabs(vi), du = fabs(uu - ua);
    const double vm0 = aa > ab ? aa : ab, vm = vm0 > av ? vm0 : av;
    const double rmin1 = r < 1.0 ? r : 1.0;
    /* 1/|v| = σ0·h·ρ/r */
    const double inv_v = s0 * hh * rho * inv_r;
    /* ε of one piece: 0.3·A·Q, A = |Δg|·ρ, Q = |Δu|/|v|·min(1, r) */
    const double Q = r < 1.0 ? du * s0 * hh * rho : du * inv_v;
    const double fe = LF_BETWEEN_ERRC * fabs(gb - ga) * rho * Q > tol ? 1.0 : 0.0;
    /* the flags as 0/1 doubles, so that the loop stays one vector type */
    const double big = s0 * hh * vm * rho >= LF_BETWEEN_NEGLIGIBLE ? 1.0 : 0.0;
    const double f1 = ua * uu < 0.0 ? 1.0 : 0.0;
    const double f2 = vi * ua < 0.0 ? 1.0 : (vi * uu < 0.0 ? 1.0 : 0.0);
    const double inside = num * den > 0.0 ? (fabs(num) < fabs(den) ? 1.0 : 0.0) : 0.0;
    const double f3 = (ua * Cq - 0.25 * Bq * Bq) * Cq * (ua + uu) < 0.0 ? inside : 0.0;
    /* the vertex's ε_v = 0.3·κ·w²/|v|·min(1, r), κ = kn·ρ, with
     * w·|4C| = B² + |4C·(u_a − u_b) − B²| (q(s*) − u_a = −B²/(4C)) */
    const double W4 = Bq * Bq + fabs(4.0 * Cq * (ua - uu) - Bq * Bq);
    const double f4 = LF_BETWEEN_ERRC * kn * rho * W4 * W4 * inv_v * rmin1 > tol * 16.0 * Cq * Cq
                          ? inside
                          : 0.0;
    return big * (f1 + f2 + f3 + f4) + fe;
}

/* Intervals i0..i0+m-1 (tb = t + i0 - 1, vb = v + i0, ub = u + i0 - 1, so
 * that interval j runs from tb[j] to tb[j+1] with slopes ub[j], ub[j+1]).
 * G, IG: m+1 levels and their inverses at the samples i0-1..i0+m-1;
 * E, C, K, FL: m values. */
LF_CLONES LF_NOPC static void prepare(const double *restrict p, const double *restrict tb,
                                      const double *restrict vb, const double *restrict ub,
                                      size_t m, double tol, double *restrict E,
                                      double *restrict C, double *restrict K,
                                      double *restrict G, double *restrict IG,
                                      double *restrict FL)
{
    const double inv_vs = 1.0 / p[LF_P_VS], fc = p[LF_P_FC], dfs = p[LF_P_FS] - p[LF_P_FC];
    const double s0 = p[LF_P_SIGMA0], inv_s0 = 1.0 / s0, kn = LF_BETWEEN_KAPPA * fabs(dfs) * inv_vs;
    size_t j;
    for (j = 0; j <= m; j++) {
        double r = ub[j] * inv_vs;
        G[j] = fc + dfs * lf_exp_nonpos_inline(-(r * r));
        IG[j] = 1.0 / G[j];
    }
    for (j = 0; j < m; j++) {
        const double ua = ub[j], uu = ub[j + 1], vi = vb[j], hh = tb[j + 1] - tb[j];
        const double ga = G[j], gb = G[j + 1], rho = 0.5 * (IG[j] + IG[j + 1]);
        const double sg = vi > 0.0 ? 1.0 : (vi < 0.0 ? -1.0 : 0.0);
        const double r = s0 * fabs(vi) * hh * rho, e = lf_exp_nonpos_inline(-r);
        const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
        const double phi = r < 1e-3 ? 1.0 - r * (0.5 - r * (1.0 / 6.0 - r * (1.0 / 24.0)))
                                    : (1.0 - e) * inv_r;
        const double za = sg * ga * inv_s0, zb = sg * gb * inv_s0;
        E[j] = e;
        C[j] = zb - za * e - (zb - za) * phi;
        K[j] = s0 * fabs(uu) * IG[j + 1];
        FL[j] = interval_flag(s0, ua, uu, vi, hh, ga, gb, rho, r, inv_r, kn, tol);
    }
}

/* As prepare, plus ∂E, ∂C (NG × LF_BLOCK, by parameter) and ∂K/K for Fc,
 * Fs, vs (3 × LF_BLOCK: −∂g(u)/g(u)). */
LF_CLONES LF_NOPC static void prepare_jac(const double *restrict p, const double *restrict tb,
                                          const double *restrict vb, const double *restrict ub,
                                          size_t m, double tol, double *restrict E,
                                          double *restrict C, double *restrict K,
                                          double *restrict G, double *restrict IG,
                                          double *restrict ES, double *restrict FL,
                                          double *restrict dE, double *restrict dC,
                                          double *restrict dKr)
{
    const double vs = p[LF_P_VS], inv_vs = 1.0 / vs, fc = p[LF_P_FC];
    const double dfs = p[LF_P_FS] - p[LF_P_FC];
    const double s0 = p[LF_P_SIGMA0], inv_s0 = 1.0 / s0, kn = LF_BETWEEN_KAPPA * fabs(dfs) * inv_vs;
    size_t j;
    for (j = 0; j <= m; j++) {
        double r = ub[j] * inv_vs, es = lf_exp_nonpos_inline(-(r * r));
        ES[j] = es;
        G[j] = fc + dfs * es;
        IG[j] = 1.0 / G[j];
    }
    for (j = 0; j < m; j++) {
        const double ua = ub[j], uu = ub[j + 1], vi = vb[j], hh = tb[j + 1] - tb[j];
        const double ga = G[j], gb = G[j + 1], ia = IG[j], ib = IG[j + 1];
        const double rho = 0.5 * (ia + ib), irho = 1.0 / (ia + ib);
        const double esa = ES[j], esb = ES[j + 1];
        const double sg = vi > 0.0 ? 1.0 : (vi < 0.0 ? -1.0 : 0.0);
        const double r = s0 * fabs(vi) * hh * rho, e = lf_exp_nonpos_inline(-r);
        const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
        const double phi = r < 1e-3 ? 1.0 - r * (0.5 - r * (1.0 / 6.0 - r * (1.0 / 24.0)))
                                    : (1.0 - e) * inv_r;
        const double dphi = r < 1e-3 ? -0.5 + r * (1.0 / 3.0 - r * (0.125 - r * (1.0 / 30.0)))
                                     : (e * (1.0 + r) - 1.0) * inv_r * inv_r;
        const double za = sg * ga * inv_s0, zb = sg * gb * inv_s0;
        const double ra = ua * inv_vs, rb = uu * inv_vs;
        /* ∂g at the two ends for Fc, Fs, vs */
        const double ga1 = 1.0 - esa, ga2 = esa, ga3 = dfs * esa * 2.0 * ra * ra * inv_vs;
        const double gb1 = 1.0 - esb, gb2 = esb, gb3 = dfs * esb * 2.0 * rb * rb * inv_vs;
        double dr, dza, dzb, de;
        E[j] = e;
        C[j] = zb - za * e - (zb - za) * phi;
        K[j] = s0 * fabs(uu) * ib;
        FL[j] = interval_flag(s0, ua, uu, vi, hh, ga, gb, rho, r, inv_r, kn, tol);
        /* σ0 */
        dr = r * inv_s0;
        dza = -za * inv_s0;
        dzb = -zb * inv_s0;
        de = -e * dr;
        dE[j] = de;
        dC[j] = dzb - dza * e - za * de - (dzb - dza) * phi - (zb - za) * dphi * dr;
        /* Fc, Fs, vs: ∂r/r = ∂ρ/ρ = −(∂g_a·ia² + ∂g_b·ib²)/(ia + ib) */
#define LF_SG(kk, gak, gbk)                                                                \
    dr = -r * ((gak) * ia * ia + (gbk) * ib * ib) * irho;                                  \
    dza = sg * (gak) * inv_s0;                                                             \
    dzb = sg * (gbk) * inv_s0;                                                             \
    de = -e * dr;                                                                          \
    dE[(kk) * LF_BLOCK + j] = de;                                                          \
    dC[(kk) * LF_BLOCK + j] = dzb - dza * e - za * de - (dzb - dza) * phi - (zb - za) * dphi * dr;
        LF_SG(1, ga1, gb1)
        LF_SG(2, ga2, gb2)
        LF_SG(3, ga3, gb3)
#undef LF_SG
        dKr[j] = -gb1 * ib;
        dKr[LF_BLOCK + j] = -gb2 * ib;
        dKr[2 * LF_BLOCK + j] = -gb3 * ib;
    }
}

/* Redo the flagged intervals with pieces. */
static void fix_flagged(const double *p, const double *tb, const double *vb, const double *ub,
                        size_t m, const lf_bt_opts *o, const double *FL, double *E, double *C,
                        double *dE, double *dC)
{
    size_t j;
    for (j = 0; j < m; j++) {
        bt_step st;
        int k;
        if (FL[j] == 0.0 && o->substeps <= 1)
            continue;
        interval_update(p, ub[j], ub[j + 1], vb[j], tb[j + 1] - tb[j], o, dE != NULL, &st);
        E[j] = st.e;
        C[j] = st.c;
        if (dE)
            for (k = 0; k < NG; k++) {
                dE[k * LF_BLOCK + j] = st.de[k];
                dC[k * LF_BLOCK + j] = st.dc[k];
            }
    }
}

/* ---- the kernels ------------------------------------------------------ */

void lf_kernel_s_replay_part(const double *p, const double *t, const double *v,
                             const double *u, size_t a, size_t b, const lf_bt_opts *o,
                             double *zstate, double *force, double *zout)
{
    double E[LF_BLOCK], C[LF_BLOCK], K[LF_BLOCK], G[LF_BLOCK + 1], IG[LF_BLOCK + 1];
    double FL[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    double z = *zstate;
    const size_t a0 = a; /* force and zout are indexed from a0 */
    size_t i0, j;
    if (a >= b)
        return;
    if (a == 0) {
        force[0] = (s1 + s2) * u[0];
        if (zout)
            zout[0] = 0.0;
        z = 0.0;
        a = 1;
    }
    for (i0 = a; i0 < b; i0 += LF_BLOCK) {
        size_t m = b - i0 < LF_BLOCK ? b - i0 : LF_BLOCK;
        const double *tb = t + i0 - 1, *vb = v + (i0 - a0), *ub = u + i0 - 1;
        prepare(p, tb, vb, ub, m, o->tol, E, C, K, G, IG, FL);
        fix_flagged(p, tb, vb, ub, m, o, FL, E, C, NULL, NULL);
        for (j = 0; j < m; j++) {
            const double ui = u[i0 + j];
            z = E[j] * z + C[j];
            force[i0 + j - a0] = s0 * z + s1 * (ui - K[j] * z) + s2 * ui;
            if (zout)
                zout[i0 + j - a0] = z;
        }
    }
    *zstate = z;
}

void lf_kernel_s_replay(const double *p, const double *t, const double *v, const double *u,
                        size_t n, const lf_bt_opts *o, double *force, double *zout)
{
    double z = 0.0;
    lf_kernel_s_replay_part(p, t, v, u, 0, n, o, &z, force, zout);
}

double lf_kernel_s_ssr(const double *p, const double *t, const double *v, const double *u,
                       const double *f, const unsigned char *mask, size_t n,
                       const lf_bt_opts *o)
{
    double E[LF_BLOCK], C[LF_BLOCK], K[LF_BLOCK], G[LF_BLOCK + 1], IG[LF_BLOCK + 1];
    double FL[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    double z = 0.0, ssr, r;
    size_t i0, j;
    if (!n)
        return 0.0;
    r = f[0] - (s1 + s2) * u[0];
    ssr = (!mask || mask[0]) ? r * r : 0.0;
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        const double *tb = t + i0 - 1, *vb = v + i0, *ub = u + i0 - 1;
        prepare(p, tb, vb, ub, m, o->tol, E, C, K, G, IG, FL);
        fix_flagged(p, tb, vb, ub, m, o, FL, E, C, NULL, NULL);
        for (j = 0; j < m; j++) {
            const double ui = u[i0 + j];
            z = E[j] * z + C[j];
            r = f[i0 + j] - (s0 * z + s1 * (ui - K[j] * z) + s2 * ui);
            ssr += (!mask || mask[i0 + j]) ? r * r : 0.0;
        }
    }
    return ssr;
}

void lf_kernel_s_vp_sums(const double *p, const double *t, const double *v, const double *u,
                         const double *f, const unsigned char *mask, size_t n,
                         const lf_bt_opts *o, double *sums)
{
    double E[LF_BLOCK], C[LF_BLOCK], K[LF_BLOCK], G[LF_BLOCK + 1], IG[LF_BLOCK + 1];
    double FL[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0];
    double z = 0.0, S0 = 0, S1 = 0, S2 = 0, S3 = 0, S4 = 0, S5 = 0;
    size_t i0, j;
    if (n && (!mask || mask[0])) {
        double w = u[0], y = f[0];
        S0 += w * w;
        S1 += w * u[0];
        S2 += u[0] * u[0];
        S3 += w * y;
        S4 += u[0] * y;
        S5 += y * y;
    }
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        const double *tb = t + i0 - 1, *vb = v + i0, *ub = u + i0 - 1;
        prepare(p, tb, vb, ub, m, o->tol, E, C, K, G, IG, FL);
        fix_flagged(p, tb, vb, ub, m, o, FL, E, C, NULL, NULL);
        for (j = 0; j < m; j++) {
            double w, y, uu = u[i0 + j];
            z = E[j] * z + C[j];
            if (mask && !mask[i0 + j])
                continue;
            w = uu - K[j] * z;
            y = f[i0 + j] - s0 * z;
            S0 += w * w;
            S1 += w * uu;
            S2 += uu * uu;
            S3 += w * y;
            S4 += uu * y;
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

void lf_kernel_s_jacobian(const double *p, const double *t, const double *v, const double *u,
                          size_t n, size_t np, const lf_bt_opts *o, double *force, double *dF)
{
    double E[LF_BLOCK], C[LF_BLOCK], K[LF_BLOCK], G[LF_BLOCK + 1], IG[LF_BLOCK + 1];
    double ES[LF_BLOCK + 1];
    double dE[NG * LF_BLOCK], dC[NG * LF_BLOCK], dKr[3 * LF_BLOCK];
    double FL[LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    const double inv_s0 = 1.0 / s0;
    double z = 0.0, d0 = 0.0, d1 = 0.0, d2 = 0.0, d3 = 0.0;
    size_t i0, j;
    if (!n)
        return;
    force[0] = (s1 + s2) * u[0];
    memset(dF, 0, np * sizeof *dF);
    dF[LF_P_SIGMA1] = u[0];
    dF[LF_P_SIGMA2] = u[0];
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        const double *tb = t + i0 - 1, *vb = v + i0, *ub = u + i0 - 1;
        prepare_jac(p, tb, vb, ub, m, o->tol, E, C, K, G, IG, ES, FL, dE, dC, dKr);
        fix_flagged(p, tb, vb, ub, m, o, FL, E, C, dE, dC);
        for (j = 0; j < m; j++) {
            const size_t i = i0 + j;
            const double ui = u[i], e = E[j], k = K[j], zp = z;
            double *row = dF + i * np, w;
            z = e * zp + C[j];
            d0 = e * d0 + zp * dE[j] + dC[j];
            d1 = e * d1 + zp * dE[LF_BLOCK + j] + dC[LF_BLOCK + j];
            d2 = e * d2 + zp * dE[2 * LF_BLOCK + j] + dC[2 * LF_BLOCK + j];
            d3 = e * d3 + zp * dE[3 * LF_BLOCK + j] + dC[3 * LF_BLOCK + j];
            w = ui - k * z;
            /* dw = −K·dz − z·∂K, ∂K = K/σ0 (σ0), K·dKr (Fc, Fs, vs) */
            row[LF_P_SIGMA0] = z + s0 * d0 + s1 * (-k * d0 - z * k * inv_s0);
            row[LF_P_FC] = s0 * d1 + s1 * (-k * d1 - z * k * dKr[j]);
            row[LF_P_FS] = s0 * d2 + s1 * (-k * d2 - z * k * dKr[LF_BLOCK + j]);
            row[LF_P_VS] = s0 * d3 + s1 * (-k * d3 - z * k * dKr[2 * LF_BLOCK + j]);
            row[LF_P_SIGMA1] = w;
            row[LF_P_SIGMA2] = ui;
            force[i] = s0 * z + s1 * w + s2 * ui;
        }
    }
}

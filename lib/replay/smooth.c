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
#include "replay/simd.h"

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__)
#define LF_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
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

/* The vectorised pass's flag of an interval (1: redo it with pieces): a
 * reversal inside that is not negligible, an |v| extremum inside whose ε_v
 * exceeds tol, or the one-piece ε above tol — the tests of lf_bt_pieces /
 * lf_bt_err without branches or divisions.  What depends on the stroke
 * alone (s_geom) is computed once per interval; what depends on the
 * parameters too (s_interval) per parameter set.  On LF_VW intervals at
 * once (simd.h: consecutive intervals of one set, or one interval of
 * LF_VW sets). */
typedef struct s_geo {
    lf_vd sg;     /* sign of the chord velocity */
    lf_vd av, au; /* |v|, |u_b| */
    lf_vd vm;     /* max(|u_a|, |u_b|, |v|) */
    lf_vd du;     /* |u_b − u_a| */
    lf_vd w4w4;   /* W4², W4 = B² + |4C·(u_a − u_b) − B²|: the vertex's w·|4C| */
    lf_vd cc16;   /* 16·C² */
    /* flags as 0/1 doubles (a mask combined with another mask is
     * scalarised by GCC 12; doubles keep the loop one vector type) */
    lf_vd rev;    /* a reversal inside: u_a·u_b < 0, or v against u_a or u_b, or a
                     root of q inside (vertex inside with q(s*) of the other sign) */
    lf_vd inside; /* the vertex s* = −B/(2C) lies in (0, 1) */
} s_geo;

LF_VI void s_geom(lf_vd ua, lf_vd uu, lf_vd vi, s_geo *G)
{
    const lf_vd Bq = -4.0 * ua - 2.0 * uu + 6.0 * vi, Cq = 3.0 * ua + 3.0 * uu - 6.0 * vi;
    const lf_vd num = -Bq, den = 2.0 * Cq, aa = lf_v_abs(ua);
    const lf_vd f1 = lf_v_one_if(ua * uu < 0.0);
    const lf_vd f2 = lf_v_one_if(vi * ua < 0.0) + lf_v_one_if(vi * uu < 0.0);
    const lf_vd inside =
        lf_v_one_if(num * den > 0.0) * lf_v_one_if(lf_v_abs(num) < lf_v_abs(den));
    const lf_vd f3 = lf_v_one_if((ua * Cq - 0.25 * Bq * Bq) * Cq * (ua + uu) < 0.0) * inside;
    const lf_vd W4 = Bq * Bq + lf_v_abs(4.0 * Cq * (ua - uu) - Bq * Bq);
    G->sg = lf_v_sign(vi);
    G->av = lf_v_abs(vi);
    G->au = lf_v_abs(uu);
    G->vm = lf_v_max(lf_v_max(aa, G->au), G->av);
    G->du = lf_v_abs(uu - ua);
    G->w4w4 = W4 * W4;
    G->cc16 = 16.0 * (Cq * Cq);
    G->rev = f1 + f2 + f3;
    G->inside = inside;
}

/* The level at a sample and its inverse. */
LF_VI void s_level(lf_vd u, lf_vd inv_vs, lf_vd fc, lf_vd dfs, lf_vd *g, lf_vd *ig)
{
    lf_vd r = u * inv_vs;
    *g = fc + dfs * lf_v_exp_nonpos(-(r * r));
    *ig = 1.0 / *g;
}

/* The one-piece update (E, C) and output gain K of intervals of geometry
 * G and length hh, from the levels ga, gb (inverses ia, ib) at their ends;
 * *rho, *r, *inv_r for s_flag. */
LF_VI void s_update(const s_geo *G, lf_vd hh, lf_vd ga, lf_vd gb, lf_vd ia, lf_vd ib, lf_vd s0,
                    lf_vd inv_s0, lf_vd *E, lf_vd *C, lf_vd *K, lf_vd *rho_out, lf_vd *r_out,
                    lf_vd *inv_r_out)
{
    const lf_vd rho = 0.5 * (ia + ib);
    const lf_vd r = s0 * G->av * hh * rho, e = lf_v_exp_nonpos(-r);
    const lf_vd inv_r = lf_v_sel(r > 0.0, 1.0 / r, lf_v_set1(0.0));
    const lf_vd phi = lf_v_sel(r < 1e-3, 1.0 - r * (0.5 - r * (1.0 / 6.0 - r * (1.0 / 24.0))),
                               (1.0 - e) * inv_r);
    const lf_vd za = G->sg * ga * inv_s0, zb = G->sg * gb * inv_s0;
    *E = e;
    *C = zb - za * e - (zb - za) * phi;
    *K = s0 * G->au * ib;
    *rho_out = rho;
    *r_out = r;
    *inv_r_out = inv_r;
}

/* The one-piece criterion (3) and the negligible-motion test (1) of
 * intervals of geometry G: *fe = 1 where ε exceeds tol, *big = 1 where the
 * bristles move enough for a reversal to count; *inv_v = 1/|v|. */
LF_VI void s_flag_piece(const s_geo *G, lf_vd hh, lf_vd ga, lf_vd gb, lf_vd s0, lf_vd rho,
                        lf_vd r, lf_vd inv_r, lf_vd tol, lf_vd *fe, lf_vd *big, lf_vd *inv_v)
{
    /* 1/|v| = σ0·h·ρ/r;  ε of one piece: 0.3·A·Q, A = |Δg|·ρ, Q = |Δu|/|v|·min(1, r) */
    const lf_vd s0hr = s0 * hh * rho, iv = s0hr * inv_r;
    const lf_vd Q = lf_v_sel(r < 1.0, G->du * s0hr, G->du * iv);
    *fe = lf_v_one_if(LF_BETWEEN_ERRC * lf_v_abs(gb - ga) * rho * Q > tol);
    *big = lf_v_one_if(s0hr * G->vm >= LF_BETWEEN_NEGLIGIBLE);
    *inv_v = iv;
}

/* The flag (> 0: redo with pieces) of intervals of geometry G. */
LF_VI lf_vd s_flag(const s_geo *G, lf_vd hh, lf_vd ga, lf_vd gb, lf_vd s0, lf_vd kn, lf_vd rho,
                   lf_vd r, lf_vd inv_r, lf_vd tol)
{
    lf_vd fe, big, inv_v, f4;
    s_flag_piece(G, hh, ga, gb, s0, rho, r, inv_r, tol, &fe, &big, &inv_v);
    /* the vertex's ε_v = 0.3·κ·w²/|v|·min(1, r), κ = kn·ρ, against tol */
    f4 = lf_v_one_if(LF_BETWEEN_ERRC * kn * rho * G->w4w4 * inv_v * lf_v_min(r, lf_v_set1(1.0)) >
                     tol * G->cc16) *
         G->inside;
    return big * (G->rev + f4) + fe;
}

/* s_update and s_flag. */
LF_VI void s_interval(const s_geo *G, lf_vd hh, lf_vd ga, lf_vd gb, lf_vd ia, lf_vd ib,
                      lf_vd s0, lf_vd inv_s0, lf_vd kn, lf_vd tol, lf_vd *E, lf_vd *C, lf_vd *K,
                      lf_vd *FL)
{
    lf_vd rho, r, inv_r;
    s_update(G, hh, ga, gb, ia, ib, s0, inv_s0, E, C, K, &rho, &r, &inv_r);
    *FL = s_flag(G, hh, ga, gb, s0, kn, rho, r, inv_r, tol);
}

/* x[j..j+LF_VW−1] of an array of cnt values, past cnt copies of the last
 * (the tail of a block: kept out of line, so that the vector loops load
 * whole vectors). */
static void load_padded(const double *x, size_t j, size_t cnt, double *pad)
{
    size_t k;
    for (k = 0; k < LF_VW; k++)
        pad[k] = x[j + k < cnt ? j + k : cnt - 1];
}

/* The geometry and lengths of intervals j..j+LF_VW−1 of a block of m
 * intervals. */
LF_VI void load_geom(const double *tb, const double *vb, const double *ub, size_t j, size_t m,
                     s_geo *G, lf_vd *hh)
{
    if (j + LF_VW <= m) {
        s_geom(lf_v_load(ub + j), lf_v_load(ub + j + 1), lf_v_load(vb + j), G);
        *hh = lf_v_load(tb + j + 1) - lf_v_load(tb + j);
    } else {
        double a[LF_VW], b[LF_VW], c[LF_VW], d[LF_VW], e[LF_VW];
        load_padded(ub, j, m + 1, a);
        load_padded(ub + 1, j, m, b);
        load_padded(vb, j, m, c);
        load_padded(tb + 1, j, m, d);
        load_padded(tb, j, m, e);
        s_geom(lf_v_load(a), lf_v_load(b), lf_v_load(c), G);
        *hh = lf_v_load(d) - lf_v_load(e);
    }
}

/* The level of samples j..j+LF_VW−1 of the m+1 of a block. */
LF_VI lf_vd load_u(const double *ub, size_t j, size_t m)
{
    double a[LF_VW];
    if (j + LF_VW <= m + 1)
        return lf_v_load(ub + j);
    load_padded(ub, j, m + 1, a);
    return lf_v_load(a);
}

/* Intervals i0..i0+m-1 (tb = t + i0 - 1, vb = v + i0, ub = u + i0 - 1, so
 * that interval j runs from tb[j] to tb[j+1] with slopes ub[j], ub[j+1]).
 * G, IG: m+1 levels and their inverses at the samples i0-1..i0+m-1;
 * E, C, K, FL: m values.  The arrays hold LF_BLOCK + LF_VW values (the
 * vector passes run past m: junk there). */
LF_CLONES static void prepare(const double *restrict p, const double *restrict tb,
                              const double *restrict vb, const double *restrict ub, size_t m,
                              double tol, double *restrict E, double *restrict C,
                              double *restrict K, double *restrict G, double *restrict IG,
                              double *restrict FL)
{
    const double dfs_ = p[LF_P_FS] - p[LF_P_FC], inv_vs_ = 1.0 / p[LF_P_VS];
    const lf_vd inv_vs = lf_v_set1(inv_vs_), fc = lf_v_set1(p[LF_P_FC]);
    const lf_vd dfs = lf_v_set1(dfs_), s0 = lf_v_set1(p[LF_P_SIGMA0]);
    const lf_vd inv_s0 = lf_v_set1(1.0 / p[LF_P_SIGMA0]), vtol = lf_v_set1(tol);
    const lf_vd kn = lf_v_set1(LF_BETWEEN_KAPPA * fabs(dfs_) * inv_vs_);
    size_t j;
    for (j = 0; j <= m; j += LF_VW) {
        lf_vd g, ig;
        s_level(load_u(ub, j, m), inv_vs, fc, dfs, &g, &ig);
        lf_v_store(G + j, g);
        lf_v_store(IG + j, ig);
    }
    for (j = 0; j < m; j += LF_VW) {
        s_geo geo;
        lf_vd hh, e, c, k, fl;
        load_geom(tb, vb, ub, j, m, &geo, &hh);
        s_interval(&geo, hh, lf_v_load(G + j), lf_v_load(G + j + 1), lf_v_load(IG + j),
                   lf_v_load(IG + j + 1), s0, inv_s0, kn, vtol, &e, &c, &k, &fl);
        lf_v_store(E + j, e);
        lf_v_store(C + j, c);
        lf_v_store(K + j, k);
        lf_v_store(FL + j, fl);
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
    const double vs = p[LF_P_VS], inv_vs = 1.0 / vs;
    const double dfs = p[LF_P_FS] - p[LF_P_FC];
    const double s0 = p[LF_P_SIGMA0], inv_s0 = 1.0 / s0;
    size_t j;
    prepare(p, tb, vb, ub, m, tol, E, C, K, G, IG, FL);
    for (j = 0; j <= m; j++) {
        double r = ub[j] * inv_vs;
        ES[j] = lf_exp_nonpos_inline(-(r * r));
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
    double E[LF_BLOCK + LF_VW], C[LF_BLOCK + LF_VW], K[LF_BLOCK + LF_VW];
    double G[LF_BLOCK + LF_VW], IG[LF_BLOCK + LF_VW], FL[LF_BLOCK + LF_VW];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    double z = *zstate;
    const size_t a0 = a; /* force and zout are indexed from a0 */
    size_t i0, j;
    if (a >= b)
        return;
    if (a == 0) {
        force[0] = s1 * u[0] + s2 * u[0]; /* the batched kernel's expression (same bits) */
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
    double E[LF_BLOCK + LF_VW], C[LF_BLOCK + LF_VW], K[LF_BLOCK + LF_VW];
    double G[LF_BLOCK + LF_VW], IG[LF_BLOCK + LF_VW], FL[LF_BLOCK + LF_VW];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    double z = 0.0, ssr, r;
    size_t i0, j;
    if (!n)
        return 0.0;
    r = f[0] - (s1 * u[0] + s2 * u[0]);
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
    double E[LF_BLOCK + LF_VW], C[LF_BLOCK + LF_VW], K[LF_BLOCK + LF_VW];
    double G[LF_BLOCK + LF_VW], IG[LF_BLOCK + LF_VW], FL[LF_BLOCK + LF_VW];
    const double s0 = p[LF_P_SIGMA0];
    double z = 0.0, S[6] = {0, 0, 0, 0, 0, 0};
    size_t i0, j;
    if (n && (!mask || mask[0])) {
        double w = u[0], y = f[0];
        LF_VP_ADD(S, w, u[0], y);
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
            LF_VP_ADD(S, w, uu, y);
        }
    }
    memcpy(sums, S, sizeof S);
}

void lf_kernel_s_jacobian(const double *p, const double *t, const double *v, const double *u,
                          size_t n, size_t np, const lf_bt_opts *o, double *force, double *dF)
{
    double E[LF_BLOCK + LF_VW], C[LF_BLOCK + LF_VW], K[LF_BLOCK + LF_VW];
    double G[LF_BLOCK + LF_VW], IG[LF_BLOCK + LF_VW], FL[LF_BLOCK + LF_VW];
    double ES[LF_BLOCK + 1];
    double dE[NG * LF_BLOCK], dC[NG * LF_BLOCK], dKr[3 * LF_BLOCK];
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    const double inv_s0 = 1.0 / s0;
    double z = 0.0, d0 = 0.0, d1 = 0.0, d2 = 0.0, d3 = 0.0;
    size_t i0, j;
    if (!n)
        return;
    force[0] = s1 * u[0] + s2 * u[0];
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

/* ---- the batched kernel (kernel.h): LF_LANES sets in lock-step ---------
 * Per block of LF_SBLOCK intervals: the levels at the samples, the
 * one-piece updates and flags of every lane (s_level, s_interval: the
 * one-set pass's functions, with the lanes in the vector's elements); the
 * flagged (lane, interval) pairs redone by the scalar piece code with that
 * lane's parameters; then the lanes' chains, side by side. */
#define LF_SBLOCK 64

typedef struct s_lane_block {
    lf_vd G[LF_SBLOCK + 1], IG[LF_SBLOCK + 1];
    lf_vd E[LF_SBLOCK], C[LF_SBLOCK], K[LF_SBLOCK], FL[LF_SBLOCK];
    /* the intervals' geometry (s_geo's fields), one value per interval */
    double sg[LF_SBLOCK], av[LF_SBLOCK], au[LF_SBLOCK], vm[LF_SBLOCK], du[LF_SBLOCK];
    double w4w4[LF_SBLOCK], cc16[LF_SBLOCK], rev[LF_SBLOCK], inside[LF_SBLOCK];
    double hh[LF_SBLOCK];
} s_lane_block;

LF_VI void prepare_lanes(const lf_lane_par *q, const double *restrict tb,
                         const double *restrict vb, const double *restrict ub, size_t m,
                         double tol, s_lane_block *restrict B)
{
    const lf_vd vtol = lf_v_set1(tol);
    size_t j;
    for (j = 0; j < m; j += LF_VW) {
        s_geo g;
        lf_vd hh;
        load_geom(tb, vb, ub, j, m, &g, &hh);
        lf_v_store(B->sg + j, g.sg);
        lf_v_store(B->av + j, g.av);
        lf_v_store(B->au + j, g.au);
        lf_v_store(B->vm + j, g.vm);
        lf_v_store(B->du + j, g.du);
        lf_v_store(B->w4w4 + j, g.w4w4);
        lf_v_store(B->cc16 + j, g.cc16);
        lf_v_store(B->rev + j, g.rev);
        lf_v_store(B->inside + j, g.inside);
        lf_v_store(B->hh + j, hh);
    }
    for (j = 0; j <= m; j++)
        s_level(lf_v_set1(ub[j]), q->inv_vs, q->fc, q->df, &B->G[j], &B->IG[j]);
    for (j = 0; j < m; j++) {
        s_geo g;
        g.sg = lf_v_set1(B->sg[j]);
        g.av = lf_v_set1(B->av[j]);
        g.au = lf_v_set1(B->au[j]);
        g.vm = lf_v_set1(B->vm[j]);
        g.du = lf_v_set1(B->du[j]);
        g.w4w4 = lf_v_set1(B->w4w4[j]);
        g.cc16 = lf_v_set1(B->cc16[j]);
        g.rev = lf_v_set1(B->rev[j]);
        g.inside = lf_v_set1(B->inside[j]);
        const lf_vd hh = lf_v_set1(B->hh[j]);
        lf_vd rho, r, inv_r;
        s_update(&g, hh, B->G[j], B->G[j + 1], B->IG[j], B->IG[j + 1], q->s0, q->inv_s0,
                 &B->E[j], &B->C[j], &B->K[j], &rho, &r, &inv_r);
        if (B->rev[j] == 0.0 && B->inside[j] == 0.0) {
            /* no reversal and no vertex inside (the same in every lane): only
             * the one-piece criterion can flag it (s_flag's value is fe) */
            lf_vd big, inv_v;
            s_flag_piece(&g, hh, B->G[j], B->G[j + 1], q->s0, rho, r, inv_r, vtol, &B->FL[j],
                         &big, &inv_v);
        } else {
            B->FL[j] = s_flag(&g, hh, B->G[j], B->G[j + 1], q->s0, q->kn, rho, r, inv_r, vtol);
        }
    }
}

static void fix_flagged_lanes(const lf_lanes *L, const double *tb, const double *vb,
                              const double *ub, size_t m, const lf_bt_opts *o, s_lane_block *B)
{
    size_t j, l;
    for (j = 0; j < m; j++) {
        double fl[LF_LANES], e[LF_LANES], c[LF_LANES];
        int any = o->substeps > 1;
        lf_v_store(fl, B->FL[j]);
        for (l = 0; l < LF_LANES; l++)
            any |= fl[l] != 0.0;
        if (!any)
            continue;
        lf_v_store(e, B->E[j]);
        lf_v_store(c, B->C[j]);
        for (l = 0; l < LF_LANES; l++) {
            bt_step st;
            if (fl[l] == 0.0 && o->substeps <= 1)
                continue;
            interval_update(L->p[l], ub[j], ub[j + 1], vb[j], tb[j + 1] - tb[j], o, 0, &st);
            e[l] = st.e;
            c[l] = st.c;
        }
        B->E[j] = lf_v_load(e);
        B->C[j] = lf_v_load(c);
    }
}

LF_CLONES void lf_kernel_s_ssr_lanes(const lf_lanes *L, const double *t, const double *v,
                                     const double *u, const double *f,
                                     const unsigned char *mask, size_t n, const lf_bt_opts *o,
                                     double *ssr)
{
    s_lane_block B;
    lf_lane_par q;
    lf_vd z = lf_v_set1(0.0), s = z;
    size_t i0, j;
    lf_lane_par_load(L, &q);
    if (n && (!mask || mask[0])) {
        lf_vd r = f[0] - (q.s1 * u[0] + q.s2 * u[0]);
        s = r * r;
    }
    for (i0 = 1; i0 < n; i0 += LF_SBLOCK) {
        size_t m = n - i0 < LF_SBLOCK ? n - i0 : LF_SBLOCK;
        const double *tb = t + i0 - 1, *vb = v + i0, *ub = u + i0 - 1;
        prepare_lanes(&q, tb, vb, ub, m, o->tol, &B);
        fix_flagged_lanes(L, tb, vb, ub, m, o, &B);
        for (j = 0; j < m; j++) {
            const double uu = u[i0 + j], ff = f[i0 + j];
            lf_vd r;
            z = B.E[j] * z + B.C[j];
            r = ff - (q.s0 * z + q.s1 * (uu - B.K[j] * z) + q.s2 * uu);
            if (!mask || mask[i0 + j])
                s += r * r;
        }
    }
    lf_v_store(ssr, s);
}

LF_CLONES void lf_kernel_s_vp_sums_lanes(const lf_lanes *L, const double *t, const double *v,
                                         const double *u, const double *f,
                                         const unsigned char *mask, size_t n,
                                         const lf_bt_opts *o, double *sums)
{
    s_lane_block B;
    lf_lane_par q;
    lf_vd z = lf_v_set1(0.0), S[6];
    size_t i0, j;
    lf_lane_sums_start(L, &q, S);
    if (n && (!mask || mask[0])) {
        double w = u[0], y = f[0];
        LF_VP_ADD(S, w, u[0], y);
    }
    for (i0 = 1; i0 < n; i0 += LF_SBLOCK) {
        size_t m = n - i0 < LF_SBLOCK ? n - i0 : LF_SBLOCK;
        const double *tb = t + i0 - 1, *vb = v + i0, *ub = u + i0 - 1;
        prepare_lanes(&q, tb, vb, ub, m, o->tol, &B);
        fix_flagged_lanes(L, tb, vb, ub, m, o, &B);
        for (j = 0; j < m; j++) {
            const double uu = u[i0 + j], ff = f[i0 + j];
            lf_vd w, y;
            z = B.E[j] * z + B.C[j];
            if (mask && !mask[i0 + j])
                continue;
            w = uu - B.K[j] * z;
            y = ff - q.s0 * z;
            LF_VP_ADD(S, w, uu, y);
        }
    }
    lf_v_put_sums6(S, sums);
}

/* ---- a trajectory shared by many (σ1, σ2) (kernel.h) -------------------- */

void lf_kernel_s_zw(const double *p, const double *t, const double *v, const double *u, size_t n,
                    const lf_bt_opts *o, double *zo, double *wo)
{
    double E[LF_BLOCK + LF_VW], C[LF_BLOCK + LF_VW], K[LF_BLOCK + LF_VW];
    double G[LF_BLOCK + LF_VW], IG[LF_BLOCK + LF_VW], FL[LF_BLOCK + LF_VW];
    double z = 0.0;
    size_t i0, j;
    if (!n)
        return;
    zo[0] = 0.0;
    wo[0] = u[0];
    for (i0 = 1; i0 < n; i0 += LF_BLOCK) {
        size_t m = n - i0 < LF_BLOCK ? n - i0 : LF_BLOCK;
        const double *tb = t + i0 - 1, *vb = v + i0, *ub = u + i0 - 1;
        prepare(p, tb, vb, ub, m, o->tol, E, C, K, G, IG, FL);
        fix_flagged(p, tb, vb, ub, m, o, FL, E, C, NULL, NULL);
        for (j = 0; j < m; j++) {
            z = E[j] * z + C[j];
            zo[i0 + j] = z;
            wo[i0 + j] = u[i0 + j] - K[j] * z;
        }
    }
}

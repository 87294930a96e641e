/* lugrefit — private: the smooth between-sample model (LF_BETWEEN_SMOOTH).
 *
 * The stroke inside the interval (t[i-1], t[i]] of length h is the cubic
 * Hermite interpolant with end slopes u[i-1], u[i] (the C² spline slopes,
 * history.h) whose mean velocity is the chord v[i].  With s = (τ − t[i-1])/h
 * its velocity is the quadratic
 *     q(s) = A + B·s + C·s²,
 *     A = u[i-1],  B = −4u[i-1] − 2u[i] + 6v[i],  C = 3u[i-1] + 3u[i] − 6v[i],
 * and the displacement from t[i-1] is h·X(s), X(s) = A·s + B·s²/2 + C·s³/3.
 *
 * The bristle update over a piece that moves one way (no reversal inside).
 * With the displacement ς along the piece and L(ς) = g(v(ς))/σ0 the
 * presliding length, the z equation is  dz/dς = sg − z/L(ς)  (sg = ±1 the
 * direction): time drops out, which is why a piece is split at every
 * reversal of q.  Taking the target sg·L linear in ς between the piece's
 * ends and the rate 1/L at the mean of its end values,
 * ρ = (1/g_a + 1/g_b)/2, the update is exact:
 *     z_b = e·z_a + c,   r = σ0·S·ρ,  e = exp(−r),  φ = (1 − e)/r,
 *     c = ζ_b − ζ_a·e − (ζ_b − ζ_a)·φ,   ζ = sg·g/σ0 at the piece's ends,
 * S the piece's displacement.  It is second-order accurate in the piece
 * (the zero-order hold is first order once r is large: it holds g at the
 * chord velocity, half a step behind) and reduces to the exact ZOH update
 * when g is constant.  Pieces compose: over a whole interval z ← E·z + C,
 * E = Πe, so the replay's sequential chain is one multiply-add whatever
 * the sub-steps.
 *
 * The adaptive criterion (ḡ = 1/ρ below, v̄ = S/δt a piece's mean
 * velocity).  An interval is split
 *   (1) at every root of q in (0, 1) — a velocity reversal inside it —
 *       unless the interval moves the bristles by less than
 *       LF_BETWEEN_NEGLIGIBLE of the presliding length (the spline's
 *       ringing while the stroke holds still);
 *   (2) at the vertex of q, an extremum of |v| inside, when its estimate
 *           ε_v = 0.3·κ·w²/|v̄|·min(1, r),  w = |q(s*) − u_a| + |q(s*) − u_b|,
 *       κ = 0.8578·|Fs − Fc|/(vs·ḡ) (the steepest relative slope of the
 *       Stribeck curve, so κ·w bounds the level's excursion), exceeds tol:
 *       g would peak inside the piece;
 *   (3) and each piece into m equal sub-steps (in s), from the estimated
 *       relative force error of one step
 *           ε = 0.3·A·Q,   A = |g_b − g_a|/ḡ,   Q = |v_b − v_a|/|v̄|·min(1, r):
 *       the change of the level along the piece times the change of the
 *       velocity, which bends the level's course along the displacement
 *       away from the straight line the update assumes.  The constant 0.3
 *       bounds the measured ratio of the true local error to A·Q·ḡ on
 *       thesis-like, multi-sine and dithered strokes at σ0 = 1.6e8–1e10 N/m
 *       where that error exceeds 1 N.  A step's error falls as 1/m² with m
 *       sub-steps, so m = ⌈√(ε/tol)⌉, tol (relative to ḡ) default
 *       LF_BETWEEN_TOL; between two counts the results for ⌊√(ε/tol)⌋ and
 *       one more are blended by the fractional part, so that the replay
 *       stays continuous in the parameters.
 * A caller may ask for at least `substeps` sub-steps per piece
 * (convergence checks).  The criterion uses the base parameters' levels.
 *
 * The force at t[i] uses the velocity there, u[i]:
 *     dz/dt = u − σ0·|u|·z/g(u) = u − K·z,   F = σ0·z + σ1·dz/dt + σ2·u.
 */
#ifndef LF_REPLAY_BETWEEN_H
#define LF_REPLAY_BETWEEN_H

#include <math.h>
#include <stddef.h>

#include "lugrefit/model.h"
#include "replay/kernel.h"

#define LF_BETWEEN_MAX_ROOTS 2
#define LF_BETWEEN_MAX_BOUNDS (3 + LF_BETWEEN_MAX_ROOTS) /* piece boundaries, at most */
#define LF_BETWEEN_MAX_SUB 4096  /* sub-steps per piece, at most */
#define LF_BETWEEN_AUTO_SUB 64   /* ... that the criterion alone may ask for */
#define LF_BETWEEN_ERRC 0.3      /* the criterion's constant (see above) */
#define LF_BETWEEN_KAPPA 0.8578  /* √(2/e): max |dg/dv|·vs/|Fs − Fc| */
#define LF_BETWEEN_NEGLIGIBLE 1e-6

/* How the smooth replay is stepped (see lf_replay_options). */
typedef struct lf_bt_opts {
    double tol;        /* the criterion's tolerance; INFINITY: no adaptive steps */
    unsigned substeps; /* at least this many per piece (>= 1) */
} lf_bt_opts;

void lf_bt_opts_make(lf_bt_opts *o, double tol, unsigned substeps);

/* The interval's velocity quadratic. */
typedef struct lf_bt_quad {
    double A, B, C, h;
} lf_bt_quad;

static inline void lf_bt_quad_make(lf_bt_quad *q, double ua, double ub, double v, double h)
{
    q->A = ua;
    q->B = -4.0 * ua - 2.0 * ub + 6.0 * v;
    q->C = 3.0 * ua + 3.0 * ub - 6.0 * v;
    q->h = h;
}
static inline double lf_bt_vel(const lf_bt_quad *q, double s)
{
    return q->A + s * (q->B + s * q->C);
}
/* displacement from the interval's start to s [m] */
static inline double lf_bt_disp(const lf_bt_quad *q, double s)
{
    return q->h * s * (q->A + s * (0.5 * q->B + s * (q->C / 3.0)));
}
/* acceleration at s [m/s²] */
static inline double lf_bt_acc(const lf_bt_quad *q, double s)
{
    return (q->B + 2.0 * s * q->C) / q->h;
}

/* Roots of q in (0, 1), ascending, into r[]; returns their number (0-2). */
int lf_bt_roots(const lf_bt_quad *q, double *r);

/* Whether the interval (end slopes ua, ub, chord v, length h, rate mean ρ
 * of its end levels) moves the bristles so little that a reversal inside
 * it is ignored (criterion (1)). */
static inline int lf_bt_negligible(double s0, double ua, double ub, double v, double h,
                                   double rho)
{
    double m = fabs(ua);
    if (fabs(ub) > m)
        m = fabs(ub);
    if (fabs(v) > m)
        m = fabs(v);
    return s0 * h * m * rho < LF_BETWEEN_NEGLIGIBLE;
}

/* The vertex of q, s* = −B/(2C), when it lies inside (lo, hi): its ε_v
 * (criterion (2)) for κ, the interval's |v̄| and min(1, r); 0 when it is
 * outside.  *sv = s*. */
static inline double lf_bt_vertex_err(const lf_bt_quad *q, double lo, double hi, double kappa,
                                      double vbar, double rmin1, double *sv)
{
    const double num = -q->B, den = 2.0 * q->C;
    double s, qv, w;
    if (!(num * den > 0.0) || !(fabs(num) < fabs(den)) || !(vbar > 0.0))
        return 0.0;
    s = num / den;
    if (!(s > lo && s < hi))
        return 0.0;
    qv = q->A - 0.25 * q->B * q->B / q->C;
    w = fabs(qv - q->A) + fabs(qv - (q->A + q->B + q->C));
    *sv = s;
    return LF_BETWEEN_ERRC * kappa * w * w / vbar * rmin1;
}

/* ε_v and s* of interval q (chord v, levels ga, gb at its ends) for base
 * parameters p. */
static inline double lf_bt_interval_vertex(const double *p, const lf_bt_quad *q, double v,
                                           double ga, double gb, double *sv)
{
    const double rho = 0.5 * (1.0 / ga + 1.0 / gb);
    const double r = p[LF_P_SIGMA0] * fabs(v) * q->h * rho;
    const double kappa = LF_BETWEEN_KAPPA * fabs(p[LF_P_FS] - p[LF_P_FC]) / p[LF_P_VS] * rho;
    *sv = 0.5;
    return lf_bt_vertex_err(q, 0.0, 1.0, kappa, fabs(v), r < 1.0 ? r : 1.0, sv);
}

/* The pieces of the part [lo, hi] of an interval (0 <= lo < hi <= 1):
 * boundaries lo = b[0] < … < b[k] = hi at the roots of q inside (lo, hi)
 * and at its vertex sv when vertex_err exceeds tol; root[j] = 1 where b[j]
 * is a root (the velocity is exactly 0 there).  Returns k (1 to
 * 2 + LF_BETWEEN_MAX_ROOTS); b and root need LF_BETWEEN_MAX_BOUNDS values. */
int lf_bt_pieces(const lf_bt_quad *q, double lo, double hi, double vertex_err, double sv,
                 double tol, double *b, unsigned char *root);

/* The criterion's ε of one step over a piece with levels ga, gb and
 * velocities va, vb at its ends, displacement S > 0 in time dt > 0,
 * stiffness s0 (criterion (3)); *r_out = r (may be NULL). */
static inline double lf_bt_err(double s0, double ga, double gb, double va, double vb,
                               double S, double dt, double *r_out)
{
    const double rho = 0.5 * (1.0 / ga + 1.0 / gb), r = s0 * S * rho, dv = fabs(vb - va);
    const double Q = r < 1.0 ? dv * s0 * dt * rho : dv * dt / S;
    if (r_out)
        *r_out = r;
    return LF_BETWEEN_ERRC * fabs(gb - ga) * rho * Q;
}

/* Sub-steps of a piece: m, and the weight w in [0, 1) of a second solution
 * with m + 1 sub-steps (result = (1 − w)·R(m) + w·R(m + 1)), from
 * m_real = √(ε/tol): m = ⌊m_real⌋, w = m_real − m (w = 0 below 1, at the
 * cap, and when `substeps` asks for more). */
static inline unsigned lf_bt_substeps(const lf_bt_opts *o, double err, double *w)
{
    double mr = sqrt(err / o->tol), mf;
    *w = 0.0;
    if (!(mr > 1.0))
        return o->substeps;
    if (mr >= (double)LF_BETWEEN_AUTO_SUB)
        return LF_BETWEEN_AUTO_SUB > o->substeps ? LF_BETWEEN_AUTO_SUB : o->substeps;
    mf = floor(mr);
    if ((unsigned)mf < o->substeps)
        return o->substeps;
    *w = mr - mf;
    return (unsigned)mf;
}

/* φ(r) = (1 − e^{−r})/r and its derivative, accurate for small r. */
static inline double lf_bt_phi(double r, double e)
{
    return r < 1e-3 ? 1.0 - r * (0.5 - r * (1.0 / 6.0 - r * (1.0 / 24.0))) : (1.0 - e) / r;
}
static inline double lf_bt_dphi(double r, double e)
{
    return r < 1e-3 ? -0.5 + r * (1.0 / 3.0 - r * (0.125 - r * (1.0 / 30.0)))
                    : (e * (1.0 + r) - 1.0) / (r * r);
}

/* The piece update z_b = e·z_a + c for levels ga, gb at its ends, stiffness
 * s0, displacement S >= 0 and direction sg (±1); *r_out = r (may be NULL). */
static inline void lf_bt_piece(double s0, double ga, double gb, double S, double sg, double *e,
                               double *c, double *r_out)
{
    double r = s0 * S * 0.5 * (1.0 / ga + 1.0 / gb), ee = lf_exp_nonpos_inline(-r);
    double phi = lf_bt_phi(r, ee), za = sg * ga / s0, zb = sg * gb / s0;
    *e = ee;
    *c = zb - za * ee - (zb - za) * phi;
    if (r_out)
        *r_out = r;
}

/* The replay's resolved choice (replay.c). */
struct lf_history;
struct lf_replay_options;
typedef struct lf_replay_mode {
    int smooth;     /* 1: LF_BETWEEN_SMOOTH */
    lf_bt_opts bt;  /* its stepping */
} lf_replay_mode;
void lf_replay_resolve(const struct lf_history *h, const struct lf_replay_options *o,
                       lf_replay_mode *rm);

/* ---- the base-model kernels (smooth.c) --------------------------------
 * p: base parameters (LF_P_* order); t, v, u: the history's arrays. */
void lf_kernel_s_replay(const double *p, const double *t, const double *v, const double *u,
                        size_t n, const lf_bt_opts *o, double *force, double *zout);
/* Samples a..b-1 of lf_kernel_s_replay (b <= n): v[i - a] the chord
 * velocity of sample i (v = the whole array + a; t, u whole arrays),
 * force[i - a], zout[i - a];
 * *zstate is z at sample a-1 on entry (ignored for a = 0), z at sample b-1
 * on return.  Chunks in sequence give the bits of one whole replay. */
void lf_kernel_s_replay_part(const double *p, const double *t, const double *v,
                             const double *u, size_t a, size_t b, const lf_bt_opts *o,
                             double *zstate, double *force, double *zout);
double lf_kernel_s_ssr(const double *p, const double *t, const double *v, const double *u,
                       const double *f, const unsigned char *mask, size_t n,
                       const lf_bt_opts *o);
void lf_kernel_s_vp_sums(const double *p, const double *t, const double *v, const double *u,
                         const double *f, const unsigned char *mask, size_t n,
                         const lf_bt_opts *o, double *sums);
void lf_kernel_s_jacobian(const double *p, const double *t, const double *v, const double *u,
                          size_t n, size_t np, const lf_bt_opts *o, double *force, double *dF);


/* z and w = dz/dt of one set in the smooth model (lf_kernel_cells_ssr with
 * vv = u). */
void lf_kernel_s_zw(const double *p, const double *t, const double *v, const double *u, size_t n,
                    const lf_bt_opts *o, double *z, double *w);

/* The batched kernels of the smooth model (kernel.h's lanes): per lane what
 * lf_kernel_s_ssr / lf_kernel_s_vp_sums compute, bit for bit. */
void lf_kernel_s_ssr_lanes(const lf_lanes *L, const double *t, const double *v, const double *u,
                           const double *f, const unsigned char *mask, size_t n,
                           const lf_bt_opts *o, double *ssr);
void lf_kernel_s_vp_sums_lanes(const lf_lanes *L, const double *t, const double *v,
                               const double *u, const double *f, const unsigned char *mask,
                               size_t n, const lf_bt_opts *o, double *sums);

#endif

/* lugrefit — the replay of a model with effects: the bristle update of the
 * between-sample model (linear: the exact zero-order hold; smooth: the
 * pieces of between.h) with the effects' hooks around it (see effect.h for
 * the order).
 *
 * Output instants.  The force of sample j is the model force at
 * τ_j = t_j − lag, lag the sum of the effects' lags (sensor delay; 0
 * without): an instant inside an interval cuts it into two pieces and the
 * force is taken at the cut.  Instants before the first sample hold its
 * force, instants after the last hold the last.
 *
 * With every effect at its null value this is the base replay of the same
 * between-sample model (the same pieces, the same sub-step criterion —
 * evaluated with the base levels —, the same update). */
#include <math.h>
#include <string.h>

#include "lugrefit/effect.h"
#include "replay/between.h"
#include "replay/generic.h"
#include "replay/kernel.h"

#define PROBE 1e-9 /* length of a probe step, relative to its piece */
/* stop_at_zero acts only once the element has been loaded by more than this
 * fraction of its presliding length g/σ0 (effect.h): before the first real
 * load the element has no side yet, and a spline's wiggle at a start from
 * rest is not an unloading; after it, every zero crossing is one (however
 * small the load: contact, then a reversal at once, goes slack again, which
 * keeps the force continuous in the clearance) */
#define LF_SLACK_LOAD 1e-3

typedef struct engine {
    const lf_model *m;
    const double *p;
    int smooth;
    lf_step_state s;     /* z, the effects' states, the slack rule's mark */
    lf_step_output prev; /* the previous step's output (the smooth predictor) */
    int has_kin;         /* an effect changes the kinematics */
    int has_update;      /* an effect has slow states it updates */
    int start_ok;        /* the next piece's start level is start_g ... */
    double start_v, start_g; /* ... if it starts at the stroke velocity start_v */
    /* the base levels at the current interval's ends (the criterion) */
    double cg0, cg1;
    double crossed; /* the last smooth step stopped z at this fraction of its
                       displacement (a clearance went slack); 0 if not */
} engine;

/* May a zero crossing of z, from z0, make a clearance go slack?  Marks the
 * element loaded once |z0| has exceeded the threshold. */
static int may_unload(lf_step_state *s, double z0, double gg, double sigma0)
{
    if (!s->loaded && fabs(z0) > LF_SLACK_LOAD * gg / sigma0)
        s->loaded = 1;
    return s->loaded;
}

static double accel_at(const lf_history *h, size_t i)
{
    if (h->n < 3)
        return 0.0;
    if (i + 1 < h->n) {
        double dt = 0.5 * (h->t[i + 1] - h->t[i - 1]);
        return dt > 0 ? (h->v[i + 1] - h->v[i]) / dt : 0.0;
    }
    return accel_at(h, i - 1);
}

static void levels(const lf_model *m, const double *p, const double (*st)[LF_EFFECT_MAX_STATES],
                   const lf_step_input *in, lf_step_level *lvl)
{
    size_t k;
    lvl->sigma0 = p[LF_P_SIGMA0];
    lvl->sigma1 = p[LF_P_SIGMA1];
    lvl->Fc = p[LF_P_FC];
    lvl->Fs = p[LF_P_FS];
    lvl->vs = p[LF_P_VS];
    lvl->delta = 2.0;
    lvl->v_strib = in->v_elem;
    lvl->viscous = p[LF_P_SIGMA2] * in->v_elem;
    lvl->engaged = 1;
    lvl->stop_at_zero = 0;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->level)
            m->etype[k]->level(p + m->eoffset[k], st[k], in, lvl);
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->viscous)
            m->etype[k]->viscous(p + m->eoffset[k], in, lvl);
}

/* the Stribeck curve of a level set */
static double stribeck(const lf_step_level *lvl)
{
    double r = fabs(lvl->v_strib / lvl->vs);
    double ex = lvl->delta == 2.0 ? r * r : pow(r, lvl->delta);
    double g = lvl->Fc + (lvl->Fs - lvl->Fc) * lf_exp_nonpos_inline(-ex);
    return g > 0.0 ? g : 1e-300; /* a level driven to zero by an effect: no friction */
}

static double outputs(const lf_model *m, const double *p,
                      const double (*st)[LF_EFFECT_MAX_STATES], const lf_step_input *in)
{
    double F = 0.0;
    size_t k;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->output)
            F += m->etype[k]->output(p + m->eoffset[k], st[k], in);
    return F;
}

static void updates(const lf_model *m, const double *p, double (*st)[LF_EFFECT_MAX_STATES],
                    const lf_step_input *in, const lf_step_output *out)
{
    size_t k;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->update)
            m->etype[k]->update(p + m->eoffset[k], st[k], in, out);
}

static void kinematics(const lf_model *m, const double *p, double (*st)[LF_EFFECT_MAX_STATES],
                       lf_step_input *in)
{
    size_t k;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->kinematics)
            m->etype[k]->kinematics(p + m->eoffset[k], st[k], in);
}

#define CST(st) ((const double(*)[LF_EFFECT_MAX_STATES])(st))

double lf_step_start(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in)
{
    size_t k;
    memset(s, 0, sizeof *s);
    in->x_elem = in->x;
    in->v_elem = in->v;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->init)
            m->etype[k]->init(p + m->eoffset[k], s->st[k], in);
    return outputs(m, p, CST(s->st), in);
}

/* One step of the linear model over the piece `in` (t, h, x, v, a, volt
 * set): the exact zero-order hold.  Returns the force at its end. */
double lf_step_advance(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in,
                       double *zout)
{
    lf_step_level lvl;
    lf_step_output out;
    double ve, zdot = 0.0, F;
    in->x_elem = in->x;
    in->v_elem = in->v;
    kinematics(m, p, s->st, in);
    ve = in->v_elem;
    levels(m, p, CST(s->st), in, &lvl);
    out.crossing = 0.0;
    if (!lvl.engaged) {
        /* disconnected: no force holds the bristles, they relax */
        s->z = 0.0;
        lvl.viscous = 0.0;
    } else if (ve != 0.0) {
        double gg = stribeck(&lvl), a = lvl.sigma0 * fabs(ve) / gg;
        double zss = (ve > 0.0 ? gg : -gg) / lvl.sigma0, e = lf_exp_nonpos_inline(-a * in->h);
        double z0 = s->z;
        s->z = zss + (z0 - zss) * e;
        zdot = a * (zss - s->z);
        if (lvl.stop_at_zero && may_unload(s, z0, gg, lvl.sigma0) && s->z * z0 < 0.0) {
            /* unloading from a load (not from a deflection of the size of a
             * spline's wiggle at a start from rest): z(τ) = zss + (z0 −
             * zss)·e^(−aτ) = 0 within the interval */
            double ratio = zss / (zss - z0), tau = -log(ratio) / a;
            out.crossing = tau / in->h;
            if (!(out.crossing > 0.0) || out.crossing > 1.0)
                out.crossing = 1.0;
            s->z = 0.0;
            zdot = 0.0;
            lvl.viscous = 0.0;
        }
    }
    out.friction = lvl.sigma0 * s->z + lvl.sigma1 * zdot + lvl.viscous;
    out.z = s->z;
    out.power = out.friction * ve;
    F = out.friction + outputs(m, p, CST(s->st), in);
    updates(m, p, s->st, in, &out);
    if (zout)
        *zout = s->z;
    return F;
}

/* The displacement ς in [0, S] at which the piece's bristle trajectory
 * z(ς) = ζ_a + ζ'·ς − ζ'·L + (z0 − ζ_a + ζ'·L)·e^{−ς/L} crosses zero
 * (z(0) = z0 and z(S) have opposite signs), as a fraction of S. */
static double crossing_fraction(double z0, double za, double zb, double L, double S)
{
    const double zp = (zb - za) / S;
    double lo = 0.0, hi = S, flo = z0, fhi, x = 0.0;
    int it, side = 0;
#define LF_ZTRAJ(s) (za + zp * (s) - zp * L + (z0 - za + zp * L) * exp(-(s) / L))
    fhi = LF_ZTRAJ(S);
    for (it = 0; it < 100; it++) {
        double fx;
        x = (lo * fhi - hi * flo) / (fhi - flo); /* regula falsi, Illinois */
        if (!(x > lo && x < hi))
            x = 0.5 * (lo + hi);
        fx = LF_ZTRAJ(x);
        if (fx == 0.0 || hi - lo < 1e-15 * S)
            break;
        if ((fx > 0.0) == (flo > 0.0)) {
            lo = x;
            flo = fx;
            if (side == -1)
                fhi *= 0.5;
            side = -1;
        } else {
            hi = x;
            fhi = fx;
            if (side == 1)
                flo *= 0.5;
            side = 1;
        }
    }
#undef LF_ZTRAJ
    x /= S;
    return x > 0.0 && x <= 1.0 ? x : 1.0;
}

/* One step of the smooth model over the monotone piece `in` (t, h, x, v, a,
 * volt set; v its mean velocity), va, vb the stroke velocities at its ends.
 * Returns the force at its end.  The level at the piece's start is the
 * previous piece's end level when the element moved on continuously
 * (g->start_ok), else a probe at the start. */
static double step_smooth(engine *g, lf_step_input *in, double va, double vb)
{
    double pred[LF_MODEL_MAX_EFFECTS][LF_EFFECT_MAX_STATES];
    lf_step_level lb;
    lf_step_output out;
    lf_step_input ib;
    double ve, gb, F, fr = 0.0;
    int whole;
    in->x_elem = in->x;
    in->v_elem = in->v;
    if (g->has_kin)
        kinematics(g->m, g->p, g->s.st, in);
    ve = in->v_elem;
    /* the end probe: the element's velocity there is what the kinematics
     * hooks say for a vanishing step at that instant (on a copy of the
     * states: a clearance engaged by now moves with the stroke, one still
     * open stands); the slow states predicted to the piece's end from the
     * previous step's friction power */
    ib = *in;
    ib.h = PROBE * in->h;
    ib.v = vb;
    ib.x_elem = in->x;
    ib.v_elem = vb;
    const size_t nst = g->m->n_effects * sizeof g->s.st[0]; /* the states in use */
    if (g->has_kin || g->has_update)
        memcpy(pred, g->s.st, nst);
    if (g->has_kin) {
        kinematics(g->m, g->p, pred, &ib);
        ib.x_elem = in->x_elem;
        memcpy(pred, g->s.st, nst);
    }
    if (g->has_update)
        updates(g->m, g->p, pred, in, &g->prev);
    levels(g->m, g->p, CST(g->has_update ? pred : g->s.st), &ib, &lb);
    gb = stribeck(&lb);
    /* did the element move all the piece (else: contact inside it, its
     * level at the end holds over the part it moved) */
    whole = ve == in->v;
    out.crossing = 0.0;
    if (!lb.engaged) {
        g->s.z = 0.0;
    } else {
        int crossed = 0;
        if (ve != 0.0) {
            double S = fabs(ve) * in->h, sg = ve > 0.0 ? 1.0 : -1.0, ga, e, c, z0 = g->s.z;
            if (!whole) {
                ga = gb;
            } else if (g->start_ok && g->start_v == va) {
                ga = g->start_g;
            } else {
                lf_step_level la;
                lf_step_input ia = *in;
                ia.t = in->t - in->h;
                ia.h = PROBE * in->h;
                ia.x = in->x - in->v * in->h;
                ia.x_elem = in->x_elem - ve * in->h;
                ia.v = ia.v_elem = va;
                levels(g->m, g->p, CST(g->s.st), &ia, &la);
                ga = stribeck(&la);
            }
            lf_bt_piece(lb.sigma0, ga, gb, S, sg, &e, &c, NULL);
            g->s.z = e * z0 + c;
            if (lb.stop_at_zero && may_unload(&g->s, z0, ga, lb.sigma0) && g->s.z * z0 < 0.0) {
                /* L̄ = 1/(σ0·ρ), ρ the mean of 1/g at the ends (between.h) */
                out.crossing = crossing_fraction(z0, sg * ga / lb.sigma0, sg * gb / lb.sigma0,
                                                 2.0 / (lb.sigma0 * (1.0 / ga + 1.0 / gb)), S);
                g->s.z = 0.0;
                crossed = 1;
            }
        }
        if (!crossed) {
            double vbe = ib.v_elem;
            double zdot = vbe - lb.sigma0 * fabs(vbe) * g->s.z / gb;
            fr = lb.sigma0 * g->s.z + lb.sigma1 * zdot + lb.viscous;
        }
    }
    out.friction = fr;
    out.z = g->s.z;
    out.power = fr * ve;
    F = fr + outputs(g->m, g->p, CST(g->s.st), &ib);
    updates(g->m, g->p, g->s.st, in, &out);
    g->crossed = out.crossing;
    g->prev = out;
    g->prev.crossing = 0.0; /* the predictor advances the continuous states only */
    /* the next piece starts where this one ends */
    g->start_ok = lb.engaged && ib.v_elem == vb;
    g->start_v = vb;
    g->start_g = gb;
    return F;
}

/* Sum of the effects' lags [s]. */
static double total_lag(const lf_model *m, const double *p)
{
    double d = 0.0;
    size_t k;
    for (k = 0; k < m->n_effects; k++) {
        double (*lag)(const double *) = lf_effect_lag_of(m->etype[k]);
        if (lag)
            d += lag(p + m->eoffset[k]);
    }
    return isfinite(d) ? d : 0.0;
}

/* The force at t[0] (z = 0): the probe at the first sample. */
static double first_force(engine *g, const lf_history *h, lf_step_input *in)
{
    if (!g->smooth) {
        return g->p[LF_P_SIGMA2] * h->v[0] + outputs(g->m, g->p, CST(g->s.st), in);
    } else {
        lf_step_level lvl;
        lf_step_input ib = *in;
        double u0 = h->u[0];
        ib.h = PROBE * in->h;
        ib.v = ib.v_elem = u0;
        levels(g->m, g->p, CST(g->s.st), &ib, &lvl);
        return (lvl.engaged ? lvl.sigma1 * u0 + lvl.viscous : 0.0) +
               outputs(g->m, g->p, CST(g->s.st), &ib);
    }
}

/* The s in (sa, sb) at which a monotone piece has covered the fraction c
 * of its displacement xb − xa (bisection on the cubic). */
static double disp_fraction(const lf_bt_quad *q, double sa, double sb, double xa, double xb,
                            double c)
{
    const double target = xa + c * (xb - xa);
    double lo = sa, hi = sb;
    int it;
    for (it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi), xm = lf_bt_disp(q, mid);
        if ((xm - target) * (xb - xa) < 0.0)
            lo = mid;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* Steps the smooth model over [s_lo, s_hi] of interval i (quadratic q),
 * returns the force at s_hi. */
static double run_smooth(engine *g, const lf_history *h, size_t i, const lf_bt_quad *q,
                         const lf_bt_opts *o, double s_lo, double s_hi,
                         const unsigned char *discrete)
{
    double b[LF_BETWEEN_MAX_BOUNDS], F = 0.0;
    unsigned char root[LF_BETWEEN_MAX_BOUNDS];
    const double t0 = h->t[i - 1], x0 = h->x[i - 1];
    /* the base levels at the interval's ends (the criterion's, cached) */
    const double g0 = g->cg0, g1 = g->cg1;
    int np, j;
    if (lf_bt_negligible(g->p[LF_P_SIGMA0], h->u[i - 1], h->u[i], h->v[i], q->h,
                         0.5 * (1.0 / g0 + 1.0 / g1))) {
        b[0] = s_lo;
        b[1] = s_hi;
        root[0] = root[1] = 0;
        np = 1;
    } else {
        double sv, ev = lf_bt_interval_vertex(g->p, q, h->v[i], g0, g1, &sv);
        np = lf_bt_pieces(q, s_lo, s_hi, ev, sv, o->tol, b, root);
    }
    for (j = 0; j < np; j++) {
        const double va = root[j] ? 0.0 : lf_bt_vel(q, b[j]);
        const double vb = root[j + 1] ? 0.0 : lf_bt_vel(q, b[j + 1]);
        const double xa = lf_bt_disp(q, b[j]), S = fabs(lf_bt_disp(q, b[j + 1]) - xa);
        const double ga = b[j] == 0.0 ? g0 : (root[j] ? g->p[LF_P_FS] : lf_lugre_g(g->p, va));
        const double gb = b[j + 1] == 1.0 ? g1
                                          : (root[j + 1] ? g->p[LF_P_FS] : lf_lugre_g(g->p, vb));
        double w;
        unsigned mm = S > 0.0 ? lf_bt_substeps(o, lf_bt_err(g->p[LF_P_SIGMA0], ga, gb, va, vb, S,
                                                            (b[j + 1] - b[j]) * q->h, NULL),
                                               &w)
                              : (w = 0.0, o->substeps),
                 run, nrun;
        engine save;
        double z_m = 0.0, F_m = 0.0, st_m[LF_MODEL_MAX_EFFECTS][LF_EFFECT_MAX_STATES];
        nrun = w > 0.0 ? 2 : 1;
        if (nrun == 2)
            save = *g;
        for (run = 0; run < nrun; run++) {
            unsigned k, msub = mm + run;
            double sa = b[j], vprev = va, xprev = xa;
            if (run == 1) {
                z_m = g->s.z;
                F_m = F;
                memcpy(st_m, g->s.st, sizeof st_m);
                *g = save;
            }
            for (k = 1; k <= msub; k++) {
                double sb = k == msub ? b[j + 1] : b[j] + (b[j + 1] - b[j]) * (double)k / msub;
                double vnext = k == msub ? vb : lf_bt_vel(q, sb), xb = lf_bt_disp(q, sb);
                int again;
                for (again = 0; again < 8; again++) {
                    lf_step_input in;
                    memset(&in, 0, sizeof in);
                    in.t0 = h->t[0];
                    in.t = t0 + sb * q->h;
                    in.h = (sb - sa) * q->h;
                    in.x = sb == 1.0 ? h->x[i] : x0 + xb;
                    in.v = in.h > 0.0 ? (xb - xprev) / in.h : 0.0;
                    in.a = lf_bt_acc(q, sb);
                    in.volt = h->volt ? h->volt[i] : NAN;
                    F = step_smooth(g, &in, vprev, vnext);
                    if (!(g->crossed > 0.0 && g->crossed < 1.0))
                        break;
                    /* a clearance went slack inside the step: the rest of
                     * it is stepped again (contact may come back inside it) */
                    sa = disp_fraction(q, sa, sb, xprev, xb, g->crossed);
                    vprev = lf_bt_vel(q, sa);
                    xprev = lf_bt_disp(q, sa);
                }
                sa = sb;
                vprev = vnext;
                xprev = xb;
            }
        }
        if (nrun == 2) {
            /* the blend of the two counts (between.h); an effect that
             * changes the kinematics has discrete states (a clearance
             * engaged or not): it keeps those of the heavier run */
            size_t e, c;
            g->s.z = z_m + w * (g->s.z - z_m);
            F = F_m + w * (F - F_m);
            for (e = 0; e < g->m->n_effects; e++)
                for (c = 0; c < LF_EFFECT_MAX_STATES; c++) {
                    if (!discrete[e])
                        g->s.st[e][c] = st_m[e][c] + w * (g->s.st[e][c] - st_m[e][c]);
                    else if (w < 0.5)
                        g->s.st[e][c] = st_m[e][c];
                }
        }
    }
    return F;
}

/* Steps the linear model over [s_lo, s_hi] of interval i. */
static double run_linear(engine *g, const lf_history *h, size_t i, double s_lo, double s_hi)
{
    lf_step_input in;
    const double hh = h->t[i] - h->t[i - 1];
    memset(&in, 0, sizeof in);
    in.t0 = h->t[0];
    in.t = s_hi == 1.0 ? h->t[i] : h->t[i - 1] + s_hi * hh;
    in.h = (s_hi - s_lo) * hh;
    in.x = s_hi == 1.0 ? h->x[i] : h->x[i - 1] + s_hi * (h->x[i] - h->x[i - 1]);
    in.v = h->v[i];
    in.a = accel_at(h, i);
    in.volt = h->volt ? h->volt[i] : NAN;
    return lf_step_advance(g->m, g->p, &g->s, &in, NULL);
}

void lf_replay_effects(const lf_model *m, const double *p, const lf_history *h,
                       const lf_replay_mode *rm, double *force, double *zout)
{
    engine g;
    lf_step_input in;
    const double lag = total_lag(m, p);
    double F0, Flast;
    size_t i, k, jo = 0;
    unsigned char discrete[LF_MODEL_MAX_EFFECTS];

    memset(&g, 0, sizeof g);
    g.m = m;
    g.p = p;
    g.smooth = rm->smooth;
    memset(&in, 0, sizeof in);
    in.t = in.t0 = h->t[0];
    in.h = h->n > 1 ? h->t[1] - h->t[0] : 1.0;
    in.x = h->x[0];
    in.v = g.smooth ? h->u[0] : 0.0;
    in.volt = h->volt ? h->volt[0] : NAN;
    in.a = h->n > 2 ? accel_at(h, 1) : 0.0;
    if (g.smooth && h->n > 1) {
        lf_bt_quad q;
        lf_bt_quad_make(&q, h->u[0], h->u[1], h->v[1], h->t[1] - h->t[0]);
        in.a = lf_bt_acc(&q, 0.0);
    }
    lf_step_start(m, p, &g.s, &in); /* its force: first_force */
    for (k = 0; k < m->n_effects; k++) {
        discrete[k] = m->etype[k]->kinematics != NULL; /* a clearance's states */
        g.has_kin |= discrete[k];
        g.has_update |= m->etype[k]->update != NULL;
    }
    F0 = first_force(&g, h, &in);
    Flast = F0;
    if (zout)
        zout[0] = 0.0;
    /* outputs at or before the first sample hold its force */
    while (jo < h->n &&
           h->t[jo] - lag <= h->t[0] + 1e-9 * (h->n > 1 ? h->t[1] - h->t[0] : 1.0))
        force[jo++] = F0;
    for (i = 1; i < h->n; i++) {
        const double t0 = h->t[i - 1], hh = h->t[i] - t0;
        double s_lo = 0.0, F = Flast;
        lf_bt_quad q;
        if (g.smooth) {
            lf_bt_quad_make(&q, h->u[i - 1], h->u[i], h->v[i], hh);
            g.cg0 = i == 1 ? lf_lugre_g(p, h->u[0]) : g.cg1;
            g.cg1 = lf_lugre_g(p, h->u[i]);
        }
        /* the output instants inside the interval, then its end */
        for (;;) {
            double s_hi = 1.0;
            int out_here = 0;
            if (jo < h->n) {
                /* an instant within 1e-9 of an interval of a sample is that
                 * sample (the linear model's force jumps there, with v) */
                double tau = h->t[jo] - lag, st = (tau - t0) / hh;
                if (st < 1.0 - 1e-9) {
                    s_hi = st > s_lo + 1e-9 ? st : s_lo;
                    out_here = 1;
                } else if (st <= 1.0 + 1e-9) {
                    out_here = 1;
                }
            }
            if (s_hi > s_lo)
                F = g.smooth ? run_smooth(&g, h, i, &q, &rm->bt, s_lo, s_hi, discrete)
                             : run_linear(&g, h, i, s_lo, s_hi);
            s_lo = s_hi;
            if (out_here)
                force[jo++] = F;
            if (s_hi >= 1.0 &&
                !(out_here && jo < h->n && (h->t[jo] - lag - t0) / hh <= 1.0 + 1e-9))
                break;
        }
        Flast = F;
        if (zout)
            zout[i] = g.s.z;
    }
    while (jo < h->n)
        force[jo++] = Flast;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->post)
            m->etype[k]->post(p + m->eoffset[k], h->t, force, h->n);
}

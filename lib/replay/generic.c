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
 * evaluated with the base levels —, the same update).
 *
 * Sensitivities.  One implementation carries the values and, when asked
 * (nd > 0 directions, the model's parameters), their tangents: every
 * quantity q below has its tangent dq[0..nd) computed beside it by the
 * chain rule, the effects' *_d hooks (effect.h, ABI 3) propagate theirs,
 * and the replay returns ∂F_i/∂θ_j exactly for the discrete algorithm.
 * With nd = 0 the tangent loops are empty: the value replay is the same
 * code.  What the derivative follows:
 *   - the exact-ZOH step (linear): a = σ0|v|/g, z_ss = ±g/σ0, e = e^{−a·h};
 *   - a smooth piece's update (between.h) with ρ, r, e, φ, ζ_a, ζ_b;
 *   - a clearance's slack instant (stop_at_zero) by the implicit function
 *     theorem on the closed-form trajectory, and the point where the rest
 *     of a piece is stepped again after it;
 *   - the cut of an interval at an output instant t_j − lag (the lag's
 *     derivative), and the probes' instants and velocities there;
 *   - the blend of two sub-step counts: the weight's own derivative times
 *     the difference of the two solutions (as smooth.c does for the base);
 *   - switches (a piece split at a velocity vertex or not, a clearance
 *     engaged or not, the number of sub-steps) are piecewise constant:
 *     the derivative is the one of the branch taken. */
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
/* a piece is stepped again after a clearance went slack inside it, this
 * many times at most */
#define LF_RESTEPS 8
/* the directions: the model's parameters, and with a lag one more (the
 * shift of an interval's end, see replay()) */
#define MAXD (LF_MODEL_MAX_PARAMS + 1)
#define NST LF_EFFECT_MAX_STATES

/* ---- tangents ------------------------------------------------------------ */

/* The tangents of lf_step_state: dz and each effect's states (state s of
 * effect k at dst[k][s·nd ...], the hooks' layout). */
typedef struct tstate {
    double dz[MAXD];
    double dst[LF_MODEL_MAX_EFFECTS][NST * MAXD];
} tstate;

/* The tangents of lf_step_input, lf_step_level, lf_step_output. */
typedef struct tin {
    double t[MAXD], h[MAXD], x[MAXD], v[MAXD], a[MAXD], x_elem[MAXD], v_elem[MAXD];
} tin;
typedef struct tlvl {
    double sigma0[MAXD], sigma1[MAXD], Fc[MAXD], Fs[MAXD], vs[MAXD], delta[MAXD];
    double v_strib[MAXD], viscous[MAXD];
} tlvl;
typedef struct tout {
    double friction[MAXD], z[MAXD], power[MAXD], crossing[MAXD];
} tout;

static void din_of(tin *t, lf_step_input_d *d)
{
    d->t = t->t;
    d->h = t->h;
    d->x = t->x;
    d->v = t->v;
    d->a = t->a;
    d->x_elem = t->x_elem;
    d->v_elem = t->v_elem;
}

static void dlvl_of(tlvl *t, lf_step_level_d *d)
{
    d->sigma0 = t->sigma0;
    d->sigma1 = t->sigma1;
    d->Fc = t->Fc;
    d->Fs = t->Fs;
    d->vs = t->vs;
    d->delta = t->delta;
    d->v_strib = t->v_strib;
    d->viscous = t->viscous;
}

static void dout_of(const tout *t, lf_step_output_d *d)
{
    d->friction = t->friction;
    d->z = t->z;
    d->power = t->power;
    d->crossing = t->crossing;
}

/* (loops: the lengths are a few tens at most) */
static inline void tzero(double *d, size_t nd)
{
    size_t j;
    for (j = 0; j < nd; j++)
        d[j] = 0.0;
}

static inline void tcopy(double *d, const double *s, size_t nd)
{
    size_t j;
    for (j = 0; j < nd; j++)
        d[j] = s[j];
}

/* the tangents of the input fields the engine sets itself */
static void tin_copy(tin *d, const tin *s, size_t nd)
{
    tcopy(d->t, s->t, nd);
    tcopy(d->h, s->h, nd);
    tcopy(d->x, s->x, nd);
    tcopy(d->v, s->v, nd);
    tcopy(d->a, s->a, nd);
    tcopy(d->x_elem, s->x_elem, nd);
    tcopy(d->v_elem, s->v_elem, nd);
}

static void tin_zero(tin *d, size_t nd)
{
    tzero(d->t, nd);
    tzero(d->h, nd);
    tzero(d->x, nd);
    tzero(d->v, nd);
    tzero(d->a, nd);
    tzero(d->x_elem, nd);
    tzero(d->v_elem, nd);
}

static void tout_copy(tout *d, const tout *s, size_t nd)
{
    tcopy(d->friction, s->friction, nd);
    tcopy(d->z, s->z, nd);
    tcopy(d->power, s->power, nd);
    tcopy(d->crossing, s->crossing, nd);
}

/* the states in use of model m (values and tangents) */
static void states_copy(const lf_model *m, double (*st)[NST], const double (*src)[NST],
                        tstate *dt, const tstate *ds, size_t nd)
{
    size_t k;
    memcpy(st, src, m->n_effects * sizeof *st);
    if (nd)
        for (k = 0; k < m->n_effects; k++)
            tcopy(dt->dst[k], ds->dst[k], m->etype[k]->nstate * nd);
}

/* ---- the engine ------------------------------------------------------------ */

typedef struct engine {
    const lf_model *m;
    const double *p;
    size_t nd;           /* directions of the tangents (0: values only) */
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
    /* tangents */
    tstate ds;
    tout dprev;
    double dstart_g[MAXD], dcrossed[MAXD];
} engine;

/* Copies the part of an engine a blend restores (values and the tangents
 * in use). */
static void engine_copy(engine *d, const engine *s)
{
    const size_t nd = s->nd;
    d->s = s->s;
    d->prev = s->prev;
    d->start_ok = s->start_ok;
    d->start_v = s->start_v;
    d->start_g = s->start_g;
    d->crossed = s->crossed;
    if (nd) {
        tcopy(d->ds.dz, s->ds.dz, nd);
        states_copy(s->m, d->s.st, (const double(*)[NST])s->s.st, &d->ds, &s->ds, nd);
        tout_copy(&d->dprev, &s->dprev, nd);
        tcopy(d->dstart_g, s->dstart_g, nd);
        tcopy(d->dcrossed, s->dcrossed, nd);
    }
}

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

/* The effects' hooks over all effects, with tangents when nd > 0 (the *_d
 * hooks) and without (the plain ones).  levels(), updates() and
 * kinematics() share one shape on purpose: each is the loop of one hook
 * pair, with the value branch kept apart so that the value replay calls
 * the plain hooks only (a plugin may have no *_d hooks). */
static inline void levels(const lf_model *m, const double *p, const double (*st)[NST],
                   const tstate *ds, const lf_step_input *in, tin *din, lf_step_level *lvl,
                   tlvl *dl, size_t nd)
{
    size_t k, j;
    lf_step_level_base(p, in->v_elem, lvl);
    for (j = 0; j < nd; j++) {
        dl->sigma0[j] = j == LF_P_SIGMA0;
        dl->sigma1[j] = j == LF_P_SIGMA1;
        dl->Fc[j] = j == LF_P_FC;
        dl->Fs[j] = j == LF_P_FS;
        dl->vs[j] = j == LF_P_VS;
        dl->delta[j] = 0.0;
        dl->v_strib[j] = din->v_elem[j];
        dl->viscous[j] = p[LF_P_SIGMA2] * din->v_elem[j] + (j == LF_P_SIGMA2 ? in->v_elem : 0.0);
    }
    if (!nd) {
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->level)
                m->etype[k]->level(p + m->eoffset[k], st[k], in, lvl);
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->viscous)
                m->etype[k]->viscous(p + m->eoffset[k], in, lvl);
    } else {
        lf_step_input_d di;
        lf_step_level_d dd;
        din_of(din, &di);
        dlvl_of(dl, &dd);
        for (k = 0; k < m->n_effects; k++) {
            const lf_tangent tg = {nd, m->eoffset[k]};
            if (m->etype[k]->level_d)
                m->etype[k]->level_d(p + m->eoffset[k], st[k], ds->dst[k], in, &di, lvl, &dd,
                                     &tg);
        }
        for (k = 0; k < m->n_effects; k++) {
            const lf_tangent tg = {nd, m->eoffset[k]};
            if (m->etype[k]->viscous_d)
                m->etype[k]->viscous_d(p + m->eoffset[k], in, &di, lvl, &dd, &tg);
        }
    }
}

/* the Stribeck curve of a level set, and its tangent dg */
static inline double stribeck(const lf_step_level *lvl, const tlvl *dl, double *dg, size_t nd)
{
    const double q = lvl->v_strib / lvl->vs, r = fabs(q);
    const double ex = lvl->delta == 2.0 ? r * r : pow(r, lvl->delta);
    const double E = lf_exp_nonpos_inline(-ex), g = lvl->Fc + (lvl->Fs - lvl->Fc) * E;
    size_t j;
    if (!(g > 0.0)) { /* a level driven to zero by an effect: no friction */
        tzero(dg, nd);
        return 1e-300;
    }
    if (nd) {
        /* ∂r = r·(∂v/v − ∂vs/vs), ∂(r^δ) = r^δ·(δ·∂r/r + ln r·∂δ) */
        const double dfe = (lvl->Fs - lvl->Fc) * E, iv = r > 0.0 ? 1.0 / lvl->v_strib : 0.0;
        const double ivs = 1.0 / lvl->vs, lr = r > 0.0 ? log(r) : 0.0, dex_s = ex * lvl->delta;
        for (j = 0; j < nd; j++) {
            const double dex = r > 0.0 ? dex_s * (dl->v_strib[j] * iv - dl->vs[j] * ivs) +
                                             ex * lr * dl->delta[j]
                                       : 0.0;
            dg[j] = dl->Fc[j] + (dl->Fs[j] - dl->Fc[j]) * E - dfe * dex;
        }
    }
    return g;
}

/* Σ outputs (and their tangent dF, nd values, overwritten) */
static inline double outputs(const lf_model *m, const double *p, const double (*st)[NST],
                      const tstate *ds, const lf_step_input *in, tin *din, double *dF,
                      size_t nd)
{
    double F = 0.0;
    size_t k;
    tzero(dF, nd);
    if (!nd) {
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->output)
                F += m->etype[k]->output(p + m->eoffset[k], st[k], in);
    } else {
        lf_step_input_d di;
        din_of(din, &di);
        for (k = 0; k < m->n_effects; k++) {
            const lf_tangent tg = {nd, m->eoffset[k]};
            if (m->etype[k]->output_d)
                F += m->etype[k]->output_d(p + m->eoffset[k], st[k], ds->dst[k], in, &di, dF,
                                           &tg);
        }
    }
    return F;
}

static inline void updates(const lf_model *m, const double *p, double (*st)[NST], tstate *ds,
                    const lf_step_input *in, tin *din, const lf_step_output *out,
                    const tout *dout, size_t nd)
{
    size_t k;
    if (!nd) {
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->update)
                m->etype[k]->update(p + m->eoffset[k], st[k], in, out);
    } else {
        lf_step_input_d di;
        lf_step_output_d dd;
        din_of(din, &di);
        dout_of(dout, &dd);
        for (k = 0; k < m->n_effects; k++) {
            const lf_tangent tg = {nd, m->eoffset[k]};
            if (m->etype[k]->update_d)
                m->etype[k]->update_d(p + m->eoffset[k], st[k], ds->dst[k], in, &di, out, &dd,
                                      &tg);
        }
    }
}

static inline void kinematics(const lf_model *m, const double *p, double (*st)[NST], tstate *ds,
                       lf_step_input *in, tin *din, size_t nd)
{
    size_t k;
    if (!nd) {
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->kinematics)
                m->etype[k]->kinematics(p + m->eoffset[k], st[k], in);
    } else {
        lf_step_input_d di;
        din_of(din, &di);
        for (k = 0; k < m->n_effects; k++) {
            const lf_tangent tg = {nd, m->eoffset[k]};
            if (m->etype[k]->kinematics_d)
                m->etype[k]->kinematics_d(p + m->eoffset[k], st[k], ds->dst[k], in, &di, &tg);
        }
    }
}

#define CST(st) ((const double(*)[NST])(st))

/* lf_step_start with tangents: the first inputs do not depend on the
 * parameters, the states' tangents are what the init hooks make of that */
static double step_start(const lf_model *m, const double *p, lf_step_state *s, tstate *ds,
                         lf_step_input *in, double *dF, size_t nd)
{
    tin din;
    size_t k;
    memset(s, 0, sizeof *s);
    in->x_elem = in->x;
    in->v_elem = in->v;
    tin_zero(&din, nd);
    tzero(ds->dz, nd);
    if (!nd) {
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->init)
                m->etype[k]->init(p + m->eoffset[k], s->st[k], in);
    } else {
        lf_step_input_d di;
        din_of(&din, &di);
        for (k = 0; k < m->n_effects; k++) {
            const lf_tangent tg = {nd, m->eoffset[k]};
            tzero(ds->dst[k], m->etype[k]->nstate * nd);
            if (m->etype[k]->init_d)
                m->etype[k]->init_d(p + m->eoffset[k], s->st[k], ds->dst[k], in, &di, &tg);
        }
    }
    return outputs(m, p, CST(s->st), ds, in, &din, dF, nd);
}

double lf_step_start(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in)
{
    tstate ds; /* not read: no directions */
    return step_start(m, p, s, &ds, in, NULL, 0);
}

/* One step of the linear model over the piece `in` (t, h, x, v, a, volt
 * set; din their tangents): the exact zero-order hold.  Returns the force
 * at its end (dF its tangent). */
static double step_linear(const lf_model *m, const double *p, lf_step_state *s, tstate *ds,
                          lf_step_input *in, tin *din, double *dF, size_t nd)
{
    lf_step_level lvl;
    lf_step_output out;
    tlvl dl;
    tout dout;
    double ve, zdot = 0.0, F, dzdot[MAXD];
    size_t j;
    in->x_elem = in->x;
    in->v_elem = in->v;
    tcopy(din->x_elem, din->x, nd);
    tcopy(din->v_elem, din->v, nd);
    kinematics(m, p, s->st, ds, in, din, nd);
    ve = in->v_elem;
    levels(m, p, CST(s->st), ds, in, din, &lvl, &dl, nd);
    out.crossing = 0.0;
    tzero(dout.crossing, nd);
    tzero(dzdot, nd);
    if (!lvl.engaged) {
        /* disconnected: no force holds the bristles, they relax */
        s->z = 0.0;
        lvl.viscous = 0.0;
        tzero(ds->dz, nd);
        tzero(dl.viscous, nd);
    } else if (ve != 0.0) {
        double dg[MAXD];
        const double gg = stribeck(&lvl, &dl, dg, nd), av = fabs(ve), sg = ve > 0.0 ? 1.0 : -1.0;
        const double a = lvl.sigma0 * av / gg;
        const double zss = (ve > 0.0 ? gg : -gg) / lvl.sigma0, e = lf_exp_nonpos_inline(-a * in->h);
        const double z0 = s->z;
        double da[MAXD], dzss[MAXD], de[MAXD], dz0[MAXD];
        for (j = 0; j < nd; j++) {
            da[j] = (dl.sigma0[j] * av + lvl.sigma0 * sg * din->v_elem[j]) / gg - a * dg[j] / gg;
            dzss[j] = sg * (dg[j] - gg * dl.sigma0[j] / lvl.sigma0) / lvl.sigma0;
            de[j] = -e * (da[j] * in->h + a * din->h[j]);
            dz0[j] = ds->dz[j];
        }
        s->z = zss + (z0 - zss) * e;
        zdot = a * (zss - s->z);
        for (j = 0; j < nd; j++) {
            ds->dz[j] = dzss[j] + (dz0[j] - dzss[j]) * e + (z0 - zss) * de[j];
            dzdot[j] = da[j] * (zss - s->z) + a * (dzss[j] - ds->dz[j]);
        }
        if (lvl.stop_at_zero && may_unload(s, z0, gg, lvl.sigma0) && s->z * z0 < 0.0) {
            /* unloading from a load (not from a deflection of the size of a
             * spline's wiggle at a start from rest): z(τ) = zss + (z0 −
             * zss)·e^(−aτ) = 0 within the interval */
            const double ratio = zss / (zss - z0), tau = -log(ratio) / a;
            out.crossing = tau / in->h;
            if (!(out.crossing > 0.0) || out.crossing > 1.0) {
                out.crossing = 1.0;
            } else {
                for (j = 0; j < nd; j++) {
                    const double dd = zss - z0;
                    const double dratio = (zss * dz0[j] - z0 * dzss[j]) / (dd * dd);
                    const double dtau = -dratio / (ratio * a) - tau * da[j] / a;
                    dout.crossing[j] = dtau / in->h - out.crossing * din->h[j] / in->h;
                }
            }
            s->z = 0.0;
            zdot = 0.0;
            lvl.viscous = 0.0;
            tzero(ds->dz, nd);
            tzero(dzdot, nd);
            tzero(dl.viscous, nd);
        }
    }
    out.friction = lvl.sigma0 * s->z + lvl.sigma1 * zdot + lvl.viscous;
    out.z = s->z;
    out.power = out.friction * ve;
    for (j = 0; j < nd; j++) {
        dout.friction[j] = dl.sigma0[j] * s->z + lvl.sigma0 * ds->dz[j] + dl.sigma1[j] * zdot +
                           lvl.sigma1 * dzdot[j] + dl.viscous[j];
        dout.z[j] = ds->dz[j];
        dout.power[j] = dout.friction[j] * ve + out.friction * din->v_elem[j];
    }
    F = out.friction + outputs(m, p, CST(s->st), ds, in, din, dF, nd);
    for (j = 0; j < nd; j++)
        dF[j] += dout.friction[j];
    updates(m, p, s->st, ds, in, din, &out, &dout, nd);
    return F;
}

double lf_step_advance(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in,
                       double *zout)
{
    tstate ds; /* not read: no directions */
    tin din;
    double F = step_linear(m, p, s, &ds, in, &din, NULL, 0);
    if (zout)
        *zout = s->z;
    return F;
}

/* The bristle trajectory of a smooth piece along its displacement ς:
 * z(ς) = ζ_a + ζ'·ς − ζ'·L + (z0 − ζ_a + ζ'·L)·e^{−ς/L}, ζ' = (ζ_b − ζ_a)/S. */
static double ztraj(double z0, double za, double zp, double L, double s)
{
    return za + zp * s - zp * L + (z0 - za + zp * L) * exp(-s / L);
}

/* The displacement ς in [0, S] at which the trajectory crosses zero
 * (z(0) = z0 and z(S) have opposite signs), as a fraction of S; 1 when it
 * cannot be found (*found = 0). */
static double crossing_fraction(double z0, double za, double zb, double L, double S, int *found)
{
    const double zp = (zb - za) / S;
    double lo = 0.0, hi = S, flo = z0, fhi, x = 0.0;
    int it, side = 0;
    fhi = ztraj(z0, za, zp, L, S);
    for (it = 0; it < 100; it++) {
        double fx;
        x = (lo * fhi - hi * flo) / (fhi - flo); /* regula falsi, Illinois */
        if (!(x > lo && x < hi))
            x = 0.5 * (lo + hi);
        fx = ztraj(z0, za, zp, L, x);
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
    x /= S;
    *found = x > 0.0 && x <= 1.0;
    return *found ? x : 1.0;
}

/* The tangent of the crossing fraction c = ς₀/S, z(ς₀) = 0, by the
 * implicit function theorem: dς₀ = −(Σ ∂z/∂y·dy)/(∂z/∂ς). */
static void crossing_tangent(double c, double z0, double za, double zb, double L, double S,
                             const double *dz0, const double *dza, const double *dzb,
                             const double *dL, const double *dS, double *dc, size_t nd)
{
    const double s = c * S, zp = (zb - za) / S, E = exp(-s / L), A = z0 - za + zp * L;
    const double fs = zp - A * E / L;           /* ∂z/∂ς */
    const double fzp = s - L + L * E;           /* ∂z/∂ζ' */
    const double fza = 1.0 - E;                 /* ∂z/∂ζ_a, ζ' held */
    const double fL = -zp + zp * E + A * E * s / (L * L);
    size_t j;
    if (!(fs != 0.0) || !isfinite(fs)) {
        tzero(dc, nd);
        return;
    }
    for (j = 0; j < nd; j++) {
        const double dzp = (dzb[j] - dza[j]) / S - zp * dS[j] / S;
        const double df = E * dz0[j] + fza * dza[j] + fzp * dzp + fL * dL[j];
        dc[j] = -df / fs / S - c * dS[j] / S;
    }
}

/* One step of the smooth model over the monotone piece `in` (t, h, x, v, a,
 * volt set; v its mean velocity; din their tangents), va, vb the stroke
 * velocities at its ends (dva, dvb).  Returns the force at its end (dF).
 * The level at the piece's start is the previous piece's end level when
 * the element moved on continuously (g->start_ok), else a probe at the
 * start. */
static double step_smooth(engine *g, lf_step_input *in, tin *din, double va, const double *dva,
                          double vb, const double *dvb, double *dF, const size_t nd)
{
    const lf_model *m = g->m;
    const double *p = g->p;
    double pred[LF_MODEL_MAX_EFFECTS][NST];
    lf_step_level lb;
    tlvl dlb;
    lf_step_output out;
    tout dout;
    lf_step_input ib;
    tin dib;
    double ve, gb, F, fr = 0.0, dgb[MAXD], dfr[MAXD];
    int whole;
    size_t j;
    tstate dpred_buf, *dpred = &dpred_buf;
    in->x_elem = in->x;
    in->v_elem = in->v;
    tcopy(din->x_elem, din->x, nd);
    tcopy(din->v_elem, din->v, nd);
    if (g->has_kin)
        kinematics(m, p, g->s.st, &g->ds, in, din, nd);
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
    tin_copy(&dib, din, nd);
    for (j = 0; j < nd; j++)
        dib.h[j] = PROBE * din->h[j];
    tcopy(dib.v, dvb, nd);
    tcopy(dib.x_elem, din->x, nd);
    tcopy(dib.v_elem, dvb, nd);
    if (g->has_kin || g->has_update)
        states_copy(m, pred, CST(g->s.st), dpred, &g->ds, nd);
    if (g->has_kin) {
        kinematics(m, p, pred, dpred, &ib, &dib, nd);
        ib.x_elem = in->x_elem;
        tcopy(dib.x_elem, din->x_elem, nd);
        states_copy(m, pred, CST(g->s.st), dpred, &g->ds, nd);
    }
    if (g->has_update)
        updates(m, p, pred, dpred, in, din, &g->prev, &g->dprev, nd);
    levels(m, p, CST(g->has_update ? pred : g->s.st), g->has_update ? dpred : &g->ds, &ib, &dib,
           &lb, &dlb, nd);
    gb = stribeck(&lb, &dlb, dgb, nd);
    /* did the element move all the piece (else: contact inside it, its
     * level at the end holds over the part it moved) */
    whole = ve == in->v;
    out.crossing = 0.0;
    tzero(dout.crossing, nd);
    tzero(dfr, nd);
    if (!lb.engaged) {
        g->s.z = 0.0;
        tzero(g->ds.dz, nd);
    } else {
        int crossed = 0;
        if (ve != 0.0) {
            const double S = fabs(ve) * in->h, sg = ve > 0.0 ? 1.0 : -1.0, z0 = g->s.z;
            const double s0 = lb.sigma0;
            double ga, e, c, r, dga[MAXD], dS[MAXD], dz0[MAXD];
            for (j = 0; j < nd; j++) {
                dS[j] = sg * din->v_elem[j] * in->h + fabs(ve) * din->h[j];
                dz0[j] = g->ds.dz[j];
            }
            if (!whole) {
                ga = gb;
                tcopy(dga, dgb, nd);
            } else if (g->start_ok && g->start_v == va) {
                ga = g->start_g;
                tcopy(dga, g->dstart_g, nd);
            } else {
                lf_step_level la;
                tlvl dla;
                lf_step_input ia = *in;
                tin dia;
                ia.t = in->t - in->h;
                ia.h = PROBE * in->h;
                ia.x = in->x - in->v * in->h;
                ia.x_elem = in->x_elem - ve * in->h;
                ia.v = ia.v_elem = va;
                tin_copy(&dia, din, nd);
                for (j = 0; j < nd; j++) {
                    dia.t[j] = din->t[j] - din->h[j];
                    dia.h[j] = PROBE * din->h[j];
                    dia.x[j] = din->x[j] - din->v[j] * in->h - in->v * din->h[j];
                    dia.x_elem[j] = din->x_elem[j] - din->v_elem[j] * in->h - ve * din->h[j];
                    dia.v[j] = dia.v_elem[j] = dva[j];
                }
                levels(m, p, CST(g->s.st), &g->ds, &ia, &dia, &la, &dla, nd);
                ga = stribeck(&la, &dla, dga, nd);
            }
            lf_bt_piece(s0, ga, gb, S, sg, &e, &c, &r);
            g->s.z = e * z0 + c;
            if (nd) {
                /* the piece's update with tangents (between.h; smooth.c's
                 * sub_update for the base parameters) */
                const double phi = lf_bt_phi(r, e), dphi = lf_bt_dphi(r, e);
                const double za = sg * ga / s0, zb = sg * gb / s0;
                const double ia = 1.0 / ga, ibb = 1.0 / gb, rho = 0.5 * (ia + ibb);
                for (j = 0; j < nd; j++) {
                    const double drho = -0.5 * (dga[j] * ia * ia + dgb[j] * ibb * ibb);
                    const double dr = r * (dlb.sigma0[j] / s0 + dS[j] / S + drho / rho);
                    const double dza = sg * (dga[j] - ga * dlb.sigma0[j] / s0) / s0;
                    const double dzb = sg * (dgb[j] - gb * dlb.sigma0[j] / s0) / s0;
                    const double de = -e * dr;
                    const double dc = dzb - dza * e - za * de - (dzb - dza) * phi - (zb - za) * dphi * dr;
                    g->ds.dz[j] = de * z0 + e * dz0[j] + dc;
                }
            }
            if (lb.stop_at_zero && may_unload(&g->s, z0, ga, s0) && g->s.z * z0 < 0.0) {
                /* L̄ = 1/(σ0·ρ), ρ the mean of 1/g at the ends (between.h) */
                const double za = sg * ga / s0, zb = sg * gb / s0;
                const double L = 2.0 / (s0 * (1.0 / ga + 1.0 / gb));
                int found;
                out.crossing = crossing_fraction(z0, za, zb, L, S, &found);
                if (nd && found) {
                    double dza[MAXD], dzb[MAXD], dL[MAXD];
                    for (j = 0; j < nd; j++) {
                        const double drho =
                            -0.5 * (dga[j] / (ga * ga) + dgb[j] / (gb * gb)); /* ∂(1/L)/σ0 */
                        dza[j] = sg * (dga[j] - ga * dlb.sigma0[j] / s0) / s0;
                        dzb[j] = sg * (dgb[j] - gb * dlb.sigma0[j] / s0) / s0;
                        /* L = 1/(σ0·ρ): ∂L = −L·(∂σ0/σ0 + ∂ρ/ρ) */
                        dL[j] = -L * (dlb.sigma0[j] / s0 + drho * L * s0);
                    }
                    crossing_tangent(out.crossing, z0, za, zb, L, S, dz0, dza, dzb, dL, dS,
                                     dout.crossing, nd);
                }
                g->s.z = 0.0;
                tzero(g->ds.dz, nd);
                crossed = 1;
            }
        }
        if (!crossed) {
            const double vbe = ib.v_elem, avb = fabs(vbe), svb = vbe > 0.0 ? 1.0 : -1.0;
            const double zdot = vbe - lb.sigma0 * avb * g->s.z / gb;
            fr = lb.sigma0 * g->s.z + lb.sigma1 * zdot + lb.viscous;
            for (j = 0; j < nd; j++) {
                const double dzdot =
                    dib.v_elem[j] -
                    (dlb.sigma0[j] * avb * g->s.z + lb.sigma0 * svb * dib.v_elem[j] * g->s.z +
                     lb.sigma0 * avb * g->ds.dz[j]) / gb +
                    lb.sigma0 * avb * g->s.z * dgb[j] / (gb * gb);
                dfr[j] = dlb.sigma0[j] * g->s.z + lb.sigma0 * g->ds.dz[j] +
                         dlb.sigma1[j] * zdot + lb.sigma1 * dzdot + dlb.viscous[j];
            }
        }
    }
    out.friction = fr;
    out.z = g->s.z;
    out.power = fr * ve;
    for (j = 0; j < nd; j++) {
        dout.friction[j] = dfr[j];
        dout.z[j] = g->ds.dz[j];
        dout.power[j] = dfr[j] * ve + fr * din->v_elem[j];
    }
    F = fr + outputs(m, p, CST(g->s.st), &g->ds, &ib, &dib, dF, nd);
    for (j = 0; j < nd; j++)
        dF[j] += dfr[j];
    updates(m, p, g->s.st, &g->ds, in, din, &out, &dout, nd);
    g->crossed = out.crossing;
    tcopy(g->dcrossed, dout.crossing, nd);
    g->prev = out;
    g->prev.crossing = 0.0; /* the predictor advances the continuous states only */
    tout_copy(&g->dprev, &dout, nd);
    tzero(g->dprev.crossing, nd);
    /* the next piece starts where this one ends */
    g->start_ok = lb.engaged && ib.v_elem == vb;
    g->start_v = vb;
    g->start_g = gb;
    tcopy(g->dstart_g, dgb, nd);
    return F;
}

/* Sum of the effects' lags [s] (dlag its tangent). */
static double total_lag(const lf_model *m, const double *p, double *dlag, size_t nd)
{
    double d = 0.0;
    size_t k, j;
    tzero(dlag, nd);
    for (k = 0; k < m->n_effects; k++) {
        double (*lag)(const double *) = lf_effect_lag_of(m->etype[k]);
        if (!lag)
            continue;
        if (nd) {
            double dl[MAXD];
            d += lf_effect_d_of(m->etype[k]).lag_d(p + m->eoffset[k], dl);
            for (j = 0; j < m->etype[k]->np; j++)
                dlag[m->eoffset[k] + j] += dl[j];
        } else {
            d += lag(p + m->eoffset[k]);
        }
    }
    if (!isfinite(d)) {
        tzero(dlag, nd);
        return 0.0;
    }
    return d;
}

/* The force at t[0] (z = 0): the probe at the first sample (dF). */
static double first_force(engine *g, const lf_history *h, lf_step_input *in, double *dF,
                          const size_t nd)
{
    tin din;
    size_t j;
    tin_zero(&din, nd);
    if (!g->smooth) {
        double F = g->p[LF_P_SIGMA2] * h->v[0] + outputs(g->m, g->p, CST(g->s.st), &g->ds, in,
                                                          &din, dF, nd);
        if (nd)
            dF[LF_P_SIGMA2] += h->v[0];
        return F;
    } else {
        lf_step_level lvl;
        tlvl dl;
        lf_step_input ib = *in;
        const double u0 = h->u[0];
        double F;
        ib.h = PROBE * in->h;
        ib.v = ib.v_elem = u0;
        levels(g->m, g->p, CST(g->s.st), &g->ds, &ib, &din, &lvl, &dl, nd);
        F = (lvl.engaged ? lvl.sigma1 * u0 + lvl.viscous : 0.0) +
            outputs(g->m, g->p, CST(g->s.st), &g->ds, &ib, &din, dF, nd);
        if (lvl.engaged)
            for (j = 0; j < nd; j++)
                dF[j] += dl.sigma1[j] * u0 + dl.viscous[j];
        return F;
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

/* The base model's level g(v) = Fc + (Fs − Fc)·exp(−(v/vs)²)'s tangent (the
 * sub-step criterion's), v with tangent dv (NULL: fixed); at a reversal
 * (root) g = Fs. */
static void lf_base_level_tangent(const double *p, double v, int root, const double *dv,
                                  double *dg, size_t nd)
{
    const double vs = p[LF_P_VS], dfs = p[LF_P_FS] - p[LF_P_FC], r = v / vs;
    const double E = lf_exp_nonpos_inline(-(r * r));
    size_t j;
    for (j = 0; j < nd; j++) {
        if (root) {
            dg[j] = j == LF_P_FS;
            continue;
        }
        dg[j] = (j == LF_P_FC ? 1.0 - E : 0.0) + (j == LF_P_FS ? E : 0.0) +
                (j == LF_P_VS ? dfs * E * 2.0 * r * r / vs : 0.0) -
                (dv ? dfs * E * 2.0 * r / vs * dv[j] : 0.0);
    }
}

/* ∂q/∂s of the velocity quadratic */
static double qslope(const lf_bt_quad *q, double s) { return q->B + 2.0 * s * q->C; }

/* The sub-step weight's tangent dw (between.h: w = √(ε/tol) − m) of a piece
 * whose criterion ε = lf_bt_err(σ0, ga, gb, va, vb, S, dt) took the value
 * err, from the tangents of its arguments. */
static void weight_tangent(double s0, double ga, double gb, double va, double vb, double S,
                           double dt, double err, const lf_bt_opts *o, const double *dga,
                           const double *dgb, const double *dva, const double *dvb,
                           const double *dS, const double *ddt, double *dw, size_t nd)
{
    const double rho = 0.5 * (1.0 / ga + 1.0 / gb), r = s0 * S * rho;
    const double dg = gb - ga, dv = vb - va, half = 0.5 * sqrt(err / o->tol);
    size_t j;
    for (j = 0; j < nd; j++) {
        /* ε = 0.3·|Δg|·ρ·Q, Q = |Δv|·σ0·dt·ρ (r < 1) or |Δv|·dt/S */
        const double drho = -0.5 * (dga[j] / (ga * ga) + dgb[j] / (gb * gb)) / rho;
        const double dA = (dgb[j] - dga[j]) / dg + drho;
        const double dQ = (dvb[j] - dva[j]) / dv + ddt[j] / dt +
                          (r < 1.0 ? (j == LF_P_SIGMA0 ? 1.0 / s0 : 0.0) + drho : -dS[j] / S);
        dw[j] = half * (dA + dQ);
    }
}

/* Steps the smooth model over [s_lo, s_hi] of interval i (quadratic q;
 * ds_lo, ds_hi the tangents of the ends), returns the force at s_hi (dF). */
static double run_smooth(engine *g, const lf_history *h, size_t i, const lf_bt_quad *q,
                         const lf_bt_opts *o, double s_lo, const double *ds_lo, double s_hi,
                         const double *ds_hi, const unsigned char *discrete, double *dF,
                         const size_t nd)
{
    const double *p = g->p;
    double b[LF_BETWEEN_MAX_BOUNDS], F = 0.0;
    double db[LF_BETWEEN_MAX_BOUNDS][MAXD];
    unsigned char root[LF_BETWEEN_MAX_BOUNDS];
    const double t0 = h->t[i - 1], x0 = h->x[i - 1];
    /* the base levels at the interval's ends (the criterion's, cached) */
    const double g0 = g->cg0, g1 = g->cg1;
    int np, jp;
    size_t j;
    if (lf_bt_negligible(p[LF_P_SIGMA0], h->u[i - 1], h->u[i], h->v[i], q->h,
                         0.5 * (1.0 / g0 + 1.0 / g1))) {
        b[0] = s_lo;
        b[1] = s_hi;
        root[0] = root[1] = 0;
        np = 1;
    } else {
        double sv, ev = lf_bt_interval_vertex(p, q, h->v[i], g0, g1, &sv);
        np = lf_bt_pieces(q, s_lo, s_hi, ev, sv, o->tol, b, root);
        if (np < 1 || np >= LF_BETWEEN_MAX_BOUNDS) /* (it cannot: 1 to 4) */
            np = 1;
    }
    /* only the ends move with the parameters (a lag's cut) */
    for (jp = 0; jp <= np; jp++)
        tzero(db[jp], nd);
    tcopy(db[0], ds_lo, nd);
    tcopy(db[np], ds_hi, nd);
    for (jp = 0; jp < np; jp++) {
        const double va = root[jp] ? 0.0 : lf_bt_vel(q, b[jp]);
        const double vb = root[jp + 1] ? 0.0 : lf_bt_vel(q, b[jp + 1]);
        const double xa = lf_bt_disp(q, b[jp]), S = fabs(lf_bt_disp(q, b[jp + 1]) - xa);
        const double ga = b[jp] == 0.0 ? g0 : (root[jp] ? p[LF_P_FS] : lf_lugre_g(p, va));
        const double gb = b[jp + 1] == 1.0 ? g1
                                           : (root[jp + 1] ? p[LF_P_FS] : lf_lugre_g(p, vb));
        const double dtp = (b[jp + 1] - b[jp]) * q->h;
        double dva[MAXD], dvb[MAXD], dxa[MAXD], dw[MAXD];
        double w, err = 0.0;
        unsigned mm, run, nrun;
        engine save_buf, *save = &save_buf;
        double z_m = 0.0, F_m = 0.0, st_m[LF_MODEL_MAX_EFFECTS][NST];
        tstate dst_m;
        double dz_m[MAXD], dF_m[MAXD];
        for (j = 0; j < nd; j++) {
            dva[j] = root[jp] ? 0.0 : qslope(q, b[jp]) * db[jp][j];
            dvb[j] = root[jp + 1] ? 0.0 : qslope(q, b[jp + 1]) * db[jp + 1][j];
            dxa[j] = q->h * lf_bt_vel(q, b[jp]) * db[jp][j];
        }
        if (S > 0.0) {
            err = lf_bt_err(p[LF_P_SIGMA0], ga, gb, va, vb, S, dtp, NULL);
            mm = lf_bt_substeps(o, err, &w);
        } else {
            w = 0.0;
            mm = o->substeps;
        }
        if (w > 0.0 && nd) {
            /* the criterion's levels are the base model's, at the piece's
             * end velocities (the interval's ends: the cached levels) */
            double dga[MAXD], dgb[MAXD], dS[MAXD], ddt[MAXD];
            const double sS = lf_bt_disp(q, b[jp + 1]) - xa > 0.0 ? 1.0 : -1.0;
            for (j = 0; j < nd; j++) {
                const double dxb = q->h * lf_bt_vel(q, b[jp + 1]) * db[jp + 1][j];
                dS[j] = sS * (dxb - dxa[j]);
                ddt[j] = (db[jp + 1][j] - db[jp][j]) * q->h;
            }
            lf_base_level_tangent(p, va, root[jp], dva, dga, nd);
            lf_base_level_tangent(p, vb, root[jp + 1], dvb, dgb, nd);
            weight_tangent(p[LF_P_SIGMA0], ga, gb, va, vb, S, dtp, err, o, dga, dgb, dva, dvb,
                           dS, ddt, dw, nd);
        } else {
            tzero(dw, nd);
        }
        nrun = w > 0.0 ? 2 : 1;
        if (nrun == 2) {
            save->m = g->m;
            save->nd = nd;
            engine_copy(save, g);
        }
        for (run = 0; run < nrun; run++) {
            unsigned k, msub = mm + run;
            double sa = b[jp], vprev = va, xprev = xa;
            double dsa[MAXD], dvprev[MAXD], dxprev[MAXD];
            tcopy(dsa, db[jp], nd);
            tcopy(dvprev, dva, nd);
            tcopy(dxprev, dxa, nd);
            if (run == 1) {
                z_m = g->s.z;
                F_m = F;
                memcpy(st_m, g->s.st, sizeof st_m);
                if (nd) {
                    tcopy(dz_m, g->ds.dz, nd);
                    tcopy(dF_m, dF, nd);
                    states_copy(g->m, st_m, CST(g->s.st), &dst_m, &g->ds, nd);
                }
                engine_copy(g, save);
            }
            for (k = 1; k <= msub; k++) {
                const double fk = (double)k / msub;
                double sb = k == msub ? b[jp + 1] : b[jp] + (b[jp + 1] - b[jp]) * fk;
                double vnext = k == msub ? vb : lf_bt_vel(q, sb), xb = lf_bt_disp(q, sb);
                double dsb[MAXD], dvnext[MAXD], dxb[MAXD];
                int again;
                for (j = 0; j < nd; j++) {
                    dsb[j] = k == msub ? db[jp + 1][j]
                                       : db[jp][j] + (db[jp + 1][j] - db[jp][j]) * fk;
                    dvnext[j] = k == msub ? dvb[j] : qslope(q, sb) * dsb[j];
                    dxb[j] = q->h * lf_bt_vel(q, sb) * dsb[j];
                }
                for (again = 0; again < LF_RESTEPS; again++) {
                    lf_step_input in;
                    tin din;
                    memset(&in, 0, sizeof in);
                    in.t0 = h->t[0];
                    in.t = t0 + sb * q->h;
                    in.h = (sb - sa) * q->h;
                    in.x = sb == 1.0 ? h->x[i] : x0 + xb;
                    in.v = in.h > 0.0 ? (xb - xprev) / in.h : 0.0;
                    in.a = lf_bt_acc(q, sb);
                    in.volt = h->volt ? h->volt[i] : NAN;
                    for (j = 0; j < nd; j++) {
                        din.t[j] = q->h * dsb[j];
                        din.h[j] = (dsb[j] - dsa[j]) * q->h;
                        din.x[j] = dxb[j];
                        din.v[j] = in.h > 0.0 ? (dxb[j] - dxprev[j] - in.v * din.h[j]) / in.h
                                              : 0.0;
                        din.a[j] = 2.0 * q->C / q->h * dsb[j];
                    }
                    F = step_smooth(g, &in, &din, vprev, dvprev, vnext, dvnext, dF, nd);
                    if (!(g->crossed > 0.0 && g->crossed < 1.0))
                        break;
                    /* a clearance went slack inside the step: the rest of
                     * it is stepped again (contact may come back inside it);
                     * x(sa') = xprev + c·(xb − xprev), ∂x(sa') = h·q(sa')·∂sa' */
                    {
                        const double c = g->crossed, sn = disp_fraction(q, sa, sb, xprev, xb, c);
                        const double vq = lf_bt_vel(q, sn);
                        for (j = 0; j < nd; j++) {
                            const double dx = dxprev[j] + g->dcrossed[j] * (xb - xprev) +
                                              c * (dxb[j] - dxprev[j]);
                            dsa[j] = vq != 0.0 ? dx / (q->h * vq) : 0.0;
                            dvprev[j] = qslope(q, sn) * dsa[j];
                            dxprev[j] = dx;
                        }
                        sa = sn;
                        vprev = vq;
                        xprev = lf_bt_disp(q, sa);
                    }
                }
                sa = sb;
                vprev = vnext;
                xprev = xb;
                tcopy(dsa, dsb, nd);
                tcopy(dvprev, dvnext, nd);
                tcopy(dxprev, dxb, nd);
            }
        }
        if (nrun == 2) {
            /* the blend of the two counts (between.h); an effect that
             * changes the kinematics has discrete states (a clearance
             * engaged or not): it keeps those of the heavier run */
            size_t e, c;
            for (j = 0; j < nd; j++) {
                g->ds.dz[j] = dz_m[j] + w * (g->ds.dz[j] - dz_m[j]) + dw[j] * (g->s.z - z_m);
                dF[j] = dF_m[j] + w * (dF[j] - dF_m[j]) + dw[j] * (F - F_m);
            }
            g->s.z = z_m + w * (g->s.z - z_m);
            F = F_m + w * (F - F_m);
            for (e = 0; e < g->m->n_effects; e++) {
                const size_t ns = g->m->etype[e]->nstate;
                for (c = 0; c < ns; c++) {
                    double *d = nd ? g->ds.dst[e] + c * nd : NULL;
                    const double *dm = nd ? dst_m.dst[e] + c * nd : NULL;
                    if (!discrete[e]) {
                        for (j = 0; j < nd; j++)
                            d[j] = dm[j] + w * (d[j] - dm[j]) +
                                   dw[j] * (g->s.st[e][c] - st_m[e][c]);
                        g->s.st[e][c] = st_m[e][c] + w * (g->s.st[e][c] - st_m[e][c]);
                    } else if (w < 0.5) {
                        g->s.st[e][c] = st_m[e][c];
                        tcopy(d, dm, nd);
                    }
                }
            }
        }
    }
    return F;
}

/* Steps the linear model over [s_lo, s_hi] of interval i (ds_lo, ds_hi
 * the tangents of the ends); returns the force at s_hi (dF). */
static double run_linear(engine *g, const lf_history *h, size_t i, double s_lo,
                         const double *ds_lo, double s_hi, const double *ds_hi, double *dF,
                         const size_t nd)
{
    lf_step_input in;
    tin din;
    const double hh = h->t[i] - h->t[i - 1], dx = h->x[i] - h->x[i - 1];
    size_t j;
    memset(&in, 0, sizeof in);
    in.t0 = h->t[0];
    in.t = s_hi == 1.0 ? h->t[i] : h->t[i - 1] + s_hi * hh;
    in.h = (s_hi - s_lo) * hh;
    in.x = s_hi == 1.0 ? h->x[i] : h->x[i - 1] + s_hi * dx;
    in.v = h->v[i];
    in.a = accel_at(h, i);
    in.volt = h->volt ? h->volt[i] : NAN;
    tin_zero(&din, nd);
    for (j = 0; j < nd; j++) {
        din.t[j] = ds_hi[j] * hh;
        din.h[j] = (ds_hi[j] - ds_lo[j]) * hh;
        din.x[j] = ds_hi[j] * dx;
    }
    return step_linear(g->m, g->p, &g->s, &g->ds, &in, &din, dF, nd);
}

/* Clears direction E of the tangents an interval starts with: the shift
 * of its end moves nothing before it. */
static void clear_direction(engine *g, size_t E)
{
    const size_t nd = g->nd;
    size_t k, c;
    g->ds.dz[E] = 0.0;
    for (k = 0; k < g->m->n_effects; k++)
        for (c = 0; c < g->m->etype[k]->nstate; c++)
            g->ds.dst[k][c * nd + E] = 0.0;
    g->dprev.friction[E] = g->dprev.z[E] = g->dprev.power[E] = g->dprev.crossing[E] = 0.0;
    g->dstart_g[E] = g->dcrossed[E] = 0.0;
}

/* The replay (forces, and with np > 0 their tangents dFo, h->n × np
 * row-major, for the np model parameters).
 *
 * The lag.  An output instant t_j − lag inside an interval is a cut whose
 * position moves with the lag: its tangent comes with the cut.  An
 * instant on a sample (within 1e-9 of the interval) is that sample's
 * force, and its derivative in the lag is the one from the left: the
 * force's derivative with respect to the end of the interval's last
 * piece, carried in one more direction E (np), which every interval
 * starts at zero, times −∂lag/h. */
static void replay(const lf_model *m, const double *p, const lf_history *h,
                   const lf_replay_mode *rm, double *force, double *zout, double *dFo, size_t np)
{
    engine gbuf, *g = &gbuf; /* large: cleared field by field */
    lf_step_input in;
    double dlag[MAXD], dF0[MAXD], dFlast[MAXD], dF[MAXD], ds_lo[MAXD] = {0}, ds_hi[MAXD] = {0};
    double lag, F0, Flast, hhE = 1.0;
    size_t i, k, jo = 0, j, nd, E;
    int has_lag = 0;
    unsigned char discrete[LF_MODEL_MAX_EFFECTS];

    for (k = 0; k < m->n_effects; k++)
        has_lag |= lf_effect_lag_of(m->etype[k]) != NULL;
    E = np;
    nd = np && has_lag ? np + 1 : np;
    lag = total_lag(m, p, dlag, nd);
    g->m = m;
    g->p = p;
    g->nd = nd;
    g->smooth = rm->smooth;
    g->has_kin = g->has_update = 0;
    g->start_ok = 0;
    g->start_v = g->start_g = 0.0;
    g->cg0 = g->cg1 = 0.0;
    g->crossed = 0.0;
    memset(&g->prev, 0, sizeof g->prev);
    if (nd) {
        memset(&g->dprev, 0, sizeof g->dprev);
        tzero(g->dstart_g, nd);
        tzero(g->dcrossed, nd);
    }
    memset(&in, 0, sizeof in);
    in.t = in.t0 = h->t[0];
    in.h = h->n > 1 ? h->t[1] - h->t[0] : 1.0;
    in.x = h->x[0];
    in.v = g->smooth ? h->u[0] : 0.0;
    in.volt = h->volt ? h->volt[0] : NAN;
    in.a = h->n > 2 ? accel_at(h, 1) : 0.0;
    if (g->smooth && h->n > 1) {
        lf_bt_quad q;
        lf_bt_quad_make(&q, h->u[0], h->u[1], h->v[1], h->t[1] - h->t[0]);
        in.a = lf_bt_acc(&q, 0.0);
    }
    step_start(m, p, &g->s, &g->ds, &in, dF0, nd); /* its force: first_force */
    for (k = 0; k < m->n_effects; k++) {
        discrete[k] = m->etype[k]->kinematics != NULL; /* a clearance's states */
        g->has_kin |= discrete[k];
        g->has_update |= m->etype[k]->update != NULL;
    }
    F0 = first_force(g, h, &in, dF0, nd);
    Flast = F0;
    tcopy(dFlast, dF0, nd);
    if (zout)
        zout[0] = 0.0;
    /* outputs at or before the first sample hold its force */
    while (jo < h->n &&
           h->t[jo] - lag <= h->t[0] + 1e-9 * (h->n > 1 ? h->t[1] - h->t[0] : 1.0)) {
        if (np)
            tcopy(dFo + jo * np, dF0, np);
        force[jo++] = F0;
    }
    for (i = 1; i < h->n; i++) {
        const double t0 = h->t[i - 1], hh = h->t[i] - t0;
        double s_lo = 0.0, F = Flast;
        lf_bt_quad q;
        tzero(ds_lo, nd);
        tcopy(dF, dFlast, nd);
        if (nd > np)
            clear_direction(g, E);
        if (g->smooth) {
            lf_bt_quad_make(&q, h->u[i - 1], h->u[i], h->v[i], hh);
            g->cg0 = i == 1 ? lf_lugre_g(p, h->u[0]) : g->cg1;
            g->cg1 = lf_lugre_g(p, h->u[i]);
        }
        /* the output instants inside the interval, then its end */
        for (;;) {
            double s_hi = 1.0;
            int out_here = 0, cut = 0;
            if (jo < h->n) {
                /* an instant within 1e-9 of an interval of a sample is that
                 * sample (the linear model's force jumps there, with v) */
                double tau = h->t[jo] - lag, st = (tau - t0) / hh;
                if (st < 1.0 - 1e-9) {
                    if (st > s_lo + 1e-9) {
                        s_hi = st;
                        cut = 1;
                    } else {
                        s_hi = s_lo;
                    }
                    out_here = 1;
                } else if (st <= 1.0 + 1e-9) {
                    out_here = 1;
                }
            }
            if (s_hi > s_lo) {
                /* the end's tangent: a cut moves with the lag, the
                 * interval's end in direction E */
                for (j = 0; j < nd; j++)
                    ds_hi[j] = cut ? (j < np ? -dlag[j] / hh : 0.0) : (j == E ? 1.0 : 0.0);
                F = g->smooth ? run_smooth(g, h, i, &q, &rm->bt, s_lo, ds_lo, s_hi, ds_hi,
                                           discrete, dF, nd)
                              : run_linear(g, h, i, s_lo, ds_lo, s_hi, ds_hi, dF, nd);
                if (!cut)
                    hhE = hh;
                s_lo = s_hi;
                tcopy(ds_lo, ds_hi, nd);
            }
            if (out_here) {
                if (np) {
                    double *row = dFo + jo * np;
                    tcopy(row, dF, np);
                    /* on a sample: the derivative from the left (dF[E] = 0
                     * after a cut) */
                    if (nd > np)
                        for (j = 0; j < np; j++)
                            row[j] -= dF[E] * dlag[j] / hhE;
                }
                force[jo++] = F;
            }
            if (s_hi >= 1.0 &&
                !(out_here && jo < h->n && (h->t[jo] - lag - t0) / hh <= 1.0 + 1e-9))
                break;
        }
        Flast = F;
        tcopy(dFlast, dF, nd);
        if (zout)
            zout[i] = g->s.z;
    }
    while (jo < h->n) {
        if (np)
            tcopy(dFo + jo * np, dFlast, np);
        force[jo++] = Flast;
    }
    if (!nd)
        for (k = 0; k < m->n_effects; k++)
            if (m->etype[k]->post)
                m->etype[k]->post(p + m->eoffset[k], h->t, force, h->n);
}

void lf_replay_effects(const lf_model *m, const double *p, const lf_history *h,
                       const lf_replay_mode *rm, double *force, double *zout)
{
    replay(m, p, h, rm, force, zout, NULL, 0);
}

void lf_replay_effects_sens(const lf_model *m, const double *p, const lf_history *h,
                            const lf_replay_mode *rm, double *force, double *dF)
{
    replay(m, p, h, rm, force, NULL, dF, m->np);
}

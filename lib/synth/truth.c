/* lugrefit — the continuous-stroke truth of synth: the model integrated on
 * a stroke defined at every instant, by an ODE solver independent of the
 * replay (GSL odeiv2, the implicit multistep BDF "msbdf", which handles
 * any σ0), then sampled.
 *
 * The states: the bristle deflection z and the effects' own states, whose
 * time derivatives come from their `rates` hooks (thermal heat, lagged
 * velocity).  The effects' algebraic hooks (level, viscous, output) are
 * evaluated at the instantaneous stroke, velocity and acceleration.  The
 * backlash clearance is a hybrid state handled here: engaged, the element
 * follows the stroke until z crosses zero after a reversal — located by
 * bisection on re-integrations from the last step — then slack (z = 0,
 * no force) until the stroke has travelled the gap past that point or
 * come back to it, located on the stroke itself.  A sensor delay is
 * honoured by sampling the continuous force at t − delay.  Effects with a
 * post hook (plugins) transform the sampled series as in the replay.
 *
 * Accuracy: the solve is split at every velocity reversal (|v| has a kink
 * there) and at every output instant, the step is bounded by half the
 * smallest sample interval, and a second solve with 16× the tolerance and
 * twice the step bound gives the stated check (the reported force is the
 * tighter solve). */
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/effect.h"
#include "model/registry_priv.h"
#include "replay/generic.h"
#include "synth/priv.h"

#define PROBE_H 1e-12 /* [s] the vanishing step of an instantaneous probe */
#define MAXY (1 + LF_MODEL_MAX_EFFECTS * LF_EFFECT_MAX_STATES)

typedef struct tsys {
    const lf_model *m;
    const double *p;
    const lf_stroke_fn *fn;
    size_t ny;                   /* ODE states: z, then the rate effects' states */
    int off[LF_MODEL_MAX_EFFECTS]; /* where effect k's states sit in y, -1: held here */
    double st[LF_MODEL_MAX_EFFECTS][LF_EFFECT_MAX_STATES];
    int backlash;                /* its effect index, -1 without */
    double gap;
    double t0;
    double zscale;               /* Fs/σ0 [m] */
    int loaded;                  /* |z| has exceeded 1e-3·zscale once (the replay's rule) */
} tsys;

/* the instantaneous input and levels at (t, y) */
static void evaluate(tsys *s, double t, const double *y, lf_step_input *in, lf_step_level *lvl)
{
    const lf_model *m = s->m;
    const double *p = s->p;
    double x, v, a;
    size_t k, j;
    s->fn->eval(s->fn->ctx, t, &x, &v, &a);
    for (k = 0; k < m->n_effects; k++)
        if (s->off[k] >= 0)
            for (j = 0; j < m->etype[k]->nstate; j++)
                s->st[k][j] = y[(size_t)s->off[k] + j];
    memset(in, 0, sizeof *in);
    in->t = t;
    in->t0 = s->t0;
    in->h = PROBE_H;
    in->x = in->x_elem = x;
    in->v = in->v_elem = v;
    in->a = a;
    in->volt = NAN;
    if (s->backlash >= 0 && s->st[s->backlash][0] == 0.0)
        in->v_elem = 0.0; /* slack: the element stands */
    lf_step_level_base(p, in->v_elem, lvl);
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->level)
            m->etype[k]->level(p + m->eoffset[k], s->st[k], in, lvl);
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->viscous)
            m->etype[k]->viscous(p + m->eoffset[k], in, lvl);
}

/* dz/dt and the friction element's force at (t, y); fills out */
static double friction(tsys *s, double t, const double *y, lf_step_input *in,
                       lf_step_output *out, double *zdot)
{
    lf_step_level lvl;
    double fr = 0.0, dz = 0.0;
    evaluate(s, t, y, in, &lvl);
    if (lvl.engaged) {
        double r = fabs(lvl.v_strib / lvl.vs);
        double ex = lvl.delta == 2.0 ? r * r : pow(r, lvl.delta);
        double g = lvl.Fc + (lvl.Fs - lvl.Fc) * exp(-ex), ve = in->v_elem;
        if (!(g > 0.0))
            g = 1e-300;
        dz = ve - lvl.sigma0 * fabs(ve) * y[0] / g;
        fr = lvl.sigma0 * y[0] + lvl.sigma1 * dz + lvl.viscous;
    }
    out->friction = fr;
    out->z = y[0];
    out->power = fr * in->v_elem;
    out->crossing = 0.0;
    *zdot = dz;
    return fr;
}

static int rhs(double t, const double y[], double dydt[], void *params)
{
    tsys *s = params;
    const lf_model *m = s->m;
    lf_step_input in;
    lf_step_output out;
    double zdot;
    size_t k;
    friction(s, t, y, &in, &out, &zdot);
    dydt[0] = zdot;
    for (k = 0; k < m->n_effects; k++)
        if (s->off[k] >= 0)
            lf_effect_rates_of(m->etype[k])(s->p + m->eoffset[k], s->st[k], &in, &out,
                                            dydt + s->off[k]);
    for (k = 0; k < s->ny; k++)
        if (!isfinite(dydt[k]))
            return GSL_EBADFUNC;
    return GSL_SUCCESS;
}

/* the Jacobian by central differences (a handful of states) */
static int jac(double t, const double y[], double *dfdy, double dfdt[], void *params)
{
    tsys *s = params;
    double yp[MAXY], fp[MAXY], fm[MAXY];
    size_t i, j, n = s->ny;
    const double dt = 1e-7;
    memcpy(yp, y, n * sizeof *yp);
    for (j = 0; j < n; j++) {
        double d = (j == 0 ? 1e-7 * s->zscale : 1e-7 * fmax(fabs(y[j]), 1e-3));
        yp[j] = y[j] + d;
        if (rhs(t, yp, fp, s) != GSL_SUCCESS)
            return GSL_EBADFUNC;
        yp[j] = y[j] - d;
        if (rhs(t, yp, fm, s) != GSL_SUCCESS)
            return GSL_EBADFUNC;
        yp[j] = y[j];
        for (i = 0; i < n; i++)
            dfdy[i * n + j] = (fp[i] - fm[i]) / (2.0 * d);
    }
    if (rhs(t + dt, y, fp, s) != GSL_SUCCESS || rhs(t - dt, y, fm, s) != GSL_SUCCESS)
        return GSL_EBADFUNC;
    for (i = 0; i < n; i++)
        dfdt[i] = (fp[i] - fm[i]) / (2.0 * dt);
    return GSL_SUCCESS;
}

/* the measured-force prediction at (t, y) */
static double model_force(tsys *s, double t, const double *y)
{
    const lf_model *m = s->m;
    lf_step_input in;
    lf_step_output out;
    double zdot, F = friction(s, t, y, &in, &out, &zdot);
    size_t k;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->output)
            F += m->etype[k]->output(s->p + m->eoffset[k], s->st[k], &in);
    return F;
}

static double vel_at(const tsys *s, double t)
{
    double x, v, a;
    s->fn->eval(s->fn->ctx, t, &x, &v, &a);
    return v;
}

static double pos_at(const tsys *s, double t)
{
    double x, v, a;
    s->fn->eval(s->fn->ctx, t, &x, &v, &a);
    return x;
}

/* The velocity reversals in (ta, tb), ascending (at most cap). */
static int reversals(const tsys *s, double ta, double tb, double *r, int cap)
{
    enum { SCAN = 8 };
    double tp = ta, vp = vel_at(s, ta);
    int k, n = 0;
    for (k = 1; k <= SCAN && n < cap; k++) {
        double tc = k == SCAN ? tb : ta + (tb - ta) * k / SCAN, vc = vel_at(s, tc);
        if ((vp < 0.0 && vc > 0.0) || (vp > 0.0 && vc < 0.0)) {
            double lo = tp, hi = tc, vlo = vp;
            int it;
            for (it = 0; it < 200 && hi - lo > 1e-15 * fmax(1.0, fabs(hi)); it++) {
                double mid = 0.5 * (lo + hi), vm = vel_at(s, mid);
                if ((vm < 0.0) == (vlo < 0.0) && vm != 0.0) {
                    lo = mid;
                    vlo = vm;
                } else {
                    hi = mid;
                }
            }
            if (hi > ta && hi < tb)
                r[n++] = hi;
        }
        tp = tc;
        vp = vc;
    }
    return n;
}

typedef struct tsolve {
    tsys *s;
    gsl_odeiv2_system sys;
    gsl_odeiv2_driver *d;
    double rtol, hmax;
    double scale_abs[MAXY];
    size_t steps, events;
} tsolve;

static int drv_new(tsolve *ts)
{
    if (ts->d)
        gsl_odeiv2_driver_free(ts->d);
    ts->d = gsl_odeiv2_driver_alloc_scaled_new(&ts->sys, gsl_odeiv2_step_msbdf, 1e-3 * ts->hmax,
                                               1.0, ts->rtol, 1.0, 0.0, ts->scale_abs);
    if (!ts->d)
        return GSL_ENOMEM;
    gsl_odeiv2_driver_set_hmax(ts->d, ts->hmax);
    gsl_odeiv2_driver_set_nmax(ts->d, 0);
    return GSL_SUCCESS;
}

/* integrates the ODE from *t to t1 (no events) */
static int integrate(tsolve *ts, double *t, double t1, double *y)
{
    int st;
    if (!(t1 > *t))
        return GSL_SUCCESS;
    if (t1 - *t < 1e-9 * ts->hmax) {
        /* a stop that coincides with this one up to rounding (a delay of
         * whole samples): nothing to integrate */
        *t = t1;
        return GSL_SUCCESS;
    }
    st = gsl_odeiv2_driver_apply(ts->d, t, t1, y); /* counts its steps in d->n */
    ts->steps += ts->d->n;
    return st;
}

/* From (*t, y) to t1 with the backlash events: engaged, z crossing zero
 * from a non-zero value → slack; slack, the stroke at gap past the slack
 * point or back at it → engaged. */
static int advance(tsolve *ts, double *t, double t1, double *y)
{
    tsys *s = ts->s;
    int st;
    while (*t < t1) {
        double *bs = s->backlash >= 0 ? s->st[s->backlash] : NULL;
        if (!bs || s->gap == 0.0) {
            return integrate(ts, t, t1, y);
        }
        if (bs[0] != 0.0) {
            /* engaged: integrate, then look for the crossing */
            double ta = *t, ya[MAXY], z0 = y[0];
            memcpy(ya, y, s->ny * sizeof *ya);
            if ((st = integrate(ts, t, t1, y)) != GSL_SUCCESS)
                return st;
            /* unloading, once the element has been loaded (the replay's
             * rule: more than 1e-3 of the presliding length once,
             * replay/generic.c) */
            if (!s->loaded && fabs(z0) > 1e-3 * s->zscale)
                s->loaded = 1;
            if (s->loaded && y[0] * z0 < 0.0) {
                double lo = ta, hi = t1, yb[MAXY];
                int it;
                for (it = 0; it < 60 && hi - lo > 1e-13 * fmax(1.0, fabs(hi)); it++) {
                    double mid = 0.5 * (lo + hi), tt = ta;
                    memcpy(yb, ya, s->ny * sizeof *yb);
                    bs[0] = 1.0;
                    if ((st = drv_new(ts)) != GSL_SUCCESS ||
                        (st = integrate(ts, &tt, mid, yb)) != GSL_SUCCESS)
                        return st;
                    if (yb[0] * z0 > 0.0)
                        lo = mid;
                    else
                        hi = mid;
                }
                /* the state just before the crossing, with z = 0 at it */
                {
                    double tt = ta;
                    memcpy(y, ya, s->ny * sizeof *y);
                    if ((st = drv_new(ts)) != GSL_SUCCESS ||
                        (st = integrate(ts, &tt, hi, y)) != GSL_SUCCESS)
                        return st;
                }
                *t = hi;
                y[0] = 0.0;
                bs[0] = 0.0;
                bs[1] = pos_at(s, hi);
                bs[2] = vel_at(s, hi) >= 0.0 ? 1.0 : -1.0;
                ts->events++;
                if ((st = drv_new(ts)) != GSL_SUCCESS)
                    return st;
            }
        } else {
            /* slack: find the contact on the stroke, integrate up to it */
            enum { SCAN = 16 };
            double tp = *t, te = t1;
            int k, found = 0;
            for (k = 1; k <= SCAN && !found; k++) {
                double tc = k == SCAN ? t1 : *t + (t1 - *t) * k / SCAN;
                double sc = (pos_at(s, tc) - bs[1]) * bs[2];
                if (sc >= s->gap || sc <= 0.0) {
                    double lo = tp, hi = tc;
                    int it;
                    for (it = 0; it < 200 && hi - lo > 1e-15 * fmax(1.0, fabs(hi)); it++) {
                        double mid = 0.5 * (lo + hi), sm = (pos_at(s, mid) - bs[1]) * bs[2];
                        if (sm >= s->gap || sm <= 0.0)
                            hi = mid;
                        else
                            lo = mid;
                    }
                    te = hi;
                    found = 1;
                }
                tp = tc;
            }
            y[0] = 0.0;
            if ((st = integrate(ts, t, te, y)) != GSL_SUCCESS)
                return st;
            *t = te;
            if (found) {
                y[0] = 0.0;
                bs[0] = 1.0;
                ts->events++;
                if ((st = drv_new(ts)) != GSL_SUCCESS)
                    return st;
            }
        }
    }
    return GSL_SUCCESS;
}

static int setup(tsys *s, const lf_model *m, const double *p, const lf_stroke_fn *fn,
                 double t0, lf_error *err)
{
    const lf_effect_type *bl = lf_builtin_effect_find("backlash");
    size_t k;
    memset(s, 0, sizeof *s);
    s->m = m;
    s->p = p;
    s->fn = fn;
    s->ny = 1;
    s->backlash = -1;
    s->t0 = t0;
    s->zscale = p[LF_P_FS] / p[LF_P_SIGMA0];
    for (k = 0; k < m->n_effects; k++) {
        const lf_effect_type *e = m->etype[k];
        s->off[k] = -1;
        if (e == bl) {
            s->backlash = (int)k;
            s->gap = p[m->eoffset[k]];
            continue;
        }
        if (e->kinematics)
            return lf_error_set(err, LF_EUSAGE,
                                "effect '%s' changes the kinematics, which synth cannot "
                                "integrate on a continuous stroke; use --truth-model zoh",
                                e->name);
        if (e->nstate) {
            if (!lf_effect_rates_of(e))
                return lf_error_set(err, LF_EUSAGE,
                                    "effect '%s' has states but no continuous form (a `rates` "
                                    "hook, effect ABI 2), so synth cannot integrate it on a "
                                    "continuous stroke; use --truth-model zoh",
                                    e->name);
            s->off[k] = (int)s->ny;
            s->ny += e->nstate;
        }
    }
    return LF_OK;
}

/* one complete solve at (rtol, hmax) */
static int solve(const lf_model *m, const double *p, const lf_stroke_fn *fn, const double *t,
                 size_t n, double rtol, double hmax, double *force, double *zout,
                 lf_truth_result *res, lf_error *err)
{
    tsys s;
    tsolve ts;
    double y[MAXY], lag = 0.0, Ffirst = 0.0, Flast = 0.0, tc;
    lf_step_input in0;
    size_t i, k, jo = 0;
    int st = GSL_SUCCESS, rc;

    if ((rc = setup(&s, m, p, fn, t[0], err)) != LF_OK)
        return rc;
    memset(&ts, 0, sizeof ts);
    ts.s = &s;
    ts.sys.function = rhs;
    ts.sys.jacobian = jac;
    ts.sys.dimension = s.ny;
    ts.sys.params = &s;
    ts.rtol = rtol;
    ts.hmax = hmax;
    /* absolute tolerances: rtol of the presliding length for z, of the
     * state's own scale for the others */
    for (k = 0; k < MAXY; k++)
        ts.scale_abs[k] = k == 0 ? rtol * s.zscale : rtol * 1e-3;
    /* initial states */
    memset(y, 0, sizeof y);
    memset(&in0, 0, sizeof in0);
    fn->eval(fn->ctx, t[0], &in0.x, &in0.v, &in0.a);
    in0.t = in0.t0 = t[0];
    in0.h = n > 1 ? t[1] - t[0] : 1.0;
    in0.x_elem = in0.x;
    in0.v_elem = in0.v;
    in0.volt = NAN;
    for (k = 0; k < m->n_effects; k++) {
        double (*lagf)(const double *) = lf_effect_lag_of(m->etype[k]);
        if (m->etype[k]->init)
            m->etype[k]->init(p + m->eoffset[k], s.st[k], &in0);
        if (s.off[k] >= 0)
            memcpy(y + s.off[k], s.st[k], m->etype[k]->nstate * sizeof *y);
        if (lagf)
            lag += lagf(p + m->eoffset[k]);
    }
    if ((st = drv_new(&ts)) != GSL_SUCCESS)
        goto solver;
    tc = t[0];
    Ffirst = model_force(&s, tc, y);
    if (zout)
        zout[0] = 0.0;
    while (jo < n && t[jo] - lag <= t[0])
        force[jo++] = Ffirst;
    for (i = 1; i < n; i++) {
        double rv[8];
        int nr = reversals(&s, t[i - 1], t[i], rv, 8), q = 0;
        for (;;) {
            /* the next stop: a reversal, an output instant, or t[i] */
            double next = t[i];
            int kind = 0; /* 0: t[i], 1: reversal, 2: output */
            if (q < nr && rv[q] < next) {
                next = rv[q];
                kind = 1;
            }
            if (jo < n && t[jo] - lag < next) {
                next = t[jo] - lag;
                kind = 2;
            }
            if ((st = advance(&ts, &tc, next, y)) != GSL_SUCCESS)
                goto solver;
            if (kind == 1) {
                q++;
                if ((st = drv_new(&ts)) != GSL_SUCCESS) /* restart across the kink */
                    goto solver;
                continue;
            }
            if (kind == 2) {
                force[jo++] = model_force(&s, tc, y);
                continue;
            }
            break;
        }
        if (jo < n && t[jo] - lag == t[i])
            force[jo++] = model_force(&s, tc, y);
        if (zout)
            zout[i] = y[0];
        Flast = model_force(&s, tc, y);
    }
    while (jo < n)
        force[jo++] = Flast;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->post)
            m->etype[k]->post(p + m->eoffset[k], t, force, n);
    res->steps = ts.steps;
    res->events = ts.events;
    if (ts.d)
        gsl_odeiv2_driver_free(ts.d);
    for (i = 0; i < n; i++)
        if (!isfinite(force[i]))
            return lf_error_set(err, LF_EINTERNAL,
                                "the continuous-stroke solve gave a non-finite force at "
                                "t = %.6g s",
                                t[i]);
    return LF_OK;
solver:
    if (ts.d)
        gsl_odeiv2_driver_free(ts.d);
    return lf_error_set(err, LF_EINTERNAL,
                        "the ODE solver (GSL msbdf) failed near t = %.6g s (%s); the "
                        "parameters may be outside any sensible range",
                        tc, gsl_strerror(st));
}

int lf_truth_continuous(const lf_model *m, const double *p, const lf_stroke_fn *fn,
                        const double *t, size_t n, double rtol, double *force, double *z,
                        lf_truth_result *res, lf_error *err)
{
    double *F2 = NULL, dtmin = INFINITY, diff = 0.0;
    lf_truth_result r1, r2;
    gsl_error_handler_t *old;
    size_t i;
    int rc;
    if (!m || !p || !fn || !t || !force || n < 2)
        return lf_error_set(err, LF_EINTERNAL, "the continuous-stroke truth: unusable arguments");
    if (!(rtol > 0.0))
        rtol = 1e-10;
    for (i = 1; i < n; i++)
        if (t[i] - t[i - 1] < dtmin)
            dtmin = t[i] - t[i - 1];
    if (!(dtmin > 0.0))
        return lf_error_set(err, LF_EDATA, "the sample times must increase strictly");
    F2 = malloc(n * sizeof *F2);
    if (!F2)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    memset(&r1, 0, sizeof r1);
    memset(&r2, 0, sizeof r2);
    old = gsl_set_error_handler_off();
    /* the check: 16× the tolerance, twice the step bound */
    rc = solve(m, p, fn, t, n, 16.0 * rtol, dtmin, F2, NULL, &r2, err);
    if (rc == LF_OK)
        rc = solve(m, p, fn, t, n, rtol, 0.5 * dtmin, force, z, &r1, err);
    gsl_set_error_handler(old);
    if (rc == LF_OK)
        for (i = 0; i < n; i++)
            diff = fmax(diff, fabs(force[i] - F2[i]));
    free(F2);
    if (rc != LF_OK)
        return rc;
    if (res) {
        *res = r1;
        res->rtol = rtol;
        res->hmax = 0.5 * dtmin;
        res->check_diff = diff;
    }
    return LF_OK;
}

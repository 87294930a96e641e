/* lugrefit — stepping a device: trial / commit / revert (see device.h).
 *
 * The friction element (passive, MFD) is stepped by lib/replay's own
 * exact-ZOH step (lf_step_advance), the MR damper's Bouc–Wen ODE by RK4 on
 * equal sub-steps with the voltage filter exact. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "device/priv.h"
#include "replay/generic.h"

/* levels at 0 V without residual drag: a tiny fraction of full, so that the
 * exact update stays finite (a zero level would make its rate infinite) */
#define LF_LEVEL_FLOOR 1e-12
#define MR_RATE_STEP 0.05 /* h_sub * lambda */
#define MR_MAX_SUB 20000

typedef struct snap {
    double t, x, v, force, friction, veff;
    lf_step_state fs; /* friction element */
    double z, y, ydot; /* MR */
} snap;

struct lf_device_state {
    const lf_device *d;
    snap com, tri;
    double *p;         /* working parameter vector (levels scaled) */
    int has_trial;
    double last_dx, last_h, last_volt;
};

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

lf_device_state *lf_device_state_alloc(const lf_device *d, lf_error *err)
{
    lf_device_state *s;
    if (!d) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_state_alloc: NULL device");
        return NULL;
    }
    s = calloc(1, sizeof *s);
    if (!s || (d->friction && !(s->p = malloc(d->friction->model->np * sizeof *s->p)))) {
        free(s);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    s->d = d;
    lf_device_state_reset(s, 0.0, 0.0);
    return s;
}

void lf_device_state_free(lf_device_state *s)
{
    if (!s)
        return;
    free(s->p);
    free(s);
}

void lf_device_state_reset(lf_device_state *s, double x0, double volt0)
{
    const lf_device *d = s->d;
    snap *c = &s->com;
    memset(c, 0, sizeof *c);
    c->x = x0;
    c->veff = clampd(volt0, 0.0, lf_device_vmax(d));
    if (d->friction) {
        lf_step_input in;
        memset(&in, 0, sizeof in);
        in.x = x0;
        in.h = 1.0;
        in.volt = c->veff;
        c->friction = lf_step_start(d->friction->model, d->friction->value, &c->fs, &in);
        c->force = c->friction;
        if (d->kind == LF_DEVICE_MFD)
            c->force += d->mfd.k * x0;
    } else {
        const lf_mr_params *m = &d->mr;
        c->y = x0; /* at rest: the internal displacement with the stroke */
        c->force = m->k1 * (x0 - m->x0);
    }
    s->tri = s->com;
    s->has_trial = 0;
}

/* ---- the friction element (passive, MFD) -------------------------------- */

/* the level factor r0 + (1 − r0)·u at a mean voltage */
static double mfd_level(const lf_mfd_params *mp, double r0, double vmean)
{
    double u = clampd(vmean / mp->vmax, 0.0, 1.0), lvl = r0 + (1.0 - r0) * u;
    return lvl < LF_LEVEL_FLOOR ? LF_LEVEL_FLOOR : lvl;
}

static void friction_step(lf_device_state *s, const snap *from, double dx, double h, double volt,
                          snap *to)
{
    const lf_device *d = s->d;
    const lf_model *m = d->friction->model;
    const double *p0 = d->friction->value;
    lf_step_input in;
    double V = 0.0, r0 = 0.0, ve = from->veff, hs = h, dxs = dx;
    long nsub = 1, k;
    *to = *from;
    memcpy(s->p, p0, m->np * sizeof *s->p);
    if (d->kind == LF_DEVICE_MFD) {
        const lf_mfd_params *mp = &d->mfd;
        V = clampd(volt, 0.0, mp->vmax);
        r0 = mp->drag0 / p0[LF_P_FC];
        if (mp->tau_v > 0.0 && ve != V) {
            /* V_eff moves inside the step: sub-steps (each the same exact
             * update, dx and h divided) so that the level changes by at most
             * 0.5 % (of itself, or of 0.1 % of full) in each */
            double vend = V + (ve - V) * exp(-h / mp->tau_v);
            double l0 = mfd_level(mp, r0, ve), l1 = mfd_level(mp, r0, vend);
            double lref = fmax(fmin(l0, l1), 1e-3);
            nsub = (long)ceil(fabs(l1 - l0) / (0.005 * lref));
            nsub = nsub < 1 ? 1 : nsub > 1024 ? 1024 : nsub;
            hs = h / (double)nsub;
            dxs = dx / (double)nsub;
        }
    }
    memset(&in, 0, sizeof in);
    to->v = dx / h;
    in.h = hs;
    in.v = dxs / hs;
    in.a = (to->v - from->v) / h; /* backward difference (inertia is refused) */
    in.volt = NAN;
    for (k = 1; k <= nsub; k++) {
        if (d->kind == LF_DEVICE_MFD) {
            const lf_mfd_params *mp = &d->mfd;
            double vmean = V, lvl;
            if (mp->tau_v > 0.0) {
                /* exact: V_eff at the end of the sub-step and its mean, V held */
                double x = hs / mp->tau_v, e = exp(-x);
                vmean = V + (ve - V) * (-expm1(-x) / x);
                ve = V + (ve - V) * e;
            } else {
                ve = V;
            }
            lvl = mfd_level(mp, r0, vmean);
            s->p[LF_P_FC] = p0[LF_P_FC] * lvl;
            s->p[LF_P_FS] = p0[LF_P_FS] * lvl;
            in.volt = vmean;
        }
        in.t = from->t + (double)k * hs;
        in.x = k == nsub ? from->x + dx : from->x + (double)k * dxs;
        to->friction = lf_step_advance(m, s->p, &to->fs, &in, &to->z);
    }
    to->t = from->t + h;
    to->x = from->x + dx;
    to->veff = d->kind == LF_DEVICE_MFD ? ve : 0.0;
    to->force = to->friction;
    if (d->kind == LF_DEVICE_MFD)
        to->force += d->mfd.k * to->x + d->mfd.c * to->v;
}

/* ---- the MR damper ------------------------------------------------------ */

typedef struct mr_ctx {
    const lf_mr_params *m;
    double x0, v, u0, V; /* x(t) = x0 + v t; u(t) = V + (u0 - V) e^(-eta t) */
} mr_ctx;

static void mr_rhs(const mr_ctx *c, double t, double z, double y, double *dz, double *dy)
{
    const lf_mr_params *m = c->m;
    double u = c->V + (c->u0 - c->V) * exp(-m->eta * t);
    double alpha = m->alpha_a + m->alpha_b * u, c0 = m->c0a + m->c0b * u;
    double c1 = m->c1a + m->c1b * u, x = c->x0 + c->v * t;
    double ydot = (alpha * z + c0 * c->v + m->k0 * (x - y)) / (c0 + c1), w = c->v - ydot;
    double az = fabs(z), zn1 = m->n == 2.0 ? az : pow(az, m->n - 1.0);
    *dz = -m->gamma * fabs(w) * z * zn1 - m->beta * w * zn1 * az + m->A * w;
    *dy = ydot;
}

static void mr_step(const lf_device_state *s, const snap *from, double dx, double h, double volt,
                    snap *to)
{
    const lf_mr_params *m = &s->d->mr;
    mr_ctx c;
    double z = from->z, y = from->y, t = 0.0, hs, lam, umax, umin, lo_c;
    double u, alpha, c0, c1;
    long nsub, k;
    *to = *from;
    c.m = m;
    c.x0 = from->x;
    c.v = dx / h;
    c.u0 = from->veff;
    c.V = clampd(volt, 0.0, m->vmax);
    /* sub-steps: the fastest rate of the equations over this step */
    umax = c.u0 > c.V ? c.u0 : c.V;
    umin = c.u0 < c.V ? c.u0 : c.V;
    lo_c = m->c0a + m->c1a + (m->c0b + m->c1b) * umin;
    lam = m->n * pow(m->gamma + m->beta, 1.0 / m->n) * pow(m->A, (m->n - 1.0) / m->n) *
              (fabs(c.v) + fabs(from->ydot)) +
          (m->A * (m->alpha_a + m->alpha_b * umax) + m->k0) / lo_c;
    nsub = (long)ceil(h * lam / MR_RATE_STEP);
    if (nsub < 1)
        nsub = 1;
    if (nsub > MR_MAX_SUB)
        nsub = MR_MAX_SUB;
    hs = h / (double)nsub;
    for (k = 0; k < nsub; k++) {
        double k1z, k1y, k2z, k2y, k3z, k3y, k4z, k4y;
        mr_rhs(&c, t, z, y, &k1z, &k1y);
        mr_rhs(&c, t + 0.5 * hs, z + 0.5 * hs * k1z, y + 0.5 * hs * k1y, &k2z, &k2y);
        mr_rhs(&c, t + 0.5 * hs, z + 0.5 * hs * k2z, y + 0.5 * hs * k2y, &k3z, &k3y);
        mr_rhs(&c, t + hs, z + hs * k3z, y + hs * k3y, &k4z, &k4y);
        z += hs / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z);
        y += hs / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
        t = (double)(k + 1) * hs;
    }
    u = c.V + (c.u0 - c.V) * exp(-m->eta * h);
    alpha = m->alpha_a + m->alpha_b * u;
    c0 = m->c0a + m->c0b * u;
    c1 = m->c1a + m->c1b * u;
    to->t = from->t + h;
    to->x = from->x + dx;
    to->v = c.v;
    to->z = z;
    to->y = y;
    to->veff = u;
    to->ydot = (alpha * z + c0 * c.v + m->k0 * (to->x - y)) / (c0 + c1);
    to->friction = alpha * z;
    to->force = c1 * to->ydot + m->k1 * (to->x - m->x0);
}

static void step(lf_device_state *s, const snap *from, double dx, double h, double volt,
                 snap *to)
{
    if (s->d->kind == LF_DEVICE_MR)
        mr_step(s, from, dx, h, volt, to);
    else
        friction_step(s, from, dx, h, volt, to);
}

int lf_device_trial(lf_device_state *s, double dx, double h, double volt, double *force)
{
    snap to;
    if (!s)
        return LF_EINTERNAL;
    if (!(h > 0.0) || !isfinite(h) || !isfinite(dx) ||
        (s->d->kind != LF_DEVICE_PASSIVE && !isfinite(volt)))
        return LF_EDATA;
    step(s, &s->com, dx, h, volt, &to);
    if (!isfinite(to.force))
        return LF_EINTERNAL;
    s->tri = to;
    s->has_trial = 1;
    s->last_dx = dx;
    s->last_h = h;
    s->last_volt = volt;
    if (force)
        *force = to.force;
    return LF_OK;
}

double lf_device_tangent(lf_device_state *s)
{
    snap a, b;
    double del;
    if (!s || !s->has_trial)
        return 0.0;
    del = 1e-7 * (fabs(s->last_dx) + 1e-6);
    step(s, &s->com, s->last_dx + del, s->last_h, s->last_volt, &a);
    step(s, &s->com, s->last_dx - del, s->last_h, s->last_volt, &b);
    return (a.force - b.force) / (2.0 * del);
}

void lf_device_commit(lf_device_state *s)
{
    s->com = s->tri;
    s->has_trial = 0;
}

void lf_device_revert(lf_device_state *s)
{
    s->tri = s->com;
    s->has_trial = 0;
}

void lf_device_get(const lf_device_state *s, int trial, lf_device_vars *out)
{
    const snap *c = trial ? &s->tri : &s->com;
    out->x = c->x;
    out->v = c->v;
    out->force = c->force;
    out->friction = c->friction;
    out->z = s->d->kind == LF_DEVICE_MR ? c->z : c->fs.z;
    out->y = c->y;
    out->volt_eff = s->d->kind == LF_DEVICE_PASSIVE ? 0.0 : c->veff;
}

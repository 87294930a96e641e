/* lugrefit — the replay of a model with effects: the same exact-ZOH update
 * of z, with the effects' hooks around it (see effect.h for the order). */
#include <math.h>
#include <string.h>

#include "lugrefit/effect.h"
#include "replay/generic.h"
#include "replay/kernel.h"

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

double lf_step_start(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in)
{
    double F0;
    size_t k;
    memset(s, 0, sizeof *s);
    in->x_elem = in->x;
    in->v_elem = in->v;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->init)
            m->etype[k]->init(p + m->eoffset[k], s->st[k], in);
    F0 = 0.0;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->output)
            F0 += m->etype[k]->output(p + m->eoffset[k], s->st[k], in);
    return F0;
}

double lf_step_advance(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in,
                       double *zout)
{
    lf_step_level lvl;
    lf_step_output out;
    double ve, zdot = 0.0, F, z = s->z;
    size_t k;
    in->x_elem = in->x;
    in->v_elem = in->v;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->kinematics)
            m->etype[k]->kinematics(p + m->eoffset[k], s->st[k], in);
    ve = in->v_elem;
    lvl.sigma0 = p[LF_P_SIGMA0];
    lvl.sigma1 = p[LF_P_SIGMA1];
    lvl.Fc = p[LF_P_FC];
    lvl.Fs = p[LF_P_FS];
    lvl.vs = p[LF_P_VS];
    lvl.delta = 2.0;
    lvl.v_strib = ve;
    lvl.viscous = p[LF_P_SIGMA2] * ve;
    lvl.engaged = 1;
    lvl.stop_at_zero = 0;
    out.crossing = 0.0;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->level)
            m->etype[k]->level(p + m->eoffset[k], s->st[k], in, &lvl);
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->viscous)
            m->etype[k]->viscous(p + m->eoffset[k], in, &lvl);
    if (!lvl.engaged) {
        /* disconnected: no force holds the bristles, they relax */
        z = 0.0;
        zdot = 0.0;
        lvl.viscous = 0.0;
    } else if (ve != 0.0) {
        double r = fabs(lvl.v_strib / lvl.vs);
        double ex = lvl.delta == 2.0 ? r * r : pow(r, lvl.delta);
        double g = lvl.Fc + (lvl.Fs - lvl.Fc) * lf_exp_nonpos_inline(-ex);
        double a, zss, e;
        if (!(g > 0.0))
            g = 1e-300; /* a level driven to zero by an effect: no friction */
        a = lvl.sigma0 * fabs(ve) / g;
        zss = (ve > 0.0 ? g : -g) / lvl.sigma0;
        e = lf_exp_nonpos_inline(-a * in->h);
        {
            double z0 = z;
            z = zss + (z0 - zss) * e;
            zdot = a * (zss - z);
            if (lvl.stop_at_zero && z0 != 0.0 && z * z0 < 0.0) {
                /* z(τ) = zss + (z0 − zss)·e^(−aτ) = 0 within the interval */
                double ratio = zss / (zss - z0), tau = -log(ratio) / a;
                out.crossing = tau / in->h;
                if (!(out.crossing > 0.0) || out.crossing > 1.0)
                    out.crossing = 1.0;
                z = 0.0;
                zdot = 0.0;
                lvl.viscous = 0.0;
            }
        }
    }
    out.friction = lvl.sigma0 * z + lvl.sigma1 * zdot + lvl.viscous;
    out.z = z;
    out.power = out.friction * ve;
    F = out.friction;
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->output)
            F += m->etype[k]->output(p + m->eoffset[k], s->st[k], in);
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->update)
            m->etype[k]->update(p + m->eoffset[k], s->st[k], in, &out);
    s->z = z;
    if (zout)
        *zout = z;
    return F;
}

void lf_replay_effects(const lf_model *m, const double *p, const lf_history *h, double *force,
                       double *zout)
{
    lf_step_state s;
    lf_step_input in;
    size_t i, k;

    memset(&in, 0, sizeof in);
    in.t = in.t0 = h->t[0];
    in.h = h->n > 1 ? h->t[1] - h->t[0] : 1.0;
    in.x = h->x[0];
    in.volt = h->volt ? h->volt[0] : NAN;
    in.a = h->n > 2 ? accel_at(h, 1) : 0.0;
    force[0] = lf_step_start(m, p, &s, &in) + p[LF_P_SIGMA2] * h->v[0];
    if (zout)
        zout[0] = 0.0;
    for (i = 1; i < h->n; i++) {
        in.t = h->t[i];
        in.h = h->t[i] - h->t[i - 1];
        in.x = h->x[i];
        in.v = h->v[i];
        in.a = accel_at(h, i);
        in.volt = h->volt ? h->volt[i] : NAN;
        force[i] = lf_step_advance(m, p, &s, &in, zout ? zout + i : NULL);
    }
    for (k = 0; k < m->n_effects; k++)
        if (m->etype[k]->post)
            m->etype[k]->post(p + m->eoffset[k], h->t, force, h->n);
}

/* lfx — the exact zero-order-hold step of the LuGre friction model and the
 * causal effects of lugrefit's catalogue, self-contained (C99 or C++, libm
 * only), for simulators.
 *
 * Over a step of length h the velocity is held at v = dx/h (exact for a
 * piecewise-linear displacement), so the bristle equation
 *     dz/dt = v - sigma0*|v|*z/g(v),  g(v) = Fc + (Fs - Fc)*exp(-|v/vs|^delta)
 * is linear with constant coefficients and is solved in closed form from the
 * state at the start of the step:
 *     z <- zss + (z - zss)*exp(-a*h),  a = sigma0*|v|/g,  zss = sign(v)*g/sigma0,
 *     F  = sigma0*z + sigma1*dz/dt + sigma2*v   (+ the effects' terms).
 * It is unconditionally stable at any sigma0 and any h.  The effects and their
 * hook order are those of lugrefit's effect interface (lugrefit effects).
 *
 * A state is plain data: copy it to commit, copy it back to revert.
 * Units: SI (m, s, N).
 */
#ifndef LFX_H
#define LFX_H

#include <math.h>
#include <stddef.h>

/* effect flags */
#define LFX_STRIBECK_SHAPE 0x001
#define LFX_ASYMMETRY 0x002
#define LFX_POSITION 0x004
#define LFX_THERMAL 0x008
#define LFX_NONLINEAR_VISCOUS 0x010
#define LFX_FRICTIONAL_LAG 0x020
#define LFX_OFFSET 0x040
#define LFX_SPRING 0x080
#define LFX_SIGMA1_VELOCITY 0x100
#define LFX_BACKLASH 0x200

typedef struct lfx_params {
    double sigma0, sigma1, sigma2, Fc, Fs, vs; /* N/m, N.s/m, N.s/m, N, N, m/s */
    unsigned effects;                          /* LFX_* flags of the effects used */
    double delta;                              /* stribeck-shape [1] */
    double asym;                               /* asymmetry [1] */
    double pos1, pos2;                         /* position [1/m], [1/m^2] */
    double fade, tau;                          /* thermal [1/J], [s] */
    double alpha;                              /* nonlinear-viscous [1] */
    double tau_lag;                            /* frictional-lag [s] */
    double F0;                                 /* offset [N] */
    double k_par;                              /* spring [N/m] */
    double inv_vd;                             /* sigma1-velocity [s/m] */
    double gap;                                /* backlash [m] */
} lfx_params;

typedef struct lfx_state {
    double x;      /* [m] displacement */
    double v;      /* [m/s] velocity of the last step */
    double z;      /* [m] bristle deflection */
    double F;      /* [N] force at the end of the last step */
    double Q;      /* [J] thermal: stored heat */
    double vl;     /* [m/s] frictional-lag: lagged velocity */
    double bl_on;  /* backlash: 1 engaged, 0 slack */
    double bl_x;   /* backlash: stroke where it went slack */
    double bl_dir; /* backlash: direction of motion then */
    double bl_load; /* backlash: 1 once |z| has exceeded 1e-3 of g/sigma0 (before
                       the element's first load a zero crossing of z is no unloading) */
} lfx_state;

/* @@LFX_FUNCTIONS@@ (the code exports split the file here: types above) */

/* The parameters by name (the names of lugrefit's parameter files), for
 * hosts that set them by name: i = 0 .. LFX_NPARAMS-1.  lfx_param_name
 * returns NULL past the end; lfx_param_flag the effect a parameter belongs
 * to (0 for the six base parameters); lfx_param_slot its place in p;
 * lfx_param_unit its SI unit. */
#define LFX_NPARAMS 18
static inline const char *lfx_param_name(int i)
{
    static const char *const names[LFX_NPARAMS] = {
        "sigma0", "sigma1", "sigma2", "Fc",   "Fs",      "vs", "delta", "asym",  "pos1",
        "pos2",   "fade",   "tau",    "alpha", "tau_lag", "F0", "k_par", "inv_vd", "gap"};
    return i >= 0 && i < LFX_NPARAMS ? names[i] : NULL;
}
/* The SI unit of parameter i as lugrefit writes it ("1": a plain number). */
static inline const char *lfx_param_unit(int i)
{
    static const char *const units[LFX_NPARAMS] = {
        "N/m", "N.s/m", "N.s/m", "N", "N", "m/s", "1", "1", "1/m",
        "1/m^2", "1/J", "s", "1", "s", "N", "N/m", "s/m", "m"};
    return i >= 0 && i < LFX_NPARAMS ? units[i] : NULL;
}
static inline unsigned lfx_param_flag(int i)
{
    static const unsigned flags[LFX_NPARAMS] = {
        0, 0, 0, 0, 0, 0, LFX_STRIBECK_SHAPE, LFX_ASYMMETRY, LFX_POSITION, LFX_POSITION,
        LFX_THERMAL, LFX_THERMAL, LFX_NONLINEAR_VISCOUS, LFX_FRICTIONAL_LAG, LFX_OFFSET,
        LFX_SPRING, LFX_SIGMA1_VELOCITY, LFX_BACKLASH};
    return i >= 0 && i < LFX_NPARAMS ? flags[i] : 0u;
}
static inline double *lfx_param_slot(lfx_params *p, int i)
{
    double *slot[LFX_NPARAMS];
    slot[0] = &p->sigma0; slot[1] = &p->sigma1; slot[2] = &p->sigma2; slot[3] = &p->Fc;
    slot[4] = &p->Fs; slot[5] = &p->vs; slot[6] = &p->delta; slot[7] = &p->asym;
    slot[8] = &p->pos1; slot[9] = &p->pos2; slot[10] = &p->fade; slot[11] = &p->tau;
    slot[12] = &p->alpha; slot[13] = &p->tau_lag; slot[14] = &p->F0; slot[15] = &p->k_par;
    slot[16] = &p->inv_vd; slot[17] = &p->gap;
    return i >= 0 && i < LFX_NPARAMS ? slot[i] : NULL;
}
/* The effect of flag bit k (0..9) by its lugrefit name, or NULL. */
static inline const char *lfx_effect_name(int k)
{
    static const char *const names[10] = {
        "stribeck-shape", "asymmetry", "position", "thermal", "nonlinear-viscous",
        "frictional-lag", "offset",    "spring",   "sigma1-velocity", "backlash"};
    return k >= 0 && k < 10 ? names[k] : NULL;
}

/* At rest at x0: z = 0, thermal heat 0, lagged velocity 0, engaged. */
static inline void lfx_init(const lfx_params *p, lfx_state *s, double x0)
{
    s->x = x0;
    s->v = 0.0;
    s->z = 0.0;
    s->Q = 0.0;
    s->vl = 0.0;
    s->bl_on = 1.0;
    s->bl_x = 0.0;
    s->bl_dir = 0.0;
    s->bl_load = 0.0;
    s->F = 0.0;
    if (p->effects & LFX_OFFSET)
        s->F += p->F0;
    if (p->effects & LFX_SPRING)
        s->F += p->k_par * x0;
}

/* One step to displacement x1 [m] over h [s] > 0; advances s, returns F [N]. */
static inline double lfx_step_to(const lfx_params *p, lfx_state *s, double x1, double h)
{
    const unsigned e = p->effects;
    double v = (x1 - s->x) / h, ve = v, xe = x1;
    double s0 = p->sigma0, s1 = p->sigma1, Fc = p->Fc, Fs = p->Fs, vs = p->vs, delta = 2.0;
    double vstrib, visc, z = s->z, zdot = 0.0, fr, F, crossing = 0.0;
    int engaged = 1, stop_at_zero = 0;
    /* kinematics: backlash */
    if ((e & LFX_BACKLASH) && p->gap != 0.0 && s->bl_on == 0.0) {
        double d = (x1 - s->bl_x) * s->bl_dir;
        if (d >= p->gap || d <= 0.0) {
            double beyond = d >= p->gap ? d - p->gap : d;
            s->bl_on = 1.0;
            ve = s->bl_dir * beyond / h;
        } else {
            ve = 0.0;
        }
    }
    vstrib = ve;
    visc = p->sigma2 * ve;
    /* levels */
    if (e & LFX_STRIBECK_SHAPE)
        delta = p->delta;
    if (e & LFX_ASYMMETRY) {
        double k = ve > 0.0 ? 1.0 + p->asym : (ve < 0.0 ? 1.0 - p->asym : 1.0);
        Fc *= k;
        Fs *= k;
    }
    if (e & LFX_POSITION) {
        double k = 1.0 + (p->pos1 + p->pos2 * xe) * xe;
        if (k < 1e-3)
            k = 1e-3;
        Fc *= k;
        Fs *= k;
    }
    if (e & LFX_THERMAL) {
        double k = exp(-p->fade * s->Q);
        Fc *= k;
        Fs *= k;
    }
    if ((e & LFX_FRICTIONAL_LAG) && p->tau_lag != 0.0) {
        double r = h / p->tau_lag;
        vstrib = ve + (s->vl - ve) * (-expm1(-r) / r);
    }
    if (e & LFX_SIGMA1_VELOCITY) {
        double r = ve * p->inv_vd;
        s1 *= exp(-r * r);
    }
    if ((e & LFX_BACKLASH) && p->gap != 0.0) {
        if (s->bl_on == 0.0)
            engaged = 0;
        else
            stop_at_zero = 1;
    }
    /* viscous */
    if ((e & LFX_NONLINEAR_VISCOUS)) {
        double r = fabs(ve) / 0.01;
        if (p->alpha != 1.0 && r != 0.0)
            visc *= pow(r, p->alpha - 1.0);
    }
    /* the bristles: exact update with the levels held */
    if (!engaged) {
        z = 0.0;
        zdot = 0.0;
        visc = 0.0;
    } else if (ve != 0.0) {
        double r = fabs(vstrib / vs);
        double ex = delta == 2.0 ? r * r : pow(r, delta);
        double g = Fc + (Fs - Fc) * exp(-ex), a, zss, ee, z0 = z;
        if (!(g > 0.0))
            g = 1e-300;
        a = s0 * fabs(ve) / g;
        zss = (ve > 0.0 ? g : -g) / s0;
        ee = exp(-a * h);
        z = zss + (z0 - zss) * ee;
        zdot = a * (zss - z);
        /* a zero crossing goes slack once the element has been loaded */
        if (stop_at_zero && s->bl_load == 0.0 && fabs(z0) > 1e-3 * g / s0)
            s->bl_load = 1.0;
        if (stop_at_zero && s->bl_load != 0.0 && z * z0 < 0.0) {
            double ratio = zss / (zss - z0), tz = -log(ratio) / a;
            crossing = tz / h;
            if (!(crossing > 0.0) || crossing > 1.0)
                crossing = 1.0;
            z = 0.0;
            zdot = 0.0;
            visc = 0.0;
        }
    }
    fr = s0 * z + s1 * zdot + visc;
    F = fr;
    if (e & LFX_OFFSET)
        F += p->F0;
    if (e & LFX_SPRING)
        F += p->k_par * x1;
    /* slow states */
    if (e & LFX_THERMAL) {
        double ee = exp(-h / p->tau);
        s->Q = s->Q * ee + p->tau * fabs(fr * ve) * (1.0 - ee);
    }
    if (e & LFX_FRICTIONAL_LAG) {
        if (p->tau_lag == 0.0)
            s->vl = ve;
        else
            s->vl = ve + (s->vl - ve) * exp(-h / p->tau_lag);
    }
    if ((e & LFX_BACKLASH) && p->gap != 0.0 && s->bl_on != 0.0 && crossing > 0.0) {
        double x0 = x1 - v * h;
        s->bl_on = 0.0;
        s->bl_x = x0 + crossing * (x1 - x0);
        s->bl_dir = ve > 0.0 ? 1.0 : -1.0;
    }
    s->x = x1;
    s->v = v;
    s->z = z;
    s->F = F;
    return F;
}

/* One step by a displacement increment dx [m] over h [s] > 0. */
static inline double lfx_step(const lfx_params *p, lfx_state *s, double dx, double h)
{
    return lfx_step_to(p, s, s->x + dx, h);
}

/* Force F[i] (and z[i] if z != NULL) for a sampled record t[0..n-1] [s],
 * x[0..n-1] [m], starting at rest at x[0]; the velocity of each interval is
 * its stroke difference over its time step.  Returns 0, or -1 if time does
 * not increase strictly. */
static inline int lfx_replay(const lfx_params *p, const double *t, const double *x, size_t n, double *F,
                      double *z)
{
    lfx_state s;
    size_t i;
    if (n == 0)
        return 0;
    lfx_init(p, &s, x[0]);
    F[0] = s.F;
    if (z)
        z[0] = 0.0;
    for (i = 1; i < n; i++) {
        double h = t[i] - t[i - 1];
        if (!(h > 0.0))
            return -1;
        F[i] = lfx_step_to(p, &s, x[i], h);
        if (z)
            z[i] = s.z;
    }
    return 0;
}

#endif

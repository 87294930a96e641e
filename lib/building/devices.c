/* lugrefit — device adapters for the building simulation (building.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "lugrefit/building.h"
#include "lugrefit/device.h"
#include "lugrefit/model.h"

void lf_bdevice_free(lf_bdevice *d)
{
    if (!d)
        return;
    if (d->type && d->type->free)
        d->type->free(d->self);
    free(d);
}

/* ---- the linear viscoelastic device: F = c·v + k·y --------------------- */

typedef struct {
    double c, k;
    double y, f;     /* committed stroke [m] and force [N] */
    double y_t, f_t; /* trial */
} linear_dev;

static int linear_trial(void *self, double dx, double h, double volt, double *f_end, double *f_mean,
                        lf_error *err)
{
    linear_dev *d = self;
    double v = dx / h;
    (void)volt;
    (void)err;
    d->y_t = d->y + dx;
    d->f_t = d->c * v + d->k * d->y_t;
    *f_end = d->f_t;
    /* stroke linear over the step: mean k·y is k at the midpoint */
    *f_mean = d->c * v + d->k * (d->y + 0.5 * dx);
    return LF_OK;
}

static void linear_commit(void *self)
{
    linear_dev *d = self;
    d->y = d->y_t;
    d->f = d->f_t;
}

static void linear_revert(void *self)
{
    linear_dev *d = self;
    d->y_t = d->y;
    d->f_t = d->f;
}

static void linear_reset(void *self)
{
    linear_dev *d = self;
    d->y = d->y_t = d->f = d->f_t = 0.0;
}

static double linear_stored(const void *self)
{
    const linear_dev *d = self;
    return 0.5 * d->k * d->y * d->y;
}

static const lf_bdevice_type linear_type = {
    "linear", linear_trial, linear_commit, linear_revert, linear_reset, linear_stored, NULL, free,
};

lf_bdevice *lf_bdevice_linear(double c, double k, lf_error *err)
{
    lf_bdevice *d;
    linear_dev *s;
    if (!(c >= 0) || !(k >= 0) || !isfinite(c) || !isfinite(k)) {
        lf_error_set(err, LF_EUSAGE, "a linear device needs c >= 0 and k >= 0");
        return NULL;
    }
    d = calloc(1, sizeof *d);
    s = calloc(1, sizeof *s);
    if (!d || !s) {
        free(d);
        free(s);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    s->c = c;
    s->k = k;
    d->type = &linear_type;
    d->self = s;
    d->fscale = 1e5;
    snprintf(d->label, sizeof d->label, "linear (c %g N.s/m, k %g N/m)", c, k);
    return d;
}

/* ---- a device of device.h (MFD, MR damper, passive fitted set) ---------- */

typedef struct {
    const lf_device *d;
    lf_device_state *st;
    lf_device_kind kind;
    double f_rest; /* force at rest (the MR accumulator's preload), subtracted */
    double k, c;   /* MFD spring and dashpot (0 otherwise) */
    double sigma0; /* friction element's σ0 (stored energy), 0 for MR */
    double k0, k1; /* MR springs (stored energy) */
    double last_volt;
    double x_c, fr_c, v_c; /* the committed displacement, friction force, voltage (cached) */
    int lagfree;           /* an MFD without voltage lag */
} dev_adapter;

static void cache_committed(dev_adapter *a);

static int dev_trial(void *self, double dx, double h, double volt, double *f_end, double *f_mean,
                     lf_error *err)
{
    dev_adapter *a = self;
    lf_device_vars t;
    int rc = lf_device_trial(a->st, dx, h, volt, NULL);
    if (rc != LF_OK)
        return lf_error_set(err, rc, "device step failed (dx %g m, h %g s, %g V)", dx, h, volt);
    a->last_volt = volt;
    lf_device_get(a->st, 1, &t);
    *f_end = t.force - a->f_rest;
    if (a->kind == LF_DEVICE_MR) {
        *f_mean = NAN; /* the end forces are point values of its ODE: trapezoid */
        return LF_OK;
    }
    /* friction element: trapezoid of its force — or, when its level drops
     * at the step's start without a voltage lag (the bristles let go at
     * once), its end value; the spring's mean over a linear stroke; the
     * dashpot's exact mean c·dx/h */
    {
        double fr = a->lagfree && volt < a->v_c ? t.friction : 0.5 * (a->fr_c + t.friction);
        *f_mean = fr + a->k * (a->x_c + 0.5 * dx) + a->c * dx / h;
    }
    return LF_OK;
}

static void cache_committed(dev_adapter *a)
{
    lf_device_vars c;
    lf_device_get(a->st, 0, &c);
    a->x_c = c.x;
    a->fr_c = c.friction;
    a->v_c = c.volt_eff;
}

static void dev_commit(void *self)
{
    dev_adapter *a = self;
    lf_device_commit(a->st);
    cache_committed(a);
}
static void dev_revert(void *self) { lf_device_revert(((dev_adapter *)self)->st); }

static void dev_reset(void *self)
{
    dev_adapter *a = self;
    lf_device_state_reset(a->st, 0.0, 0.0);
    a->last_volt = 0.0;
    cache_committed(a);
}

static double dev_stored(const void *self)
{
    const dev_adapter *a = self;
    lf_device_vars c;
    lf_device_get(a->st, 0, &c);
    if (a->kind == LF_DEVICE_MR)
        return 0.5 * a->k1 * c.x * c.x + 0.5 * a->k0 * (c.x - c.y) * (c.x - c.y);
    return 0.5 * a->k * c.x * c.x + 0.5 * a->sigma0 * c.z * c.z;
}

static double dev_voltage(const void *self)
{
    const dev_adapter *a = self;
    lf_device_vars c;
    if (a->kind == LF_DEVICE_PASSIVE)
        return 0.0;
    lf_device_get(a->st, 0, &c);
    return c.volt_eff;
}

static void dev_free(void *self)
{
    dev_adapter *a = self;
    if (!a)
        return;
    lf_device_state_free(a->st);
    free(a);
}

static const lf_bdevice_type dev_type = {
    "device", dev_trial, dev_commit, dev_revert, dev_reset, dev_stored, dev_voltage, dev_free,
};

lf_bdevice *lf_bdevice_from_device(const lf_device *dev, const char *label, lf_error *err)
{
    lf_bdevice *b;
    dev_adapter *a;
    if (!dev) {
        lf_error_set(err, LF_EINTERNAL, "lf_bdevice_from_device: NULL device");
        return NULL;
    }
    b = calloc(1, sizeof *b);
    a = calloc(1, sizeof *a);
    if (!b || !a || !(a->st = lf_device_state_alloc(dev, err))) {
        free(b);
        free(a);
        if (err && err->status == LF_OK)
            lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    a->d = dev;
    a->kind = lf_device_kind_of(dev);
    {
        lf_device_vars c;
        lf_device_get(a->st, 0, &c);
        a->f_rest = c.force;
    }
    cache_committed(a);
    b->type = &dev_type;
    b->self = a;
    b->vmax = lf_device_vmax(dev);
    if (a->kind == LF_DEVICE_MR) {
        const lf_mr_params *m = lf_device_mr(dev);
        /* the internal dashpot's time constant at full voltage,
         * (c0 + c1)/(A·α + k0): its force peaks need steps of that order —
         * the largest 2.5 ms / 2^j not above 2.5 of it */
        double tau = (m->c0a + m->c1a + (m->c0b + m->c1b) * m->vmax) /
                     (m->A * (m->alpha_a + m->alpha_b * m->vmax) + m->k0);
        double hint = 0.0025;
        while (hint > 2.5 * tau && hint > 1e-6)
            hint *= 0.5;
        b->dt_hint = hint;
        a->k0 = m->k0;
        a->k1 = m->k1;
        b->fscale = 2e5;
    } else {
        const lf_paramset *fr = lf_device_friction(dev);
        const double *p = fr->value;
        a->sigma0 = p[LF_P_SIGMA0];
        b->Fc = p[LF_P_FC];
        b->Fs = p[LF_P_FS];
        b->vs = p[LF_P_VS];
        b->sigma2 = p[LF_P_SIGMA2];
        b->fscale = p[LF_P_FS] > 0 ? p[LF_P_FS] : 1.0;
        if (a->kind == LF_DEVICE_MFD) {
            const lf_mfd_params *mp = lf_device_mfd(dev);
            a->k = b->k = mp->k;
            a->c = b->c = mp->c;
            b->tau_v = mp->tau_v;
            a->lagfree = !(mp->tau_v > 0);
            b->drag0 = mp->drag0;
            b->has_law = 1;
        }
    }
    snprintf(b->label, sizeof b->label, "%s%s%s%s", lf_device_model(dev), label ? " (" : "",
             label ? label : "", label ? ")" : "");
    return b;
}

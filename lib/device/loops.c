/* lugrefit — a device's force–displacement and force–velocity loops under a
 * sine, at a constant command voltage (the thesis's Figures 35–36). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/device.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

void lf_loops_default_options(lf_loops_options *o)
{
    o->amplitude = 0.0152;
    o->frequency = 0.66;
    o->rate = 2000.0;
    o->cycles = 0;
    o->settle = 1e-5;
    o->max_cycles = 500;
}

void lf_loop_free(lf_loop *l)
{
    if (!l)
        return;
    free(l->t);
    free(l->x);
    free(l->v);
    free(l->F);
    l->t = l->x = l->v = l->F = NULL;
    l->n = 0;
}

static double rel_change(double now, double before)
{
    double den = fmax(fabs(now), fabs(before));
    return den > 0.0 ? fabs(now - before) / den : 0.0;
}

int lf_device_loop(const lf_device *d, double volt, const lf_loops_options *opt, lf_loop *out,
                   lf_error *err)
{
    lf_loops_options o;
    lf_device_state *s;
    lf_device_vars dv;
    size_t per, ncyc, c, i;
    double h, w, xprev = 0.0, Fprev, peak_before = NAN, energy_before = NAN;
    int rc = LF_OK;
    if (!d || !out)
        return lf_error_set(err, LF_EINTERNAL, "lf_device_loop: NULL argument");
    if (opt)
        o = *opt;
    else
        lf_loops_default_options(&o);
    if (!(o.amplitude > 0.0) || !(o.frequency > 0.0) || !(o.rate > 0.0) ||
        !isfinite(o.amplitude + o.frequency + o.rate) || !isfinite(volt) ||
        !(o.settle > 0.0) || (o.cycles == 0 && o.max_cycles < 3))
        return lf_error_set(err, LF_EDATA,
                            "loops: amplitude, frequency, rate and settle must be positive and "
                            "finite, max_cycles at least 3");
    per = (size_t)llround(o.rate / o.frequency);
    if (per < 8 || per > 50000000)
        return lf_error_set(err, LF_EDATA,
                            "loops: %g steps per cycle (rate/frequency) is out of range "
                            "[8, 5e7]",
                            o.rate / o.frequency);
    h = 1.0 / (o.frequency * (double)per); /* a whole number of steps per cycle */
    w = 2.0 * M_PI * o.frequency;
    ncyc = o.cycles ? o.cycles : o.max_cycles;
    memset(out, 0, sizeof *out);
    out->volt = volt;
    out->n = per + 1;
    out->change = NAN;
    out->t = malloc(out->n * sizeof *out->t);
    out->x = malloc(out->n * sizeof *out->x);
    out->v = malloc(out->n * sizeof *out->v);
    out->F = malloc(out->n * sizeof *out->F);
    if (!(s = lf_device_state_alloc(d, err)) || !out->t || !out->x || !out->v || !out->F) {
        lf_device_state_free(s);
        lf_loop_free(out);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    lf_device_state_reset(s, 0.0, volt);
    lf_device_get(s, 0, &dv);
    Fprev = dv.force;
    for (c = 1; c <= ncyc && rc == LF_OK; c++) {
        /* sample 0: where the cycle before ended (the state at rest for the first) */
        out->t[0] = 0.0;
        out->x[0] = xprev;
        out->v[0] = dv.v;
        out->F[0] = Fprev;
        out->fmax = -INFINITY;
        out->fmin = INFINITY;
        out->energy = 0.0;
        for (i = 1; i <= per; i++) {
            double x = o.amplitude * sin(w * (double)((c - 1) * per + i) * h), F;
            rc = lf_device_trial(s, x - xprev, h, volt, &F);
            if (rc != LF_OK) {
                lf_error_set(err, rc, "loops: the device step failed at t = %g s",
                             (double)((c - 1) * per + i) * h);
                break;
            }
            lf_device_commit(s);
            lf_device_get(s, 0, &dv);
            out->t[i] = (double)i * h;
            out->x[i] = x;
            out->v[i] = dv.v;
            out->F[i] = F;
            out->fmax = fmax(out->fmax, F);
            out->fmin = fmin(out->fmin, F);
            out->energy += 0.5 * (F + Fprev) * (x - xprev);
            xprev = x;
            Fprev = F;
        }
        if (rc != LF_OK)
            break;
        out->peak = fmax(fabs(out->fmax), fabs(out->fmin));
        out->cycles = c;
        if (c > 1)
            out->change = fmax(rel_change(out->peak, peak_before),
                               rel_change(out->energy, energy_before));
        out->settled = c >= 3 && out->change < o.settle;
        if (o.cycles == 0 && out->settled)
            break;
        peak_before = out->peak;
        energy_before = out->energy;
    }
    lf_device_state_free(s);
    if (rc != LF_OK) {
        lf_loop_free(out);
        return rc;
    }
    return LF_OK;
}

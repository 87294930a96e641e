/* lugrefit — the control rules of thesis §5.3: clipped (§5.3.2) and the
 * sliding-mode voltage law (§5.3.3), and the control-mode names. */
#include <math.h>
#include <string.h>

#include "lugrefit/building.h"

static const char *const control_names[] = {"none", "passive", "clipped", "sliding", "active"};

int lf_control_parse(const char *text, lf_control *c, lf_error *err)
{
    size_t i;
    for (i = 0; text && i < sizeof control_names / sizeof *control_names; i++)
        if (strcmp(text, control_names[i]) == 0) {
            *c = (lf_control)i;
            return LF_OK;
        }
    return lf_error_set(err, LF_EUSAGE,
                        "unknown control '%s' (none, passive, clipped, sliding, "
                        "active)",
                        text ? text : "(null)");
}

const char *lf_control_name(lf_control c)
{
    return (size_t)c < sizeof control_names / sizeof *control_names ? control_names[c] : "?";
}

static const char *const rule_names[] = {"thesis", "dyke"};

int lf_clipped_rule_parse(const char *text, lf_clipped_rule *rule, lf_error *err)
{
    size_t i;
    for (i = 0; text && i < sizeof rule_names / sizeof *rule_names; i++)
        if (strcmp(text, rule_names[i]) == 0) {
            *rule = (lf_clipped_rule)i;
            return LF_OK;
        }
    return lf_error_set(err, LF_EUSAGE, "unknown clipped rule '%s' (thesis, dyke)",
                        text ? text : "(null)");
}

const char *lf_clipped_rule_name(lf_clipped_rule rule)
{
    return (size_t)rule < sizeof rule_names / sizeof *rule_names ? rule_names[rule] : "?";
}

void lf_sliding_default_options(lf_sliding_options *opt)
{
    if (!opt)
        return;
    opt->eps = 50.0;
    opt->v_hyst = 0.0;
    opt->clipped = LF_CLIPPED_THESIS;
}

double lf_clipped_voltage(double vmax, double yd, double f, double freq)
{
    int same = (yd > 0 && freq > 0) || (yd < 0 && freq < 0);
    return (fabs(freq) > fabs(f) && same) ? vmax : 0.0;
}

double lf_clipped_voltage_dyke(double vmax, double f, double freq)
{
    return (freq - f) * f > 0.0 ? vmax : 0.0;
}

double lf_clipped_rule_voltage(lf_clipped_rule rule, double vmax, double yd, double f, double freq)
{
    return rule == LF_CLIPPED_DYKE ? lf_clipped_voltage_dyke(vmax, f, freq)
                                   : lf_clipped_voltage(vmax, yd, f, freq);
}

double lf_sliding_voltage(const lf_bdevice *d, const lf_sliding_options *opt, double y, double yd,
                          double ydd, double f, double volt, double freq, double freq_dot, double h)
{
    double vh, eta, sg, u, g, dg, alpha, fric_dot, s, v, r0, lvl;
    lf_sliding_options def;
    if (!opt) {
        lf_sliding_default_options(&def);
        opt = &def;
    }
    if (!d || !d->has_law || !(d->vmax > 0))
        return 0.0;
    vh = opt->v_hyst > 0 ? opt->v_hyst : d->vs;
    if (fabs(yd) < vh)
        return lf_clipped_rule_voltage(opt->clipped, d->vmax, yd, f, freq);
    sg = yd > 0 ? 1.0 : -1.0;
    u = yd / d->vs;
    r0 = d->Fc > 0 ? d->drag0 / d->Fc : 0.0;
    g = d->Fc + (d->Fs - d->Fc) * exp(-u * u);
    dg = -2.0 * u / d->vs * (d->Fs - d->Fc) * exp(-u * u); /* dg/dv */
    lvl = r0 + (1.0 - r0) * volt / d->vmax;                /* the levels' factor now */
    alpha = sg * g * (1.0 - r0) / d->vmax;                 /* ∂F/∂V while sliding [N/V] */
    fric_dot = sg * dg * ydd * lvl;                        /* dF/dt from the Stribeck curve */
    eta = d->tau_v > 0 ? d->tau_v : h;
    s = f - freq;
    v = volt +
        eta / alpha * (freq_dot - d->k * yd - (d->c + d->sigma2) * ydd - fric_dot - opt->eps * s);
    (void)y;
    if (!(v > 0))
        return 0.0;
    return v > d->vmax ? d->vmax : v;
}

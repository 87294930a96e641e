/* Effect "sensor-delay": the force channel lags the stroke channel by a
 * constant time (filters, a different ADC path, a sample skew):
 *     F_measured(t) = F(t - delay).
 * The replay evaluates the model force at t[i] - delay itself — inside the
 * sample interval, with the between-sample model of the history (the
 * stroke between samples, and the bristle state stepped to that instant)
 * — rather than interpolating the force series, whose presliding jumps
 * after a reversal take less than a sample.  Outside the record the force
 * is held at the first / last sample's value.  delay < 0: the force leads.
 * delay = 0: the base model exactly. */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"delay", "s", -0.1, 0.1, 0.0, 0.005, 0,
     "time by which the force channel lags the stroke channel (negative: leads)"},
};

static double lag(const double *p) { return p[0]; }

const lf_effect_type lf_effect_sensor_delay = {
    LF_EFFECT_ABI,
    "sensor-delay",
    "the force channel lags the stroke channel by a constant time",
    "F_measured(t) = F(t - delay)   (the model force at t - delay, inside the sample interval)",
    "the force channel lags (or leads) the stroke channel: the residual is proportional to "
    "the rate of change of the force, largest at the reversals",
    1, params, 0,
    NULL, NULL, NULL, NULL, NULL, NULL, NULL, NULL,
    NULL, lag,
};

/* lugrefit — model descriptions (the LuGre base; effects register here). */
#include "lugrefit/model.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const lf_param_info lugre_base[LF_P_NBASE] = {
    {"sigma0", "N/m", 0.0, INFINITY, 0.0, 1e8, 1,
     "bristle (pre-sliding) stiffness"},
    {"sigma1", "N.s/m", 0.0, INFINITY, 0.0, 1e5, 0,
     "bristle micro-damping"},
    {"sigma2", "N.s/m", 0.0, INFINITY, 0.0, 1e4, 0,
     "viscous friction coefficient"},
    {"Fc", "N", 0.0, INFINITY, 0.0, 1e4, 1, "Coulomb friction level"},
    {"Fs", "N", 0.0, INFINITY, 0.0, 1.2e4, 1, "static (stiction) friction level"},
    {"vs", "m/s", 0.0, INFINITY, 0.0, 1e-3, 1, "Stribeck velocity"},
};

static int streq_ci(const char *a, const char *b, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (tolower((unsigned char)a[i]) != tolower((unsigned char)b[i]))
            return 0;
    return b[n] == '\0';
}

lf_model *lf_model_alloc(const char *spec, lf_error *err)
{
    lf_model *m;
    const char *s = spec && *spec ? spec : "lugre";
    const char *plus;
    size_t len;

    while (isspace((unsigned char)*s))
        s++;
    plus = strchr(s, '+');
    len = plus ? (size_t)(plus - s) : strlen(s);
    while (len && isspace((unsigned char)s[len - 1]))
        len--;
    if (!streq_ci(s, "lugre", len)) {
        lf_error_set(err, LF_EUSAGE,
                     "unknown model '%s': a model is 'lugre' or 'lugre+EFFECT[+EFFECT...]'",
                     spec);
        return NULL;
    }
    if (plus) {
        const char *e = plus + 1;
        size_t el = strcspn(e, "+");
        lf_error_set(err, LF_EUSAGE,
                     "model '%s': effect '%.*s' is not available in this build of lugrefit "
                     "(`lugrefit effects` lists the effects it has)",
                     spec, (int)el, e);
        return NULL;
    }
    m = calloc(1, sizeof *m);
    if (!m) {
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    strcpy(m->name, "lugre");
    m->np = LF_P_NBASE;
    memcpy(m->param, lugre_base, sizeof lugre_base);
    return m;
}

lf_model *lf_model_copy(const lf_model *m, lf_error *err)
{
    lf_model *c;
    if (!m) {
        lf_error_set(err, LF_EINTERNAL, "lf_model_copy: NULL model");
        return NULL;
    }
    c = malloc(sizeof *c);
    if (!c) {
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    *c = *m;
    return c;
}

void lf_model_free(lf_model *m) { free(m); }

int lf_model_index(const lf_model *m, const char *name)
{
    size_t i;
    for (i = 0; i < m->np; i++)
        if (strcmp(m->param[i].name, name) == 0)
            return (int)i;
    return -1;
}

void lf_model_typical(const lf_model *m, double *p)
{
    size_t i;
    for (i = 0; i < m->np; i++)
        p[i] = m->param[i].typical;
}

int lf_model_check(const lf_model *m, const double *p, lf_error *err)
{
    size_t i;
    for (i = 0; i < m->np; i++) {
        const lf_param_info *pi = &m->param[i];
        if (!isfinite(p[i]))
            return lf_error_set(err, LF_EDATA, "parameter %s is not finite (%g)", pi->name, p[i]);
        if (pi->positive && !(p[i] > 0.0))
            return lf_error_set(err, LF_EDATA, "parameter %s must be positive (got %g %s)",
                                pi->name, p[i], pi->unit);
        if (p[i] < pi->lo || p[i] > pi->hi)
            return lf_error_set(err, LF_EDATA, "parameter %s = %g %s is outside [%g, %g]",
                                pi->name, p[i], pi->unit, pi->lo, pi->hi);
    }
    return LF_OK;
}

double lf_lugre_g(const double *p, double v)
{
    double r = v / p[LF_P_VS];
    return p[LF_P_FC] + (p[LF_P_FS] - p[LF_P_FC]) * exp(-r * r);
}

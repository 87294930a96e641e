/* lugrefit — model descriptions: the LuGre base and its effects. */
#include "lugrefit/model.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/effect.h"
#include "model/registry_priv.h"

static const lf_param_info lugre_base[LF_P_NBASE] = {
    {"sigma0", "N/m", 0.0, INFINITY, 0.0, 1e8, 1, "bristle (pre-sliding) stiffness"},
    {"sigma1", "N.s/m", 0.0, INFINITY, 0.0, 1e5, 0, "bristle micro-damping"},
    {"sigma2", "N.s/m", 0.0, INFINITY, 0.0, 1e4, 0, "viscous friction coefficient"},
    {"Fc", "N", 0.0, INFINITY, 0.0, 1e4, 1, "Coulomb friction level"},
    {"Fs", "N", 0.0, INFINITY, 0.0, 1.2e4, 1, "static (stiction) friction level"},
    {"vs", "m/s", 0.0, INFINITY, 0.0, 1e-3, 1, "Stribeck velocity"},
};

static int span_eq_ci(const char *a, size_t n, const char *b)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (tolower((unsigned char)a[i]) != tolower((unsigned char)b[i]))
            return 0;
    return b[n] == '\0';
}

static lf_model *base_model(lf_error *err)
{
    lf_model *m = calloc(1, sizeof *m);
    if (!m) {
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    strcpy(m->name, "lugre");
    m->np = LF_P_NBASE;
    memcpy(m->param, lugre_base, sizeof lugre_base);
    return m;
}

lf_model *lf_model_extend(const lf_model *m, const lf_effect_type *e, lf_error *err)
{
    lf_model *c;
    size_t k, j;
    if (!m || !e) {
        lf_error_set(err, LF_EINTERNAL, "lf_model_extend: NULL argument");
        return NULL;
    }
    for (k = 0; k < m->n_effects; k++)
        if (strcmp(m->effect[k], e->name) == 0) {
            lf_error_set(err, LF_EUSAGE, "model '%s' already has effect '%s'", m->name, e->name);
            return NULL;
        }
    if (m->n_effects >= LF_MODEL_MAX_EFFECTS || m->np + e->np > LF_MODEL_MAX_PARAMS ||
        strlen(m->name) + strlen(e->name) + 2 > sizeof m->name) {
        lf_error_set(err, LF_EUSAGE, "model '%s+%s' has too many effects or parameters", m->name,
                     e->name);
        return NULL;
    }
    for (j = 0; j < e->np; j++)
        if (lf_model_index(m, e->param[j].name) >= 0) {
            lf_error_set(err, LF_EUSAGE,
                         "effect '%s' has a parameter '%s', which model '%s' already has",
                         e->name, e->param[j].name, m->name);
            return NULL;
        }
    c = lf_model_copy(m, err);
    if (!c)
        return NULL;
    strcat(c->name, "+");
    strcat(c->name, e->name);
    c->effect[c->n_effects] = e->name;
    c->etype[c->n_effects] = e;
    c->eoffset[c->n_effects] = c->np;
    c->n_effects++;
    if (e->np) /* an effect without parameters may have param == NULL */
        memcpy(c->param + c->np, e->param, e->np * sizeof *e->param);
    c->np += e->np;
    return c;
}

lf_model *lf_model_alloc_with(const lf_registry *reg, const char *spec, lf_error *err)
{
    const char *s = spec && *spec ? spec : "lugre", *p;
    size_t len;
    lf_model *m;
    char shown[160]; /* the model string as it may be echoed: escaped, cut */

    while (isspace((unsigned char)*s))
        s++;
    len = strcspn(s, "+");
    while (len && isspace((unsigned char)s[len - 1]))
        len--;
    lf_text_escape(shown, sizeof shown, spec ? spec : "");
    if (!span_eq_ci(s, len, "lugre")) {
        lf_error_set(err, LF_EUSAGE,
                     "unknown model '%s': a model is 'lugre' or 'lugre+EFFECT[+EFFECT...]' "
                     "(`lugrefit effects` lists the effects)",
                     shown);
        return NULL;
    }
    if (!(m = base_model(err)))
        return NULL;
    p = s + strcspn(s, "+");
    while (*p == '+') {
        char name[64];
        size_t n;
        const lf_effect_type *e;
        lf_model *next;
        p++;
        while (isspace((unsigned char)*p))
            p++;
        n = strcspn(p, "+");
        while (n && isspace((unsigned char)p[n - 1]))
            n--;
        if (n == 0 || n >= sizeof name) {
            lf_error_set(err, LF_EUSAGE, "model '%s': an empty or over-long effect name", shown);
            goto fail;
        }
        memcpy(name, p, n);
        name[n] = '\0';
        e = reg ? lf_registry_find(reg, name) : lf_builtin_effect_find(name);
        if (!e) {
            char list[512], ename[96];
            lf_registry_names(reg, list, sizeof list);
            lf_error_set(err, LF_EUSAGE, "model '%s': unknown effect '%s' (known: %s)", shown,
                         lf_text_escape(ename, sizeof ename, name), list);
            goto fail;
        }
        next = lf_model_extend(m, e, err);
        if (!next)
            goto fail;
        lf_model_free(m);
        m = next;
        p += strcspn(p, "+");
    }
    return m;
fail:
    lf_model_free(m);
    return NULL;
}

lf_model *lf_model_alloc(const char *spec, lf_error *err)
{
    return lf_model_alloc_with(NULL, spec, err);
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
        p[i] = i < LF_P_NBASE ? m->param[i].typical : m->param[i].null_value;
}

int lf_model_check(const lf_model *m, const double *p, lf_error *err)
{
    size_t i, k;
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
    for (k = 0; k < m->n_effects; k++) {
        const lf_effect_type *e = m->etype[k];
        int rc;
        if (e && e->check && (rc = e->check(p + m->eoffset[k], err)) != LF_OK)
            return rc;
    }
    return LF_OK;
}

double lf_lugre_g(const double *p, double v)
{
    double r = v / p[LF_P_VS];
    return p[LF_P_FC] + (p[LF_P_FS] - p[LF_P_FC]) * exp(-r * r);
}

int lf_effect_has_derivatives(const lf_effect_type *e, const char **missing)
{
    const lf_effect_d d = lf_effect_d_of(e);
    const char *miss = NULL;
    if (e->post)
        miss = "post";
    else if (e->init && !d.init_d)
        miss = "init";
    else if (e->kinematics && !d.kinematics_d)
        miss = "kinematics";
    else if (e->level && !d.level_d)
        miss = "level";
    else if (e->viscous && !d.viscous_d)
        miss = "viscous";
    else if (e->output && !d.output_d)
        miss = "output";
    else if (e->update && !d.update_d)
        miss = "update";
    else if (lf_effect_lag_of(e) && !d.lag_d)
        miss = "lag";
    if (missing)
        *missing = miss ? miss : "";
    return miss == NULL;
}

int lf_model_has_sensitivities(const lf_model *m, char *why, size_t size)
{
    size_t k;
    if (why && size)
        why[0] = '\0';
    for (k = 0; k < m->n_effects; k++) {
        const lf_effect_type *e = m->etype[k];
        const char *miss;
        if (lf_effect_has_derivatives(e, &miss))
            continue;
        if (why && size)
            snprintf(why, size,
                     e->abi < 3 ? "effect '%s' was built for effect ABI %d, without the "
                                  "derivatives of its hooks"
                                : "effect '%s' (ABI %d) has no derivative of its '%s' hook",
                     e->name, e->abi, miss);
        return 0;
    }
    return 1;
}

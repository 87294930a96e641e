/* lugrefit — device descriptions: reading and writing device files
 * (SPEC §3: "mfd", "mr-bouc-wen", or any fitted set as a passive device). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "device/priv.h"
#include "io/input.h"
#include "io/numfmt.h"
#include "lugrefit/atomic.h"

const char *const lf_mr_param_names[LF_MR_NPARAMS] = {
    "alpha_a", "alpha_b", "c0a", "c0b", "c1a", "c1b", "k0", "k1",
    "x0", "gamma", "beta", "A", "n", "eta", "vmax"};

static const char *const mr_units[LF_MR_NPARAMS] = {
    "N/m", "N/(m.V)", "N.s/m", "N.s/(m.V)", "N.s/m", "N.s/(m.V)", "N/m", "N/m",
    "m", NULL, NULL, "1", "1", "1/s", "V"};

/* The MFD parts: name, unit, whether required */
static const struct {
    const char *name, *unit;
    int required;
} mfd_fields[] = {
    {"k", "N/m", 1}, {"c", "N.s/m", 1}, {"vmax", "V", 1}, {"tau_v", "s", 0}, {"drag0", "N", 0}};
#define N_MFD_FIELDS (sizeof mfd_fields / sizeof *mfd_fields)

static double *mfd_slot(lf_mfd_params *m, size_t i)
{
    switch (i) {
    case 0: return &m->k;
    case 1: return &m->c;
    case 2: return &m->vmax;
    case 3: return &m->tau_v;
    default: return &m->drag0;
    }
}

double *lf_mr_slot(lf_mr_params *mr, size_t i)
{
    double *f[LF_MR_NPARAMS] = {&mr->alpha_a, &mr->alpha_b, &mr->c0a, &mr->c0b, &mr->c1a,
                                &mr->c1b,     &mr->k0,      &mr->k1,  &mr->x0,  &mr->gamma,
                                &mr->beta,    &mr->A,       &mr->n,   &mr->eta, &mr->vmax};
    return i < LF_MR_NPARAMS ? f[i] : NULL;
}

const char *lf_mr_unit(size_t i, double n, char *buf, size_t cap)
{
    if (i >= LF_MR_NPARAMS)
        return "";
    if (mr_units[i])
        return mr_units[i];
    snprintf(buf, cap, "1/m^%g", n);
    return buf;
}

/* Unit spellings: spaces dropped, '·' '*' '-' read as '.', "/m/V" as "/(m.V)". */
static void unit_norm(const char *in, char *out, size_t cap)
{
    size_t j = 0;
    char tmp[96];
    const char *p;
    for (p = in; *p && j + 1 < sizeof tmp; p++) {
        if (*p == ' ')
            continue;
        if ((unsigned char)p[0] == 0xc2 && (unsigned char)p[1] == 0xb7) {
            tmp[j++] = '.';
            p++;
            continue;
        }
        tmp[j++] = (*p == '*' || *p == '-') && p != in && p[1] != '\0' && p[-1] != '^' ? '.'
                                                                                     : *p;
    }
    tmp[j] = '\0';
    if (strcmp(tmp, "Ns/m") == 0)
        strcpy(tmp, "N.s/m");
    {
        char *q = strstr(tmp, "/m/V");
        if (q && q[4] == '\0') {
            *q = '\0';
            snprintf(out, cap, "%.80s/(m.V)", tmp);
            return;
        }
    }
    if (strncmp(tmp, "m^-", 3) == 0) {
        snprintf(out, cap, "1/m^%.60s", tmp + 3);
        return;
    }
    snprintf(out, cap, "%s", tmp);
}

static int unit_ok(const char *want, const char *got)
{
    char a[96], b[96];
    unit_norm(want, a, sizeof a);
    unit_norm(got, b, sizeof b);
    return strcmp(a, b) == 0;
}

/* parameters.NAME.value (or a bare number); 0 absent, 1 read, <0 error set */
static int read_value(json_t *params, const char *name, const char *unit, const char *file,
                      double *out, lf_error *err)
{
    json_t *jp = json_object_get(params, name), *jv, *ju;
    if (!jp)
        return 0;
    if (json_is_number(jp)) {
        *out = json_number_value(jp);
    } else if (json_is_object(jp)) {
        jv = json_object_get(jp, "value");
        if (!json_is_number(jv))
            return -lf_error_set(err, LF_EDATA, "%s: parameters.%s.value must be a number",
                                 file, name);
        *out = json_number_value(jv);
        ju = json_object_get(jp, "unit");
        if (ju && unit && (!json_is_string(ju) || !unit_ok(unit, json_string_value(ju)))) {
            char shown[96];
            if (json_is_string(ju))
                lf_text_escape(shown, sizeof shown, json_string_value(ju));
            return -lf_error_set(err, LF_EDATA,
                                 "%s: parameters.%s: the unit is %s%s%s; device files are SI: "
                                 "give it in %s",
                                 file, name, json_is_string(ju) ? "\"" : "not a string",
                                 json_is_string(ju) ? shown : "", json_is_string(ju) ? "\"" : "",
                                 unit);
        }
    } else {
        return -lf_error_set(err, LF_EDATA,
                             "%s: parameters.%s must be an object {\"value\": ..., \"unit\": ...}",
                             file, name);
    }
    if (!isfinite(*out))
        return -lf_error_set(err, LF_EDATA, "%s: parameters.%s is not finite", file, name);
    return 1;
}

int lf_device_check_causal(const lf_model *m, lf_error *err)
{
    size_t k;
    for (k = 0; k < m->n_effects; k++) {
        const lf_effect_type *e = m->etype[k];
        if (strcmp(e->name, "sensor-delay") == 0 || e->post || lf_effect_lag_of(e))
            return lf_error_set(
                err, LF_EUSAGE,
                "effect '%s' cannot be stepped inside a simulator: it shifts the whole force "
                "record in time (the force at t needs the model at t - delay, i.e. the past "
                "of a record, not the state of one step); it describes the test rig's sensor, "
                "not the device: refit without it, or drop it for simulation",
                e->name);
        if (strcmp(e->name, "inertia") == 0)
            return lf_error_set(
                err, LF_EUSAGE,
                "effect 'inertia' cannot be stepped inside a simulator: the replay's "
                "acceleration at a sample is a central difference that needs the next step's "
                "velocity; model the moving mass as a mass in the structure instead");
    }
    return LF_OK;
}

int lf_mr_check(const lf_mr_params *mr, lf_error *err)
{
    size_t i;
    lf_mr_params c = *mr;
    for (i = 0; i < LF_MR_NPARAMS; i++) {
        double v = *lf_mr_slot(&c, i);
        if (!isfinite(v))
            return lf_error_set(err, LF_EDATA, "MR parameter '%s' is not finite",
                                lf_mr_param_names[i]);
        if (i != 8 && v < 0.0) /* all but x0 are >= 0 */
            return lf_error_set(err, LF_EDATA, "MR parameter '%s' = %g must not be negative",
                                lf_mr_param_names[i], v);
    }
    if (mr->n < 1.0)
        return lf_error_set(err, LF_EDATA, "MR parameter 'n' = %g must be >= 1", mr->n);
    if (!(mr->eta > 0.0) || !(mr->vmax > 0.0))
        return lf_error_set(err, LF_EDATA, "MR parameters 'eta' and 'vmax' must be > 0");
    if (!(mr->c0a + mr->c1a > 0.0))
        return lf_error_set(err, LF_EDATA, "MR parameters: c0a + c1a must be > 0");
    if (!(mr->gamma + mr->beta > 0.0) || !(mr->A > 0.0))
        return lf_error_set(err, LF_EDATA, "MR parameters: gamma + beta and A must be > 0");
    return LF_OK;
}

static int mfd_check(const lf_paramset *fr, const lf_mfd_params *mp, lf_error *err)
{
    if (!isfinite(mp->k) || mp->k < 0.0)
        return lf_error_set(err, LF_EDATA, "MFD parameter 'k' = %g must be >= 0", mp->k);
    if (!isfinite(mp->c) || mp->c < 0.0)
        return lf_error_set(err, LF_EDATA, "MFD parameter 'c' = %g must be >= 0", mp->c);
    if (!isfinite(mp->vmax) || !(mp->vmax > 0.0))
        return lf_error_set(err, LF_EDATA, "MFD parameter 'vmax' = %g must be > 0", mp->vmax);
    if (!isfinite(mp->tau_v) || mp->tau_v < 0.0)
        return lf_error_set(err, LF_EDATA, "MFD parameter 'tau_v' = %g must be >= 0",
                            mp->tau_v);
    if (!isfinite(mp->drag0) || mp->drag0 < 0.0 || mp->drag0 > fr->value[LF_P_FC])
        return lf_error_set(err, LF_EDATA,
                            "MFD parameter 'drag0' = %g N must lie between 0 and Fc = %g N",
                            mp->drag0, fr->value[LF_P_FC]);
    return LF_OK;
}

static lf_device *device_new(lf_device_kind kind, lf_error *err)
{
    lf_device *d = calloc(1, sizeof *d);
    if (!d || !(d->notes = json_object()) || !(d->blocks = json_object())) {
        lf_device_free(d);
        lf_error_set(err, LF_EINTERNAL, "out of memory");
        return NULL;
    }
    d->kind = kind;
    return d;
}

void lf_device_free(lf_device *d)
{
    if (!d)
        return;
    lf_paramset_free(d->friction);
    if (d->doc)
        json_decref(d->doc);
    if (d->notes)
        json_decref(d->notes);
    if (d->blocks)
        json_decref(d->blocks);
    free(d);
}

/* a copy of a paramset: values by name, and the document read (unknown keys) */
static lf_paramset *paramset_copy(const lf_paramset *ps, lf_error *err)
{
    lf_paramset *c = lf_paramset_convert(ps, ps->model, NULL, err);
    if (c && ps->doc_) {
        if (c->doc_)
            json_decref((json_t *)c->doc_);
        c->doc_ = json_deep_copy((json_t *)ps->doc_);
    }
    return c;
}

lf_device *lf_device_passive_new(const lf_paramset *ps, lf_error *err)
{
    lf_device *d;
    if (!ps) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_passive_new: NULL set");
        return NULL;
    }
    if (lf_device_check_causal(ps->model, err) != LF_OK)
        return NULL;
    if (!(d = device_new(LF_DEVICE_PASSIVE, err)))
        return NULL;
    if (!(d->friction = paramset_copy(ps, err))) {
        lf_device_free(d);
        return NULL;
    }
    snprintf(d->model, sizeof d->model, "%s", ps->model->name);
    return d;
}

lf_device *lf_device_mfd_new(const lf_paramset *friction, const lf_mfd_params *mp, lf_error *err)
{
    lf_device *d;
    if (!friction || !mp) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_mfd_new: NULL argument");
        return NULL;
    }
    if (lf_device_check_causal(friction->model, err) != LF_OK ||
        lf_model_check(friction->model, friction->value, err) != LF_OK ||
        mfd_check(friction, mp, err) != LF_OK)
        return NULL;
    if (!(d = device_new(LF_DEVICE_MFD, err)))
        return NULL;
    if (!(d->friction = paramset_copy(friction, err))) {
        lf_device_free(d);
        return NULL;
    }
    d->mfd = *mp;
    snprintf(d->model, sizeof d->model, "mfd%s", friction->model->name + strlen("lugre"));
    return d;
}

lf_device *lf_device_mr_new(const lf_mr_params *mr, lf_error *err)
{
    lf_device *d;
    if (!mr) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_mr_new: NULL argument");
        return NULL;
    }
    if (lf_mr_check(mr, err) != LF_OK)
        return NULL;
    if (!(d = device_new(LF_DEVICE_MR, err)))
        return NULL;
    d->mr = *mr;
    snprintf(d->model, sizeof d->model, "mr-bouc-wen");
    return d;
}

/* ---- reading ------------------------------------------------------------ */

static lf_device *parse_mr(json_t *root, const char *name, lf_error *err)
{
    json_t *params = json_object_get(root, "parameters");
    lf_mr_params mr;
    lf_device *d;
    size_t i;
    char ubuf[32];
    double n = 2.0;
    if (!json_is_object(params)) {
        lf_error_set(err, LF_EDATA, "%s: no \"parameters\" object", name);
        return NULL;
    }
    memset(&mr, 0, sizeof mr);
    if (read_value(params, "n", "1", name, &n, err) < 0)
        return NULL;
    if (!(n >= 1.0)) /* before the units of gamma and beta (1/m^n) are read */
        return lf_error_set(err, LF_EDATA, "%s: parameters.n = %g must be >= 1", name, n), NULL;
    for (i = 0; i < LF_MR_NPARAMS; i++) {
        int r = read_value(params, lf_mr_param_names[i], lf_mr_unit(i, n, ubuf, sizeof ubuf),
                           name, lf_mr_slot(&mr, i), err);
        if (r < 0)
            return NULL;
        if (r == 0) {
            lf_error_set(err, LF_EDATA,
                         "%s: model 'mr-bouc-wen' needs parameter '%s' (the parameters are "
                         "alpha_a alpha_b c0a c0b c1a c1b k0 k1 x0 gamma beta A n eta vmax)",
                         name, lf_mr_param_names[i]);
            return NULL;
        }
    }
    if (lf_mr_check(&mr, err) != LF_OK) {
        lf_error_prefix(err, name);
        return NULL;
    }
    if (!(d = lf_device_mr_new(&mr, err)))
        return NULL;
    d->doc = json_deep_copy(root);
    return d;
}

/* model "mfd[+E…]" (parameters hold k, c, vmax, …) or "lugre[+E…]" with a
 * "device" block (the legacy fits/thesis-table2-mfd200.json shape) */
static lf_device *parse_mfd(const lf_registry *reg, json_t *root, const char *name, int legacy,
                            lf_error *err)
{
    json_t *copy = json_deep_copy(root), *params, *src;
    lf_mfd_params mp = {0, 0, 0, 0, 0};
    lf_paramset *fr = NULL;
    lf_device *d = NULL;
    char model[300], *text = NULL;
    const char *mstr = json_string_value(json_object_get(root, "model"));
    size_t i;
    if (!copy)
        goto oom;
    params = json_object_get(copy, "parameters");
    if (!json_is_object(params)) {
        lf_error_set(err, LF_EDATA, "%s: no \"parameters\" object", name);
        goto done;
    }
    src = legacy ? json_object_get(copy, "device") : params;
    for (i = 0; i < N_MFD_FIELDS; i++) {
        int r;
        const char *unit = mfd_fields[i].unit;
        if (legacy) {
            /* legacy block: bare numbers, units in device.units */
            json_t *ju = json_object_get(json_object_get(src, "units"), mfd_fields[i].name);
            if (ju && (!json_is_string(ju) || !unit_ok(unit, json_string_value(ju)))) {
                lf_error_set(err, LF_EDATA, "%s: device.%s must be in %s", name,
                             mfd_fields[i].name, unit);
                goto done;
            }
        }
        r = read_value(src, mfd_fields[i].name, unit, name, mfd_slot(&mp, i), err);
        if (r < 0)
            goto done;
        if (r == 0 && mfd_fields[i].required) {
            lf_error_set(err, LF_EDATA,
                         "%s: model 'mfd' needs parameter '%s' [%s] (besides the friction "
                         "element's sigma0 sigma1 sigma2 Fc Fs vs: k, c, vmax; optional tau_v, "
                         "drag0)",
                         name, mfd_fields[i].name, unit);
            goto done;
        }
        if (!legacy)
            json_object_del(params, mfd_fields[i].name);
    }
    {
        json_t *law = legacy ? json_object_get(src, "voltage_law")
                             : json_object_get(copy, "voltage_law");
        if (law && (!json_is_string(law) || strcmp(json_string_value(law), "linear") != 0)) {
            lf_error_set(err, LF_EDATA,
                         "%s: voltage_law must be \"linear\" (Fc and Fs proportional to the "
                         "command voltage); no other law is known",
                         name);
            goto done;
        }
    }
    if (legacy)
        json_object_del(copy, "device");
    snprintf(model, sizeof model, "lugre%s", mstr + (legacy ? strlen("lugre") : strlen("mfd")));
    json_object_set_new(copy, "model", json_string(model));
    json_object_del(copy, "voltage_law");
    if (!(text = json_dumps(copy, JSON_REAL_PRECISION(17))))
        goto oom;
    if (!(fr = lf_paramset_parse_with(reg, text, name, err)))
        goto done;
    if (!(d = lf_device_mfd_new(fr, &mp, err))) {
        lf_error_prefix(err, name);
        goto done;
    }
    d->doc = json_deep_copy(root);
    goto done;
oom:
    lf_error_set(err, LF_EINTERNAL, "out of memory");
done:
    free(text);
    lf_paramset_free(fr);
    if (copy)
        json_decref(copy);
    return d;
}

lf_device *lf_device_parse(const char *text, const char *name, const lf_registry *reg,
                           lf_error *err)
{
    json_t *root, *jm;
    lf_device *d = NULL;
    const char *m;
    if (!text) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_parse: NULL text");
        return NULL;
    }
    if (!name)
        name = "(string)";
    if (!(root = lf_io_json_parse(text, name, err)))
        return NULL;
    if (!json_is_object(root)) {
        lf_error_set(err, LF_EDATA, "%s: a device file is a JSON object", name);
        goto done;
    }
    jm = json_object_get(root, "model");
    if (!json_is_string(json_object_get(root, "format")) ||
        strcmp(json_string_value(json_object_get(root, "format")), LF_PARAMS_FORMAT) != 0) {
        json_t *jf = json_object_get(root, "format");
        char found[96] = "";
        if (json_is_string(jf))
            lf_text_escape(found, sizeof found, json_string_value(jf));
        lf_error_set(err, LF_EDATA, "%s: \"format\" must be \"%s\" (%s%s%s)", name,
                     LF_PARAMS_FORMAT, !jf ? "missing" : json_is_string(jf) ? "found \"" : "found a JSON value that is not a string",
                     found, json_is_string(jf) ? "\"" : "");
        goto done;
    }
    if (!json_is_string(jm)) {
        lf_error_set(err, LF_EDATA, "%s: no \"model\" string", name);
        goto done;
    }
    m = json_string_value(jm);
    if (strcmp(m, "mr-bouc-wen") == 0) {
        d = parse_mr(root, name, err);
    } else if (strcmp(m, "mfd") == 0 || strncmp(m, "mfd+", 4) == 0) {
        d = parse_mfd(reg, root, name, 0, err);
    } else if (json_is_object(json_object_get(root, "device")) &&
               (strcmp(m, "lugre") == 0 || strncmp(m, "lugre+", 6) == 0)) {
        d = parse_mfd(reg, root, name, 1, err);
    } else {
        lf_paramset *ps = lf_paramset_parse_with(reg, text, name, err);
        if (ps) {
            d = lf_device_passive_new(ps, err);
            if (!d)
                lf_error_prefix(err, name);
            else
                d->doc = json_deep_copy(root);
            lf_paramset_free(ps);
        }
    }
done:
    json_decref(root);
    return d;
}

lf_device *lf_device_read(const char *path, const lf_registry *reg, lf_error *err)
{
    char *buf;
    lf_device *d;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_read: NULL path");
        return NULL;
    }
    /* a device file is a few kB: 64 MiB is not one */
    if (!(buf = lf_io_read_text(path, (size_t)64 << 20, "device file", NULL, err)))
        return NULL;
    d = lf_device_parse(buf, path, reg, err);
    free(buf);
    return d;
}

/* ---- accessors ---------------------------------------------------------- */

lf_device_kind lf_device_kind_of(const lf_device *d) { return d->kind; }
const char *lf_device_model(const lf_device *d) { return d->model; }
const lf_paramset *lf_device_friction(const lf_device *d) { return d->friction; }
const lf_mfd_params *lf_device_mfd(const lf_device *d)
{
    return d->kind == LF_DEVICE_MFD ? &d->mfd : NULL;
}
const lf_mr_params *lf_device_mr(const lf_device *d)
{
    return d->kind == LF_DEVICE_MR ? &d->mr : NULL;
}
double lf_device_vmax(const lf_device *d)
{
    return d->kind == LF_DEVICE_MFD ? d->mfd.vmax : d->kind == LF_DEVICE_MR ? d->mr.vmax : 0.0;
}

static int has_param(const lf_device *d, const char *name)
{
    size_t i;
    if (d->kind == LF_DEVICE_MR) {
        for (i = 0; i < LF_MR_NPARAMS; i++)
            if (strcmp(name, lf_mr_param_names[i]) == 0)
                return 1;
        return 0;
    }
    if (lf_model_index(d->friction->model, name) >= 0)
        return 1;
    if (d->kind == LF_DEVICE_MFD)
        for (i = 0; i < N_MFD_FIELDS; i++)
            if (strcmp(name, mfd_fields[i].name) == 0)
                return 1;
    return 0;
}

int lf_device_set_note(lf_device *d, const char *name, const char *note, lf_error *err)
{
    if (!d || !name || !note)
        return lf_error_set(err, LF_EINTERNAL, "lf_device_set_note: NULL argument");
    if (!has_param(d, name))
        return lf_error_set(err, LF_EUSAGE, "the device has no parameter '%s'", name);
    if (json_object_set_new(d->notes, name, json_string(note)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    return LF_OK;
}

int lf_device_set_block(lf_device *d, const char *key, const char *json_text, lf_error *err)
{
    json_error_t je;
    json_t *b;
    if (!d || !key || !json_text)
        return lf_error_set(err, LF_EINTERNAL, "lf_device_set_block: NULL argument");
    if (!(b = json_loads(json_text, 0, &je))) {
        char why[256];
        lf_text_escape(why, sizeof why, je.text);
        return lf_error_set(err, LF_EUSAGE, "block '%s': malformed JSON: %s", key, why);
    }
    if (json_object_set_new(d->blocks, key, b))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    return LF_OK;
}

/* ---- writing ------------------------------------------------------------ */

static int put_param(json_t *params, const json_t *old_params, const char *name, double value,
                     const char *unit)
{
    json_t *old = old_params ? json_object_get(old_params, name) : NULL;
    json_t *jp = json_is_object(old) ? json_deep_copy(old) : json_object();
    if (!jp)
        return -1;
    json_object_set_new(jp, "value", json_real(value));
    json_object_set_new(jp, "unit", json_string(unit));
    return json_object_set_new(params, name, jp);
}

char *lf_device_dump(const lf_device *d, lf_error *err)
{
    json_t *root = NULL, *params, *old_params = d && d->doc ? json_object_get(d->doc, "parameters")
                                                            : NULL;
    const char *key;
    json_t *val;
    char *out = NULL;
    size_t i;
    if (!d) {
        lf_error_set(err, LF_EINTERNAL, "lf_device_dump: NULL device");
        return NULL;
    }
    if (d->friction) {
        char *text = lf_paramset_dump(d->friction, err);
        json_error_t je;
        if (!text)
            return NULL;
        root = json_loads(text, 0, &je);
        free(text);
    } else {
        root = d->doc ? json_deep_copy(d->doc) : json_object();
        if (root) {
            json_object_set_new(root, "format", json_string(LF_PARAMS_FORMAT));
            json_t *tool = json_object();
            json_object_set_new(tool, "name", json_string("lugrefit"));
            json_object_set_new(tool, "version", json_string(lf_version()));
            json_object_set_new(root, "tool", tool);
        }
    }
    if (!root)
        goto oom;
    json_object_set_new(root, "model", json_string(d->model));
    params = json_object_get(root, "parameters");
    if (!json_is_object(params)) {
        params = json_object();
        if (!params || json_object_set_new(root, "parameters", params))
            goto oom;
    }
    if (d->kind == LF_DEVICE_MFD) {
        lf_mfd_params mp = d->mfd;
        json_object_del(root, "device");
        for (i = 0; i < N_MFD_FIELDS; i++)
            if (put_param(params, old_params, mfd_fields[i].name, *mfd_slot(&mp, i),
                          mfd_fields[i].unit))
                goto oom;
        json_object_set_new(root, "voltage_law", json_string("linear"));
    } else if (d->kind == LF_DEVICE_MR) {
        lf_mr_params mr = d->mr;
        char ubuf[32];
        for (i = 0; i < LF_MR_NPARAMS; i++)
            if (put_param(params, old_params, lf_mr_param_names[i], *lf_mr_slot(&mr, i),
                          lf_mr_unit(i, mr.n, ubuf, sizeof ubuf)))
                goto oom;
    }
    json_object_foreach(d->notes, key, val) {
        json_t *jp = json_object_get(params, key);
        if (json_is_object(jp))
            json_object_set(jp, "from", val);
    }
    json_object_foreach(d->blocks, key, val) json_object_set(root, key, val);
    out = json_dumps(root, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
    if (!out)
        goto oom;
    lf_json_shorten_reals(out); /* 0.025, not 0.025000000000000001: same doubles */
    json_decref(root);
    return out;
oom:
    if (root)
        json_decref(root);
    lf_error_set(err, LF_EINTERNAL, "out of memory writing the device file");
    return NULL;
}

int lf_device_write(const lf_device *d, const char *path, lf_error *err)
{
    char *text = lf_device_dump(d, err);
    int rc;
    if (!text)
        return err ? err->status : LF_EINTERNAL;
    rc = lf_atomic_write_line(path, text, err);
    free(text);
    return rc;
}

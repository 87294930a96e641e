/* lugrefit — "lugrefit-params/1" parameter files (jansson). */
#include "lugrefit/params.h"

#include <jansson.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/numfmt.h"
#include "lugrefit/atomic.h"
#include "lugrefit/effect.h"
#include "io/input.h"

static char *dupstr(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

lf_paramset *lf_paramset_alloc(const lf_model *m, lf_error *err)
{
    lf_paramset *ps;
    size_t np, i;
    if (!m) {
        lf_error_set(err, LF_EINTERNAL, "lf_paramset_alloc: NULL model");
        return NULL;
    }
    ps = calloc(1, sizeof *ps);
    if (!ps)
        goto fail;
    np = m->np;
    ps->model = lf_model_copy(m, err);
    ps->value = malloc(np * sizeof(double));
    ps->stderr_ = malloc(np * sizeof(double));
    ps->ci_lo = malloc(np * sizeof(double));
    ps->ci_hi = malloc(np * sizeof(double));
    ps->identifiable = malloc(np);
    ps->fixed = calloc(np, 1);
    ps->between_shift = malloc(np * sizeof(double));
    ps->between_sensitive = malloc(np);
    ps->between_note = calloc(np, sizeof(char *));
    if (!ps->model || !ps->value || !ps->stderr_ || !ps->ci_lo || !ps->ci_hi ||
        !ps->identifiable || !ps->fixed || !ps->between_shift || !ps->between_sensitive ||
        !ps->between_note)
        goto fail;
    lf_model_typical(m, ps->value);
    for (i = 0; i < np; i++) {
        ps->stderr_[i] = ps->ci_lo[i] = ps->ci_hi[i] = NAN;
        ps->identifiable[i] = -1;
        ps->between_shift[i] = NAN;
        ps->between_sensitive[i] = -1;
    }
    ps->fit.between_alt_rms = NAN;
    return ps;
fail:
    lf_paramset_free(ps);
    lf_error_set(err, LF_EINTERNAL, "out of memory");
    return NULL;
}

void lf_paramset_free(lf_paramset *ps)
{
    size_t i;
    if (!ps)
        return;
    free(ps->value);
    free(ps->stderr_);
    free(ps->ci_lo);
    free(ps->ci_hi);
    free(ps->identifiable);
    free(ps->fixed);
    free(ps->between_shift);
    free(ps->between_sensitive);
    if (ps->between_note && ps->model)
        for (i = 0; i < ps->model->np; i++)
            free(ps->between_note[i]);
    free(ps->between_note);
    lf_model_free(ps->model); /* last: the notes are counted by its np */
    for (i = 0; i < ps->ndata; i++)
        free(ps->data[i].path);
    free(ps->data);
    if (ps->doc_)
        json_decref((json_t *)ps->doc_);
    free(ps);
}

/* The SI unit check: exact, or an accepted spelling of N.s/m. */
static int unit_matches(const char *want, const char *got)
{
    static const char *ns_m[] = {"N.s/m", "N*s/m", "N s/m", "Ns/m", "N\xc2\xb7s/m", "N-s/m"};
    size_t i;
    if (strcmp(want, got) == 0)
        return 1;
    if (strcmp(want, "N.s/m") == 0)
        for (i = 0; i < sizeof ns_m / sizeof *ns_m; i++)
            if (strcmp(got, ns_m[i]) == 0)
                return 1;
    return 0;
}

static int get_number(json_t *o, const char *key, double *out)
{
    json_t *v = json_object_get(o, key);
    if (!v)
        return 0;
    if (!json_is_number(v))
        return -1;
    *out = json_number_value(v);
    return 1;
}

/* The largest count accepted for fit.n, fit.evaluations, data[].samples:
 * 2^53, below which every whole number is a double (so a file read and
 * written again says the same), far above any test's sample count. */
#define LF_MAX_COUNT 9007199254740992.0

/* An optional number at o.key: 0 absent, 1 read; -1 (err set) when it is
 * there but not a number. */
static int opt_number(json_t *o, const char *key, double *out, const char *name,
                      const char *where, lf_error *err)
{
    int r;
    if (json_is_null(json_object_get(o, key))) {
        *out = NAN; /* written for a value that was not finite: unknown */
        return 1;
    }
    r = get_number(o, key, out);
    if (r < 0)
        lf_error_set(err, LF_EDATA, "%s: %s%s must be a number", name, where, key);
    return r;
}

/* An optional count (a whole number 0..2^53) at o.key; -1 (err set) when
 * it is something else.  A cast of a larger double to size_t would be
 * undefined behaviour, and a count above 2^63 cannot be written back. */
static int opt_count(json_t *o, const char *key, size_t *out, const char *name,
                     const char *where, lf_error *err)
{
    double v = 0.0;
    int r;
    if (json_is_null(json_object_get(o, key)))
        return 0;
    r = opt_number(o, key, &v, name, where, err);
    if (r <= 0)
        return r;
    if (!(v >= 0.0 && v <= LF_MAX_COUNT && v == floor(v))) {
        lf_error_set(err, LF_EDATA,
                     "%s: %s%s = %.17g is not a count (a whole number from 0 to 2^53)", name,
                     where, key, v);
        return -1;
    }
    *out = (size_t)v;
    return 1;
}

/* Copies a UTF-8 string into buf[size], cut at a character boundary. */
static void copy_utf8(char *buf, size_t size, const char *s)
{
    size_t n = strlen(s);
    if (n >= size) {
        n = size - 1;
        while (n > 0 && ((unsigned char)s[n] & 0xc0) == 0x80)
            n--; /* s[n] would start the cut character: drop it whole */
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
}

/* A SHA-256 as written: hexadecimal digits, at most 64 ("" = unknown). */
static int is_sha256_hex(const char *s)
{
    size_t i;
    for (i = 0; s[i]; i++)
        if (i >= 64 || !((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f') ||
                         (s[i] >= 'A' && s[i] <= 'F')))
            return 0;
    return 1;
}

static lf_paramset *from_json(const lf_registry *reg, json_t *root, const char *name,
                              lf_error *err)
{
    json_t *jfmt, *jmodel, *jparams, *jfit, *jdata;
    lf_model *m = NULL;
    lf_paramset *ps = NULL;
    size_t i;

    if (!json_is_object(root)) {
        lf_error_set(err, LF_EDATA, "%s: a parameter file is a JSON object", name);
        goto fail;
    }
    jfmt = json_object_get(root, "format");
    if (!json_is_string(jfmt) || strcmp(json_string_value(jfmt), LF_PARAMS_FORMAT) != 0) {
        char found[96];
        lf_text_escape(found, sizeof found, json_is_string(jfmt) ? json_string_value(jfmt) : "");
        lf_error_set(err, LF_EDATA, "%s: \"format\" must be \"%s\"%s%s%s", name,
                     LF_PARAMS_FORMAT,
                     json_is_string(jfmt) ? " (found \""
                     : jfmt               ? " (found a JSON value that is not a string)"
                                          : " (missing)",
                     found, json_is_string(jfmt) ? "\")" : "");
        goto fail;
    }
    jmodel = json_object_get(root, "model");
    if (!json_is_string(jmodel)) {
        lf_error_set(err, LF_EDATA, "%s: \"model\" (a string such as \"lugre\") is required", name);
        goto fail;
    }
    m = lf_model_alloc_with(reg, json_string_value(jmodel), err);
    if (!m) {
        lf_error_prefix(err, name);
        if (err)
            err->status = LF_EDATA;
        goto fail;
    }
    ps = lf_paramset_alloc(m, err);
    if (!ps)
        goto fail;
    jparams = json_object_get(root, "parameters");
    if (!json_is_object(jparams)) {
        lf_error_set(err, LF_EDATA, "%s: \"parameters\" (an object) is required", name);
        goto fail;
    }
    for (i = 0; i < m->np; i++) {
        const lf_param_info *pi = &m->param[i];
        json_t *jp = json_object_get(jparams, pi->name), *ju, *jci, *jid, *jfx;
        double v;
        int r;
        if (!jp) {
            lf_error_set(err, LF_EDATA, "%s: parameters.%s is missing (model '%s' needs %s [%s])",
                         name, pi->name, m->name, pi->name, pi->unit);
            goto fail;
        }
        if (json_is_number(jp)) { /* tolerate a bare number */
            ps->value[i] = json_number_value(jp);
        } else if (!json_is_object(jp) || (r = get_number(jp, "value", &v)) != 1) {
            lf_error_set(err, LF_EDATA, "%s: parameters.%s.value must be a number", name, pi->name);
            goto fail;
        } else {
            ps->value[i] = v;
            char where[96];
            ju = json_object_get(jp, "unit");
            if (ju && (!json_is_string(ju) || !unit_matches(pi->unit, json_string_value(ju)))) {
                char unit[96];
                if (!json_is_string(ju)) {
                    lf_error_set(err, LF_EDATA, "%s: parameters.%s.unit must be a string (\"%s\")",
                                 name, pi->name, pi->unit);
                    goto fail;
                }
                lf_text_escape(unit, sizeof unit, json_string_value(ju));
                lf_error_set(err, LF_EDATA,
                             "%s: parameters.%s has unit \"%s\"; parameter files are SI and %s is in %s",
                             name, pi->name, unit, pi->name, pi->unit);
                goto fail;
            }
            snprintf(where, sizeof where, "parameters.%s.", pi->name);
            if ((r = opt_number(jp, "stderr", &v, name, where, err)) < 0)
                goto fail;
            if (r == 1)
                ps->stderr_[i] = v;
            jci = json_object_get(jp, "ci95");
            if (jci) {
                if (!json_is_array(jci) || json_array_size(jci) != 2 ||
                    !json_is_number(json_array_get(jci, 0)) ||
                    !json_is_number(json_array_get(jci, 1))) {
                    lf_error_set(err, LF_EDATA, "%s: %sci95 must be [LO, HI], two numbers", name,
                                 where);
                    goto fail;
                }
                ps->ci_lo[i] = json_number_value(json_array_get(jci, 0));
                ps->ci_hi[i] = json_number_value(json_array_get(jci, 1));
            }
            jid = json_object_get(jp, "identifiable");
            jfx = json_object_get(jp, "fixed");
            if ((jid && !json_is_boolean(jid)) || (jfx && !json_is_boolean(jfx))) {
                lf_error_set(err, LF_EDATA, "%s: %s%s must be true or false", name, where,
                             jid && !json_is_boolean(jid) ? "identifiable" : "fixed");
                goto fail;
            }
            if (jid)
                ps->identifiable[i] = (signed char)json_is_true(jid);
            if (jfx)
                ps->fixed[i] = (unsigned char)json_is_true(jfx);
        }
        if (!isfinite(ps->value[i])) {
            lf_error_set(err, LF_EDATA, "%s: parameters.%s.value is not finite", name, pi->name);
            goto fail;
        }
    }
    if (lf_model_check(m, ps->value, err) != LF_OK) {
        lf_error_prefix(err, name);
        goto fail;
    }
    jfit = json_object_get(root, "fit");
    if (jfit && !json_is_object(jfit)) {
        lf_error_set(err, LF_EDATA, "%s: \"fit\" must be an object", name);
        goto fail;
    }
    if (jfit) {
        json_t *jm = json_object_get(jfit, "method");
        ps->fit.present = 1;
        if (opt_count(jfit, "n", &ps->fit.n, name, "fit.", err) < 0 ||
            opt_number(jfit, "ssr", &ps->fit.ssr, name, "fit.", err) < 0 ||
            opt_number(jfit, "rms", &ps->fit.rms, name, "fit.", err) < 0 ||
            opt_number(jfit, "rel_rms", &ps->fit.rel_rms, name, "fit.", err) < 0 ||
            opt_number(jfit, "aic", &ps->fit.aic, name, "fit.", err) < 0 ||
            opt_number(jfit, "bic", &ps->fit.bic, name, "fit.", err) < 0 ||
            opt_count(jfit, "evaluations", &ps->fit.evaluations, name, "fit.", err) < 0 ||
            opt_number(jfit, "seconds", &ps->fit.seconds, name, "fit.", err) < 0)
            goto fail;
        if (jm && !json_is_string(jm)) {
            lf_error_set(err, LF_EDATA, "%s: fit.method must be a string", name);
            goto fail;
        }
        if (jm)
            copy_utf8(ps->fit.method, sizeof ps->fit.method, json_string_value(jm));
    }
    jdata = json_object_get(root, "data");
    if (jdata && !json_is_array(jdata)) {
        lf_error_set(err, LF_EDATA, "%s: \"data\" must be an array of {\"path\", \"sha256\", "
                                    "\"samples\"} objects", name);
        goto fail;
    }
    if (jdata) {
        size_t k;
        json_t *jd;
        json_array_foreach(jdata, k, jd) {
            json_t *jpath = json_object_get(jd, "path"), *jsha = json_object_get(jd, "sha256");
            size_t samples = 0;
            char where[48];
            snprintf(where, sizeof where, "data[%zu].", k);
            if (!json_is_object(jd) || !json_is_string(jpath) || (jsha && !json_is_string(jsha))) {
                lf_error_set(err, LF_EDATA,
                             "%s: data[%zu] must be an object with a \"path\" string (and "
                             "optionally \"sha256\" and \"samples\")",
                             name, k);
                goto fail;
            }
            if (jsha && !is_sha256_hex(json_string_value(jsha))) {
                lf_error_set(err, LF_EDATA, "%s: %ssha256 must be a SHA-256 in hexadecimal digits (64 of them)", name,
                             where);
                goto fail;
            }
            if (opt_count(jd, "samples", &samples, name, where, err) < 0)
                goto fail;
            if (lf_paramset_add_data(ps, json_string_value(jpath),
                                     jsha ? json_string_value(jsha) : "", samples, err) != LF_OK)
                goto fail;
        }
    }
    ps->doc_ = json_incref(root);
    lf_model_free(m);
    return ps;
fail:
    lf_model_free(m);
    lf_paramset_free(ps);
    return NULL;
}

lf_paramset *lf_paramset_parse(const char *text, const char *name, lf_error *err)
{
    return lf_paramset_parse_with(NULL, text, name, err);
}

lf_paramset *lf_paramset_parse_with(const lf_registry *reg, const char *text, const char *name,
                                    lf_error *err)
{
    json_t *root;
    lf_paramset *ps;
    if (!text) {
        lf_error_set(err, LF_EINTERNAL, "lf_paramset_parse: NULL text");
        return NULL;
    }
    if (!name)
        name = "(string)";
    if (!(root = lf_io_json_parse(text, name, err)))
        return NULL;
    ps = from_json(reg, root, name, err);
    json_decref(root);
    return ps;
}

lf_paramset *lf_paramset_read(const char *path, lf_error *err)
{
    return lf_paramset_read_with(NULL, path, err);
}

lf_paramset *lf_paramset_read_with(const lf_registry *reg, const char *path, lf_error *err)
{
    char *buf;
    lf_paramset *ps;
    if (!path) {
        lf_error_set(err, LF_EINTERNAL, "lf_paramset_read: NULL path");
        return NULL;
    }
    if (!(buf = lf_io_read_text(path, (size_t)64 << 20, "parameter file", NULL, err)))
        return NULL;
    ps = lf_paramset_parse_with(reg, buf, path, err);
    free(buf);
    return ps;
}

static json_t *real_or_null(double x) { return isfinite(x) ? json_real(x) : json_null(); }

static int set_new(json_t *o, const char *key, json_t *v)
{
    return v ? json_object_set_new(o, key, v) : -1;
}

char *lf_paramset_dump(const lf_paramset *ps, lf_error *err)
{
    json_t *root, *params, *tool, *ja = NULL;
    char *out = NULL;
    size_t i;
    if (!ps) {
        lf_error_set(err, LF_EINTERNAL, "lf_paramset_dump: NULL set");
        return NULL;
    }
    root = ps->doc_ ? json_deep_copy((json_t *)ps->doc_) : json_object();
    if (!root)
        goto oom;
    /* Keep "format" and "model" first for new documents. */
    set_new(root, "format", json_string(LF_PARAMS_FORMAT));
    set_new(root, "model", json_string(ps->model->name));
    params = json_object_get(root, "parameters");
    if (!json_is_object(params)) {
        params = json_object();
        if (!params || json_object_set_new(root, "parameters", params))
            goto oom;
    }
    for (i = 0; i < ps->model->np; i++) {
        const lf_param_info *pi = &ps->model->param[i];
        json_t *jp = json_object_get(params, pi->name);
        if (!json_is_object(jp)) {
            jp = json_object();
            if (!jp || json_object_set_new(params, pi->name, jp))
                goto oom;
        }
        set_new(jp, "value", json_real(ps->value[i]));
        set_new(jp, "unit", json_string(pi->unit));
        if (isfinite(ps->stderr_[i]))
            set_new(jp, "stderr", json_real(ps->stderr_[i]));
        else
            json_object_del(jp, "stderr");
        if (isfinite(ps->ci_lo[i]) && isfinite(ps->ci_hi[i]))
            set_new(jp, "ci95", json_pack("[ff]", ps->ci_lo[i], ps->ci_hi[i]));
        else
            json_object_del(jp, "ci95");
        if (ps->identifiable[i] >= 0)
            set_new(jp, "identifiable", json_boolean(ps->identifiable[i]));
        else
            json_object_del(jp, "identifiable");
        if (ps->fixed[i])
            set_new(jp, "fixed", json_true());
        else if (json_object_get(jp, "fixed"))
            set_new(jp, "fixed", json_false());
        if (isfinite(ps->between_shift[i]) && ps->between_sensitive[i] >= 0) {
            json_t *jb = json_pack("{s:s,s:f,s:b}", "alternative", ps->fit.between_alt,
                                   "shift", ps->between_shift[i], "sensitive",
                                   (int)ps->between_sensitive[i]);
            if (jb && ps->between_note[i])
                json_object_set_new(jb, "note", json_string(ps->between_note[i]));
            set_new(jp, "between", jb);
        } else {
            json_object_del(jp, "between");
        }
    }
    if (ps->fit.present) {
        /* A statistic that is not finite (the relative rms of a test whose
         * force is zero, the AIC of a zero SSR) is written as null: JSON
         * has no NaN or infinity.  Counts above 2^53 are refused on input. */
        json_t *jf = json_pack("{s:I,s:o,s:o,s:o,s:o,s:o,s:s,s:I,s:o}", "n",
                               (json_int_t)ps->fit.n, "ssr", real_or_null(ps->fit.ssr), "rms",
                               real_or_null(ps->fit.rms), "rel_rms", real_or_null(ps->fit.rel_rms),
                               "aic", real_or_null(ps->fit.aic), "bic", real_or_null(ps->fit.bic),
                               "method", ps->fit.method, "evaluations",
                               (json_int_t)ps->fit.evaluations, "seconds",
                               real_or_null(ps->fit.seconds));
        if (jf && ps->fit.between[0])
            json_object_set_new(jf, "between", json_string(ps->fit.between));
        if (jf && ps->fit.between_alt[0] && isfinite(ps->fit.between_alt_rms))
            json_object_set_new(jf, "between_alternative",
                                json_pack("{s:s,s:f}", "between", ps->fit.between_alt, "rms",
                                          ps->fit.between_alt_rms));
        if (!jf || json_object_set_new(root, "fit", jf))
            goto oom;
    }
    if (ps->ndata) {
        ja = json_array();
        if (!ja)
            goto oom;
        for (i = 0; i < ps->ndata; i++) {
            const char *path = ps->data[i].path;
            json_t *jd = json_pack("{s:s,s:s,s:I}", "path", path, "sha256", ps->data[i].sha256,
                                   "samples", (json_int_t)ps->data[i].samples);
            if (!jd) {
                /* JSON strings are UTF-8: a file name in another encoding
                 * is kept in escaped form (\xNN) rather than dropped */
                size_t cap = 4 * strlen(path) + 16;
                char *esc = malloc(cap);
                if (!esc)
                    goto oom_ja;
                jd = json_pack("{s:s,s:s,s:I}", "path", lf_text_escape(esc, cap, path), "sha256",
                               ps->data[i].sha256, "samples", (json_int_t)ps->data[i].samples);
                free(esc);
            }
            if (!jd || json_array_append_new(ja, jd))
                goto oom_ja;
        }
        if (json_object_set_new(root, "data", ja))
            goto oom;
    }
    tool = json_pack("{s:s,s:s}", "name", "lugrefit", "version", lf_version());
    if (!tool || json_object_set_new(root, "tool", tool))
        goto oom;
    out = json_dumps(root, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
    lf_json_shorten_reals(out); /* shortest decimals that read back bit for bit */
    json_decref(root);
    if (!out)
        lf_error_set(err, LF_EINTERNAL, "cannot serialise the parameter set (non-finite value?)");
    return out;
oom_ja:
    json_decref(ja);
oom:
    json_decref(root);
    lf_error_set(err, LF_EINTERNAL, "out of memory writing a parameter set");
    return NULL;
}

int lf_paramset_write(const lf_paramset *ps, const char *path, lf_error *err)
{
    char *text = lf_paramset_dump(ps, err);
    int rc;
    if (!text)
        return err ? err->status : LF_EINTERNAL;
    rc = lf_atomic_write_line(path, text, err);
    free(text);
    return rc;
}

int lf_paramset_get(const lf_paramset *ps, const char *name, double *value, lf_error *err)
{
    int k = ps && name ? lf_model_index(ps->model, name) : -1;
    if (k < 0)
        return lf_error_set(err, LF_EUSAGE, "model '%s' has no parameter '%s'",
                            ps ? ps->model->name : "?", name ? name : "(null)");
    *value = ps->value[k];
    return LF_OK;
}

int lf_paramset_set(lf_paramset *ps, const char *name, double value, lf_error *err)
{
    int k = ps && name ? lf_model_index(ps->model, name) : -1;
    if (k < 0)
        return lf_error_set(err, LF_EUSAGE, "model '%s' has no parameter '%s'",
                            ps ? ps->model->name : "?", name ? name : "(null)");
    ps->value[k] = value;
    return LF_OK;
}

int lf_paramset_add_data(lf_paramset *ps, const char *path, const char *sha256,
                         size_t samples, lf_error *err)
{
    lf_data_ref *nd;
    size_t n;
    if (!ps || !path)
        return lf_error_set(err, LF_EINTERNAL, "lf_paramset_add_data: NULL argument");
    /* The array's capacity is implicit: 8, then the next power of two at
     * or above ndata; it doubles when full, so adding N records costs
     * O(N) (it was one realloc per record: quadratic in copies). */
    n = ps->ndata;
    if (n == 0 || (n >= 8 && (n & (n - 1)) == 0)) {
        size_t cap = n ? 2 * n : 8;
        if (cap > SIZE_MAX / sizeof *nd)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        nd = realloc(ps->data, cap * sizeof *nd);
        if (!nd)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        ps->data = nd;
    }
    nd = ps->data;
    nd[ps->ndata].path = dupstr(path);
    if (!nd[ps->ndata].path)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    snprintf(nd[ps->ndata].sha256, sizeof nd[ps->ndata].sha256, "%s", sha256 ? sha256 : "");
    nd[ps->ndata].samples = samples;
    ps->ndata++;
    return LF_OK;
}

lf_paramset *lf_paramset_convert(const lf_paramset *ps, const lf_model *m, size_t *missing,
                                 lf_error *err)
{
    lf_paramset *out;
    size_t j, miss = 0;
    if (!ps || !m) {
        lf_error_set(err, LF_EINTERNAL, "lf_paramset_convert: NULL argument");
        return NULL;
    }
    out = lf_paramset_alloc(m, err);
    if (!out)
        return NULL;
    for (j = 0; j < m->np; j++) {
        int k = lf_model_index(ps->model, m->param[j].name);
        if (k >= 0) {
            out->value[j] = ps->value[k];
            out->fixed[j] = ps->fixed[k];
        } else {
            out->value[j] = m->param[j].null_value;
            miss++;
        }
    }
    if (missing)
        *missing = miss;
    return out;
}

/* lugrefit — batch QA: summary rows, outliers against the batch, the
 * summary table (see batch.h). */
#include "lugrefit/batch.h"

#include <jansson.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "io/sha256.h"
#include "lugrefit/params.h"

#define MAXP LF_MODEL_MAX_PARAMS

static void copy_str(char *dst, size_t size, const char *src)
{
    snprintf(dst, size, "%s", src ? src : "");
}

void lf_batch_default_options(lf_batch_options *o)
{
    if (!o)
        return;
    o->z = 6.0;
    o->k = 3.0;
    o->min_devices = 8;
}

int lf_batch_file_sha256(const char *path, char hex[65], lf_error *err)
{
    lf_sha256_ctx c;
    unsigned char buf[65536];
    size_t got;
    FILE *fp = path ? fopen(path, "rb") : NULL;
    if (!fp)
        return lf_error_set(err, LF_ENOINPUT, "%s: cannot be read", path ? path : "(null)");
    lf_sha256_init(&c);
    while ((got = fread(buf, 1, sizeof buf, fp)) > 0)
        lf_sha256_update(&c, buf, got);
    if (ferror(fp)) {
        fclose(fp);
        return lf_error_set(err, LF_ENOINPUT, "%s: read error", path);
    }
    fclose(fp);
    lf_sha256_final_hex(&c, hex);
    return LF_OK;
}

void lf_batch_row_failed(const char *name, const char *message, lf_batch_row *row)
{
    size_t j;
    memset(row, 0, sizeof *row);
    copy_str(row->name, sizeof row->name, name);
    copy_str(row->error, sizeof row->error, message);
    row->rms = row->noise = row->ratio = row->z_ratio = row->z_noise = NAN;
    for (j = 0; j < MAXP; j++)
        row->z[j] = NAN;
    row->flags = LF_BATCH_FAILED;
    snprintf(row->flag_text, sizeof row->flag_text, "the fit failed: %s", row->error);
}

static double jnum(json_t *o, const char *key)
{
    json_t *v = o ? json_object_get(o, key) : NULL;
    return json_is_number(v) ? json_number_value(v) : NAN;
}

int lf_batch_row_read(const char *name, const char *params_text, const char *diag_text,
                      const struct lf_registry *reg, lf_batch_row *row, lf_error *err)
{
    lf_paramset *ps;
    size_t j;
    if (!name || !params_text || !row)
        return lf_error_set(err, LF_EINTERNAL, "lf_batch_row_read: NULL argument");
    lf_batch_row_failed(name, "", row);
    row->flags = 0;
    row->flag_text[0] = '\0';
    if (!(ps = lf_paramset_parse_with(reg, params_text, name, err)))
        return LF_EDATA;
    if (ps->model->np > MAXP) {
        lf_paramset_free(ps);
        return lf_error_set(err, LF_EDATA, "%s: too many parameters", name);
    }
    row->ok = 1;
    copy_str(row->model, sizeof row->model, ps->model->name);
    row->np = ps->model->np;
    for (j = 0; j < row->np; j++) {
        copy_str(row->pname[j], sizeof row->pname[j], ps->model->param[j].name);
        copy_str(row->unit[j], sizeof row->unit[j], ps->model->param[j].unit);
        row->value[j] = ps->value[j];
        row->se[j] = ps->stderr_ ? ps->stderr_[j] : NAN;
        row->ci_lo[j] = ps->ci_lo ? ps->ci_lo[j] : NAN;
        row->ci_hi[j] = ps->ci_hi ? ps->ci_hi[j] : NAN;
        row->identifiable[j] = ps->identifiable ? ps->identifiable[j] : -1;
        row->fixed[j] = ps->fixed ? ps->fixed[j] : 0;
        row->positive[j] = (unsigned char)(ps->model->param[j].positive != 0);
    }
    row->n = ps->fit.present ? ps->fit.n : 0;
    row->rms = ps->fit.present ? ps->fit.rms : NAN;
    lf_paramset_free(ps);
    if (diag_text) {
        json_error_t je;
        json_t *d = json_loads(diag_text, 0, &je), *v;
        if (!d)
            return lf_error_set(err, LF_EDATA, "%s: the diagnosis: %d:%d: %s", name, je.line,
                                je.column, je.text);
        row->diagnosed = 1;
        row->noise = jnum(d, "noise_estimate");
        row->ratio = jnum(d, "rms_over_noise");
        if (!isfinite(row->rms))
            row->rms = jnum(d, "rms");
        row->adequate = json_is_true(json_object_get(d, "adequate"));
        v = json_object_get(d, "verdict");
        if (json_is_object(v)) {
            json_t *k = json_object_get(v, "kind"), *e = json_object_get(v, "effect");
            json_t *t = json_object_get(v, "text");
            copy_str(row->verdict, sizeof row->verdict, json_is_string(k) ? json_string_value(k) : "");
            copy_str(row->suggest, sizeof row->suggest, json_is_string(e) ? json_string_value(e) : "");
            copy_str(row->verdict_text, sizeof row->verdict_text,
                     json_is_string(t) ? json_string_value(t) : "");
        }
        json_decref(d);
    }
    return LF_OK;
}

/* ---- the batch's centre and spread -------------------------------------- */

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* median of v[0..n-1] (sorted in place) */
static double median_of(double *v, size_t n)
{
    qsort(v, n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* centre and robust spread of the finite x[0..n-1]; 0 when too few */
static int robust(const double *x, size_t n, size_t min_n, double *med, double *s)
{
    double *v = malloc((n ? n : 1) * sizeof *v);
    size_t k, m = 0;
    if (!v)
        return 0;
    for (k = 0; k < n; k++)
        if (isfinite(x[k]))
            v[m++] = x[k];
    if (m < min_n || m < 3) {
        free(v);
        return 0;
    }
    *med = median_of(v, m);
    for (k = 0; k < m; k++)
        v[k] = fabs(v[k] - *med);
    *s = 1.4826 * median_of(v, m);
    free(v);
    return *s > 0.0;
}

typedef struct batch_stats {
    int tested[MAXP], tested_ratio, tested_noise;
    double med[MAXP], s[MAXP], med_ratio, s_ratio, med_noise, s_noise;
} batch_stats;

/* x of parameter j of a row (log for a positive parameter), NaN when it
 * does not count (failed, fixed, not identifiable) */
static double xval(const lf_batch_row *r, size_t j, double *se_x)
{
    double v = r->value[j];
    *se_x = NAN;
    if (!r->ok || r->fixed[j] || r->identifiable[j] == 0 || !isfinite(v))
        return NAN;
    if (r->positive[j]) {
        if (!(v > 0.0))
            return NAN;
        *se_x = r->se[j] / v;
        return log(v);
    }
    *se_x = r->se[j];
    return v;
}

static int stats_of(const lf_batch_row *rows, size_t n, const lf_batch_options *o,
                    batch_stats *st, lf_error *err)
{
    const lf_batch_row *ref = NULL;
    double *x = malloc((n ? n : 1) * sizeof *x), se;
    size_t k, j, nok = 0;
    memset(st, 0, sizeof *st);
    if (!x)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    for (k = 0; k < n; k++)
        if (rows[k].ok) {
            if (!ref)
                ref = &rows[k];
            else if (strcmp(ref->model, rows[k].model) != 0) {
                free(x);
                return lf_error_set(err, LF_EUSAGE, "the batch mixes models ('%s' in %s, '%s' "
                                                    "in %s): compare devices fitted with one model",
                                    ref->model, ref->name, rows[k].model, rows[k].name);
            }
            nok++;
        }
    if (ref) {
        for (j = 0; j < ref->np; j++) {
            size_t ident = 0;
            for (k = 0; k < n; k++) {
                x[k] = xval(&rows[k], j, &se);
                if (isfinite(x[k]))
                    ident++;
            }
            /* a parameter most tests cannot pin is no yardstick */
            if (2 * ident > nok)
                st->tested[j] = robust(x, n, o->min_devices, &st->med[j], &st->s[j]);
        }
        for (k = 0; k < n; k++)
            x[k] = rows[k].ok && rows[k].ratio > 0.0 ? log(rows[k].ratio) : NAN;
        st->tested_ratio = robust(x, n, o->min_devices, &st->med_ratio, &st->s_ratio);
        for (k = 0; k < n; k++)
            x[k] = rows[k].ok && rows[k].noise > 0.0 ? log(rows[k].noise) : NAN;
        st->tested_noise = robust(x, n, o->min_devices, &st->med_noise, &st->s_noise);
    }
    free(x);
    return LF_OK;
}

static void append(char *buf, size_t size, const char *fmt, double a, double b)
{
    size_t used = strlen(buf);
    if (used + 3 >= size)
        return;
    if (used)
        used += (size_t)snprintf(buf + used, size - used, "; ");
    if (used < size)
        snprintf(buf + used, size - used, fmt, a, b);
}

int lf_batch_flag_outliers(lf_batch_row *rows, size_t n, const lf_batch_options *o_in,
                           size_t *nflagged, lf_error *err)
{
    lf_batch_options o;
    batch_stats st;
    size_t k, j, nf = 0;
    int rc;
    if (!rows && n)
        return lf_error_set(err, LF_EINTERNAL, "lf_batch_flag_outliers: NULL rows");
    if (o_in)
        o = *o_in;
    else
        lf_batch_default_options(&o);
    if ((rc = stats_of(rows, n, &o, &st, err)) != LF_OK)
        return rc;
    for (k = 0; k < n; k++) {
        lf_batch_row *r = &rows[k];
        char *t = r->flag_text;
        if (!r->ok) {
            nf++;
            continue;
        }
        r->flags = 0;
        t[0] = '\0';
        r->z_ratio = r->z_noise = NAN;
        for (j = 0; j < r->np; j++) {
            double se, x = xval(r, j, &se), d;
            r->z[j] = NAN;
            if (!st.tested[j] || !isfinite(x))
                continue;
            d = x - st.med[j];
            r->z[j] = d / st.s[j];
            if (fabs(r->z[j]) > o.z && !(fabs(d) <= o.k * se)) {
                char fmt[160];
                r->flags |= LF_BATCH_PARAM;
                if (r->positive[j])
                    snprintf(fmt, sizeof fmt, "%s %%.0f%%%% %s the batch median (z = %%.1f)",
                             r->pname[j], d > 0 ? "above" : "below");
                else
                    snprintf(fmt, sizeof fmt, "%s %%.3g %s off the batch median (z = %%.1f)",
                             r->pname[j], r->unit[j]);
                append(t, sizeof r->flag_text, fmt,
                       r->positive[j] ? 100.0 * fabs(exp(d) - 1.0) : d, r->z[j]);
            }
        }
        if (st.tested_ratio && r->ratio > 0.0) {
            r->z_ratio = (log(r->ratio) - st.med_ratio) / st.s_ratio;
            if (r->z_ratio > o.z) {
                r->flags |= LF_BATCH_FIT;
                append(t, sizeof r->flag_text,
                       "fit: rms/noise %.2f against the batch's %.2f", r->ratio,
                       exp(st.med_ratio));
            }
        }
        if (st.tested_noise && r->noise > 0.0) {
            r->z_noise = (log(r->noise) - st.med_noise) / st.s_noise;
            if (r->z_noise > o.z) {
                r->flags |= LF_BATCH_NOISE;
                append(t, sizeof r->flag_text,
                       "noise: the force channel's noise %.3g N against the batch's %.3g N",
                       r->noise, exp(st.med_noise));
            }
        }
        if (r->diagnosed && !r->adequate) {
            size_t used = strlen(t);
            r->flags |= LF_BATCH_MODEL;
            snprintf(t + used, sizeof r->flag_text - used, "%smodel: %s", used ? "; " : "",
                     r->verdict_text[0] ? r->verdict_text : r->verdict);
        }
        if (r->flags)
            nf++;
    }
    if (nflagged)
        *nflagged = nf;
    return LF_OK;
}

/* ---- the summary --------------------------------------------------------- */

static void num(FILE *fp, double v)
{
    if (isfinite(v))
        fprintf(fp, "%.17g", v);
    else
        fputs("nan", fp);
}

/* ",v0,v1,…" */
static void nums(FILE *fp, const double *v, size_t n)
{
    size_t k;
    for (k = 0; k < n; k++) {
        fputc(',', fp);
        num(fp, v[k]);
    }
}

static const double nan1 = NAN;

/* a CSV field, quoted when it needs to be */
static void field(FILE *fp, const char *s)
{
    if (strpbrk(s, ",\"\n")) {
        fputc('"', fp);
        for (; *s; s++) {
            if (*s == '"')
                fputc('"', fp);
            fputc(*s, fp);
        }
        fputc('"', fp);
    } else {
        fputs(s, fp);
    }
}

static void flag_words(unsigned f, char *buf, size_t size)
{
    static const char *const w[] = {"param", "fit", "noise", "model", "failed"};
    size_t k, used = 0;
    buf[0] = '\0';
    for (k = 0; k < 5; k++)
        if (f & (1u << k)) {
            int q = snprintf(buf + used, size - used, "%s%s", used ? "|" : "", w[k]);
            if (q < 0 || (size_t)q >= size - used)
                break;
            used += (size_t)q;
        }
}

static const lf_batch_row *first_ok(const lf_batch_row *rows, size_t n)
{
    size_t k;
    for (k = 0; k < n; k++)
        if (rows[k].ok)
            return &rows[k];
    return NULL;
}

static int stream_ok(FILE *fp, lf_error *err)
{
    if (fflush(fp) != 0 || ferror(fp))
        return lf_error_set(err, LF_ECANTCREAT, "writing the summary failed");
    return LF_OK;
}

int lf_batch_summary_csv(FILE *fp, const lf_batch_row *rows, size_t n, lf_error *err)
{
    const lf_batch_row *ref = first_ok(rows, n);
    size_t k, j, np = ref ? ref->np : 0;
    char words[64];
    if (!fp || (!rows && n))
        return lf_error_set(err, LF_EINTERNAL, "lf_batch_summary_csv: NULL argument");
    fputs("file,status,model,n", fp);
    for (j = 0; j < np; j++)
        fprintf(fp, ",%s [%s],%s_stderr,%s_ci95_lo,%s_ci95_hi,%s_identifiable,%s_z",
                ref->pname[j], ref->unit[j], ref->pname[j], ref->pname[j], ref->pname[j],
                ref->pname[j], ref->pname[j]);
    fputs(",rms [N],noise [N],rms_over_noise,rms_over_noise_z,noise_z,verdict,effect,flags,"
          "why\n",
          fp);
    for (k = 0; k < n; k++) {
        const lf_batch_row *r = &rows[k];
        field(fp, r->name);
        fprintf(fp, ",%s,", r->ok ? "ok" : "failed");
        field(fp, r->model);
        fprintf(fp, ",%zu", r->n);
        for (j = 0; j < np; j++) {
            int have = r->ok && j < r->np;
            const double v[4] = {have ? r->value[j] : NAN, have ? r->se[j] : NAN,
                                 have ? r->ci_lo[j] : NAN, have ? r->ci_hi[j] : NAN};
            nums(fp, v, 4);
            fprintf(fp, ",%s", !have || r->identifiable[j] < 0 ? "" : (r->identifiable[j] ? "yes" : "no"));
            nums(fp, have ? &r->z[j] : &nan1, 1);
        }
        {
            const double v[5] = {r->rms, r->noise, r->ratio, r->z_ratio, r->z_noise};
            nums(fp, v, 5);
        }
        fputc(',', fp);
        field(fp, r->verdict);
        fputc(',', fp);
        field(fp, r->suggest);
        flag_words(r->flags, words, sizeof words);
        fprintf(fp, ",%s,", words);
        field(fp, r->flag_text);
        fputc('\n', fp);
    }
    return stream_ok(fp, err);
}

/* the free parameters of the batch (fixed in every row: left out) */
static size_t free_params(const lf_batch_row *rows, size_t n, size_t *idx)
{
    const lf_batch_row *ref = first_ok(rows, n);
    size_t j, k, m = 0;
    if (!ref)
        return 0;
    for (j = 0; j < ref->np; j++) {
        int any = 0;
        for (k = 0; k < n; k++)
            if (rows[k].ok && !rows[k].fixed[j])
                any = 1;
        if (any)
            idx[m++] = j;
    }
    return m;
}

/* The options in force and the batch's statistics, for the summaries. */
static int summary_setup(const lf_batch_row *rows, size_t n, const lf_batch_options *o_in,
                         lf_batch_options *o, batch_stats *st, lf_error *err)
{
    if (o_in)
        *o = *o_in;
    else
        lf_batch_default_options(o);
    return stats_of(rows, n, o, st, err);
}

int lf_batch_summary_text(FILE *fp, const lf_batch_row *rows, size_t n,
                          const lf_batch_options *o_in, lf_error *err)
{
    lf_batch_options o;
    batch_stats st;
    size_t k, q, idx[MAXP], nfp, nflag = 0, nfail = 0, wname = 6;
    const lf_batch_row *ref = first_ok(rows, n);
    int rc;
    if (!fp || (!rows && n))
        return lf_error_set(err, LF_EINTERNAL, "lf_batch_summary_text: NULL argument");
    if ((rc = summary_setup(rows, n, o_in, &o, &st, err)) != LF_OK)
        return rc;
    nfp = free_params(rows, n, idx);
    for (k = 0; k < n; k++) {
        size_t l = strlen(rows[k].name);
        if (l > wname)
            wname = l > 28 ? 28 : l;
        if (rows[k].flags)
            nflag++;
        if (!rows[k].ok)
            nfail++;
    }
    fprintf(fp, "%zu device%s, model %s; value (95 %% half-width in %%) of each free "
                "parameter\n\n",
            n, n == 1 ? "" : "s", ref ? ref->model : "-");
    fprintf(fp, "%-*s", (int)wname, "device");
    for (q = 0; q < nfp; q++)
        fprintf(fp, " %13s", ref->pname[idx[q]]);
    fprintf(fp, " %8s %6s  %-10s %s\n", "rms [N]", "ratio", "verdict", "flags");
    for (k = 0; k < n; k++) {
        const lf_batch_row *r = &rows[k];
        char words[64];
        fprintf(fp, "%-*.*s", (int)wname, (int)wname, r->name);
        if (!r->ok) {
            fprintf(fp, "  failed: %s\n", r->error);
            continue;
        }
        for (q = 0; q < nfp; q++) {
            size_t j = idx[q];
            double hw = 0.5 * (r->ci_hi[j] - r->ci_lo[j]), pct = 100.0 * hw / fabs(r->value[j]);
            char cell[32];
            if (r->fixed[j])
                snprintf(cell, sizeof cell, "%.4g fixed", r->value[j]);
            else if (isfinite(pct) && pct < 1000.0)
                snprintf(cell, sizeof cell, "%.4g(%.*f)%s", r->value[j],
                         pct < 1 ? 2 : (pct < 10 ? 1 : 0), pct, r->identifiable[j] == 0 ? "?" : "");
            else
                snprintf(cell, sizeof cell, "%.4g%s", r->value[j],
                         r->identifiable[j] == 0 ? "?" : "");
            fprintf(fp, " %13s", cell);
        }
        flag_words(r->flags, words, sizeof words);
        fprintf(fp, " %8.4g %6.3f  %-10s %s\n", r->rms, r->ratio, r->verdict[0] ? r->verdict : "-",
                words[0] ? words : "-");
    }
    fputs("\n(? : not identifiable in that test; ratio: rms over the model-free noise "
          "estimate)\n",
          fp);
    if (ref) {
        fputs("\nthe batch (median, robust spread 1.4826*MAD):\n", fp);
        for (q = 0; q < nfp; q++) {
            size_t j = idx[q];
            if (!st.tested[j])
                fprintf(fp, "  %-14s not used (identifiable in too few tests, or too few "
                            "devices)\n",
                        ref->pname[j]);
            else if (ref->positive[j])
                fprintf(fp, "  %-14s %.5g %s, spread %.2f %%\n", ref->pname[j], exp(st.med[j]),
                        ref->unit[j], 100.0 * (exp(st.s[j]) - 1.0));
            else
                fprintf(fp, "  %-14s %.5g %s, spread %.3g %s\n", ref->pname[j], st.med[j],
                        ref->unit[j], st.s[j], ref->unit[j]);
        }
        if (st.tested_ratio)
            fprintf(fp, "  %-14s %.3f, spread %.2f %%\n", "rms/noise", exp(st.med_ratio),
                    100.0 * (exp(st.s_ratio) - 1.0));
        if (st.tested_noise)
            fprintf(fp, "  %-14s %.4g N, spread %.2f %%\n", "noise", exp(st.med_noise),
                    100.0 * (exp(st.s_noise) - 1.0));
        fprintf(fp, "a device stands out beyond %g spreads from the median and %g of its own "
                    "standard errors\n",
                o.z, o.k);
    }
    if (nflag) {
        fprintf(fp, "\n%zu device%s flagged:\n", nflag, nflag == 1 ? "" : "s");
        for (k = 0; k < n; k++)
            if (rows[k].flags)
                fprintf(fp, "  %s: %s\n", rows[k].name, rows[k].flag_text);
    } else {
        fputs("\nno device stands out from the batch\n", fp);
    }
    if (nfail)
        fprintf(fp, "%zu test%s could not be fitted\n", nfail, nfail == 1 ? "" : "s");
    return stream_ok(fp, err);
}

static json_t *jn(double v) { return isfinite(v) ? json_real(v) : json_null(); }

int lf_batch_summary_json(FILE *fp, const lf_batch_row *rows, size_t n,
                          const lf_batch_options *o_in, lf_error *err)
{
    lf_batch_options o;
    batch_stats st;
    const lf_batch_row *ref = first_ok(rows, n);
    json_t *root, *arr, *batch, *opt;
    size_t k, j, nflag = 0;
    char *text;
    int rc;
    if (!fp || (!rows && n))
        return lf_error_set(err, LF_EINTERNAL, "lf_batch_summary_json: NULL argument");
    if ((rc = summary_setup(rows, n, o_in, &o, &st, err)) != LF_OK)
        return rc;
    root = json_object();
    arr = json_array();
    batch = json_object();
    opt = json_object();
    json_object_set_new(opt, "z", json_real(o.z));
    json_object_set_new(opt, "k", json_real(o.k));
    json_object_set_new(opt, "min_devices", json_integer((json_int_t)o.min_devices));
    for (j = 0; ref && j < ref->np; j++)
        if (st.tested[j]) {
            json_t *b = json_object();
            json_object_set_new(b, "median", json_real(ref->positive[j] ? exp(st.med[j]) : st.med[j]));
            json_object_set_new(b, "spread", json_real(st.s[j]));
            json_object_set_new(b, "log", json_boolean(ref->positive[j]));
            json_object_set_new(batch, ref->pname[j], b);
        }
    for (k = 0; k < n; k++) {
        const lf_batch_row *r = &rows[k];
        json_t *row = json_object(), *pars = json_object(), *flags = json_array();
        static const char *const w[] = {"param", "fit", "noise", "model", "failed"};
        size_t b;
        if (r->flags)
            nflag++;
        json_object_set_new(row, "file", json_string(r->name));
        json_object_set_new(row, "ok", json_boolean(r->ok));
        if (!r->ok)
            json_object_set_new(row, "error", json_string(r->error));
        json_object_set_new(row, "model", json_string(r->model));
        json_object_set_new(row, "n", json_integer((json_int_t)r->n));
        for (j = 0; r->ok && j < r->np; j++) {
            json_t *p = json_object(), *ci = json_array();
            json_object_set_new(p, "value", jn(r->value[j]));
            json_object_set_new(p, "stderr", jn(r->se[j]));
            json_array_append_new(ci, jn(r->ci_lo[j]));
            json_array_append_new(ci, jn(r->ci_hi[j]));
            json_object_set_new(p, "ci95", ci);
            json_object_set_new(p, "identifiable", r->identifiable[j] < 0 ? json_null()
                                                                          : json_boolean(r->identifiable[j]));
            json_object_set_new(p, "fixed", json_boolean(r->fixed[j]));
            json_object_set_new(p, "z", jn(r->z[j]));
            json_object_set_new(pars, r->pname[j], p);
        }
        json_object_set_new(row, "parameters", pars);
        json_object_set_new(row, "rms", jn(r->rms));
        json_object_set_new(row, "noise", jn(r->noise));
        json_object_set_new(row, "rms_over_noise", jn(r->ratio));
        json_object_set_new(row, "verdict", r->verdict[0] ? json_string(r->verdict) : json_null());
        json_object_set_new(row, "effect", r->suggest[0] ? json_string(r->suggest) : json_null());
        for (b = 0; b < 5; b++)
            if (r->flags & (1u << b))
                json_array_append_new(flags, json_string(w[b]));
        json_object_set_new(row, "flags", flags);
        json_object_set_new(row, "why", json_string(r->flag_text));
        json_array_append_new(arr, row);
    }
    json_object_set_new(root, "devices", json_integer((json_int_t)n));
    json_object_set_new(root, "flagged", json_integer((json_int_t)nflag));
    json_object_set_new(root, "options", opt);
    json_object_set_new(root, "batch", batch);
    json_object_set_new(root, "rows", arr);
    text = json_dumps(root, JSON_REAL_PRECISION(17));
    json_decref(root);
    if (!text)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    fprintf(fp, "%s\n", text);
    free(text);
    return stream_ok(fp, err);
}

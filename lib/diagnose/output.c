/* lugrefit — the diagnosis as JSON (jansson) and as an engineer's note. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/priv.h"

/* ---- JSON ------------------------------------------------------------------ */

static json_t *num(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *str_or_null(const char *s)
{
    return s ? json_string(s) : json_null();
}

/* Sets key to value; returns 0, or -1 when value is NULL (out of memory). */
static int put(json_t *o, const char *key, json_t *value)
{
    if (!value)
        return -1;
    return json_object_set_new(o, key, value) == 0 ? 0 : -1;
}

static json_t *candidate_json(const lf_diagnosis *d, const lf_diag_candidate *c)
{
    json_t *o = json_object(), *par = json_object(), *ind = json_array();
    size_t j;
    int bad = !o || !par || !ind;
    if (bad) {
        json_decref(o);
        json_decref(par);
        json_decref(ind);
        return NULL;
    }
    bad |= put(o, "effect", json_string(c->effect));
    bad |= put(o, "statistic", num(c->statistic));
    bad |= put(o, "p_value", num(c->p_value));
    bad |= put(o, "significant", json_boolean(c->significant));
    bad |= put(o, "predicted_rms", num(c->predicted_rms));
    bad |= put(o, "explanation", str_or_null(c->explanation));
    bad |= put(o, "k", json_integer((json_int_t)c->k));
    bad |= put(o, "model", json_string(c->model));
    bad |= put(o, "test", json_string(c->refit ? "likelihood-ratio" : "score"));
    bad |= put(o, "df", num(c->df));
    bad |= put(o, "material", json_boolean(c->material));
    bad |= put(o, "score", num(c->score));
    bad |= put(o, "score_p", num(c->score_p));
    bad |= put(o, "delta_aic", num(c->delta_aic));
    bad |= put(o, "delta_bic", num(c->delta_bic));
    if (c->error)
        bad |= put(o, "refit_failed", json_true());
    bad |= put(o, "ambiguous", json_boolean(c->ambiguous));
    if (c->note[0])
        bad |= put(o, "note", json_string(c->note));
    for (j = 0; j < c->k && c->type; j++) {
        json_t *pv = json_object();
        if (!pv) {
            bad = 1;
            break;
        }
        bad |= put(pv, "value", num(c->value[j]));
        bad |= put(pv, "unit", json_string(c->type->param[j].unit));
        bad |= put(par, c->type->param[j].name, pv);
    }
    bad |= put(o, "parameters", par);
    for (j = 0; j < c->nindist; j++)
        bad |= json_array_append_new(ind, json_string(d->cand[c->indist[j]].effect)) != 0;
    bad |= put(o, "indistinguishable_from", ind);
    if (c->nindist) {
        size_t p;
        for (p = 0; p < d->npair; p++)
            if (&d->cand[d->pair[p].a] == c || &d->cand[d->pair[p].b] == c) {
                bad |= put(o, "separate", json_string(d->pair[p].separate));
                break;
            }
    }
    if (bad) {
        json_decref(o);
        return NULL;
    }
    return o;
}

static void command_for(const lf_diagnosis *d, const char *data, char *buf, size_t size)
{
    const char *path = data ? data : (d->source ? d->source : "DATA.csv");
    if (d->verdict == LF_DIAG_ADD_EFFECT && d->suggest)
        snprintf(buf, size, "lugrefit fit %s --model %s+%s", path, d->model, d->suggest);
    else if (d->verdict == LF_DIAG_REFIT)
        snprintf(buf, size, "lugrefit fit %s --model %s", path, d->model);
    else if (d->verdict == LF_DIAG_ADEQUATE && d->between_explains)
        snprintf(buf, size, "lugrefit fit %s --model %s --between %s", path, d->model,
                 d->between_alt);
    else if (d->verdict == LF_DIAG_FIX_DATA)
        snprintf(buf, size, "lugrefit diagnose %s --params FIT.json --smooth auto", path);
    else
        buf[0] = '\0';
}

char *lf_diagnosis_json(const lf_diagnosis *d, lf_error *err)
{
    json_t *root = NULL, *arr, *o;
    size_t k;
    int bad = 0;
    char *s = NULL, cmd[1024];
    if (!d) {
        lf_error_set(err, LF_EINTERNAL, "lf_diagnosis_json: NULL argument");
        return NULL;
    }
    if (!(root = json_object()))
        goto oom;
    bad |= put(root, "source", str_or_null(d->source));
    bad |= put(root, "model", json_string(d->model));
    bad |= put(root, "n", json_integer((json_int_t)d->n));
    bad |= put(root, "rms", num(d->rms));
    bad |= put(root, "noise_estimate", num(d->noise_estimate));
    bad |= put(root, "rms_over_noise", num(d->rms_over_noise));
    bad |= put(root, "adequate", json_boolean(d->adequate));

    if (!(arr = json_array()))
        goto oom;
    for (k = 0; k < d->nregime; k++) {
        const lf_diag_regime *g = &d->regime[k];
        if (!(o = json_object())) {
            json_decref(arr);
            goto oom;
        }
        bad |= put(o, "name", json_string(g->name));
        bad |= put(o, "n", json_integer((json_int_t)g->n));
        bad |= put(o, "rms", num(g->rms));
        bad |= put(o, "group", json_string(g->group));
        bad |= put(o, "mean", num(g->mean));
        if (isfinite(g->lo)) {
            bad |= put(o, "lo", num(g->lo));
            bad |= put(o, "hi", num(g->hi));
            bad |= put(o, "unit", json_string(strcmp(g->group, "time") == 0 ? "s" : "m"));
        }
        bad |= json_array_append_new(arr, o) != 0;
    }
    bad |= put(root, "regimes", arr);

    if (!(arr = json_array()))
        goto oom;
    for (k = 0; k < d->ncand; k++) {
        json_t *c = candidate_json(d, &d->cand[k]);
        if (!c) {
            json_decref(arr);
            goto oom;
        }
        bad |= json_array_append_new(arr, c) != 0;
    }
    bad |= put(root, "candidates", arr);

    if (!(arr = json_array()))
        goto oom;
    for (k = 0; k < d->ndata; k++) {
        const lf_diag_finding *f = &d->data[k];
        if (!(o = json_object())) {
            json_decref(arr);
            goto oom;
        }
        bad |= put(o, "kind", json_string(f->kind));
        bad |= put(o, "severity", json_string(lf_diag_severity_name(f->severity)));
        bad |= put(o, "message", json_string(f->message));
        bad |= put(o, "action", json_string(f->action));
        bad |= put(o, "value", num(f->value));
        bad |= json_array_append_new(arr, o) != 0;
    }
    bad |= put(root, "data", arr);

    /* extras */
    if (!(o = json_object()))
        goto oom;
    bad |= put(o, "rms", num(d->base_rms));
    bad |= put(o, "ssr", num(d->base_ssr));
    bad |= put(o, "k", json_integer((json_int_t)d->base_k));
    bad |= put(o, "refitted", json_boolean(d->base_refitted));
    bad |= put(root, "base", o);

    if (isfinite(d->transducer_floor)) {
        if (!(o = json_object()))
            goto oom;
        bad |= put(o, "stroke_force_error", num(d->stroke_force_error));
        bad |= put(o, "stroke_force_error_hi", num(d->stroke_force_error_hi));
        bad |= put(o, "floor", num(d->transducer_floor));
        bad |= put(o, "rms_over_floor", num(d->rms_over_floor));
        bad |= put(root, "transducer_floor", o);
    }
    if (!(o = json_object()))
        goto oom;
    bad |= put(o, "model", json_string(d->between));
    bad |= put(o, "alternative", json_string(d->between_alt));
    bad |= put(o, "alternative_rms", num(d->between_alt_rms));
    bad |= put(o, "explains", json_boolean(d->between_explains));
    bad |= put(root, "between", o);

    if (!(o = json_object()))
        goto oom;
    bad |= put(o, "name", d->worst < d->nregime ? json_string(d->regime[d->worst].name)
                                                : json_null());
    bad |= put(o, "text", json_string(d->worst_text));
    bad |= put(root, "worst_regime", o);

    if (!(o = json_object()))
        goto oom;
    bad |= put(o, "lag1", num(d->lag1));
    bad |= put(o, "ljung_box", num(d->ljung_box));
    bad |= put(o, "lags", json_integer((json_int_t)d->lags));
    bad |= put(o, "p_value", num(d->ljung_box_p));
    bad |= put(o, "white", json_boolean(d->white));
    bad |= put(root, "whiteness", o);

    if (!(arr = json_array()))
        goto oom;
    for (k = 0; k < LF_DIAG_NCORR; k++) {
        if (!d->corr[k].name)
            continue;
        if (!(o = json_object())) {
            json_decref(arr);
            goto oom;
        }
        bad |= put(o, "with", json_string(d->corr[k].name));
        bad |= put(o, "r", num(d->corr[k].r));
        bad |= put(o, "n", json_integer((json_int_t)d->corr[k].n));
        bad |= put(o, "notable", json_boolean(d->corr[k].notable));
        bad |= json_array_append_new(arr, o) != 0;
    }
    bad |= put(root, "correlations", arr);

    if (!(arr = json_array()))
        goto oom;
    for (k = 0; k < d->npair; k++) {
        const lf_diag_pair *p = &d->pair[k];
        if (!(o = json_object())) {
            json_decref(arr);
            goto oom;
        }
        bad |= put(o, "a", json_string(d->cand[p->a].effect));
        bad |= put(o, "b", json_string(d->cand[p->b].effect));
        bad |= put(o, "cosine", num(p->cosine));
        bad |= put(o, "gain_ratio", num(p->gain_ratio));
        bad |= put(o, "delta_bic", num(p->delta_bic));
        bad |= put(o, "differ_most", json_string(p->where));
        bad |= put(o, "separate", json_string(p->separate));
        bad |= json_array_append_new(arr, o) != 0;
    }
    bad |= put(root, "indistinguishable", arr);

    if (!(o = json_object()))
        goto oom;
    command_for(d, NULL, cmd, sizeof cmd);
    bad |= put(o, "kind", json_string(lf_diag_verdict_name(d->verdict)));
    bad |= put(o, "effect", str_or_null(d->suggest));
    bad |= put(o, "text", json_string(d->verdict_text));
    bad |= put(o, "command", cmd[0] ? json_string(cmd) : json_null());
    bad |= put(root, "verdict", o);

    if (!(o = json_object()))
        goto oom;
    bad |= put(o, "alpha", num(d->opt.alpha));
    bad |= put(o, "alpha_per_candidate",
               num(d->ntested ? d->opt.alpha / (double)d->ntested : d->opt.alpha));
    bad |= put(o, "candidates_tested", json_integer((json_int_t)d->ntested));
    bad |= put(o, "material_fraction", num(d->opt.material_fraction));
    bad |= put(o, "adequate_ratio", num(d->opt.adequate_ratio));
    bad |= put(o, "indistinct_corr", num(d->opt.indistinct_corr));
    bad |= put(o, "indistinct_gain", num(d->opt.indistinct_gain));
    bad |= put(o, "ranking", json_string("delta_bic"));
    bad |= put(root, "thresholds", o);

    bad |= put(root, "seconds", num(d->seconds));
    if (!(o = json_object()))
        goto oom;
    bad |= put(o, "screen", num(d->seconds_screen));
    bad |= put(o, "refit", num(d->seconds_refit));
    bad |= put(root, "timing", o);
    if (bad)
        goto oom;
    s = json_dumps(root, JSON_REAL_PRECISION(10));
    json_decref(root);
    if (!s)
        lf_error_set(err, LF_EINTERNAL, "out of memory");
    return s;
oom:
    json_decref(root);
    lf_error_set(err, LF_EINTERNAL, "out of memory while writing the diagnosis");
    return NULL;
}

int lf_diagnosis_write_json(FILE *fp, const lf_diagnosis *d, lf_error *err)
{
    char *s;
    if (!fp || !d)
        return lf_error_set(err, LF_EINTERNAL, "lf_diagnosis_write_json: NULL argument");
    if (!(s = lf_diagnosis_json(d, err)))
        return LF_EINTERNAL;
    fputs(s, fp);
    fputc('\n', fp);
    free(s);
    if (fflush(fp) != 0 || ferror(fp))
        return lf_error_set(err, LF_ECANTCREAT, "cannot write the diagnosis");
    return LF_OK;
}

/* ---- text ------------------------------------------------------------------- */

/* Wraps text at width columns, every line indented by ind spaces. */
static void wrap(FILE *fp, const char *text, int ind, int width)
{
    const char *s = text;
    while (*s) {
        int col = ind, first = 1;
        fprintf(fp, "%*s", ind, "");
        while (*s) {
            size_t w = strcspn(s, " ");
            if (!first && col + 1 + (int)w > width)
                break;
            if (!first) {
                fputc(' ', fp);
                col++;
            }
            fwrite(s, 1, w, fp);
            col += (int)w;
            first = 0;
            s += w;
            while (*s == ' ')
                s++;
        }
        fputc('\n', fp);
    }
}

static void fmt_p(char *buf, size_t size, double p)
{
    if (!isfinite(p))
        snprintf(buf, size, "-");
    else if (p < 1e-300)
        snprintf(buf, size, "<1e-300");
    else if (p < 1e-3)
        snprintf(buf, size, "%.1e", p);
    else
        snprintf(buf, size, "%.3f", p);
}

int lf_diagnosis_write_text(FILE *fp, const lf_diagnosis *d, const char *data_path,
                            lf_error *err)
{
    size_t k, j;
    char cmd[1024], pbuf[32];
    const char *src = data_path ? data_path : (d && d->source ? d->source : "the data");
    if (!fp || !d)
        return lf_error_set(err, LF_EINTERNAL, "lf_diagnosis_write_text: NULL argument");

    fprintf(fp, "Diagnosis of %s on %s (%zu samples)\n\n", d->model, src, d->n);

    fprintf(fp, "The data, before the model\n");
    if (!d->ndata)
        fprintf(fp, "  Nothing wrong shows without the model: no clipping, gaps, chattering "
                    "velocity,\n  offset at rest or drift of the force zero.\n");
    for (k = 0; k < d->ndata; k++) {
        const lf_diag_finding *f = &d->data[k];
        char head[96];
        snprintf(head, sizeof head, "[%s] %s:", lf_diag_severity_name(f->severity), f->kind);
        fprintf(fp, "  %s\n", head);
        wrap(fp, f->message, 4, 88);
        if (f->action[0] && strcmp(f->action, "none") != 0) {
            char act[600];
            snprintf(act, sizeof act, "-> %s", f->action);
            wrap(fp, act, 4, 88);
        }
    }

    fprintf(fp, "\nNoise floor\n");
    fprintf(fp, "  force noise     %.4g N (model-free: fourth differences of the measured "
                "force)\n",
            d->noise_estimate);
    fprintf(fp, "  rms residual    %.4g N  ->  rms/noise %.3f (the floor: below %.2f)\n",
            d->rms, d->rms_over_noise, d->opt.adequate_ratio);
    if (isfinite(d->transducer_floor))
        fprintf(fp, "  transducer      %.4g N = sqrt(noise^2 + %.4g^2): what the smoothed "
                    "stroke's\n                  quantisation leaves in the model force "
                    "->  rms/floor %.3f\n",
                d->transducer_floor, d->stroke_force_error_hi, d->rms_over_floor);
    if (d->base_refitted)
        fprintf(fp, "  refitted        %.4g N: these parameters are not the best fit of %s to "
                    "these data\n",
                d->base_rms, d->model);
    if (isfinite(d->between_alt_rms))
        fprintf(fp, "  between samples %.4g N refitted with a %s stroke between samples "
                    "(this replay: %s)%s\n",
                d->between_alt_rms, d->between_alt, d->between,
                d->between_explains ? ": at the floor" : "");

    fprintf(fp, "\nWhere it fails\n");
    wrap(fp, d->worst_text, 2, 88);
    fprintf(fp, "  %-16s %7s %11s %11s\n", "regime", "n", "rms [N]", "mean [N]");
    for (k = 0; k < d->nregime; k++) {
        const lf_diag_regime *g = &d->regime[k];
        fprintf(fp, "  %-16s %7zu %11.4g %+11.4g%s", g->name, g->n, g->rms, g->mean,
                k == d->worst ? "  <- worst" : "");
        if (strcmp(g->group, "stroke") == 0)
            fprintf(fp, "%s(%.3g..%.3g mm)", k == d->worst ? " " : "  ", 1e3 * g->lo,
                    1e3 * g->hi);
        fputc('\n', fp);
    }

    fprintf(fp, "\nThe residual itself\n");
    fmt_p(pbuf, sizeof pbuf, d->ljung_box_p);
    fprintf(fp, "  lag-1 autocorrelation %+.3f; Ljung-Box Q(%zu) = %.4g, p = %s: %s\n", d->lag1,
            d->lags, d->ljung_box, pbuf,
            d->white ? "consistent with white noise"
                     : "not white (something systematic is left)");
    fprintf(fp, "  correlation of the residual with");
    for (k = 0; k < 5; k++)
        fprintf(fp, "%s %s %+.3f%s", k ? "," : "", d->corr[k].name, d->corr[k].r,
                d->corr[k].notable ? "*" : "");
    fprintf(fp, "\n  of the friction level it misses (sign(v)*residual, sliding) with");
    for (k = 5; k < LF_DIAG_NCORR; k++)
        fprintf(fp, "%s %s %+.3f%s", k > 5 ? "," : "", d->corr[k].name + 6, d->corr[k].r,
                d->corr[k].notable ? "*" : "");
    fprintf(fp, "\n  (* notable: |r| > max(0.1, 3/sqrt(n)))\n");
    {
        /* the strongest notable one, in words */
        static const char *const what[LF_DIAG_NCORR] = {
            "the velocity", "the stroke position", "time", "the dissipated energy",
            "the speed", "the stroke position", "time", "the dissipated energy"};
        size_t best = LF_DIAG_NCORR;
        for (k = 0; k < LF_DIAG_NCORR; k++)
            if (d->corr[k].notable &&
                (best == LF_DIAG_NCORR || fabs(d->corr[k].r) > fabs(d->corr[best].r)))
                best = k;
        if (best < LF_DIAG_NCORR) {
            char line[256];
            if (best >= 5)
                snprintf(line, sizeof line,
                         "The friction level the model misses %s with %s (r = %+.2f).",
                         d->corr[best].r > 0 ? "rises" : "falls", what[best], d->corr[best].r);
            else
                snprintf(line, sizeof line, "The residual %s with %s (r = %+.2f).",
                         d->corr[best].r > 0 ? "rises" : "falls", what[best], d->corr[best].r);
            wrap(fp, line, 2, 88);
        }
    }

    fprintf(fp, "\nWhich effect is missing\n");
    if (!d->ncand)
        fprintf(fp, "  No candidate to test (the model already has every effect asked "
                    "for).\n");
    else {
        char thr[32];
        fmt_p(thr, sizeof thr, d->opt.alpha / (double)(d->ntested ? d->ntested : 1));
        fprintf(fp,
                "  %zu effects tested as extensions of %s: a score test at the null for all,\n"
                "  a likelihood-ratio test n*ln(SSR0/SSR1) against chi2(k) with a refit for the\n"
                "  most promising; significant at p < %s (%.3g over %zu); material when the\n"
                "  rms falls by at least %.0f %% of the noise; ranked by delta BIC.\n\n",
                d->ntested, d->model, thr, d->opt.alpha, d->ntested,
                100.0 * d->opt.material_fraction);
        fprintf(fp, "  %2s %-18s %2s %5s %11s %9s %10s %10s  %s\n", "#", "effect", "k", "test",
                "statistic", "p", "dBIC", "rms [N]", "verdict");
        for (k = 0; k < d->ncand; k++) {
            const lf_diag_candidate *c = &d->cand[k];
            const char *v = c->significant && c->material
                                ? "significant, material"
                                : (c->significant && c->ambiguous
                                       ? "significant, ambiguous"
                                       : (c->significant && c->note[0]
                                              ? "significant, below the floor"
                                              : (c->significant ? "significant, not material"
                                                                : "-")));
            fmt_p(pbuf, sizeof pbuf, c->p_value);
            fprintf(fp, "  %2zu %-18s %2zu %5s %11.4g %9s %10.4g %10.5g  %s\n", k + 1,
                    c->effect, c->k, c->refit ? "LR" : "score", c->statistic, pbuf,
                    c->delta_bic, c->predicted_rms, v);
            if (c->significant || k < 3) {
                if (c->explanation)
                    wrap(fp, c->explanation, 8, 88);
                if (c->k && c->type) {
                    char line[512];
                    size_t l = 0;
                    l += (size_t)snprintf(line, sizeof line, "%s ",
                                          c->refit ? "fitted:" : "estimated:");
                    for (j = 0; j < c->k && l + 2 < sizeof line; j++)
                        l += (size_t)snprintf(
                            line + l, sizeof line - l, "%s%s = %.4g%s%s", j ? ", " : "",
                            c->type->param[j].name, c->value[j],
                            strcmp(c->type->param[j].unit, "1") ? " " : "",
                            strcmp(c->type->param[j].unit, "1") ? c->type->param[j].unit : "");
                    wrap(fp, line, 8, 88);
                }
                if (c->note[0]) {
                    char line[600];
                    snprintf(line, sizeof line, "not counted: %s", c->note);
                    wrap(fp, line, 8, 88);
                }
                if (c->nindist) {
                    char line[256];
                    size_t l = (size_t)snprintf(line, sizeof line, "indistinguishable from ");
                    for (j = 0; j < c->nindist && l + 2 < sizeof line; j++)
                        l += (size_t)snprintf(line + l, sizeof line - l, "%s%s", j ? ", " : "",
                                              d->cand[c->indist[j]].effect);
                    wrap(fp, line, 8, 88);
                }
            }
        }
    }
    if (d->npair) {
        fprintf(fp, "\nCandidates this test cannot tell apart\n");
        for (k = 0; k < d->npair; k++) {
            const lf_diag_pair *p = &d->pair[k];
            fprintf(fp, "  %s and %s: cosine %.3f of their force changes, SSR reductions "
                        "within %.0f %%, delta BIC %.3g\n",
                    d->cand[p->a].effect, d->cand[p->b].effect, p->cosine,
                    100.0 * (1.0 - p->gain_ratio), p->delta_bic);
            wrap(fp, p->separate, 4, 88);
        }
    }

    fprintf(fp, "\n(%.3g s: screening %.3g s, refits %.3g s)\n\n", d->seconds, d->seconds_screen,
            d->seconds_refit);
    command_for(d, data_path, cmd, sizeof cmd);
    switch (d->verdict) {
    case LF_DIAG_ADEQUATE:
        if (d->between_explains) {
            fprintf(fp, "%s\n", d->verdict_text);
            fprintf(fp, "refit: %s\n", cmd);
        } else if (isfinite(d->rms_over_floor))
            fprintf(fp, "adequate: the residual is at the floor this transducer allows; "
                        "nothing to add\n");
        else
            fprintf(fp, "adequate: the residual is at the noise floor; nothing to add\n");
        break;
    case LF_DIAG_ADD_EFFECT:
        fprintf(fp, "%s\n", d->verdict_text);
        fprintf(fp, "add %s: %s\n", d->suggest, cmd);
        break;
    case LF_DIAG_REFIT:
        fprintf(fp, "%s\n", d->verdict_text);
        fprintf(fp, "refit: %s\n", cmd);
        break;
    default:
        fprintf(fp, "%s\n", d->verdict_text);
        break;
    }
    if (fflush(fp) != 0 || ferror(fp))
        return lf_error_set(err, LF_ECANTCREAT, "cannot write the diagnosis");
    return LF_OK;
}

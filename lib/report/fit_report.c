/* lugrefit — what a fit found: the Markdown report (`fit --report`), the
 * figures (`fit --plots`) and the side-by-side comparison (`compare`).
 *
 * The residual surfaces of the report and the figures are the thesis's
 * §4.2–4.5 study (SSR against sigma0, sigma1, sigma2 and over Fs × vs)
 * redone around the fitted values with lf_scan; the ranges are documented
 * in report.h.  Several histories of one fit share the parameters, so
 * their SSR grids are summed.
 */
#include "report/priv.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "report/pl.h"

#include "lugrefit/atomic.h"
#include "lugrefit/fit.h"
#include "lugrefit/params.h"
#include "lugrefit/replay.h"
#include "lugrefit/scan.h"

#define N_PER_KIP 4448.2216152605
#define NSURF 4
#define SURF_N1D 31
#define SURF_N2D 25

/* ------------------------------------------------------------ helpers */

static const char *base_name(const char *path)
{
    const char *s;
    if (!path)
        return "";
    s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* Markdown text inside a table cell or a sentence: '|' escaped, newlines
 * flattened. */
static void md_text(FILE *fp, const char *s)
{
    for (; s && *s; s++) {
        if (*s == '|')
            fputs("\\|", fp);
        else if (*s == '\n' || *s == '\r')
            fputc(' ', fp);
        else
            fputc(*s, fp);
    }
}

/* An inline code span holding s (backticks in s are replaced). */
static void md_code(FILE *fp, const char *s)
{
    fputc('`', fp);
    for (; s && *s; s++)
        fputc(*s == '`' ? '\'' : (*s == '|' ? '/' : *s), fp);
    fputc('`', fp);
}

/* "%.*g" or an en dash for a non-finite value. */
static void fmt_g(char *buf, size_t size, int prec, double v)
{
    if (isfinite(v))
        snprintf(buf, size, "%.*g", prec, v);
    else
        snprintf(buf, size, "–");
}

static void json_str(FILE *fp, const char *s)
{
    fputc('"', fp);
    for (; s && *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            fprintf(fp, "\\%c", c);
        else if (c == '\n')
            fputs("\\n", fp);
        else if (c == '\t')
            fputs("\\t", fp);
        else if (c < 0x20)
            fprintf(fp, "\\u%04x", c);
        else
            fputc(c, fp);
    }
    fputc('"', fp);
}

static void json_num(FILE *fp, double v)
{
    char buf[40];
    if (!isfinite(v)) {
        fputs("null", fp);
        return;
    }
    rp_num_exact(buf, sizeof buf, v);
    fputs(buf, fp);
}

static double max_abs_v(const lf_history *const *h, size_t nh)
{
    size_t f, i;
    double m = 0.0;
    for (f = 0; f < nh; f++)
        for (i = 0; i < h[f]->n; i++)
            if ((!h[f]->mask || h[f]->mask[i]) && isfinite(h[f]->v[i]) && fabs(h[f]->v[i]) > m)
                m = fabs(h[f]->v[i]);
    return m;
}

/* The force-noise level of several files together: rms of the per-file
 * estimates weighted by their sample counts (NaN when none is known). */
static double combined_noise(const lf_history *const *h, size_t nh)
{
    size_t f, nn = 0;
    double s = 0.0;
    for (f = 0; f < nh; f++) {
        double e = lf_force_noise_estimate(h[f]);
        if (isfinite(e)) {
            s += e * e * (double)h[f]->n;
            nn += h[f]->n;
        }
    }
    return nn ? sqrt(s / (double)nn) : NAN;
}

static int check_fit_args(const lf_fit_result *r, const lf_history *const *h, size_t nh,
                          const char *fn, lf_error *err)
{
    size_t f;
    if (!r || !r->params || !r->params->model || !r->params->value || !h || nh == 0)
        return lf_error_set(err, LF_EINTERNAL, "%s: NULL or empty argument", fn);
    if (r->params->model->np < LF_P_NBASE)
        return lf_error_set(err, LF_EINTERNAL, "%s: not a LuGre-family model", fn);
    for (f = 0; f < nh; f++) {
        if (!h[f])
            return lf_error_set(err, LF_EINTERNAL, "%s: history %zu is NULL", fn, f + 1);
        if (!h[f]->f)
            return lf_error_set(err, LF_EDATA, "%s: the history has no measured force",
                                h[f]->source ? h[f]->source : "data");
        if (h[f]->n < 2)
            return lf_error_set(err, LF_EDATA, "%s: fewer than 2 samples",
                                h[f]->source ? h[f]->source : "data");
    }
    return LF_OK;
}

/* ------------------------------------------------------------ surfaces */

static const char *const SURF_KEY[NSURF] = {"sigma0", "sigma1", "sigma2", "Fs-vs"};

/* The axes of surface `which` around the fitted values (see report.h). */
static size_t surface_axes(const lf_fit_result *r, const lf_history *const *h, size_t nh,
                           size_t which, lf_scan_axis *ax)
{
    const double *p = r->params->value;
    memset(ax, 0, 2 * sizeof *ax);
    switch (which) {
    case 0:
        snprintf(ax[0].name, sizeof ax[0].name, "sigma0");
        ax[0].lo = 0.1 * p[LF_P_SIGMA0];
        ax[0].hi = 10.0 * p[LF_P_SIGMA0];
        ax[0].n = SURF_N1D;
        ax[0].log = 1;
        return 1;
    case 1: {
        double c = fmax(p[LF_P_SIGMA1], 1e-4 * p[LF_P_SIGMA0]);
        if (!(c > 0.0))
            c = r->params->model->param[LF_P_SIGMA1].typical;
        snprintf(ax[0].name, sizeof ax[0].name, "sigma1");
        ax[0].lo = 1e-2 * c;
        ax[0].hi = 1e2 * c;
        ax[0].n = SURF_N1D;
        ax[0].log = 1;
        return 1;
    }
    case 2: {
        double vmax = max_abs_v(h, nh);
        double c = p[LF_P_SIGMA2];
        if (vmax > 0.0)
            c = fmax(c, 0.01 * p[LF_P_FC] / vmax);
        if (!(c > 0.0))
            c = r->params->model->param[LF_P_SIGMA2].typical;
        snprintf(ax[0].name, sizeof ax[0].name, "sigma2");
        ax[0].lo = 0.0;
        ax[0].hi = 3.0 * c;
        ax[0].n = SURF_N1D;
        ax[0].log = 0;
        return 1;
    }
    default:
        snprintf(ax[0].name, sizeof ax[0].name, "Fs");
        ax[0].lo = 0.7 * p[LF_P_FS];
        ax[0].hi = 1.3 * p[LF_P_FS];
        ax[0].n = SURF_N2D;
        ax[0].log = 0;
        snprintf(ax[1].name, sizeof ax[1].name, "vs");
        ax[1].lo = 0.2 * p[LF_P_VS];
        ax[1].hi = 5.0 * p[LF_P_VS];
        ax[1].n = SURF_N2D;
        ax[1].log = 1;
        return 2;
    }
}

/* Scans surface `which` over all histories, the SSR grids summed. */
static int surface_compute(const lf_fit_result *r, const lf_history *const *h, size_t nh,
                           size_t which, lf_scan_result **out, lf_error *err)
{
    lf_scan_axis ax[2];
    size_t naxes = surface_axes(r, h, nh, which, ax), f, k, ncell, nsamp = 0;
    lf_scan_result *s = NULL;
    double *sum = NULL, secs = 0.0;
    int rc;

    *out = NULL;
    if (!(s = lf_scan_result_alloc(r->params->model, r->params->value, ax, naxes, err)))
        return err ? err->status : LF_EUSAGE;
    if (nh == 1) {
        if ((rc = lf_scan_evaluate(s, h[0], NULL, err)) != LF_OK)
            goto fail;
        *out = s;
        return LF_OK;
    }
    ncell = s->n0 * s->n1;
    if (!(sum = calloc(ncell, sizeof *sum))) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory while scanning");
        goto fail;
    }
    for (f = 0; f < nh; f++) {
        if ((rc = lf_scan_evaluate(s, h[f], NULL, err)) != LF_OK)
            goto fail;
        for (k = 0; k < ncell; k++)
            sum[k] += s->ssr[k]; /* NaN (invalid set) stays NaN */
        nsamp += s->n_samples;
        secs += s->seconds;
    }
    memcpy(s->ssr, sum, ncell * sizeof *sum);
    if ((rc = lf_scan_result_minima(s, err)) != LF_OK)
        goto fail;
    s->n_samples = nsamp;
    s->seconds = secs;
    s->evaluated = 1;
    free(sum);
    *out = s;
    return LF_OK;
fail:
    free(sum);
    lf_scan_result_free(s);
    return rc;
}

/* Grid index of axis a nearest to value v. */
static size_t nearest_index(const lf_scan_result *s, size_t a, double v)
{
    size_t k, best = 0, n = s->axis[a].n;
    double bd = INFINITY;
    for (k = 0; k < n; k++) {
        double d = s->axis[a].log && v > 0 ? fabs(log(s->values[a][k] / v))
                                           : fabs(s->values[a][k] - v);
        if (d < bd) {
            bd = d;
            best = k;
        }
    }
    return best;
}

static size_t grid_steps(const lf_scan_result *s, const lf_scan_minimum *m, const double *fit)
{
    size_t a, steps = 0;
    for (a = 0; a < s->ndim; a++) {
        size_t ia = a == 0 ? m->i : m->j;
        size_t fa = nearest_index(s, a, fit[s->index[a]]);
        size_t d = ia > fa ? ia - fa : fa - ia;
        if (d > steps)
            steps = d;
    }
    return steps;
}

/* ------------------------------------------------------- paths, links */

/* mkdir -p.  LF_ECANTCREAT naming the part that failed. */
static int make_dirs(const char *dir, lf_error *err)
{
    char *buf;
    size_t n, k;
    struct stat st;
    int rc = LF_OK;
    if (!dir || !*dir)
        return lf_error_set(err, LF_ECANTCREAT, "no figure directory given");
    n = strlen(dir);
    if (!(buf = malloc(n + 1)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    memcpy(buf, dir, n + 1);
    for (k = 1; k <= n; k++) {
        if (buf[k] != '/' && buf[k] != '\0')
            continue;
        {
            char c = buf[k];
            buf[k] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) {
                rc = lf_error_set(err, LF_ECANTCREAT, "%s: cannot create the directory: %s", buf,
                                  strerror(errno));
                goto done;
            }
            buf[k] = c;
        }
    }
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode))
        rc = lf_error_set(err, LF_ECANTCREAT, "%s: not a directory", dir);
done:
    free(buf);
    return rc;
}

/* Splits an absolute, lexically normalised version of path into its
 * components (".", "" dropped, ".." resolved) in buf; returns the count
 * or -1.  comps[k] point into buf. */
#define MAXCOMP 128
static int path_components(const char *path, char *buf, size_t size, char **comps)
{
    char cwd[4096];
    int n = 0;
    char *s, *save = NULL;
    if (path[0] == '/')
        snprintf(buf, size, "%s", path);
    else {
        if (!getcwd(cwd, sizeof cwd))
            return -1;
        if ((size_t)snprintf(buf, size, "%s/%s", cwd, path) >= size)
            return -1;
    }
    for (s = strtok_r(buf, "/", &save); s; s = strtok_r(NULL, "/", &save)) {
        if (strcmp(s, ".") == 0)
            continue;
        if (strcmp(s, "..") == 0) {
            if (n > 0)
                n--;
            continue;
        }
        if (n == MAXCOMP)
            return -1;
        comps[n++] = s;
    }
    return n;
}

/* The figure directory as seen from the report's directory. */
static void figures_link(const char *report_path, const char *dir, char *out, size_t size)
{
    char rb[4200], db[4200];
    char *rc[MAXCOMP], *dc[MAXCOMP];
    int nr, nd, common = 0, k;
    size_t len = 0;
    snprintf(out, size, "%s", dir);
    if (!report_path)
        return;
    nr = path_components(report_path, rb, sizeof rb, rc);
    nd = path_components(dir, db, sizeof db, dc);
    if (nr < 1 || nd < 0)
        return;
    nr--; /* the report's directory */
    while (common < nr && common < nd && strcmp(rc[common], dc[common]) == 0)
        common++;
    out[0] = '\0';
    for (k = common; k < nr && len + 4 < size; k++)
        len += (size_t)snprintf(out + len, size - len, "../");
    for (k = common; k < nd && len + 2 < size; k++)
        len += (size_t)snprintf(out + len, size - len, "%s%s", dc[k], k + 1 < nd ? "/" : "");
    if (len > 0 && out[len - 1] == '/')
        out[--len] = '\0';
    if (!out[0])
        snprintf(out, size, ".");
}

static void md_image(FILE *fp, const char *alt, const char *link_dir, const char *file)
{
    int angle = strpbrk(link_dir, " ()<>") != NULL;
    fprintf(fp, "![%s](%s%s/%s%s)\n", alt, angle ? "<" : "", link_dir, file, angle ? ">" : "");
}

const char *lf_plot_fit_name(const char *which, size_t k, char *buf, size_t size)
{
    size_t s;
    if (!which || !buf || size == 0)
        return NULL;
    if (strcmp(which, "force") == 0 || strcmp(which, "residual-velocity") == 0) {
        snprintf(buf, size, "fit-%zu-%s.png", k + 1, which);
        return buf;
    }
    for (s = 0; s < NSURF; s++)
        if (strcmp(which, SURF_KEY[s]) == 0) {
            snprintf(buf, size, "surface-%s.png", SURF_KEY[s]);
            return buf;
        }
    return NULL;
}

/* ------------------------------------------------------ the Markdown */

void lf_report_fit_default_options(lf_report_fit_options *opt)
{
    if (!opt)
        return;
    memset(opt, 0, sizeof *opt);
    opt->surfaces = 1;
}

static void md_data(FILE *fp, const lf_history *const *h, size_t nh, const char *link)
{
    size_t f, i;
    fprintf(fp, "## Data\n\n");
    fprintf(fp, "| # | file | samples | counted | duration [s] | rate [Hz] | stroke peak "
                "[mm] | velocity peak [mm/s] | force range [kN] | force noise [N] |\n");
    fprintf(fp, "|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|\n");
    for (f = 0; f < nh; f++) {
        const lf_history *hf = h[f];
        double xp = 0.0, vp = 0.0, fmin = INFINITY, fmax = -INFINITY;
        double dur = hf->t[hf->n - 1] - hf->t[0];
        for (i = 0; i < hf->n; i++) {
            if (hf->mask && !hf->mask[i])
                continue;
            if (fabs(hf->x_raw[i]) > xp)
                xp = fabs(hf->x_raw[i]);
            if (fabs(hf->v[i]) > vp)
                vp = fabs(hf->v[i]);
            if (hf->f[i] < fmin)
                fmin = hf->f[i];
            if (hf->f[i] > fmax)
                fmax = hf->f[i];
        }
        fprintf(fp, "| %zu | ", f + 1);
        md_text(fp, hf->source ? base_name(hf->source) : "(unnamed)");
        fprintf(fp, " | %zu | %zu | %.4g | %.4g | %.4g | %.4g | %.4g … %.4g | %.4g |\n", hf->n,
                lf_history_count(hf), dur, dur > 0 ? (double)(hf->n - 1) / dur : NAN, 1e3 * xp,
                1e3 * vp, 1e-3 * fmin, 1e-3 * fmax, lf_force_noise_estimate(hf));
    }
    fprintf(fp, "\n");
    for (f = 0; f < nh; f++) {
        const lf_history *hf = h[f];
        fprintf(fp, "%zu. ", f + 1);
        md_code(fp, hf->source ? hf->source : "(unnamed)");
        fprintf(fp, "  \n   sha256 ");
        if (hf->sha256[0])
            md_code(fp, hf->sha256);
        else
            fprintf(fp, "(none: not read from a file)");
        if (hf->columns[0]) {
            fprintf(fp, "  \n   columns: ");
            md_text(fp, hf->columns);
        }
        fprintf(fp, "  \n   velocity: %s", hf->smooth_width > 0 ? "differenced from the stroke "
                                                                 "smoothed over"
                                                               : "differenced from the stroke");
        if (hf->smooth_width > 0)
            fprintf(fp, " %.3g ms", 1e3 * hf->smooth_width);
        fprintf(fp, "; %zu of %zu samples count in the fit\n", lf_history_count(hf), hf->n);
    }
    fprintf(fp, "\n");
    if (link) {
        char name[64];
        fprintf(fp, "Measured and model force, residual and force–stroke loops; the residual "
                    "against velocity:\n\n");
        for (f = 0; f < nh; f++) {
            char alt[96];
            snprintf(alt, sizeof alt, "file %zu: force, residual, loops", f + 1);
            md_image(fp, alt, link, lf_plot_fit_name("force", f, name, sizeof name));
            fprintf(fp, "\n");
            snprintf(alt, sizeof alt, "file %zu: residual against velocity", f + 1);
            md_image(fp, alt, link, lf_plot_fit_name("residual-velocity", f, name, sizeof name));
            fprintf(fp, "\n");
        }
    }
}

static void md_quality(FILE *fp, const lf_fit_result *r, const lf_history *const *h, size_t nh)
{
    const lf_fit_info *fi = &r->params->fit;
    double noise = combined_noise(h, nh), ratio = r->rms / noise;
    size_t f;
    fprintf(fp, "## Fit quality\n\n");
    fprintf(fp, "| quantity | value |\n|---|--:|\n");
    fprintf(fp, "| residuals n | %zu |\n", r->n);
    fprintf(fp, "| free parameters | %zu of %zu |\n", r->nfree, r->np);
    fprintf(fp, "| SSR [N²] | %.6g |\n", r->ssr);
    fprintf(fp, "| rms residual [N] | %.6g |\n", r->rms);
    fprintf(fp, "| rms residual [kip] | %.5g |\n", r->rms / N_PER_KIP);
    fprintf(fp, "| rel_rms (rms / rms force) | %.4g (%.3g %%) |\n", fi->rel_rms,
            100.0 * fi->rel_rms);
    fprintf(fp, "| residual std. deviation s = √(SSR/(n−p)) [N] | %.6g |\n", r->sigma);
    if (nh > 1)
        for (f = 0; f < nh; f++)
            fprintf(fp, "| force noise, file %zu [N] | %.5g |\n", f + 1,
                    lf_force_noise_estimate(h[f]));
    fprintf(fp, "| force noise (model-free estimate) [N] | %.5g |\n", noise);
    fprintf(fp, "| rms / noise | %.4g |\n", ratio);
    fprintf(fp, "| AIC | %.8g |\n", fi->aic);
    fprintf(fp, "| BIC | %.8g |\n\n", fi->bic);
    fprintf(fp, "The noise estimate comes from the fourth differences of the measured force "
                "alone (no model), so rms / noise says how much of the residual is "
                "structure: ");
    if (!isfinite(ratio))
        fprintf(fp, "it cannot be computed here (too few samples or no noise).\n\n");
    else if (ratio < 1.1)
        fprintf(fp, "at %.3g the residual is at the noise floor — the model explains "
                    "everything in the force but the noise.\n\n",
                ratio);
    else if (ratio < 1.5)
        fprintf(fp, "at %.3g a little structure is left beyond the noise; "
                    "`lugrefit diagnose` shows where.\n\n",
                ratio);
    else
        fprintf(fp, "at %.3g most of the residual is not noise — the model misses something "
                    "(run `lugrefit diagnose` to see which effect).\n\n",
                ratio);
    fprintf(fp, "AIC = n·ln(SSR/n) + 2k and BIC = n·ln(SSR/n) + k·ln n (k = %zu free "
                "parameters) only mean something as differences between models fitted to the "
                "same data (`lugrefit compare`): lower is better.\n\n",
            r->nfree);
}

static void md_params(FILE *fp, const lf_fit_result *r)
{
    const lf_paramset *ps = r->params;
    const lf_model *m = ps->model;
    size_t j, nexp = 0;
    fprintf(fp, "## Parameters\n\n");
    fprintf(fp, "| parameter | value | unit | stderr | rel. stderr | 95 %% interval | "
                "identifiable | between-sample shift | fixed | at bound |\n");
    fprintf(fp, "|---|--:|---|--:|--:|---|:-:|--:|:-:|:-:|\n");
    for (j = 0; j < m->np; j++) {
        char v[32], se[32], rel[32], lo[32], hi[32];
        const char *idf;
        fmt_g(v, sizeof v, 6, ps->value[j]);
        fmt_g(se, sizeof se, 3, ps->stderr_[j]);
        if (isfinite(ps->stderr_[j]) && ps->value[j] != 0.0)
            snprintf(rel, sizeof rel, "%.3g %%", 100.0 * ps->stderr_[j] / fabs(ps->value[j]));
        else
            snprintf(rel, sizeof rel, "–");
        fmt_g(lo, sizeof lo, 5, ps->ci_lo[j]);
        fmt_g(hi, sizeof hi, 5, ps->ci_hi[j]);
        idf = ps->fixed[j] ? "–" : ps->identifiable[j] > 0 ? "yes"
                               : ps->identifiable[j] == 0  ? "**no**"
                                                           : "?";
        fprintf(fp, "| %s | %s | %s | %s | %s | ", m->param[j].name, v, m->param[j].unit, se,
                rel);
        if (isfinite(ps->ci_lo[j]) && isfinite(ps->ci_hi[j]))
            fprintf(fp, "[%s, %s]", lo, hi);
        else
            fprintf(fp, "–");
        {
            char bt[48] = "–";
            if (!ps->fixed[j] && isfinite(ps->between_shift[j]) && isfinite(ps->stderr_[j]) &&
                ps->stderr_[j] > 0)
                snprintf(bt, sizeof bt, ps->between_sensitive[j] > 0 ? "**%.2g se**" : "%.2g se",
                         fabs(ps->between_shift[j]) / ps->stderr_[j]);
            fprintf(fp, " | %s | %s | %s | %s |\n", idf, bt, ps->fixed[j] ? "yes" : "no",
                    r->at_bound[j] ? "**yes**" : "no");
        }
    }
    fprintf(fp, "\nValues are SI. A parameter is *identifiable* when its 95 %% interval is "
                "narrower than the value itself.");
    if (ps->fit.between_alt[0])
        fprintf(fp, " The *between-sample shift* is how far the estimate moves, in standard "
                    "errors, when the stroke between samples is taken %s instead of %s (the "
                    "fit redone under that assumption, linearised); above one it is bold and "
                    "explained below.",
                strcmp(ps->fit.between_alt, "linear") == 0 ? "as a straight line" : "as smooth",
                strcmp(ps->fit.between_alt, "linear") == 0 ? "as smooth" : "as a straight line");
    fprintf(fp, "\n\n");
    fprintf(fp, "### Identifiability\n\n");
    for (j = 0; j < m->np && j < LF_MODEL_MAX_PARAMS; j++)
        if (r->explain[j]) {
            fprintf(fp, "- ");
            md_text(fp, r->explain[j]);
            fprintf(fp, "\n");
            nexp++;
        }
    if (!nexp)
        fprintf(fp, "Every free parameter is determined by this test.\n");
    {
        size_t nb = 0;
        for (j = 0; j < m->np; j++)
            if (ps->between_note[j]) {
                if (!nb++)
                    fprintf(fp, "\n### What happens between samples\n\n");
                fprintf(fp, "- ");
                md_text(fp, ps->between_note[j]);
                fprintf(fp, "\n");
            }
        if (r->between_summary[0]) {
            if (!nb)
                fprintf(fp, "\n### What happens between samples\n\n");
            md_text(fp, r->between_summary);
            fprintf(fp, "\n");
        }
    }
    fprintf(fp, "\n### Warnings\n\n");
    if (r->warnings[0]) {
        md_text(fp, r->warnings);
        fprintf(fp, "\n\n");
    } else
        fprintf(fp, "None.\n\n");
}

static void md_corr(FILE *fp, const lf_fit_result *r)
{
    const lf_model *m = r->params->model;
    size_t a, b, np = m->np, strong = 0;
    fprintf(fp, "## Correlations\n\n");
    if (r->nfree < 2 || !r->corr) {
        fprintf(fp, "Fewer than two free parameters: no correlation matrix.\n\n");
        return;
    }
    fprintf(fp, "Correlation of the estimates of the free parameters (from the covariance "
                "s²·(JᵀJ)⁻¹). Values near ±1 mean the test cannot tell the two apart.\n\n|  |");
    for (b = 0; b < r->nfree; b++)
        fprintf(fp, " %s |", m->param[r->free_index[b]].name);
    fprintf(fp, "\n|---|");
    for (b = 0; b < r->nfree; b++)
        fprintf(fp, "--:|");
    fprintf(fp, "\n");
    for (a = 0; a < r->nfree; a++) {
        size_t ia = (size_t)r->free_index[a];
        fprintf(fp, "| **%s** |", m->param[ia].name);
        for (b = 0; b < r->nfree; b++) {
            double c = r->corr[ia * np + (size_t)r->free_index[b]];
            if (isfinite(c))
                fprintf(fp, " %+.3f |", c);
            else
                fprintf(fp, " – |");
        }
        fprintf(fp, "\n");
    }
    fprintf(fp, "\n");
    for (a = 0; a < r->nfree; a++)
        for (b = a + 1; b < r->nfree; b++) {
            size_t ia = (size_t)r->free_index[a], ib = (size_t)r->free_index[b];
            double c = r->corr[ia * np + ib];
            if (isfinite(c) && fabs(c) > 0.9) {
                fprintf(fp, "%s%s and %s (%+.3f)", strong ? ", " : "Strongly correlated: ",
                        m->param[ia].name, m->param[ib].name, c);
                strong++;
            }
        }
    if (strong)
        fprintf(fp, ".\n\n");
    else
        fprintf(fp, "No pair is correlated beyond ±0.9.\n\n");
}

static const char *surface_title(size_t which)
{
    switch (which) {
    case 0:
        return "SSR against sigma0 (bristle stiffness)";
    case 1:
        return "SSR against sigma1 (micro-damping)";
    case 2:
        return "SSR against sigma2 (viscous friction)";
    default:
        return "SSR over Fs and vs (stiction level × Stribeck velocity)";
    }
}

static void md_surface(FILE *fp, const lf_fit_result *r, const lf_history *const *h, size_t nh,
                       size_t which, int width, const char *link)
{
    lf_scan_result *s = NULL;
    lf_error e;
    const double *p = r->params->value;
    const lf_model *m = r->params->model;
    size_t a, k;
    char name[64];

    lf_error_clear(&e);
    fprintf(fp, "### %s\n\n", surface_title(which));
    if (surface_compute(r, h, nh, which, &s, &e) != LF_OK) {
        fprintf(fp, "Not computed: ");
        md_text(fp, e.msg);
        fprintf(fp, "\n\n");
        return;
    }
    for (a = 0; a < s->ndim; a++) {
        char lab[96];
        rp_axis_label(s, a, lab, sizeof lab);
        fprintf(fp, "%s%s from %.4g to %.4g, %zu points%s", a ? "; " : "", lab, s->axis[a].lo,
                s->axis[a].hi, s->axis[a].n, s->axis[a].log ? " (log-spaced)" : "");
    }
    fprintf(fp, "; the other parameters held at the fit; %zu samples, %.2g s.\n\n", s->n_samples,
            s->seconds);
    fprintf(fp, "```text\n");
    if (lf_report_surface_text(fp, s, width, LF_REPORT_SCALE_LOG, &e) != LF_OK)
        fprintf(fp, "(no drawing: %s)\n", e.msg);
    fprintf(fp, "```\n\n```text\n");
    (void)lf_report_minima_table(fp, s, 5, &e);
    fprintf(fp, "```\n\n");
    if (s->n_minima > 0) {
        const lf_scan_minimum *b = &s->minima[0];
        size_t steps = grid_steps(s, b, p);
        double lo = INFINITY, hi = -INFINITY;
        int outside = 0, at_zero = 0;
        for (a = 0; a < s->ndim; a++) {
            double v = p[s->index[a]];
            if (v < s->axis[a].lo - 1e-12 * fabs(s->axis[a].lo) ||
                v > s->axis[a].hi + 1e-12 * fabs(s->axis[a].hi)) {
                outside = 1;
                at_zero |= s->axis[a].log && v <= 0.0;
            }
        }
        for (k = 0; k < s->n0 * s->n1; k++)
            if (isfinite(s->ssr[k])) {
                lo = fmin(lo, s->ssr[k]);
                hi = fmax(hi, s->ssr[k]);
            }
        fprintf(fp, "Best grid point: ");
        for (a = 0; a < s->ndim; a++)
            fprintf(fp, "%s%s = %.5g %s", a ? ", " : "", s->axis[a].name,
                    s->values[a][a ? b->j : b->i], rp_axis_unit(s, a));
        fprintf(fp, "; the fit: ");
        for (a = 0; a < s->ndim; a++)
            fprintf(fp, "%s%s = %.5g %s", a ? ", " : "", s->axis[a].name, p[s->index[a]],
                    m->param[s->index[a]].unit);
        if (outside)
            fprintf(fp, " (outside the grid%s; %zu grid step%s from its nearest point). ",
                    at_zero ? ", which is log-spaced and cannot reach 0" : "", steps,
                    steps == 1 ? "" : "s");
        else
            fprintf(fp, " (%zu grid step%s apart). ", steps, steps == 1 ? "" : "s");
        if (hi > 0 && (hi - lo) <= 1e-3 * hi)
            fprintf(fp, "The SSR varies by only %.2g %% over the whole range: this test does "
                        "not determine %s.",
                    100.0 * (hi - lo) / hi, s->axis[0].name);
        else if (outside)
            fprintf(fp, "The SSR at the fit itself is %.6g N², %s the best grid point's %.6g N².",
                    r->ssr, r->ssr <= b->ssr ? "below" : "above", b->ssr);
        else if (steps <= 1)
            fprintf(fp, "The fit sits in the valley of this surface: SSR %.6g N² at the fit "
                        "(rms %.4g N), %.6g N² at the best grid point.",
                    r->ssr, r->rms, b->ssr);
        else
            fprintf(fp, "The lowest grid point lies away from the fit (SSR %.6g there against "
                        "%.6g N² at the fit): the valley is flat in this direction, or the fit "
                        "has not found its bottom.",
                    b->ssr, r->ssr);
        if (s->ndim == 1 && r->params->identifiable[s->index[0]] == 0 &&
            !r->params->fixed[s->index[0]])
            fprintf(fp, " The fit marks %s as not identifiable (see Identifiability above).",
                    s->axis[0].name);
        if (s->ndim == 2 && s->n_minima > 1)
            fprintf(fp, " There %s %zu other local minim%s, the next at Fs = %.5g N, "
                        "vs = %.4g m/s with %.3g × the best SSR — a local fitter started there "
                        "could stop there (the thesis found two minima in this plane).",
                    s->n_minima == 2 ? "is" : "are", s->n_minima - 1,
                    s->n_minima == 2 ? "um" : "a", s->values[0][s->minima[1].i],
                    s->values[1][s->minima[1].j], b->ssr > 0 ? s->minima[1].ssr / b->ssr : NAN);
        fprintf(fp, "\n\n");
    }
    if (link) {
        md_image(fp, surface_title(which), link,
                 lf_plot_fit_name(SURF_KEY[which], 0, name, sizeof name));
        fprintf(fp, "\n");
    }
    lf_scan_result_free(s);
}

int lf_report_fit_markdown(FILE *fp, const lf_fit_result *r, const lf_history *const *h,
                           size_t nh, const lf_report_fit_options *opt, lf_error *err)
{
    lf_report_fit_options o;
    const lf_paramset *ps;
    const lf_model *m;
    char link[4200], when[64] = "";
    const char *lk = NULL;
    size_t j, nid = 0, nnot = 0, w;
    double noise;
    int rc;

    if (!fp)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_fit_markdown: NULL stream");
    if ((rc = check_fit_args(r, h, nh, "lf_report_fit_markdown", err)) != LF_OK)
        return rc;
    if (opt)
        o = *opt;
    else
        lf_report_fit_default_options(&o);
    w = o.width >= 40 && o.width <= 200 ? (size_t)o.width : 76;
    ps = r->params;
    m = ps->model;
    if (o.figures) {
        figures_link(o.report_path, o.figures, link, sizeof link);
        lk = link;
    }
    {
        time_t now = time(NULL);
        struct tm tmv;
        if (gmtime_r(&now, &tmv))
            strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", &tmv);
    }

    /* title, provenance, summary */
    if (o.title)
        fprintf(fp, "# %s\n\n", o.title);
    else {
        fprintf(fp, "# Fit report: %s on ", m->name);
        md_text(fp, h[0]->source ? base_name(h[0]->source) : "(unnamed data)");
        if (nh > 1)
            fprintf(fp, " and %zu more file%s", nh - 1, nh > 2 ? "s" : "");
        fprintf(fp, "\n\n");
    }
    fprintf(fp, "Written by lugrefit %s%s%s.\n\n", lf_version(), when[0] ? " on " : "", when);
    if (o.command) {
        const char *c;
        fprintf(fp, "```sh\n");
        for (c = o.command; *c; c++) /* verbatim: no escapes inside a fence */
            fputc(*c == '\n' || *c == '\r' ? ' ' : *c, fp);
        fprintf(fp, "\n```\n\n");
    }
    noise = combined_noise(h, nh);
    for (j = 0; j < m->np; j++)
        if (!ps->fixed[j]) {
            if (ps->identifiable[j] > 0)
                nid++;
            else if (ps->identifiable[j] == 0)
                nnot++;
        }
    fprintf(fp, "**Summary.** rms residual %.4g N (%.4g kip), %.3g %% of the rms force", r->rms,
            r->rms / N_PER_KIP, 100.0 * ps->fit.rel_rms);
    if (isfinite(noise) && noise > 0)
        fprintf(fp, "; %.3g × the force noise", r->rms / noise);
    fprintf(fp, ". %zu free parameter%s, %zu identifiable", r->nfree, r->nfree == 1 ? "" : "s",
            nid);
    {
        size_t c = 0;
        for (j = 0; j < m->np; j++)
            if (!ps->fixed[j] && ps->between_sensitive[j] > 0)
                fprintf(fp, "%s%s", c++ ? ", " : "; set by what happens between samples: ",
                        m->param[j].name);
    }
    if (nnot) {
        size_t c = 0;
        fprintf(fp, "; not determined by this test: ");
        for (j = 0; j < m->np; j++)
            if (!ps->fixed[j] && ps->identifiable[j] == 0)
                fprintf(fp, "%s%s", c++ ? ", " : "", m->param[j].name);
    }
    fprintf(fp, ". %s%s\n\n", r->converged ? "The local solver converged." :
                                             "**The local solver did not report convergence.**",
            r->warnings[0] ? " See the warnings." : "");

    md_data(fp, h, nh, lk);

    /* method */
    fprintf(fp, "## Method\n\n");
    fprintf(fp, "- model `%s`, method `%s`", m->name, r->method);
    if (ps->fit.method[0] && strcmp(ps->fit.method, r->method) != 0)
        fprintf(fp, " (`%s`)", ps->fit.method);
    fprintf(fp, "\n- %zu grid points, %zu model evaluations, %zu solver iterations; %s\n",
            r->grid_points, r->evaluations, r->iterations,
            r->converged ? "converged" : "**not converged**");
    if (r->solver_message[0]) {
        fprintf(fp, "- solver: ");
        md_text(fp, r->solver_message);
        fprintf(fp, "\n");
    }
    fprintf(fp, "- wall time %.3g s\n\n", r->seconds);

    md_quality(fp, r, h, nh);
    md_params(fp, r);
    md_corr(fp, r);

    if (o.surfaces) {
        size_t s;
        fprintf(fp, "## Residual surfaces\n\n");
        fprintf(fp, "The sum of squared residuals SSR = Σ (measured − model)² [N²] with one or "
                    "two parameters varied and the others held at the fitted values — the "
                    "study of the thesis's §4.2–4.5 (SSR against σ0, σ1, σ2 and over the Fs–vs "
                    "plane), redone around this fit. A narrow valley at the fit means the "
                    "parameter is pinned down, a flat curve that the test does not determine "
                    "it, several minima that a fitter could stop in the wrong one. In the "
                    "text drawings low SSR is blank and high '@'; digits mark the local "
                    "minima by rank.\n\n");
        for (s = 0; s < NSURF; s++)
            md_surface(fp, r, h, nh, s, (int)w, lk);
    }
    return rp_stream_check(fp, err);
}

/* ----------------------------------------------------------- figures */

/* Binned mean and rms of y over x in nb bins spanning [-xm, xm]. */
static void binned(const double *x, const double *y, size_t n, double xm, size_t nb,
                   double *xc, double *mean, double *rms, size_t *cnt)
{
    size_t i, b;
    for (b = 0; b < nb; b++) {
        xc[b] = -xm + (2.0 * xm) * ((double)b + 0.5) / (double)nb;
        mean[b] = rms[b] = 0.0;
        cnt[b] = 0;
    }
    for (i = 0; i < n; i++) {
        double u;
        if (!isfinite(x[i]) || !isfinite(y[i]))
            continue;
        u = (x[i] + xm) / (2.0 * xm) * (double)nb;
        b = u <= 0 ? 0 : (u >= (double)nb ? nb - 1 : (size_t)u);
        mean[b] += y[i];
        rms[b] += y[i] * y[i];
        cnt[b]++;
    }
    for (b = 0; b < nb; b++)
        if (cnt[b]) {
            mean[b] /= (double)cnt[b];
            rms[b] = sqrt(rms[b] / (double)cnt[b]);
        }
}

#define NBINS 41

static int plot_residual_velocity(const char *path, const lf_history *h, const double *fm,
                                  double vs, const char *title, lf_error *err)
{
    rp_figure *fig = NULL;
    PLFLT *x = NULL, *y = NULL;
    size_t n = 0, i, b;
    double xm = 0.0, ym = 0.0, fscale, xc[NBINS], mu[NBINS], rm[NBINS];
    size_t cnt[NBINS];
    const char *funit;
    char lab[64], sub[256];
    int rc;

    x = malloc(h->n * sizeof *x);
    y = malloc(h->n * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return lf_error_set(err, LF_EINTERNAL, "out of memory while drawing");
    }
    for (i = 0; i < h->n; i++) {
        double rr = h->f[i] - fm[i];
        if ((h->mask && !h->mask[i]) || !isfinite(rr) || !isfinite(h->v[i]))
            continue;
        x[n] = 1e3 * h->v[i]; /* mm/s */
        y[n] = rr;
        xm = fmax(xm, fabs(x[n]));
        ym = fmax(ym, fabs(rr));
        n++;
    }
    fscale = ym >= 1000.0 ? 1e-3 : 1.0;
    funit = fscale < 1.0 ? "kN" : "N";
    for (i = 0; i < n; i++)
        y[i] *= fscale;
    ym *= fscale;
    if (!(xm > 0))
        xm = 1.0;
    if (!(ym > 0))
        ym = 1.0;
    binned(x, y, n, xm, NBINS, xc, mu, rm, cnt);
    snprintf(sub, sizeof sub,
             "%zu samples · red: mean and ± rms of the residual per velocity bin · "
             "grey: ±vs = ±%.3g mm/s",
             n, 1e3 * vs);

    if ((rc = rp_figure_begin(&fig, path, 1100, 700, err)) != LF_OK)
        goto done;
    plvpor(0.11, 0.96, 0.12, 0.85);
    plwind(-1.04 * xm, 1.04 * xm, -1.08 * ym, 1.08 * ym);
    rp_figure_axes(fig, 0, -1.04 * xm, 1.04 * xm, 0, -1.08 * ym, 1.08 * ym, 1, 1);
    snprintf(lab, sizeof lab, "residual = measured − model [%s]", funit);
    rp_figure_labels(fig, "velocity [mm/s]", lab, NULL);
    rp_figure_titles(title, sub);
    {
        PLFLT zx[2] = {-1.04 * xm, 1.04 * xm}, zy[2] = {0.0, 0.0};
        plcol0(RP_C_ZERO);
        plline(2, zx, zy);
    }
    if (isfinite(vs) && 1e3 * vs < xm) {
        PLFLT vy[2] = {-1.08 * ym, 1.08 * ym}, vx[2];
        plcol0(RP_C_ZERO);
        pllsty(3);
        for (b = 0; b < 2; b++) {
            vx[0] = vx[1] = (b ? -1e3 : 1e3) * vs;
            plline(2, vx, vy);
        }
        pllsty(1);
        plschr(0.0, 0.8);
        plptex(1e3 * vs, 0.98 * ym, 0.0, 0.0, -0.25, "+vs");
        plptex(-1e3 * vs, 0.98 * ym, 0.0, 0.0, 1.25, "−vs");
        plschr(0.0, 1.0);
    }
    plcol0(RP_C_MEAS);
    plschr(0.0, 0.6);
    if (n)
        plstring((PLINT)n, x, y, "·");
    plschr(0.0, 1.0);
    rp_binned_lines(NBINS, xc, mu, rm, cnt);
    rc = LF_OK;
done:
    rc = fig ? rp_figure_end(fig, path, rc, err) : rc;
    free(x);
    free(y);
    return rc;
}

static int join_path(char *buf, size_t size, const char *dir, const char *name, lf_error *err)
{
    size_t n = strlen(dir);
    int slash = n > 0 && dir[n - 1] == '/';
    if ((size_t)snprintf(buf, size, "%s%s%s", dir, slash ? "" : "/", name) >= size)
        return lf_error_set(err, LF_ECANTCREAT, "%s: path too long", dir);
    return LF_OK;
}

int lf_plot_fit(const char *dir, const lf_fit_result *r, const lf_history *const *h, size_t nh,
                lf_error *err)
{
    char path[4200], name[64], title[640];
    double *fm = NULL;
    lf_scan_result *s = NULL;
    const lf_model *m;
    size_t f, k, nmax = 0;
    int rc;

    if ((rc = check_fit_args(r, h, nh, "lf_plot_fit", err)) != LF_OK)
        return rc;
    if ((rc = make_dirs(dir, err)) != LF_OK)
        return rc;
    m = r->params->model;
    for (f = 0; f < nh; f++)
        if (h[f]->n > nmax)
            nmax = h[f]->n;
    if (!(fm = malloc(nmax * sizeof *fm)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    for (f = 0; f < nh; f++) {
        lf_plot_options po;
        const char *src = h[f]->source ? base_name(h[f]->source) : "data";
        if ((rc = lf_replay(m, r->params->value, h[f], fm, NULL, err)) != LF_OK)
            goto done;
        lf_plot_default_options(&po);
        if (nh > 1)
            snprintf(title, sizeof title, "Fit of %s, file %zu of %zu: %s", m->name, f + 1, nh,
                     src);
        else
            snprintf(title, sizeof title, "Fit of %s: %s", m->name, src);
        po.title = title;
        if ((rc = join_path(path, sizeof path, dir, lf_plot_fit_name("force", f, name, sizeof name),
                            err)) != LF_OK ||
            (rc = lf_plot_replay(path, h[f], fm, &po, err)) != LF_OK)
            goto done;
        snprintf(title, sizeof title, "Residual against velocity: %s", src);
        if ((rc = join_path(path, sizeof path, dir,
                            lf_plot_fit_name("residual-velocity", f, name, sizeof name), err)) !=
                LF_OK ||
            (rc = plot_residual_velocity(path, h[f], fm, r->params->value[LF_P_VS], title,
                                         err)) != LF_OK)
            goto done;
    }
    for (k = 0; k < NSURF; k++) {
        lf_plot_options po;
        lf_plot_default_options(&po);
        if ((rc = surface_compute(r, h, nh, k, &s, err)) != LF_OK)
            goto done;
        po.title = surface_title(k);
        po.scale = LF_REPORT_SCALE_LOG; /* as in the report: the valley's depth in decades */
        if ((rc = join_path(path, sizeof path, dir,
                            lf_plot_fit_name(SURF_KEY[k], 0, name, sizeof name), err)) != LF_OK ||
            (rc = lf_plot_surface(path, s, &po, err)) != LF_OK)
            goto done;
        lf_scan_result_free(s);
        s = NULL;
    }
    rc = LF_OK;
done:
    lf_scan_result_free(s);
    free(fm);
    return rc;
}

/* ------------------------------------------------------------ compare */

static const char *const REGIME[LF_REPORT_NREGIMES] = {"sticking", "sliding +", "sliding -",
                                                       "near reversal"};

/* Regime flags of every sample: bit k set when the sample is in regime k
 * (counted samples only; 0 for the others). */
static int regime_flags(const lf_history *h, unsigned char *fl)
{
    size_t i, n = h->n, last = 0;
    double vmax = 0.0, thr;
    int lastsign = 0;
    for (i = 0; i < n; i++)
        if ((!h->mask || h->mask[i]) && isfinite(h->v[i]))
            vmax = fmax(vmax, fabs(h->v[i]));
    thr = 0.02 * vmax;
    for (i = 0; i < n; i++) {
        double v = h->v[i];
        fl[i] = 0;
        if ((h->mask && !h->mask[i]) || !isfinite(v))
            continue;
        if (!(vmax > 0) || fabs(v) < thr)
            fl[i] = 1;
        else
            fl[i] = v > 0 ? 2 : 4;
    }
    /* near reversal: from j-2 to i+2 around each sign change j -> i */
    for (i = 0; i < n; i++) {
        int sg = h->v[i] > 0 ? 1 : (h->v[i] < 0 ? -1 : 0);
        if (!sg)
            continue;
        if (lastsign && sg != lastsign) {
            size_t a = last >= 2 ? last - 2 : 0, b = i + 2 < n ? i + 2 : n - 1, k;
            for (k = a; k <= b; k++)
                if (fl[k])
                    fl[k] |= 8;
        }
        lastsign = sg;
        last = i;
    }
    return LF_OK;
}

int lf_report_compare_stats(const lf_history *h, const lf_paramset *set, lf_compare_stats *st,
                            lf_error *err)
{
    double *fm = NULL, ss[LF_REPORT_NREGIMES] = {0}, ff = 0.0;
    unsigned char *fl = NULL;
    size_t i, j, k;
    int rc;

    if (!h || !set || !set->model || !set->value || !st)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_compare_stats: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "%s: the history has no measured force to compare "
                                           "against",
                            h->source ? h->source : "data");
    memset(st, 0, sizeof *st);
    fm = malloc(h->n * sizeof *fm);
    fl = malloc(h->n);
    if (!fm || !fl) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    if ((rc = lf_replay(set->model, set->value, h, fm, NULL, err)) != LF_OK) {
        if (rc != LF_EINTERNAL)
            rc = LF_EDATA;
        goto done;
    }
    regime_flags(h, fl);
    for (k = 0; k < LF_REPORT_NREGIMES; k++)
        st->regime_name[k] = REGIME[k];
    for (i = 0; i < h->n; i++) {
        double rr;
        if (h->mask && !h->mask[i])
            continue;
        rr = h->f[i] - fm[i];
        st->n++;
        st->ssr += rr * rr;
        ff += h->f[i] * h->f[i];
        for (k = 0; k < LF_REPORT_NREGIMES; k++)
            if (fl[i] & (1u << k)) {
                st->regime_n[k]++;
                ss[k] += rr * rr;
            }
    }
    for (k = 0; k < LF_REPORT_NREGIMES; k++)
        st->regime_rms[k] = st->regime_n[k] ? sqrt(ss[k] / (double)st->regime_n[k]) : NAN;
    for (j = 0; j < set->model->np; j++)
        if (!set->fixed || !set->fixed[j])
            st->k++;
    if (st->n == 0) {
        rc = lf_error_set(err, LF_EDATA, "no sample counts (check --window / --max-stroke)");
        goto done;
    }
    st->rms = sqrt(st->ssr / (double)st->n);
    st->rel_rms = ff > 0 ? sqrt(st->ssr / ff) : NAN;
    st->aic = (double)st->n * log(st->ssr / (double)st->n) + 2.0 * (double)st->k;
    st->bic = (double)st->n * log(st->ssr / (double)st->n) + (double)st->k * log((double)st->n);
    st->noise = lf_force_noise_estimate(h);
    st->rms_over_noise = st->noise > 0 ? st->rms / st->noise : NAN;
    rc = LF_OK;
done:
    free(fm);
    free(fl);
    return rc;
}

static void compare_json(FILE *fp, const lf_history *h, const lf_compare_stats *st,
                         const char *const *names, const lf_paramset *const *sets, size_t nsets)
{
    size_t s, k;
    fputs("{\"data\": ", fp);
    if (h->source)
        json_str(fp, h->source);
    else
        fputs("null", fp);
    fprintf(fp, ", \"n\": %zu, \"noise_estimate\": ", st[0].n);
    json_num(fp, st[0].noise);
    fputs(", \"sets\": [", fp);
    for (s = 0; s < nsets; s++) {
        char def[32];
        snprintf(def, sizeof def, "set %zu", s + 1);
        fputs(s ? ", {\"name\": " : "{\"name\": ", fp);
        json_str(fp, names && names[s] ? names[s] : def);
        fputs(", \"model\": ", fp);
        json_str(fp, sets[s]->model->name);
        fprintf(fp, ", \"k\": %zu, \"n\": %zu, \"ssr\": ", st[s].k, st[s].n);
        json_num(fp, st[s].ssr);
        fputs(", \"rms\": ", fp);
        json_num(fp, st[s].rms);
        fputs(", \"rel_rms\": ", fp);
        json_num(fp, st[s].rel_rms);
        fputs(", \"aic\": ", fp);
        json_num(fp, st[s].aic);
        fputs(", \"bic\": ", fp);
        json_num(fp, st[s].bic);
        fputs(", \"rms_over_noise\": ", fp);
        json_num(fp, st[s].rms_over_noise);
        fputs(", \"regimes\": [", fp);
        for (k = 0; k < LF_REPORT_NREGIMES; k++) {
            fprintf(fp, "%s{\"name\": ", k ? ", " : "");
            json_str(fp, st[s].regime_name[k]);
            fprintf(fp, ", \"n\": %zu, \"rms\": ", st[s].regime_n[k]);
            json_num(fp, st[s].regime_rms[k]);
            fputc('}', fp);
        }
        fputs("]}", fp);
    }
    fputs("]}\n", fp);
}

/* One table row: label, then per set a value printed by fmt, '*' on the
 * lowest (when mark). */
static void compare_row(FILE *fp, const char *label, const double *v, size_t nsets, size_t colw,
                        const char *fmt, int mark)
{
    size_t s, best = (size_t)-1;
    if (mark)
        for (s = 0; s < nsets; s++)
            if (isfinite(v[s]) && (best == (size_t)-1 || v[s] < v[best]))
                best = s;
    fprintf(fp, "%-24s", label);
    for (s = 0; s < nsets; s++) {
        char buf[48];
        if (isfinite(v[s]))
            snprintf(buf, sizeof buf, fmt, v[s]);
        else
            snprintf(buf, sizeof buf, "-");
        fprintf(fp, "  %*s%s", (int)colw, buf, mark && s == best && nsets > 1 ? "*" : " ");
    }
    fputc('\n', fp);
}

static int compare_text(FILE *fp, const lf_history *h, const lf_compare_stats *st,
                        const char *const *names, const lf_paramset *const *sets, size_t nsets,
                        lf_error *err)
{
    size_t s, k, colw = 12;
    double *v = malloc(nsets * sizeof *v);
    double amin = INFINITY, bmin = INFINITY;
    char shown[64];
    if (!v)
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    for (s = 0; s < nsets; s++) {
        size_t l = names && names[s] ? strlen(base_name(names[s])) : 6;
        if (l > colw)
            colw = l < 24 ? l : 24;
    }
    fprintf(fp, "compare on %s: %zu samples counted", h->source ? h->source : "(data)",
            st[0].n);
    if (isfinite(st[0].noise))
        fprintf(fp, ", force noise %.4g N (model-free estimate)", st[0].noise);
    fprintf(fp, "\n\n%-24s", "");
    for (s = 0; s < nsets; s++) {
        const char *nm = names && names[s] ? base_name(names[s]) : NULL;
        if (!nm) {
            snprintf(shown, sizeof shown, "set %zu", s + 1);
            nm = shown;
        }
        if (strlen(nm) > colw) {
            /* the tail of the name; nm may point into `shown` itself */
            char tail[sizeof shown];
            snprintf(tail, sizeof tail, "%s", nm + strlen(nm) - (colw - 3));
            snprintf(shown, sizeof shown, "...%.*s", (int)(sizeof shown - 4), tail);
            nm = shown;
        }
        fprintf(fp, "  %*s ", (int)colw, nm);
    }
    fprintf(fp, "\n%-24s", "model");
    for (s = 0; s < nsets; s++) {
        const char *mn = sets[s]->model->name;
        fprintf(fp, "  %*s ", (int)colw, strlen(mn) > colw ? mn + strlen(mn) - colw : mn);
    }
    fputc('\n', fp);
#define ROW(label, expr, fmt, mark)                                                            \
    do {                                                                                       \
        for (s = 0; s < nsets; s++)                                                            \
            v[s] = (expr);                                                                     \
        compare_row(fp, label, v, nsets, colw, fmt, mark);                                     \
    } while (0)
    ROW("free parameters k", (double)st[s].k, "%.0f", 0);
    ROW("samples n", (double)st[s].n, "%.0f", 0);
    ROW("rms [N]", st[s].rms, "%.5g", 1);
    ROW("rms [kip]", st[s].rms / N_PER_KIP, "%.4g", 1);
    ROW("rel_rms", st[s].rel_rms, "%.4g", 1);
    ROW("rms / noise", st[s].rms_over_noise, "%.4g", 1);
    ROW("AIC", st[s].aic, "%.7g", 1);
    ROW("BIC", st[s].bic, "%.7g", 1);
    for (s = 0; s < nsets; s++) {
        if (isfinite(st[s].aic))
            amin = fmin(amin, st[s].aic);
        if (isfinite(st[s].bic))
            bmin = fmin(bmin, st[s].bic);
    }
    if (nsets > 1) {
        ROW("delta AIC", st[s].aic - amin, "%.4g", 0);
        ROW("delta BIC", st[s].bic - bmin, "%.4g", 0);
    }
    fprintf(fp, "rms by regime [N]:\n");
    for (k = 0; k < LF_REPORT_NREGIMES; k++) {
        char lab[64];
        snprintf(lab, sizeof lab, "  %s (n=%zu)", REGIME[k], st[0].regime_n[k]);
        ROW(lab, st[s].regime_rms[k], "%.5g", 1);
    }
#undef ROW
    fprintf(fp, "\n%s"
                "regimes: sticking |v| < 2%% of max|v|; sliding +/- the rest by sign (the three\n"
                "partition the samples); near reversal = within 3 samples of a sign change of v\n"
                "(an overlay). AIC/BIC: lower is better; a difference below 2 is no evidence,\n"
                "above 10 decisive. rms / noise near 1: the residual is only noise.\n",
            nsets > 1 ? "* = best (lowest) in the row.\n" : "");
    free(v);
    return LF_OK;
}

int lf_report_compare(FILE *fp, const lf_history *h, const lf_paramset *const *sets,
                      const char *const *names, size_t nsets, int json, lf_error *err)
{
    lf_compare_stats *st = NULL;
    size_t s;
    int rc;

    if (!fp || !h || !sets || nsets == 0)
        return lf_error_set(err, LF_EINTERNAL, "lf_report_compare: NULL argument or no set");
    if (!(st = calloc(nsets, sizeof *st)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    for (s = 0; s < nsets; s++)
        if ((rc = lf_report_compare_stats(h, sets[s], &st[s], err)) != LF_OK) {
            char def[32];
            snprintf(def, sizeof def, "set %zu", s + 1);
            lf_error_prefix(err, names && names[s] ? names[s] : def);
            goto done;
        }
    if (json)
        compare_json(fp, h, st, names, sets, nsets);
    else if ((rc = compare_text(fp, h, st, names, sets, nsets, err)) != LF_OK)
        goto done;
    rc = rp_stream_check(fp, err);
done:
    free(st);
    return rc;
}
